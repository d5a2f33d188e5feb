//! GPU-vs-reference comparison: absolute, relative (with a floor) and ULP errors, non-finite and
//! negative counts, and the worst points with their coordinates.

use serde::Serialize;

use crate::grid::Grid;

/// The relative-error floor: |gpu - ref| / max(|ref|, REL_FLOOR · max|ref| of the same roughness).
/// Values far below a slice's peak carry no visual or physical weight and would make the ratio
/// meaningless where the reference underflows.
pub const REL_FLOOR: f64 = 1e-6;

/// One of the worst points.
#[derive(Clone, Debug, Serialize)]
pub struct Worst {
    /// Perceptual roughness.
    pub roughness: f64,
    /// α.
    pub alpha: f64,
    /// θi in degrees.
    pub theta_i: f64,
    /// θo in degrees.
    pub theta_o: f64,
    /// φ in degrees.
    pub phi: f64,
    /// φ_i in degrees (0 without a φ_i axis).
    pub phi_i: f64,
    /// 0, 1, 2 = R, G, B.
    pub channel: usize,
    /// Device value.
    pub gpu: f64,
    /// Reference value.
    pub reference: f64,
    /// Relative error (floored).
    pub rel_err: f64,
    /// ULP distance to the reference rounded to f32.
    pub ulp: u64,
}

/// The parity report (`vkbrdf parity --json`).
#[derive(Clone, Debug, Serialize)]
pub struct ParityReport {
    /// Model name.
    pub model: String,
    /// Variant key.
    pub variant: String,
    /// Device name.
    pub device: String,
    /// Evaluated points (each RGB).
    pub points: usize,
    /// Largest |gpu - ref|.
    pub max_abs_err: f64,
    /// Largest floored relative error, end to end: the device against f64 at the exact angles
    /// the grid names (what a user gets).
    pub max_rel_err: f64,
    /// Largest floored relative error against the f64 reference at the f32 inputs the kernel
    /// reads (what proves the kernel; not part of the verdict).
    pub rounded_input_rel_err: f64,
    /// The worst point of that comparison.
    pub rounded_input_worst: Option<Worst>,
    /// What the verdict judges: `end to end` (a catalogue model: its terms read well-conditioned
    /// inputs) or `rounded inputs` (a user file: its formulas are its own, so its f32 build is
    /// judged against its f64 build at the same inputs, and the end-to-end error is what its own
    /// formulation costs at the exact angles).
    pub judged: &'static str,
    /// The floor used, relative to each roughness slice's max |ref|.
    pub rel_floor: f64,
    /// ULP distance percentiles against the f64 reference rounded to f32.
    pub ulp_p50: u64,
    /// 99th percentile.
    pub ulp_p99: u64,
    /// Maximum.
    pub ulp_max: u64,
    /// Non-finite and negative counts, device side.
    pub gpu_nan: usize,
    /// Infinities, device side.
    pub gpu_inf: usize,
    /// Negative values, device side.
    pub gpu_negative: usize,
    /// NaNs, reference side.
    pub cpu_nan: usize,
    /// Infinities, reference side.
    pub cpu_inf: usize,
    /// Negative values, reference side.
    pub cpu_negative: usize,
    /// Relative change of the f64 reference when its inputs are the f32-rounded direction tables
    /// instead of exact f64 (the error that input rounding alone would add; not part of max_rel_err).
    pub input_rounding_rel_err: f64,
    /// The model's documented tolerance on max_rel_err.
    pub tolerance: f64,
    /// The judged error (`judged`) ≤ tolerance and no NaN/Inf/negative on either side.
    pub pass: bool,
    /// The ten worst points.
    pub worst: Vec<Worst>,
    /// Device kernel time (s).
    pub gpu_kernel_s: f64,
    /// CPU f64 time (s).
    pub cpu_f64_s: f64,
    /// Grid conventions.
    pub conventions: &'static str,
}

impl ParityReport {
    /// Whether the report passes at tolerance `t`: max_rel_err ≤ t and no NaN, Inf or negative
    /// value on either side.
    pub fn pass_at(&self, t: f64) -> bool {
        self.max_rel_err <= t
            && [
                self.gpu_nan,
                self.gpu_inf,
                self.gpu_negative,
                self.cpu_nan,
                self.cpu_inf,
                self.cpu_negative,
            ]
            .iter()
            .all(|&c| c == 0)
    }
}

/// Monotone integer image of an f32 (adjacent floats differ by 1).
fn ordered(x: f32) -> i64 {
    let b = x.to_bits() as i32;
    if b < 0 {
        -(i64::from(b & 0x7fff_ffff))
    } else {
        i64::from(b)
    }
}

/// ULP distance between two f32 values.
pub fn ulp_distance(a: f32, b: f32) -> u64 {
    (ordered(a) - ordered(b)).unsigned_abs()
}

/// Per-roughness floors: REL_FLOOR · max |ref| over each slice (at least the smallest normal f64).
pub fn floors(reference: &[f64], dirs: usize, roughs: usize) -> Vec<f64> {
    floors_at(reference, dirs, roughs, REL_FLOOR)
}

/// [`floors`] at `rel_floor` · max |ref| ([`crate::Model::rel_floor`]).
pub fn floors_at(reference: &[f64], dirs: usize, roughs: usize, rel_floor: f64) -> Vec<f64> {
    (0..roughs)
        .map(|j| {
            let s = &reference[j * dirs * 3..(j + 1) * dirs * 3];
            let m = s
                .iter()
                .filter(|x| x.is_finite())
                .fold(0.0f64, |a, &b| a.max(b.abs()));
            (rel_floor * m).max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// Max floored relative difference between two f64 arrays of the same grid.
pub fn max_rel(a: &[f64], b: &[f64], dirs: usize, roughs: usize) -> f64 {
    let fl = floors(b, dirs, roughs);
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| (x - y).abs() / y.abs().max(fl[i / (dirs * 3)]))
        .fold(0.0, f64::max)
}

/// Compares device values with the f64 reference.
#[allow(clippy::too_many_arguments)]
pub fn compare(
    m: &crate::Material,
    device: &str,
    grid: &Grid,
    gpu: &[f32],
    reference: &[f64],
    input_rounding_rel_err: f64,
    gpu_kernel_s: f64,
    cpu_f64_s: f64,
) -> ParityReport {
    let dirs = grid.dirs();
    let roughs = grid.rows();
    let fl = floors_at(reference, dirs, roughs, m.model().rel_floor());
    let count = |v: &mut [usize; 3], x: f64| {
        if x.is_nan() {
            v[0] += 1
        } else if x.is_infinite() {
            v[1] += 1
        } else if x < 0.0 {
            v[2] += 1
        }
    };
    let mut gc = [0usize; 3];
    let mut cc = [0usize; 3];
    let mut max_abs: f64 = 0.0;
    let mut ulps = Vec::with_capacity(gpu.len());
    let mut scored: Vec<(f64, usize)> = Vec::with_capacity(gpu.len());
    for (i, (&g, &c)) in gpu.iter().zip(reference).enumerate() {
        let g64 = f64::from(g);
        count(&mut gc, g64);
        count(&mut cc, c);
        let (rel, ulp) = if g64.is_finite() && c.is_finite() {
            let abs = (g64 - c).abs();
            max_abs = max_abs.max(abs);
            (
                abs / c.abs().max(fl[i / (dirs * 3)]),
                ulp_distance(g, c as f32),
            )
        } else if g64.to_bits() == c.to_bits() || (g64.is_nan() && c.is_nan()) {
            (0.0, 0)
        } else {
            (f64::INFINITY, u64::MAX)
        };
        ulps.push(ulp);
        scored.push((rel, i));
    }
    let max_rel = scored.iter().map(|s| s.0).fold(0.0, f64::max);
    ulps.sort_unstable();
    let pct = |p: f64| super::stats::quantile_rounded(&ulps, p);
    let k = scored.len().min(10);
    if k > 0 {
        scored.select_nth_unstable_by(k - 1, |a, b| b.0.total_cmp(&a.0));
    }
    let mut top: Vec<(f64, usize)> = scored[..k].to_vec();
    top.sort_by(|a, b| b.0.total_cmp(&a.0));
    let worst = top
        .into_iter()
        .map(|(rel, i)| {
            let [j, it, io, ip] = grid.unflatten(i / 3);
            let n_pi = grid.rows() / grid.roughness.len();
            let rv = grid.roughness[j / n_pi];
            Worst {
                roughness: rv.r,
                alpha: rv.alpha,
                theta_i: grid.theta_i.value(it),
                theta_o: grid.theta_o.value(io),
                phi: grid.phi.value(ip),
                phi_i: grid.phi_i_values()[j % n_pi],
                channel: i % 3,
                gpu: f64::from(gpu[i]),
                reference: reference[i],
                rel_err: rel,
                ulp: ulp_distance(gpu[i], reference[i] as f32),
            }
        })
        .collect();
    let model = m.model();
    let tolerance = model.tolerance();
    let clean = gc == [0; 3] && cc == [0; 3];
    ParityReport {
        model: model.name.clone(),
        variant: if m.is_measured() {
            format!(
                "measured file ({}): GPU f32 vs its CPU twin (f64)",
                m.measured().map_or("", |t| t.format())
            )
        } else if m.is_user() {
            "user file: f32 build vs f64 build on the device".into()
        } else {
            m.key().to_string()
        },
        device: device.to_string(),
        points: grid.points(),
        max_abs_err: max_abs,
        max_rel_err: max_rel,
        rel_floor: m.model().rel_floor(),
        ulp_p50: pct(0.5),
        ulp_p99: pct(0.99),
        ulp_max: ulps.last().copied().unwrap_or(0),
        gpu_nan: gc[0],
        gpu_inf: gc[1],
        gpu_negative: gc[2],
        cpu_nan: cc[0],
        cpu_inf: cc[1],
        cpu_negative: cc[2],
        input_rounding_rel_err,
        rounded_input_rel_err: f64::NAN,
        rounded_input_worst: None,
        judged: "end to end",
        tolerance,
        pass: clean && max_rel <= tolerance,
        worst,
        gpu_kernel_s,
        cpu_f64_s,
        conventions: crate::grid::CONVENTIONS,
    }
}

/// Evaluates a material over `grid` on the device and on the CPU f64 twin (at the exact and at the
/// f32-rounded direction tables) and compares them: what `vkbrdf parity` reports. The headline
/// and the verdict are end to end (against the exact angles); the comparison at the rounded inputs
/// is the second number. A user file's reference is its own f64 build, at the same two tables; a
/// measured file's is its CPU twin, judged at the rounded inputs.
pub fn run(
    ev: &crate::Evaluator,
    model: &crate::Material,
    grid: &Grid,
) -> crate::Result<ParityReport> {
    use crate::engine::{rounded_dirs, try_eval_cpu};
    let gpu = ev.eval(model, grid)?;
    let t = std::time::Instant::now();
    let (rounded, exact, ref_s) = if model.is_user() && !model.is_measured() {
        let r = ev.eval_f64(model, grid)?;
        let e = ev.eval_f64_exact(model, grid)?;
        let s = r.kernel_s;
        (r.values, e.values, s)
    } else {
        let r: Vec<f64> = try_eval_cpu(model, grid, &rounded_dirs(grid))?;
        let s = t.elapsed().as_secs_f64();
        let exact = if model.is_measured() {
            crate::engine::cpu::try_eval_measured_exact(model, grid)?
        } else {
            try_eval_cpu(model, grid, &grid.dirs_f64())?
        };
        (r, exact, s)
    };
    let input = max_rel(&rounded, &exact, grid.dirs(), grid.rows());
    let mut rep = compare(
        model,
        &ev.device().name,
        grid,
        &gpu.values,
        &exact,
        input,
        gpu.kernel_s,
        ref_s,
    );
    let at_rounded = compare(
        model,
        &ev.device().name,
        grid,
        &gpu.values,
        &rounded,
        input,
        gpu.kernel_s,
        ref_s,
    );
    rep.rounded_input_rel_err = at_rounded.max_rel_err;
    rep.rounded_input_worst = at_rounded.worst.into_iter().next();
    // A table read at bins or cells is judged where the kernel reads it: an input rounded across
    // a cell edge changes the value by the table's step, not by an error of the kernel.
    if model.is_user() {
        rep.judged = "rounded inputs";
        rep.pass = at_rounded.pass;
    }
    Ok(rep)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn ulps() {
        assert_eq!(ulp_distance(1.0, 1.0), 0);
        assert_eq!(ulp_distance(1.0, f32::from_bits(1.0f32.to_bits() + 3)), 3);
        assert_eq!(ulp_distance(-0.0, 0.0), 0);
        assert_eq!(ulp_distance(f32::from_bits(1), -f32::from_bits(1)), 2);
    }
}
