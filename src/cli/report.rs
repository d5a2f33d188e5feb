//! `vkbrdf report`: one self-contained HTML page of the checks, from the JSON the commands wrote
//! (`--from DIR`) or from a stated quick subset run now (`--run`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;

use vkbrdf::analysis::chi2::{Chi2Options, Sampler};
use vkbrdf::analysis::physics::Sampling;
use vkbrdf::{Evaluator, Grid};

use super::DeviceArgs;

/// One HTML page of the checks: parity, physics, stability, χ², cost, bench, fits.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Folder to write index.html and its images into (made if missing).
    #[arg(long)]
    out: PathBuf,
    /// Assemble the JSON reports in this folder (any of `parity`, `check`, `stress`, `chi2`,
    /// `cost`, `bench`, `fit --json`; PNGs named after a JSON's stem go with it).
    #[arg(long, conflicts_with = "run")]
    from: Option<PathBuf>,
    /// Run the quick subset now (see docs/report.md) and keep its JSON in OUT/data.
    #[arg(long)]
    run: bool,
    /// Models of the quick subset (default ue4 and frostbite; repeatable).
    #[arg(long, requires = "run")]
    model: Vec<String>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// The quick subset's parity grid: 19 × 19 × 36 × 3.
const PARITY_GRID: (&str, &str, &str, &str) = ("0:90:19", "0:90:19", "0:360:36", "0.1,0.5,0.9");
/// The physical checks' grid: θo every 8°, three roughness values.
const CHECK_GRID: (&str, &str, &str, &str) = ("0:90:7", "0:89:12", "0:360:12", "0.2,0.5,0.9");
/// The cost report's quick grid.
const COST_GRID: (&str, &str, &str, &str) = ("0:90:7", "0:90:7", "0:360:13", "0.1,0.5");
/// The bench grid: 31 × 31 × 64 × 16.
const BENCH_GRID: (&str, &str, &str, &str) = ("0:90:31", "0:90:31", "0:360:64", "0.05:1:16");

fn grid(g: (&str, &str, &str, &str)) -> Result<Grid> {
    Ok(Grid::parse(g.0, g.1, g.2, g.3)?)
}

/// A model spec as a file-name stem.
fn stem(spec: &str) -> String {
    let s: String = spec
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.chars().take(80).collect()
}

/// The quick subset: each command's JSON into `data`, as the command writes it.
fn run_quick(ev: &Evaluator, specs: &[String], data: &Path) -> Result<()> {
    let mut models = Vec::new();
    for spec in specs {
        let m = super::build_model(spec, &[])?;
        let mat = ev.prepare(&m)?;
        let s = stem(spec);
        let parity = vkbrdf::analysis::parity::run(ev, &mat, &grid(PARITY_GRID)?)?;
        vkbrdf::io::write_json(&data.join(format!("parity-{s}.json")), &parity)?;
        let check =
            vkbrdf::analysis::physics::check(ev, &mat, &grid(CHECK_GRID)?, Sampling::default())?;
        vkbrdf::io::write_json(&data.join(format!("check-{s}.json")), &check)?;
        models.push((m, mat, s));
    }
    let catalogue: Vec<vkbrdf::Model> = models
        .iter()
        .filter(|(m, _, _)| !m.is_user() && !m.is_measured())
        .map(|(m, _, _)| m.clone())
        .collect();
    if !catalogue.is_empty() {
        let stress = vkbrdf::analysis::stress::run(ev, &catalogue, false)?;
        vkbrdf::io::write_json(&data.join("stress.json"), &stress)?;
    }
    // χ²: the GGX and Beckmann visible-normal samplers at a moderate and a grazing θi.
    let tests = [
        (Sampler::GgxVndf, 30.0, 0.5),
        (Sampler::GgxVndf, 80.0, 0.125),
        (Sampler::BeckmannVndf, 30.0, 0.5),
    ];
    let o = Chi2Options {
        samples: 200_000,
        res: 31,
        seed: 7,
        significance: 0.01,
        tests: tests.len(),
        keep_cells: true,
        exact_integrals: false,
    };
    let mut rows = Vec::new();
    for (k, &(s, t, a)) in tests.iter().enumerate() {
        let mut r = vkbrdf::analysis::chi2::run(ev, s, t, a, &o, None)?;
        if let Some(cells) = r.cells.take() {
            let title = format!(
                "{} theta_i {t} alpha {a}: chi2 {:.1} ({} dof), p = {:.3e}: {}",
                s.name(),
                r.chi2,
                r.dof,
                r.p_value,
                r.failure.as_deref().unwrap_or("pass")
            );
            vkbrdf::plot::chi2_plot(&data.join(format!("chi2-{}.png", k + 1)), &title, &cells)?;
        }
        rows.push(r);
    }
    vkbrdf::io::write_json(
        &data.join("chi2.json"),
        &serde_json::json!({"device": ev.device().name, "rows": rows}),
    )?;
    let cost = vkbrdf::analysis::cost::report(ev, &grid(COST_GRID)?, true)?;
    vkbrdf::io::write_json(&data.join("cost.json"), &cost)?;
    let roof = vkbrdf::analysis::bench::roofline(ev)?;
    let mut bench = Vec::new();
    for (_, mat, _) in &models {
        bench.push(vkbrdf::analysis::bench::bench(
            ev,
            mat,
            &grid(BENCH_GRID)?,
            3,
            roof,
        )?);
    }
    vkbrdf::io::write_json(&data.join("bench.json"), &bench)?;
    // Each catalogue model converted to Lambert + GGX by `fit` at its defaults.
    let target = vkbrdf::Model::parse(QUICK_FIT_MODEL)?;
    let (free, notes) = vkbrdf::fit::free_set(&target, None)?;
    let opts = vkbrdf::fit::FitOptions::default();
    let pairs = vkbrdf::fit::sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let mut fits = Vec::new();
    for (m, _, _) in models
        .iter()
        .filter(|(m, _, _)| !m.is_user() && !m.is_measured())
    {
        let values = vkbrdf::fit::data_values(ev, m, 0.5, &pairs)?;
        let d = vkbrdf::fit::Data {
            name: &m.name,
            values: &values,
            pairs: &pairs,
        };
        fits.push(vkbrdf::fit::fit(
            ev,
            d,
            &target,
            (&free, notes.clone()),
            &opts,
        )?);
    }
    if !fits.is_empty() {
        vkbrdf::io::write_json(
            &data.join("fits.json"),
            &serde_json::json!({ "fits": fits }),
        )?;
    }
    Ok(())
}

/// The model the quick report fits each catalogue model to (at r 0.5).
const QUICK_FIT_MODEL: &str = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";

/// Runs the command.
pub fn run(a: &ReportArgs) -> Result<ExitCode> {
    let (dir, source) = match (&a.from, a.run) {
        (Some(d), false) => {
            anyhow::ensure!(d.is_dir(), "--from {}: not a folder", d.display());
            (d.clone(), format!("assembled from {}", d.display()))
        }
        (None, true) => {
            let data = a.out.join("data");
            std::fs::create_dir_all(&data)
                .with_context(|| format!("cannot make {}", data.display()))?;
            let specs: Vec<String> = if a.model.is_empty() {
                vec!["ue4".into(), "frostbite".into()]
            } else {
                a.model.clone()
            };
            let ev = a.d.open()?;
            let t0 = std::time::Instant::now();
            run_quick(&ev, &specs, &data)?;
            (
                data,
                format!(
                    "the quick subset (`vkbrdf report --run`) of {} on {}, {:.1} s",
                    specs.join(", "),
                    ev.device().name,
                    t0.elapsed().as_secs_f64()
                ),
            )
        }
        _ => bail!("say where the numbers come from: --from DIR or --run"),
    };
    let inputs = vkbrdf::serve::report::read_dir(&dir)?;
    let page = vkbrdf::serve::report::write(&a.out, &inputs, &source)?;
    say!(
        "report: {} report file(s){} -> {}",
        inputs.items.len(),
        if inputs.skipped.is_empty() {
            String::new()
        } else {
            format!(", {} left out", inputs.skipped.len())
        },
        page.display()
    );
    Ok(ExitCode::SUCCESS)
}
