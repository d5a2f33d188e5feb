//! `vkbrdf bench`: throughput of every backend side by side, and the fraction of the device's
//! roofline each model reaches.

use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

use vkbrdf::model::PRESETS;

use super::{DeviceArgs, GridArgs, GridDefaults, ReportArgs, check_outputs};

/// The bench grid: 90 × 90 × 180 × 16 = 23.3M points.
const BENCH_GRID: GridDefaults = GridDefaults {
    theta_i: "0:90:90",
    theta_o: "0:90:90",
    phi: "0:360:180",
    roughness: "0.05:1:16",
};

/// Throughput of every backend side by side, and the fraction of the device's roofline.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Models to benchmark (repeatable; default: every preset).
    #[arg(long = "model")]
    models: Vec<String>,
    /// Parameter NAME=V[,V,V] applied to every model (repeatable).
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
    /// A user file's float parameter on the roughness axis (user files only; see eval).
    #[arg(long, value_name = "NAME=VALUES")]
    sweep: Option<String>,
    #[command(flatten)]
    g: GridArgs,
    /// Timed runs per figure (after one warm-up); medians are reported.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Time the χ² harness's samplers instead of models: samples/s, counted flops per sample and
    /// the fraction of the compute roofline, this many samples a run.
    #[arg(long, value_name = "SAMPLES")]
    samplers: Option<u64>,
    /// Time direction pairs instead of a grid: this many random pairs a run, each model and (for
    /// a GGX or Beckmann lobe) its anisotropic form (A 0.5), kernel and vectors-to-values rates.
    #[arg(long, value_name = "PAIRS", conflicts_with = "samplers")]
    pairs: Option<usize>,
    /// Time the explorer instead: this many slider positions through its default views (polar
    /// plot, 256² sphere, 128² (θh, θd) image; ms per view and per move), then a change of terms
    /// that builds a new variant.
    #[arg(long, value_name = "MOVES", conflicts_with_all = ["samplers", "pairs"])]
    explore: Option<usize>,
    /// Time `fit` instead: this many fits (after a warm-up) of Lambert + GGX's seven parameters
    /// to data made from it, at the default sample set and starts: seconds per fit, values per
    /// second, the fraction of the roofline.
    #[arg(long, value_name = "RUNS", conflicts_with_all = ["samplers", "pairs", "explore"])]
    fit: Option<usize>,
    #[command(flatten)]
    r: ReportArgs,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &BenchArgs) -> Result<ExitCode> {
    let g = a.g.build(&BENCH_GRID)?;
    check_outputs(a.r.json.iter().chain(&a.r.plot))?;
    if !(1..=100).contains(&a.runs) {
        bail!("--runs must be in 1..=100");
    }
    let specs: Vec<String> = if a.models.is_empty() {
        PRESETS.iter().map(|p| p.name.to_string()).collect()
    } else {
        a.models.clone()
    };
    // A user file's roughness axis is its swept parameter (`--sweep`); the catalogue's stays the
    // grid's. --roughness applies to the run when any of its models has a roughness axis.
    let given = if specs.iter().all(|s| vkbrdf::io::brdf::is_file_spec(s)) {
        a.g.clone()
    } else {
        super::GridArgs::default()
    };
    let ms = specs
        .iter()
        .map(|s| {
            let margs = super::ModelArgs {
                model: s.clone(),
                set: a.set.clone(),
                sweep: a
                    .sweep
                    .clone()
                    .filter(|_| vkbrdf::io::brdf::is_file_spec(s)),
            };
            let m = margs.build()?;
            let grid = margs.fit_grid(&m, &given, g.clone(), None)?;
            Ok((m, grid))
        })
        .collect::<Result<Vec<_>>>()?;
    let runs = a.runs;
    let ev = a.d.open()?;
    if let Some(n) = a.explore {
        return explore(a, &ev, n);
    }
    let roof = vkbrdf::analysis::bench::roofline(&ev)?;
    if let Some(n) = a.fit {
        return fit(a, &ev, roof, n);
    }
    if let Some(n) = a.samplers {
        return samplers(a, &ev, roof, n);
    }
    if let Some(n) = a.pairs {
        return pairs(a, &ev, roof, &ms, n);
    }
    say!(
        "device {} ({}, {} stores): roofline {:.3e} FMA flop/s, {:.2} GB/s writes; grid {} points; medians of {runs} runs after a warm-up",
        ev.device().name,
        ev.device().driver,
        ev.stores().name(),
        roof.flops_per_s,
        roof.write_bytes_per_s * 1e-9,
        g.points()
    );
    say!(
        "{:<20} {:>12} {:>12} {:>12} {:>12} {:>12} {:>7} {:>12} {:>9}",
        "model",
        "gpu kernel/s",
        "gpu e2e/s",
        "e2e reuse/s",
        "cpu f32/s",
        "f64 ref/s",
        "flops",
        "roofline/s",
        "fraction"
    );
    let mut reps = Vec::new();
    for (m, mg) in &ms {
        let r = vkbrdf::analysis::bench::bench(&ev, &ev.prepare(m)?, mg, runs, roof)?;
        say!(
            "{:<20} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>7} {:>12.3e} {:>9.3}",
            r.model,
            r.gpu_evals_per_s,
            r.gpu_end_to_end_evals_per_s,
            r.gpu_end_to_end_reused_evals_per_s,
            r.cpu_f32_evals_per_s,
            r.gpu_f64_evals_per_s.unwrap_or(r.cpu_f64_evals_per_s),
            r.cost.flops,
            r.roofline_evals_per_s,
            r.fraction_of_roofline
        );
        reps.push(r);
    }
    // The medians' spread: on a shared machine one busy run moves a figure by 2×.
    if runs > 1 {
        let spread: Vec<String> = reps
            .iter()
            .filter_map(|r| {
                let (lo, hi) = r.samples.kernel_rate_range(r.points)?;
                Some(format!("{} {lo:.2e}–{hi:.2e}", r.model))
            })
            .collect();
        say!("gpu kernel/s over the {runs} runs: {}", spread.join(", "));
    }
    if let Some(p) = &a.r.json {
        vkbrdf::io::write_json(p, &reps)?;
    }
    if let Some(p) = &a.r.plot {
        vkbrdf::plot::bench_plot(p, &reps)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench --samplers N`: every sampler of the χ² harness, side by side with the roofline.
fn samplers(
    a: &BenchArgs,
    ev: &vkbrdf::Evaluator,
    roof: vkbrdf::analysis::bench::Roofline,
    n: u64,
) -> Result<ExitCode> {
    if n == 0 || n > u64::from(u32::MAX) {
        bail!("--samplers takes 1..=4294967295 samples");
    }
    let rows = vkbrdf::analysis::bench::sampler_bench(ev, roof, n, a.runs)?;
    say!(
        "device {} ({}): roofline {:.3e} FMA flop/s; {n} samples a run at theta_i 45 deg, alpha 0.3, histogrammed on 101x101 cells; medians of {} runs",
        ev.device().name,
        ev.device().driver,
        roof.flops_per_s,
        a.runs
    );
    say!(
        "{:<16} {:>12} {:>10} {:>8} {:>12} {:>9} {:>10} {:>11}",
        "sampler",
        "samples/s",
        "flops",
        "special",
        "roofline/s",
        "fraction",
        "test ms",
        "integr. ms"
    );
    for r in &rows {
        say!(
            "{:<16} {:>12.3e} {:>10.1} {:>8.1} {:>12.3e} {:>9.3} {:>10.2} {:>11.2}",
            r.sampler,
            r.samples_per_s,
            r.cost.flops,
            r.cost.special,
            r.roofline_samples_per_s,
            r.fraction_of_roofline,
            1e3 * r.test_s,
            1e3 * r.integrals_s
        );
    }
    if let Some(p) = &a.r.json {
        vkbrdf::io::write_json(p, &rows)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench --pairs N`: each model at N random pairs, and its anisotropic form where it has one.
/// `bench --fit RUNS`: one material × one model, fitted `runs` times.
fn fit(
    a: &BenchArgs,
    ev: &vkbrdf::Evaluator,
    roof: vkbrdf::analysis::bench::Roofline,
    runs: usize,
) -> Result<ExitCode> {
    if !(1..=100).contains(&runs) {
        bail!("--fit must be in 1..=100");
    }
    let b = vkbrdf::analysis::bench::fit_bench(ev, runs, roof)?;
    say!(
        "fit on {}: {} to {}; {} free, {} samples, {} starts; {} fits after a warm-up",
        ev.device().name,
        b.model,
        b.data,
        b.free,
        b.samples,
        b.starts,
        b.runs
    );
    say!(
        "  median {:.1} ms (min {:.1}, max {:.1}); {} evaluations in {} dispatches; {:.3e} values/s; {:.0} flops, {} B per value; fraction of the roofline {:.3}",
        b.median_s * 1e3,
        b.min_s * 1e3,
        b.max_s * 1e3,
        b.evaluations,
        b.dispatches,
        b.evals_per_s,
        b.flops,
        b.bytes_per_eval,
        b.fraction_of_roofline
    );
    say!(
        "  recovered every parameter within {:.1e} relative; error {:.3e}",
        b.max_param_rel_err,
        b.error
    );
    if let Some(p) = &a.r.json {
        vkbrdf::io::write_json(p, &b)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench --explore`: the explorer's latency on the server side.
fn explore(a: &BenchArgs, ev: &vkbrdf::Evaluator, moves: usize) -> Result<ExitCode> {
    let terms = [
        "diffuse=burley,d=beckmann,g=smith-separable,f=schlick",
        "diffuse=lambert,d=gtr,g=smith-correlated,f=dielectric",
    ];
    let roof = vkbrdf::analysis::bench::roofline(ev)?;
    let l = vkbrdf::serve::api::latency(ev, moves, &terms, roof)?;
    say!(
        "explore on {}: {moves} slider positions (ue4's albedo, one variant), medians after a warm-up; write roofline {:.2} GB/s",
        l.device,
        roof.write_bytes_per_s * 1e-9
    );
    say!(
        "{:<14} {:>6} {:>9} {:>10} {:>9} {:>9} {:>10} {:>12} {:>9}",
        "view",
        "size",
        "evals",
        "median ms",
        "p90 ms",
        "json ms",
        "json bytes",
        "evals/s",
        "fraction"
    );
    for v in &l.views {
        say!(
            "{:<14} {:>6} {:>9} {:>10.2} {:>9.2} {:>9.2} {:>10} {:>12.3e} {:>9.4}",
            v.view.name(),
            v.size,
            v.evaluations,
            v.median_ms,
            v.p90_ms,
            v.json_ms,
            v.json_bytes,
            v.evals_per_s,
            v.fraction_of_roofline
        );
    }
    say!(
        "a slider move (the three views): median {:.1} ms, p90 {:.1} ms",
        l.move_median_ms,
        l.move_p90_ms
    );
    for (t, ms) in &l.new_variant_ms {
        say!("a change of terms to {t}: {ms:.0} ms to its first polar plot");
    }
    if let Some(p) = &a.r.json {
        vkbrdf::io::write_json(p, &l)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn pairs(
    a: &BenchArgs,
    ev: &vkbrdf::Evaluator,
    roof: vkbrdf::analysis::bench::Roofline,
    ms: &[(vkbrdf::Model, vkbrdf::Grid)],
    n: usize,
) -> Result<ExitCode> {
    if !(1..=1 << 28).contains(&n) {
        bail!("--pairs takes 1 to 2^28 pairs");
    }
    say!(
        "device {} ({}): roofline {:.3e} FMA flop/s, {:.2} GB/s writes; {n} random pairs, medians of {} runs after a warm-up",
        ev.device().name,
        ev.device().driver,
        roof.flops_per_s,
        roof.write_bytes_per_s * 1e-9,
        a.runs
    );
    say!(
        "{:<36} {:>12} {:>12} {:>12} {:>10} {:>6} {:>7} {:>12} {:>9}",
        "model",
        "gpu kernel/s",
        "vectors→f/s",
        "in place/s",
        "records s",
        "bytes",
        "flops",
        "roofline/s",
        "fraction"
    );
    let mut rows = Vec::new();
    for (m, _) in ms {
        let mut forms = vec![m.clone()];
        let mut aniso = m.clone();
        if m.user.is_none() && aniso.set("anisotropy", &[0.5]).is_ok() && aniso.variant_key().aniso
        {
            aniso.name = format!("{} (anisotropy 0.5)", m.name);
            forms.push(aniso);
        }
        for f in forms {
            let mat = match ev.prepare(&f) {
                Ok(m) => m,
                Err(e) if f.name != m.name => {
                    say!("{:<36} (no anisotropic form: {e})", f.name);
                    continue;
                }
                Err(e) => return Err(e.into()),
            };
            let r = vkbrdf::analysis::bench::pairs_bench(ev, &mat, n, a.runs, roof)?;
            say!(
                "{:<36} {:>12.3e} {:>12.3e} {:>12.3e} {:>10.4} {:>6} {:>7.1} {:>12.3e} {:>9.3}",
                r.model,
                r.gpu_evals_per_s,
                r.end_to_end_evals_per_s,
                r.in_place_evals_per_s,
                r.records_s,
                r.bytes_per_eval,
                r.flops,
                r.roofline_evals_per_s,
                r.fraction_of_roofline
            );
            rows.push(r);
        }
    }
    if let Some(p) = &a.r.json {
        vkbrdf::io::write_json(p, &rows)?;
    }
    Ok(ExitCode::SUCCESS)
}
