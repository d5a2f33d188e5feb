//! The evaluation grid: three angle axes (θi, θo, φ) and a roughness list, the f64→f32 direction
//! tables both backends read, and index ↔ coordinate maps.
//!
//! Conventions (recorded in every output): local frame with z = normal;
//! ωi = (sin θi, 0, cos θi), ωo = (sin θo cos φ, sin θo sin φ, cos θo); φ = 180° is the mirror plane;
//! the value is f_r (no cosine factor); layout [roughness, θi, θo, φ, rgb], C order.

use serde::Serialize;

use crate::cpu::ndf::gaussian_norm;
use crate::error::{Error, Result};

/// The conventions string every output carries.
pub const CONVENTIONS: &str = "local frame z = normal; wi = (sin ti, 0, cos ti); wo = (sin to cos phi, sin to sin phi, cos to); phi = 180 deg is the mirror plane; value = f_r (no cosine), RGB f32; layout [roughness, theta_i, theta_o, phi, rgb] C order; alpha = r^2 unless given directly";

/// The memory budget every size a user controls is checked against before anything is allocated
/// (grids' tables, point lists, result arrays on the host): a fixed number of bytes when set
/// ([`set_memory_budget`]; the CLI's `--memory-budget`, Python's `vkbrdf.set_memory_budget`), else
/// half the machine's physical memory. A size over it is [`Error::OverBudget`].
static MEMORY_BUDGET: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Sets the memory budget in bytes; `None` returns to the default (half of physical memory).
pub fn set_memory_budget(bytes: Option<u64>) {
    MEMORY_BUDGET.store(bytes.unwrap_or(0), std::sync::atomic::Ordering::Relaxed);
}

/// The memory budget in bytes ([`set_memory_budget`]).
///
/// ```
/// assert!(vkbrdf::grid::memory_budget() > 0);
/// ```
pub fn memory_budget() -> u64 {
    match MEMORY_BUDGET.load(std::sync::atomic::Ordering::Relaxed) {
        0 => physical_memory() / 2,
        b => b,
    }
}

/// The machine's physical memory (`/proc/meminfo`), 8 GiB where it cannot be read.
fn physical_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            let l = s.lines().find(|l| l.starts_with("MemTotal:"))?;
            l.split_whitespace().nth(1)?.parse::<u64>().ok()
        })
        .map_or(8 << 30, |kib| kib * 1024)
}

/// `what` needs `bytes`: an error when that is over the memory budget.
///
/// ```
/// assert!(vkbrdf::grid::within_budget("a test", 1 << 20).is_ok());
/// assert!(vkbrdf::grid::within_budget("a test", u128::MAX).is_err());
/// ```
pub fn within_budget(what: &str, bytes: u128) -> Result<()> {
    let budget = memory_budget();
    if bytes > u128::from(budget) {
        return Err(Error::OverBudget(format!(
            "{what} needs {:.3} GB, over the memory budget of {:.3} GB (half of physical memory unless --memory-budget sets it; `eval --stream` writes a grid of any size)",
            bytes as f64 / 1e9,
            budget as f64 / 1e9
        )));
    }
    Ok(())
}

/// Smallest α evaluated: below it D's peak 1/(πα²) passes 3e23 and α² leaves f32's normal range; a
/// delta lobe has no pointwise value, so smaller α (including 0) is evaluated at this one.
pub const ALPHA_MIN: f64 = 1e-12;

/// One angle axis in degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Axis {
    /// First value (or start of the range for midpoints).
    pub start: f64,
    /// Last value (or end of the range).
    pub end: f64,
    /// Number of samples.
    pub count: usize,
    /// Midpoint rule: (k + 0.5)/count of the range instead of endpoints included.
    pub midpoints: bool,
}

impl Axis {
    /// Parses `START:END:COUNT` (degrees), or a single value `V` (count 1).
    ///
    /// ```
    /// let a = vkbrdf::grid::Axis::parse("theta-i", "0:90:91", false, (0.0, 90.0)).unwrap();
    /// assert_eq!(a.value(90), 90.0);
    /// assert!(vkbrdf::grid::Axis::parse("theta-i", "0:90:0", false, (0.0, 90.0)).is_err());
    /// ```
    pub fn parse(name: &str, s: &str, midpoints: bool, range: (f64, f64)) -> Result<Axis> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let num = |p: &str| -> Result<f64> {
            p.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::invalid(format!("--{name}: `{p}` is not a finite number")))
        };
        let axis = match parts.as_slice() {
            [v] => {
                let v = num(v)?;
                Axis {
                    start: v,
                    end: v,
                    count: 1,
                    midpoints: false,
                }
            }
            [a, b, n] => {
                let count = n.parse::<usize>().map_err(|_| {
                    Error::invalid(format!(
                        "--{name}: COUNT `{n}` is not a non-negative integer"
                    ))
                })?;
                Axis {
                    start: num(a)?,
                    end: num(b)?,
                    count,
                    midpoints,
                }
            }
            _ => {
                return Err(Error::invalid(format!(
                    "--{name}: `{s}` is not START:END:COUNT (degrees) or a single value"
                )));
            }
        };
        if axis.count == 0 {
            return Err(Error::invalid(format!(
                "--{name}: COUNT must be at least 1"
            )));
        }
        if axis.start > axis.end {
            return Err(Error::invalid(format!(
                "--{name}: START {} is greater than END {}",
                axis.start, axis.end
            )));
        }
        if axis.start < range.0 || axis.end > range.1 {
            return Err(Error::invalid(format!(
                "--{name}: {}..{} is outside {}..{} degrees",
                axis.start, axis.end, range.0, range.1
            )));
        }
        if axis.count > 1 && axis.start == axis.end && !axis.midpoints {
            return Err(Error::invalid(format!(
                "--{name}: COUNT {} over an empty range repeats one value",
                axis.count
            )));
        }
        Ok(axis)
    }

    /// The k-th value in degrees.
    pub fn value(&self, k: usize) -> f64 {
        let k = k as f64;
        let n = self.count as f64;
        if self.midpoints {
            self.start + (self.end - self.start) * (k + 0.5) / n
        } else if self.count == 1 {
            self.start
        } else {
            self.start + (self.end - self.start) * k / (n - 1.0)
        }
    }

    /// All values in degrees.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|k| self.value(k)).collect()
    }
}

/// cos and sin of an angle in degrees, exact at multiples of 90° (cos 90° = 0 exactly).
pub fn cos_sin_deg(deg: f64) -> (f64, f64) {
    let r = deg.rem_euclid(360.0);
    let q = (r / 90.0).round();
    let rem = (r - 90.0 * q).to_radians(); // in [-45°, 45°]
    let (s, c) = rem.sin_cos();
    match (q as i64).rem_euclid(4) {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// How roughness values were given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RoughnessKind {
    /// Perceptual r, α = r².
    Perceptual,
    /// α given directly, r = √α.
    Alpha,
    /// A user file's parameter values (`--sweep`), used as given.
    Sweep,
}

/// One roughness value as both conventions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RoughValue {
    /// Perceptual roughness r.
    pub r: f64,
    /// α as given or r².
    pub alpha: f64,
    /// α evaluated (α clamped to [`ALPHA_MIN`]).
    pub alpha_eval: f64,
}

/// Most roughness values one grid holds: their f32 table (16 bytes each) stays far within a
/// storage buffer's binding range, and the list is bounded before it is allocated.
pub const MAX_ROUGHNESS_VALUES: usize = 1 << 20;

/// Parses `0.1,0.5,1` or `START:END:COUNT` (endpoints included), at most
/// [`MAX_ROUGHNESS_VALUES`] values.
///
/// ```
/// use vkbrdf::grid::parse_values;
/// assert_eq!(parse_values("roughness", "0:1:3").unwrap(), [0.0, 0.5, 1.0]);
/// assert!(parse_values("roughness", "0:1:1000000000000").is_err()); // refused before allocating
/// ```
pub fn parse_values(name: &str, s: &str) -> Result<Vec<f64>> {
    let bad = |p: &str| Error::invalid(format!("--{name}: `{p}` is not a number"));
    let parts: Vec<&str> = s.split(':').map(str::trim).collect();
    let vals = if parts.len() == 3 {
        let a: f64 = parts[0].parse().map_err(|_| bad(parts[0]))?;
        let b: f64 = parts[1].parse().map_err(|_| bad(parts[1]))?;
        let n: usize = parts[2].parse().map_err(|_| {
            Error::invalid(format!("--{name}: COUNT `{}` is not an integer", parts[2]))
        })?;
        if n == 0 {
            return Err(Error::invalid(format!(
                "--{name}: COUNT must be at least 1"
            )));
        }
        if n > MAX_ROUGHNESS_VALUES {
            return Err(Error::invalid(format!(
                "--{name}: COUNT {n} is over the {MAX_ROUGHNESS_VALUES} values a grid holds"
            )));
        }
        if a > b {
            return Err(Error::invalid(format!(
                "--{name}: START {a} is greater than END {b}"
            )));
        }
        linspace(a, b, n)
    } else if parts.len() == 1 {
        s.split(',')
            .map(|p| p.trim().parse::<f64>().map_err(|_| bad(p.trim())))
            .collect::<Result<Vec<_>>>()?
    } else {
        return Err(Error::invalid(format!(
            "--{name}: `{s}` is not a list V,V,… or START:END:COUNT"
        )));
    };
    for &v in &vals {
        if !v.is_finite() || !(0.0..=1.0).contains(&v) {
            return Err(Error::invalid(format!("--{name}: {v} is outside [0, 1]")));
        }
    }
    if vals.is_empty() {
        return Err(Error::invalid(format!("--{name}: no values")));
    }
    Ok(vals)
}

/// `n` values from `a` to `b`, both included (`a` alone for one).
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
        .collect()
}

/// A user parameter's values for `--sweep NAME=…`: a list or `START:END:COUNT`, any finite numbers
/// (the file's range is checked by the model).
///
/// ```
/// assert_eq!(vkbrdf::grid::parse_sweep("n", "1:100:3").unwrap(), [1.0, 50.5, 100.0]);
/// assert!(vkbrdf::grid::parse_sweep("n", "1,x").is_err());
/// ```
pub fn parse_sweep(name: &str, s: &str) -> Result<Vec<f64>> {
    let bad = |p: &str| Error::invalid(format!("--sweep {name}: `{p}` is not a number"));
    let num = |p: &str| {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(p.trim()))
    };
    let parts: Vec<&str> = s.split(':').collect();
    let vals = match parts.as_slice() {
        [a, b, n] => {
            let (a, b) = (num(a)?, num(b)?);
            let n: usize = n.trim().parse().map_err(|_| {
                Error::invalid(format!(
                    "--sweep {name}: COUNT `{}` is not an integer",
                    n.trim()
                ))
            })?;
            if n == 0 || n > MAX_ROUGHNESS_VALUES {
                return Err(Error::invalid(format!(
                    "--sweep {name}: COUNT must be 1 to {MAX_ROUGHNESS_VALUES}"
                )));
            }
            linspace(a, b, n)
        }
        [_] => s.split(',').map(num).collect::<Result<Vec<_>>>()?,
        _ => {
            return Err(Error::invalid(format!(
                "--sweep {name}: `{s}` is not a list V,V,… or START:END:COUNT"
            )));
        }
    };
    if vals.len() > MAX_ROUGHNESS_VALUES {
        return Err(Error::invalid(format!(
            "--sweep {name}: more than {MAX_ROUGHNESS_VALUES} values"
        )));
    }
    Ok(vals)
}

/// The f32 roughness table (r, α, Gaussian normalisation, pad) both backends read.
pub fn rough_table(values: &[RoughValue]) -> Vec<[f32; 4]> {
    values
        .iter()
        .map(|r| {
            let a32 = r.alpha_eval as f32;
            [r.r as f32, a32, gaussian_norm(f64::from(a32)) as f32, 0.0]
        })
        .collect()
}

/// Roughness values from perceptual r (`alpha == false`) or α.
pub fn rough_values(values: &[f64], alpha: bool) -> Vec<RoughValue> {
    values
        .iter()
        .map(|&v| {
            let (r, a) = if alpha { (v.sqrt(), v) } else { (v, v * v) };
            RoughValue {
                r,
                alpha: a,
                alpha_eval: a.max(ALPHA_MIN),
            }
        })
        .collect()
}

/// The grid: angle axes and roughness values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Grid {
    /// Incident polar angle θi (degrees, 0..90).
    pub theta_i: Axis,
    /// Outgoing polar angle θo (degrees, 0..90).
    pub theta_o: Axis,
    /// Relative azimuth φ (degrees, 0..360).
    pub phi: Axis,
    /// How roughness was given.
    pub roughness_kind: RoughnessKind,
    /// Roughness values.
    pub roughness: Vec<RoughValue>,
    /// The azimuth of ω_i from the tangent X (degrees; `--phi-i`), ω_o at φ_i + φ; `None`: φ_i = 0
    /// and the layout has no φ_i axis. With it the layout is [roughness, φ_i, θi, θo, φ, rgb].
    pub phi_i: Option<Axis>,
}

/// Words of one direction record, what the catalogue kernels read about a direction pair:
/// cos θi, sin θi, cos θo, sin θo, cos φ, sin φ, then the well-conditioned differences the half
/// vector needs, 1 + cos φ, sin θi − sin θo, cos θi − cos θo (each made in f64 and rounded once, so
/// the mirror and grazing configurations keep f32's relative precision), then ω_i's azimuth from
/// the tangent, cos φ_i, sin φ_i (the tangent frame of an anisotropic lobe, per pair).
pub const RECORD_WORDS: usize = 11;

/// One direction record in f64 ([`RECORD_WORDS`]).
pub type Record = [f64; RECORD_WORDS];

/// sin a − sin b without cancellation when a ≈ b: near grazing (cosines below the sines) as
/// (cos b − cos a)(cos b + cos a)/(sin a + sin b), from the cosines' full relative precision.
fn diff_sin(ca: f64, sa: f64, cb: f64, sb: f64) -> f64 {
    if ca + cb < sa + sb {
        (cb - ca) * (cb + ca) / (sa + sb)
    } else {
        sa - sb
    }
}

/// The record of a pair given by the cosines and sines of θi, θo and φ (ω_i at azimuth 0), with
/// 1 + cos φ given too (`opc`; 2 cos²(φ/2) from the angle keeps it exact near the mirror).
///
/// ```
/// let r = vkbrdf::grid::record_cs(0.6, 0.8, 0.8, 0.6, -1.0, 0.0, 0.0);
/// assert_eq!(r[7], 0.8 - 0.6); // sin θi − sin θo
/// assert_eq!(r[9], 1.0); // ω_i on the tangent
/// ```
pub fn record_cs(cti: f64, sti: f64, cto: f64, sto: f64, cphi: f64, sphi: f64, opc: f64) -> Record {
    [
        cti,
        sti,
        cto,
        sto,
        cphi,
        sphi,
        opc,
        diff_sin(cti, sti, cto, sto),
        diff_sin(sti, cti, sto, cto),
        1.0,
        0.0,
    ]
}

/// The record of a pair of vectors in the local frame (z = normal; normalised here in f64): φ is
/// ω_o's azimuth relative to ω_i's, and (cos φ_i, sin φ_i) ω_i's own azimuth. Where either
/// direction is on the normal its azimuth is taken as 0. 1 + cos φ comes from the Lagrange
/// identity (sin φ)² / (1 − cos φ) where cos φ < 0, so a nearly mirrored pair keeps its digits.
///
/// ```
/// use glam::DVec3;
/// let r = vkbrdf::grid::record(DVec3::new(0.6, 0.0, 0.8), DVec3::new(-0.6, 1e-9, 0.8));
/// assert!((r[6] - 0.5 * (1e-9f64 / 0.6).powi(2)).abs() < 1e-30); // 1 + cos φ
/// assert_eq!(r[7], 0.0); // sin θi − sin θo
/// ```
pub fn record(wi: glam::DVec3, wo: glam::DVec3) -> Record {
    let (ci, si, ai) = polar(wi);
    let (co, so, ao) = polar(wo);
    // The azimuths are unit to f64's precision: cos φ and sin φ need no renormalising.
    let (cp, sp) = (ao.0 * ai.0 + ao.1 * ai.1, ao.1 * ai.0 - ao.0 * ai.1);
    let opc = if cp < 0.0 {
        sp * sp / (1.0 - cp)
    } else {
        1.0 + cp
    };
    let mut r = record_cs(ci, si, co, so, cp, sp, opc);
    r[9] = ai.0;
    r[10] = ai.1;
    r
}

/// A direction's cos θ, sin θ and unit azimuth ((1, 0) on the normal), as eval.comp's
/// `POINT_VECTORS` kernel computes them: the azimuth from the vector as given (it does not depend
/// on the length), θ from the length. A vector of huge or tiny components is scaled first so its
/// squares neither overflow nor vanish.
fn polar(w: glam::DVec3) -> (f64, f64, (f64, f64)) {
    let m = w.abs().max_element();
    let w = if (1e-100..1e100).contains(&m) {
        w
    } else {
        w / m
    };
    let sxy2 = w.x * w.x + w.y * w.y;
    let r = 1.0 / (sxy2 + w.z * w.z).sqrt();
    let sxy = sxy2.sqrt();
    let az = if sxy > 0.0 {
        let q = 1.0 / sxy;
        (w.x * q, w.y * q)
    } else {
        (1.0, 0.0)
    };
    (w.z * r, sxy * r, az)
}

/// |v| within 1e-6 of 1, as bounds on |v|² (no square root on the common path): the vectors the
/// check keeps as given. eval.comp's `POINT_CHECK` tests the same bounds.
const UNIT_SQ: std::ops::RangeInclusive<f64> =
    (1.0 - 1e-6) * (1.0 - 1e-6)..=(1.0 + 1e-6) * (1.0 + 1e-6);

/// One vector checked and made unit length into `out`: whether it had to be normalised.
#[inline(always)]
fn one_vector(
    k: usize,
    which: &str,
    v: [f64; 3],
    out: &mut [f32],
) -> std::result::Result<bool, String> {
    let s2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    // Unit vectors are kept as given (their records are made in f64 from them).
    if UNIT_SQ.contains(&s2) {
        for c in 0..3 {
            out[c] = v[c] as f32;
        }
        return Ok(false);
    }
    // Others whose squares neither overflow nor vanish are normalised as they are.
    if s2.is_finite() && s2 > 1e-250 {
        let s = s2.sqrt();
        for c in 0..3 {
            out[c] = (v[c] / s) as f32;
        }
        return Ok(true);
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!(
            "pair {k}: {which} {v:?} has a non-finite component {x}"
        ));
    }
    // Scaled by its largest component first: a finite vector of length 1e300 or 1e-200 is a
    // direction like any other (its squares would overflow or underflow).
    let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if m == 0.0 {
        return Err(format!(
            "pair {k}: {which} is the zero vector, which has no direction"
        ));
    }
    let u = [v[0] / m, v[1] / m, v[2] / m];
    let s = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    for c in 0..3 {
        out[c] = (u[c] / s) as f32;
    }
    Ok(true)
}

/// Pairs per block of the parallel check (each block reports its first bad pair).
const PAIR_BLOCK: usize = 1 << 14;

/// Direction pairs as a caller holds them, f32 or f64: ω_i and ω_o as two N×3 arrays, or one
/// N×6 array (ω_i then ω_o per row). Nothing is trusted: [`PairArrays::check_into`] checks each
/// pair as it copies it.
///
/// ```
/// use vkbrdf::grid::PairArrays;
/// let p = PairArrays::split(&[0.0f32, 0.0, 2.0], &[0.0f32, 0.6, 0.8]).unwrap();
/// let mut v = [0f32; 6];
/// assert_eq!(p.check_into(0, &mut v).unwrap(), 1); // ω_i was normalised
/// assert_eq!(v, [0.0, 0.0, 1.0, 0.0, 0.6, 0.8]);
/// assert!(PairArrays::interleaved(&[0.0f64; 6]).unwrap().check_into(0, &mut v).is_err());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct PairArrays<'a, T> {
    wi: &'a [T],
    wo: &'a [T],
    /// Values from one pair's ω_i to the next's (3 for two arrays, 6 for one).
    step: usize,
    n: usize,
}

/// A scalar type direction arrays come in: f32, which a device may read where it lies, or f64.
pub trait PairScalar: Copy + Into<f64> + Sync + 'static {
    /// The values as f32, where they are f32.
    fn as_f32(s: &[Self]) -> Option<&[f32]>;
}

impl PairScalar for f32 {
    fn as_f32(s: &[f32]) -> Option<&[f32]> {
        Some(s)
    }
}

impl PairScalar for f64 {
    fn as_f32(_: &[f64]) -> Option<&[f32]> {
        None
    }
}

impl<'a, T: PairScalar> PairArrays<'a, T> {
    /// The f32 arrays as they lie, ω_i's and ω_o's (for one interleaved array, the same slice
    /// from its first and its fourth value), and the step from one pair to the next: what a
    /// device may read where it lies, checking each vector itself as [`PairArrays::check_into`]
    /// would (`None` for f64 arrays).
    pub fn f32_arrays(&self) -> Option<(&'a [f32], &'a [f32], usize)> {
        Some((T::as_f32(self.wi)?, T::as_f32(self.wo)?, self.step))
    }
}

impl<'a, T: Copy + Into<f64> + Sync> PairArrays<'a, T> {
    /// Two N×3 arrays of one shape, N ≥ 1.
    pub fn split(wi: &'a [T], wo: &'a [T]) -> Result<Self> {
        if wi.len() != wo.len() || !wi.len().is_multiple_of(3) || wi.is_empty() {
            return Err(Error::invalid(format!(
                "{} and {} values: ω_i and ω_o are N×3 arrays of one shape, N ≥ 1",
                wi.len(),
                wo.len()
            )));
        }
        Self::new(wi, wo, 3, wi.len() / 3)
    }

    /// One N×6 array, ω_i then ω_o per pair, N ≥ 1.
    pub fn interleaved(raw: &'a [T]) -> Result<Self> {
        if raw.is_empty() || !raw.len().is_multiple_of(6) {
            return Err(Error::invalid(format!(
                "{} values: direction pairs are N×6 (ω_i then ω_o), N ≥ 1",
                raw.len()
            )));
        }
        Self::new(raw, &raw[3..], 6, raw.len() / 6)
    }

    fn new(wi: &'a [T], wo: &'a [T], step: usize, n: usize) -> Result<Self> {
        if n as u64 > MAX_PAIRS {
            return Err(Error::invalid(format!(
                "{n} pairs are over the {MAX_PAIRS} one evaluation may hold"
            )));
        }
        Ok(PairArrays { wi, wo, step, n })
    }

    /// How many pairs.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are none (never, once made).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Checks pairs [first, first + out.len() / 6) and writes them into `out` as unit f32 vectors
    /// (ω_i then ω_o), on every core: unit vectors (within 1e-6) are kept as given, others
    /// normalised in f64. Returns how many pairs had a vector normalised; a zero, NaN or infinite
    /// component is an error naming the first such pair by index.
    pub fn check_into(&self, first: usize, out: &mut [f32]) -> Result<usize> {
        use rayon::prelude::*;
        let count = out.len() / 6;
        if first + count > self.n || !out.len().is_multiple_of(6) {
            return Err(Error::invalid(format!(
                "pairs [{first}, {}) of {}: out of range",
                first + count,
                self.n
            )));
        }
        let v = |s: &[T], k: usize| {
            let b = self.step * k;
            [s[b].into(), s[b + 1].into(), s[b + 2].into()]
        };
        let blocks: Vec<std::result::Result<usize, String>> = out
            .par_chunks_mut(6 * PAIR_BLOCK)
            .enumerate()
            .map(|(b, out)| {
                let k0 = first + b * PAIR_BLOCK;
                if self.all_unit_into(k0, out) {
                    return Ok(0);
                }
                let mut normalised = 0;
                for (j, o) in out.chunks_exact_mut(6).enumerate() {
                    let k = first + b * PAIR_BLOCK + j;
                    let (oi, oo) = o.split_at_mut(3);
                    let p = one_vector(k, "ω_i", v(self.wi, k), oi)?;
                    let q = one_vector(k, "ω_o", v(self.wo, k), oo)?;
                    normalised += usize::from(p || q);
                }
                Ok(normalised)
            })
            .collect();
        let mut normalised = 0;
        for b in blocks {
            normalised += b.map_err(Error::invalid)?;
        }
        Ok(normalised)
    }
}

impl<T: Copy + Into<f64> + Sync> PairArrays<'_, T> {
    /// The common case of [`PairArrays::check_into`] in one branch-free pass: pairs k0.. copied
    /// into `out` as f32, and whether every vector was finite and unit (within 1e-6), so that
    /// nothing needs the checked path's normalisation or error.
    fn all_unit_into(&self, k0: usize, out: &mut [f32]) -> bool {
        let m = out.len() / 6;
        let (a, b) = (self.step * k0, self.step * (k0 + m - 1) + 3);
        let mut ok = true;
        for ((o, i), w) in out
            .chunks_exact_mut(6)
            .zip(self.wi[a..b].chunks(self.step))
            .zip(self.wo[a..b].chunks(self.step))
        {
            let p: [f64; 3] = [i[0].into(), i[1].into(), i[2].into()];
            let q: [f64; 3] = [w[0].into(), w[1].into(), w[2].into()];
            let sp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
            let sq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
            // NaN fails both bounds, ∞ the upper one.
            ok &= UNIT_SQ.contains(&sp) & UNIT_SQ.contains(&sq);
            for c in 0..3 {
                o[c] = p[c] as f32;
                o[3 + c] = q[c] as f32;
            }
        }
        ok
    }

    /// All the pairs checked into fresh f32 vectors ([`PairArrays::check_into`]), and how many
    /// had a vector normalised.
    pub fn to_vectors(&self) -> Result<(Vec<f32>, usize)> {
        let n = self.n;
        let what = format!("{n} direction pairs");
        within_budget(&what, (n as u128) * 24)?;
        // Reserved fallibly: a plain `vec!` of a size the host cannot give aborts the process.
        let mut v = Vec::new();
        v.try_reserve_exact(n * 6)
            .map_err(|_| Error::invalid(format!("cannot allocate host memory for {what}")))?;
        v.resize(n * 6, 0.0f32);
        let normalised = self.check_into(0, &mut v)?;
        Ok((v, normalised))
    }
}

/// Most samples of a polar plot.
pub const MAX_POLAR: usize = 1 << 16;

/// A polar plot's signed θo (degrees) and its (ω_i, ω_o) pairs.
pub type PolarPlane = (Vec<f64>, Vec<(glam::DVec3, glam::DVec3)>);

/// The plane of incidence as BRDF Explorer's polar plot samples it: ω_i at (θi, φ_i) and ω_o at
/// `n` signed θo from −90° to 90° (endpoints included, the middle sample at 0), positive on the
/// mirror side (azimuth φ_i + 180°), in f64. Returns the signed θo and the pairs.
///
/// ```
/// let (t, p) = vkbrdf::grid::polar_plane(60.0, 0.0, 5).unwrap();
/// assert_eq!(t, [-90.0, -45.0, 0.0, 45.0, 90.0]);
/// assert!(p[3].1.x < 0.0 && p[1].1.x > 0.0); // +45° opposite ω_i, −45° on its side
/// assert_eq!(p[4].1.z, 0.0); // exactly on the horizon
/// ```
pub fn polar_plane(theta_i_deg: f64, phi_i_deg: f64, n: usize) -> Result<PolarPlane> {
    if !(0.0..=90.0).contains(&theta_i_deg) || !phi_i_deg.is_finite() {
        return Err(Error::invalid(format!(
            "θi {theta_i_deg} must be in [0, 90] degrees and φ_i finite"
        )));
    }
    if !(3..=MAX_POLAR).contains(&n) {
        return Err(Error::invalid(format!(
            "a polar plot takes 3..={MAX_POLAR} samples, not {n}"
        )));
    }
    let (ci, si) = cos_sin_deg(theta_i_deg);
    let (cp, sp) = cos_sin_deg(phi_i_deg);
    let wi = glam::DVec3::new(si * cp, si * sp, ci);
    let mut thetas = Vec::with_capacity(n);
    let mut pairs = Vec::with_capacity(n);
    for k in 0..n {
        // Symmetric about 0 and exact at both ends.
        let t = 180.0 * k as f64 / (n - 1) as f64 - 90.0;
        let (co, so) = cos_sin_deg(t.abs());
        let s = if t > 0.0 { -so } else { so };
        thetas.push(t);
        pairs.push((wi, glam::DVec3::new(s * cp, s * sp, co)));
    }
    Ok((thetas, pairs))
}

/// Most direction pairs one evaluation holds.
pub const MAX_PAIRS: u64 = 1 << 28;

/// The record of a pair given by its angles in degrees (θi, θo, φ; ω_i at azimuth 0), exact at
/// multiples of 90° and with 1 + cos φ as 2 cos²(φ/2).
///
/// ```
/// let r = vkbrdf::grid::record_deg(80.0, 80.0, 180.0);
/// assert_eq!((r[4], r[6], r[7]), (-1.0, 0.0, 0.0)); // the mirror: 1 + cos φ and the sine gap 0
/// ```
pub fn record_deg(theta_i: f64, theta_o: f64, phi: f64) -> Record {
    let (ci, si) = cos_sin_deg(theta_i);
    let (co, so) = cos_sin_deg(theta_o);
    let (cp, sp) = cos_sin_deg(phi);
    record_cs(ci, si, co, so, cp, sp, one_plus_cos_deg(phi))
}

/// 1 + cos φ of an angle in degrees as 2 cos²(φ/2): no cancellation at the mirror (φ → 180°).
fn one_plus_cos_deg(phi: f64) -> f64 {
    let h = cos_sin_deg(0.5 * phi).0;
    2.0 * h * h
}

/// A direction pair (ω_i, ω_o) as the 6 f32 of a vector-pair table, ω_i first.
///
/// ```
/// let p = vkbrdf::grid::pair_f32(glam::DVec3::Z, glam::DVec3::X);
/// assert_eq!(p, [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
/// ```
pub fn pair_f32(wi: glam::DVec3, wo: glam::DVec3) -> [f32; 6] {
    [wi.x, wi.y, wi.z, wo.x, wo.y, wo.z].map(|x| x as f32)
}

/// A record's f64 words as the f32 the kernels read.
pub fn record_f32(r: &Record) -> [f32; RECORD_WORDS] {
    r.map(|x| x as f32)
}

/// Offset of the well-conditioned part of a grid's direction table ([`Tables::dirs`]).
pub const fn table_ext_offset(ni: usize, no: usize, np: usize) -> usize {
    2 * (ni + no + np)
}

/// Offset of the φ_i (cos, sin) pairs in a grid's direction table ([`Tables::dirs`]).
pub const fn table_phi_i_offset(ni: usize, no: usize, np: usize) -> usize {
    4 * (ni + no) + 3 * np
}

/// The f32 tables both backends evaluate at.
#[derive(Clone, Debug)]
pub struct Tables {
    /// cos θi, sin θi, cos θo, sin θo, cos φ, sin φ; then what f32 dropped of each θ table (cos θi
    /// − its f32, sin θi − its f32, the same for θo: hi + lo is the value to ~2⁻⁴⁸, so sin θi −
    /// sin θo and cos θi − cos θo keep their digits at any two close angles) and 1 + cos φ
    /// (2 cos²(φ/2), exact near the mirror); then per φ_i (cos, sin) and what their f32 dropped,
    /// four floats each, concatenated ([`table_ext_offset`], [`table_phi_i_offset`]).
    pub dirs: Vec<f32>,
    /// (r, α, gaussian norm, pad) per roughness.
    pub rough: Vec<[f32; 4]>,
}

/// A grid as text, the way every command's grid flags give it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GridSpec {
    /// θi axis `START:END:COUNT`, degrees in 0..90.
    pub theta_i: String,
    /// θo axis, degrees in 0..90.
    pub theta_o: String,
    /// φ axis, degrees in 0..360.
    pub phi: String,
    /// Midpoint rule ((k + 0.5)/COUNT) instead of endpoints included.
    pub midpoints: bool,
    /// Perceptual roughness, a list or a range (used when `alpha` is `None`).
    pub roughness: String,
    /// α given directly, a list or a range.
    pub alpha: Option<String>,
}

impl GridSpec {
    /// Parses and checks every axis.
    pub fn build(&self) -> Result<Grid> {
        let ti = Axis::parse("theta-i", &self.theta_i, self.midpoints, (0.0, 90.0))?;
        let to = Axis::parse("theta-o", &self.theta_o, self.midpoints, (0.0, 90.0))?;
        let ph = Axis::parse("phi", &self.phi, self.midpoints, (0.0, 360.0))?;
        let (vals, alpha) = match &self.alpha {
            Some(a) => (parse_values("alpha", a)?, true),
            None => (parse_values("roughness", &self.roughness)?, false),
        };
        Grid::new(ti, to, ph, &vals, alpha)
    }
}

impl Grid {
    /// Builds a grid; `alpha` says whether `values` are α (else perceptual r).
    ///
    /// ```
    /// use vkbrdf::grid::{Axis, Grid};
    /// let ax = |s| Axis::parse("x", s, false, (0.0, 360.0)).unwrap();
    /// let g = Grid::new(ax("0:90:10"), ax("0:90:10"), ax("0:360:8"), &[0.5], false).unwrap();
    /// assert_eq!(g.points(), 10 * 10 * 8);
    /// assert_eq!(g.roughness[0].alpha, 0.25);
    /// ```
    pub fn new(
        theta_i: Axis,
        theta_o: Axis,
        phi: Axis,
        values: &[f64],
        alpha: bool,
    ) -> Result<Grid> {
        if values.is_empty() {
            return Err(Error::invalid("no roughness values"));
        }
        if values.len() > MAX_ROUGHNESS_VALUES {
            return Err(Error::invalid(format!(
                "{} roughness values are over the {MAX_ROUGHNESS_VALUES} a grid holds",
                values.len()
            )));
        }
        let roughness = rough_values(values, alpha);
        let g = Grid {
            theta_i,
            theta_o,
            phi,
            roughness_kind: if alpha {
                RoughnessKind::Alpha
            } else {
                RoughnessKind::Perceptual
            },
            roughness,
            phi_i: None,
        };
        g.check_size()?;
        Ok(g)
    }

    /// A grid from axis strings as the CLI spells them: θi, θo and φ as `START:END:COUNT` in
    /// degrees (endpoints included), perceptual roughness as a list or a range.
    ///
    /// ```
    /// let g = vkbrdf::Grid::parse("0:90:10", "0:90:10", "0:360:8", "0.1,0.5").unwrap();
    /// assert_eq!(g.points(), 10 * 10 * 8 * 2);
    /// assert!(vkbrdf::Grid::parse("0:90:10", "0:95:10", "0:360:8", "0.5").is_err());
    /// ```
    pub fn parse(theta_i: &str, theta_o: &str, phi: &str, roughness: &str) -> Result<Grid> {
        GridSpec {
            theta_i: theta_i.into(),
            theta_o: theta_o.into(),
            phi: phi.into(),
            midpoints: false,
            roughness: roughness.into(),
            alpha: None,
        }
        .build()
    }

    /// The whole domain on endpoint axes: θi and θo over 0:90, φ over 0:360 with the given counts,
    /// and `n_rough` perceptual roughness values evenly over `r_start`:1 (`r_start` alone for one).
    ///
    /// ```
    /// let g = vkbrdf::Grid::whole_domain(91, 91, 180, 0.05, 16).unwrap();
    /// assert_eq!(g.points(), 91 * 91 * 180 * 16);
    /// assert_eq!(g.points(), vkbrdf::Grid::default_grid().points());
    /// ```
    pub fn whole_domain(
        n_ti: usize,
        n_to: usize,
        n_phi: usize,
        r_start: f64,
        n_rough: usize,
    ) -> Result<Grid> {
        let ax = |e: f64, n| Axis {
            start: 0.0,
            end: e,
            count: n,
            midpoints: false,
        };
        let last = n_rough.saturating_sub(1).max(1) as f64;
        let vals: Vec<f64> = (0..n_rough)
            .map(|k| r_start + (1.0 - r_start) * k as f64 / last)
            .collect();
        Grid::new(
            ax(90.0, n_ti),
            ax(90.0, n_to),
            ax(360.0, n_phi),
            &vals,
            false,
        )
    }

    /// The default grid: θi, θo 0:90:91, φ 0:360:180 (endpoints), r = 0.05:1:16.
    pub fn default_grid() -> Grid {
        // Sizes are fixed and small: construction cannot fail.
        Grid::whole_domain(91, 91, 180, 0.05, 16)
            .unwrap_or_else(|_| unreachable!("default grid is valid"))
    }

    /// The grid with a φ_i axis (degrees, 0..360).
    pub fn with_phi_i(mut self, phi_i: Axis) -> Result<Grid> {
        self.phi_i = Some(phi_i);
        self.check_size()?;
        Ok(self)
    }

    /// The grid with its roughness axis replaced by a user file's parameter values, used as given
    /// (`--sweep`).
    pub fn with_sweep(mut self, values: &[f64]) -> Result<Grid> {
        if values.is_empty() || values.len() > MAX_ROUGHNESS_VALUES {
            return Err(Error::invalid(format!(
                "--sweep takes 1 to {MAX_ROUGHNESS_VALUES} values"
            )));
        }
        self.roughness_kind = RoughnessKind::Sweep;
        self.roughness = values
            .iter()
            .map(|&v| RoughValue {
                r: v,
                alpha: v,
                alpha_eval: v,
            })
            .collect();
        self.check_size()?;
        Ok(self)
    }

    /// The same grid with other roughness values: perceptual r, or α when `alpha`.
    ///
    /// ```
    /// let g = vkbrdf::Grid::default_grid().with_roughness(&[0.2], true).unwrap();
    /// assert_eq!(g.roughness.len(), 1);
    /// assert_eq!(g.roughness[0].alpha, 0.2);
    /// ```
    pub fn with_roughness(self, values: &[f64], alpha: bool) -> Result<Grid> {
        let phi_i = self.phi_i.clone();
        let g = Grid::new(self.theta_i, self.theta_o, self.phi, values, alpha)?;
        Ok(Grid { phi_i, ..g })
    }

    /// φ_i values (degrees): `[0]` without the axis.
    pub fn phi_i_values(&self) -> Vec<f64> {
        self.phi_i.as_ref().map_or(vec![0.0], Axis::values)
    }

    /// Output rows: roughness values × φ_i values.
    pub fn rows(&self) -> usize {
        self.roughness.len() * self.phi_i.as_ref().map_or(1, |a| a.count)
    }

    /// The output array's shape: `[roughness, (φ_i,) θi, θo, φ, 3]`.
    pub fn shape(&self) -> Vec<u64> {
        let mut s = vec![self.roughness.len() as u64];
        if let Some(a) = &self.phi_i {
            s.push(a.count as u64);
        }
        s.extend([
            self.theta_i.count as u64,
            self.theta_o.count as u64,
            self.phi.count as u64,
            3,
        ]);
        s
    }

    fn check_size(&self) -> Result<()> {
        let dirs =
            (self.theta_i.count as u128) * (self.theta_o.count as u128) * (self.phi.count as u128);
        let points = dirs * self.rows() as u128;
        if dirs > u32::MAX as u128 {
            return Err(Error::invalid(format!(
                "grid has {dirs} direction pairs; at most {} per roughness are supported",
                u32::MAX
            )));
        }
        let bytes = points * 12;
        if bytes > usize::MAX as u128 / 2 {
            return Err(Error::invalid(format!(
                "grid of {points} points ({bytes} bytes) overflows memory"
            )));
        }
        // The direction and roughness tables are made whatever the run (streamed or not).
        let (ni, no, np) = (
            self.theta_i.count as u128,
            self.theta_o.count as u128,
            self.phi.count as u128,
        );
        let npi = self.phi_i.as_ref().map_or(0, |a| a.count) as u128;
        let tables = 4 * (4 * (ni + no) + 3 * np + 4 * npi) + 16 * self.rows() as u128;
        within_budget("the grid's direction and roughness tables", tables)
    }

    /// Direction pairs per roughness value.
    pub fn dirs(&self) -> usize {
        self.theta_i.count * self.theta_o.count * self.phi.count
    }

    /// Total points (directions × roughness (× φ_i)).
    pub fn points(&self) -> usize {
        self.dirs() * self.rows()
    }

    /// The f64 → f32 direction and roughness tables.
    pub fn tables(&self) -> Tables {
        let exact = self.dirs_f64();
        let mut dirs: Vec<f32> = exact.iter().map(|&x| x as f32).collect();
        // What rounding dropped of each θ table: hi + lo carries the f64 value.
        let e0 = table_ext_offset(self.theta_i.count, self.theta_o.count, self.phi.count);
        let lo = |x: f64| (x - f64::from(x as f32)) as f32;
        for k in 0..2 * (self.theta_i.count + self.theta_o.count) {
            dirs[e0 + k] = lo(exact[k]);
        }
        let o = table_phi_i_offset(self.theta_i.count, self.theta_o.count, self.phi.count);
        for q in (o..exact.len()).step_by(4) {
            (dirs[q + 2], dirs[q + 3]) = (lo(exact[q]), lo(exact[q + 1]));
        }
        let mut rough = if self.roughness_kind == RoughnessKind::Sweep {
            // Values as given: no α, no Gaussian normalisation (user.comp reads .x only).
            self.roughness
                .iter()
                .map(|r| [r.r as f32, 0.0, 0.0, 0.0])
                .collect()
        } else {
            rough_table(&self.roughness)
        };
        if let Some(ax) = &self.phi_i {
            // Rows [roughness][φ_i]; .w = 1 + the φ_i index into the quadruples after the tables.
            rough = rough
                .iter()
                .flat_map(|r| (0..ax.count).map(move |k| [r[0], r[1], r[2], (k + 1) as f32]))
                .collect();
        }
        Tables { dirs, rough }
    }

    /// Flat index → (roughness, θi, θo, φ) indices.
    pub fn unflatten(&self, idx: usize) -> [usize; 4] {
        let np = self.phi.count;
        let no = self.theta_o.count;
        let ni = self.theta_i.count;
        let d = idx % (np * no * ni);
        [idx / (np * no * ni), d / (np * no), (d / np) % no, d % np]
    }

    /// The direction tables in exact f64 (to measure what rounding them to f32 costs), laid out
    /// as [`Tables::dirs`] (the dropped parts 0).
    pub fn dirs_f64(&self) -> Vec<f64> {
        let mut dirs = Vec::new();
        for ax in [&self.theta_i, &self.theta_o, &self.phi] {
            let cs: Vec<(f64, f64)> = ax.values().into_iter().map(cos_sin_deg).collect();
            dirs.extend(cs.iter().map(|c| c.0));
            dirs.extend(cs.iter().map(|c| c.1));
        }
        dirs.extend(std::iter::repeat_n(
            0.0,
            2 * (self.theta_i.count + self.theta_o.count),
        ));
        dirs.extend(self.phi.values().into_iter().map(one_plus_cos_deg));
        if let Some(ax) = &self.phi_i {
            for v in ax.values() {
                let (c, s) = cos_sin_deg(v);
                dirs.extend([c, s, 0.0, 0.0]);
            }
        }
        dirs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checked_pairs_take_the_fast_path_only_where_every_vector_is_unit() {
        // One all-unit block (the branch-free copy) and one with a long vector and a
        // nearly-unit one (the checked path): each vector as one_vector makes it.
        let n = 2 * PAIR_BLOCK;
        let mut wi = Vec::new();
        let mut wo = Vec::new();
        for k in 0..n {
            let a = k as f64 * 0.37;
            let u = [a.sin() * 0.6, a.cos() * 0.6, 0.8];
            wi.extend(u.map(|x| x as f32));
            let s = match k {
                k if k == PAIR_BLOCK + 5 => 3.0,
                k if k == PAIR_BLOCK + 9 => 1.0 + 3e-6,
                _ => 1.0,
            };
            wo.extend(u.map(|x| (x * s) as f32));
        }
        let pairs = PairArrays::split(&wi, &wo).unwrap();
        let mut out = vec![0f32; 6 * n];
        assert_eq!(pairs.check_into(0, &mut out).unwrap(), 2);
        for k in 0..n {
            let mut want = [0f32; 6];
            let v = |s: &[f32]| [s[3 * k], s[3 * k + 1], s[3 * k + 2]].map(f64::from);
            one_vector(k, "ω_i", v(&wi), &mut want[..3]).unwrap();
            one_vector(k, "ω_o", v(&wo), &mut want[3..]).unwrap();
            assert_eq!(out[6 * k..6 * k + 6], want, "pair {k}");
        }
        // An infinite component in an otherwise unit block is still an error naming its pair.
        wi[3 * 7] = f32::INFINITY;
        let e = PairArrays::split(&wi, &wo).unwrap().check_into(0, &mut out);
        assert!(e.unwrap_err().to_string().contains("pair 7: ω_i"));
    }

    #[test]
    fn exact_quadrants() {
        assert_eq!(cos_sin_deg(90.0), (0.0, 1.0));
        assert_eq!(cos_sin_deg(0.0), (1.0, 0.0));
        assert_eq!(cos_sin_deg(180.0), (-1.0, 0.0));
        assert_eq!(cos_sin_deg(360.0), (1.0, 0.0));
        let (c, s) = cos_sin_deg(30.0);
        assert!((c - 3f64.sqrt() / 2.0).abs() < 3e-16 && (s - 0.5).abs() < 3e-16);
    }
    #[test]
    fn midpoints() {
        let a = Axis::parse("x", "0:90:90", true, (0.0, 90.0)).unwrap();
        assert_eq!(a.value(0), 0.5);
        assert_eq!(a.value(89), 89.5);
    }
}
