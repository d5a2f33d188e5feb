//! `vkbrdf compare`: a model against another model (a preset, a term list, a user file) or a MERL
//! measurement: floored relative differences with the worst points, the Ngan et al. 2005 and
//! Löw et al. 2012 distances, JSON, and an EXR of the difference. `--merl` keeps the MERL
//! comparison on MERL's own (θh, θd, φd) bins.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

use vkbrdf::analysis::distance::{Distance, distance};
use vkbrdf::io::exr::Slice;
use vkbrdf::io::merl::{Merl, compare, difference_slice};
use vkbrdf::{Backend, Evaluator, Grid, Model};

use super::export_merl::merl_values;
use super::{DeviceArgs, GridArgs, GridDefaults, ModelArgs, build_model, check_io};

/// The grid of `compare --against`: 46 × 46 × 90, one roughness value.
const COMPARE_GRID: GridDefaults = GridDefaults {
    theta_i: "0:90:46",
    theta_o: "0:90:46",
    phi: "0:360:90",
    roughness: "0.5",
};

/// Compare a model with another model or a MERL measurement.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The other side: a preset, a term list, a .brdf/.glsl file or a MERL .binary.
    #[arg(long, conflicts_with = "merl")]
    against: Option<String>,
    /// Parameter NAME=V[,V,V] of --against (repeatable).
    #[arg(long = "against-set", value_name = "NAME=V")]
    against_set: Vec<String>,
    /// A MERL .binary compared on its own bins (the statistics of earlier releases).
    #[arg(long)]
    merl: Option<PathBuf>,
    #[command(flatten)]
    m: ModelArgs,
    #[command(flatten)]
    g: GridArgs,
    /// Precision of the analytic sides: f64 (the CPU twin, or a file's f64 build) or f32 (GPU).
    #[arg(long, default_value = "f64")]
    precision: String,
    /// Write the statistics as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write |A - B| as an EXR (with a.* and b.* layers): the (theta_o, phi) slice at the middle
    /// theta_i (--merl: the (theta_h, theta_d) slice at phi_d = 90 deg).
    #[arg(long)]
    exr: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &CompareArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    if let Some(merl) = &a.merl {
        return merl_bins(a, &model, merl);
    }
    let Some(against) = &a.against else {
        bail!("give --against MODEL|FILE|MERL.binary (or --merl FILE)");
    };
    let f64_sides = match a.precision.as_str() {
        "f64" => true,
        "f32" => false,
        p => bail!("--precision {p}: give f64 or f32"),
    };
    let grid =
        a.m.fit_grid(&model, &a.g, a.g.build_with_phi_i(&COMPARE_GRID)?, None)?;
    // The other side's file (a MERL table or a user file) is an input too, though it is read
    // after the check.
    if against.ends_with(".binary") || vkbrdf::io::brdf::is_file_spec(against) {
        super::read_input(Path::new(against));
    }
    check_io(&[], a.json.iter().chain(&a.exr))?;
    let ev = a.d.open()?;
    let va = values(&ev, &model, &grid, f64_sides)?;
    let vb = if against.ends_with(".binary") {
        merl_at_grid(&Merl::read(Path::new(against))?, &grid)
    } else {
        let other = build_model(against, &a.against_set)?;
        // The other side on the same rows: a file's own sweep, or the grid's roughness.
        let other_grid = if other.is_user() {
            anyhow::ensure!(
                grid.rows() == grid.phi_i.as_ref().map_or(1, |p| p.count),
                "--against {against} is a user file: its one row cannot pair with {} rows of A",
                grid.rows()
            );
            grid.clone().with_sweep(&[0.0])?
        } else if model.is_user() {
            let spec = a.g.spec(&COMPARE_GRID).build()?;
            let g2 = match &grid.phi_i {
                Some(p) => spec.with_phi_i(p.clone())?,
                None => spec,
            };
            anyhow::ensure!(
                g2.rows() == grid.rows(),
                "A's {} rows (its --sweep) and B's {} roughness values (--roughness) must pair",
                grid.rows(),
                g2.rows()
            );
            g2
        } else {
            grid.clone()
        };
        values(&ev, &other, &other_grid, f64_sides)?
    };
    let d = distance(&grid, &model.name, against, &va, &vb);
    report(&d)?;
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(j, &d)?;
    }
    if let Some(e) = &a.exr {
        difference_exr(&grid, &d, &va, &vb).write(e)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A model's values over a grid: f64 from its reference (the CPU twin, or a file's f64 build on
/// the device), or f32 from the device.
fn values(ev: &Evaluator, model: &Model, grid: &Grid, f64_side: bool) -> Result<Vec<f64>> {
    let m = ev.prepare(model)?;
    Ok(match (f64_side, m.is_user()) {
        (false, _) => ev
            .eval(&m, grid)?
            .values
            .into_iter()
            .map(f64::from)
            .collect(),
        // Both f64 sides at the exact directions: the f32-rounded tables are not unit vectors to
        // f64 precision, and a file sees vectors where the twin sees cosines and sines.
        (true, true) => ev.eval_f64_exact(&m, grid)?.values,
        (true, false) => vkbrdf::try_eval_cpu(&m, grid, &grid.dirs_f64())?,
    })
}

/// A MERL table at every grid pair (nearest bin; −1 where it has no measurement).
fn merl_at_grid(t: &Merl, grid: &Grid) -> Vec<f64> {
    use glam::DVec3;
    let (ti, to, ph) = (
        grid.theta_i.values(),
        grid.theta_o.values(),
        grid.phi.values(),
    );
    let mut out = Vec::with_capacity(grid.points() * 3);
    for _ in 0..grid.roughness.len() {
        for pi in grid.phi_i_values() {
            for &a in &ti {
                for &b in &to {
                    for &p in &ph {
                        let (a, b, p, pi) = (
                            a.to_radians(),
                            b.to_radians(),
                            p.to_radians(),
                            pi.to_radians(),
                        );
                        let wi = DVec3::new(a.sin() * pi.cos(), a.sin() * pi.sin(), a.cos());
                        let wo =
                            DVec3::new(b.sin() * (pi + p).cos(), b.sin() * (pi + p).sin(), b.cos());
                        if wi.z <= 0.0 || wo.z <= 0.0 {
                            out.extend([-1.0; 3]);
                        } else {
                            out.extend(t.lookup(wi, wo));
                        }
                    }
                }
            }
        }
    }
    out
}

fn report(d: &Distance) -> Result<()> {
    say!(
        "{} vs {}: {} points ({} skipped); max rel {:.3e}, rms rel {:.3e} (floor {:.0e} of each row's max |B|), max abs {:.3e}",
        d.a,
        d.b,
        d.points,
        d.skipped,
        d.max_rel,
        d.rms_rel,
        d.rel_floor,
        d.max_abs
    );
    say!(
        "  Ngan et al. 2005 cosine-weighted L2 {:.4e}; Löw et al. 2012 log metric {:.4e} (bbm's definitions, averaged over the samples)",
        d.ngan_l2,
        d.low_log
    );
    for w in d.worst.iter().take(5) {
        say!(
            "  row {} ti={:.1} to={:.1} phi={:.1} c{}: {:.9e} vs {:.9e}  rel {:.2e}",
            w.row,
            w.theta_i,
            w.theta_o,
            w.phi,
            w.channel,
            w.a,
            w.b,
            w.rel
        );
    }
    Ok(())
}

/// |A − B| on the (θo across, φ up) slice at the middle θi of the first row, with a.* and b.*.
fn difference_exr(grid: &Grid, d: &Distance, a: &[f64], b: &[f64]) -> Slice {
    let (no, np) = (grid.theta_o.count, grid.phi.count);
    let it = grid.theta_i.count / 2;
    let mut layers = vec![
        (String::new(), Vec::with_capacity(no * np * 3)),
        ("a".to_string(), Vec::with_capacity(no * np * 3)),
        ("b".to_string(), Vec::with_capacity(no * np * 3)),
    ];
    for row in 0..np {
        let ip = np - 1 - row;
        for io in 0..no {
            let i = ((it * no + io) * np + ip) * 3;
            for c in 0..3 {
                let (x, y) = (a[i + c], b[i + c]);
                layers[0].1.push((x - y).abs() as f32);
                layers[1].1.push(x as f32);
                layers[2].1.push(y as f32);
            }
        }
    }
    Slice {
        width: no,
        height: np,
        layers,
        attributes: vec![
            ("a".into(), d.a.clone()),
            ("b".into(), d.b.clone()),
            (
                "axes".into(),
                format!(
                    "x = theta_o, y = phi (bottom = first), theta_i = {} deg",
                    grid.theta_i.value(it)
                ),
            ),
        ],
    }
}

/// `compare --merl`: MERL's own bins.
fn merl_bins(a: &CompareArgs, model: &Model, merl: &Path) -> Result<ExitCode> {
    check_io(&[merl], a.json.iter().chain(&a.exr))?;
    let table = Merl::read(merl)?;
    // One roughness value (--roughness, default 0.5) on MERL's bins.
    let r = match &a.g.roughness {
        Some(s) => s
            .trim()
            .parse::<f64>()
            .map_err(|_| anyhow::anyhow!("--roughness with --merl is one value, not `{s}`"))?,
        None => 0.5,
    };
    let values = merl_values(model, r, Backend::Gpu, &a.d)?;
    let c = compare(&model.name, &values, &table)?;
    say!(
        "{} vs {}: {} samples ({} skipped: unmeasured or below a horizon); relative error median {:.3e}, p90 {:.3e}, p99 {:.3e}; rms log ratio {:.3e}; max abs {:.3e}",
        c.model,
        merl.display(),
        c.samples,
        c.skipped,
        c.rel_median,
        c.rel_p90,
        c.rel_p99,
        c.rms_log,
        c.max_abs
    );
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(j, &c)?;
    }
    if let Some(e) = &a.exr {
        difference_slice(&model.name, &merl.display().to_string(), &table, &values).write(e)?;
    }
    Ok(ExitCode::SUCCESS)
}
