//! `vkbrdf fit`: a model's parameters fitted to a material (a measured file or any model) on the
//! device.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use super::{DeviceArgs, build_model, check_outputs};
use vkbrdf::fit::{FitOptions, Metric};

/// Fit a model's parameters to a material (a measured file, or another model).
#[derive(Args, Debug)]
pub struct FitArgs {
    /// The material: a measured file (.bsdf, .binary), any model (preset, terms, .brdf/.glsl), or a
    /// folder (every .bsdf and .binary in it: the materials × models table).
    #[arg(long)]
    data: Option<String>,
    /// A parameter NAME=V[,V,V] of a model --data (repeatable).
    #[arg(long = "data-set", value_name = "NAME=V")]
    data_set: Vec<String>,
    /// The perceptual roughness of a model --data.
    #[arg(long, default_value_t = 0.5)]
    data_roughness: f64,
    /// The model fitted (preset, terms, or a .brdf/.glsl file); repeatable: each is fitted.
    #[arg(
        long = "model",
        default_value = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick"
    )]
    models: Vec<String>,
    /// A fixed parameter NAME=V[,V,V] of the model (repeatable).
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
    /// The free parameters: NAME,NAME (roughness included) or `all`; default: every continuous
    /// parameter the model's terms read, and roughness (the notes say what was fixed).
    #[arg(long, value_delimiter = ',')]
    free: Option<Vec<String>>,
    /// The metric minimised: low-log (default), ngan-l2, log.
    #[arg(long, default_value = "low-log")]
    metric: String,
    /// Direction pairs in the sample set (uniform in solid angle).
    #[arg(long, default_value_t = 8192)]
    samples: usize,
    /// Polar cut-off of both directions in degrees (Ngan et al. 2005 fit below 80).
    #[arg(long, default_value_t = 90.0)]
    theta_max: f64,
    /// Starts of the multistart.
    #[arg(long, default_value_t = 8)]
    starts: usize,
    /// Nelder-Mead iterations per start.
    #[arg(long, default_value_t = 400)]
    iterations: u64,
    /// Print each metric's formula and stop.
    #[arg(long)]
    list_metrics: bool,
    /// Write the result as JSON (`{"fits": [...]}` for several).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the materials × models table as Markdown.
    #[arg(long)]
    md: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// The materials of `--data`: a folder's measured files (sorted), or the one spec.
fn data_sources(spec: &str) -> Result<Vec<String>> {
    let p = std::path::Path::new(spec);
    if !p.is_dir() {
        return Ok(vec![spec.to_string()]);
    }
    let mut v: Vec<String> = std::fs::read_dir(p)
        .map_err(|e| anyhow::anyhow!("--data {spec}: cannot read the folder: {e}"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|f| f.is_file())
        .map(|f| f.to_string_lossy().into_owned())
        .filter(|f| vkbrdf::measured::is_measured_spec(f))
        .collect();
    v.sort();
    anyhow::ensure!(
        !v.is_empty(),
        "--data {spec}: the folder holds no measured file (.bsdf, .binary)"
    );
    Ok(v)
}

/// One fit's lines.
fn print_fit(r: &vkbrdf::fit::FitResult, metric: Metric) -> Result<()> {
    say!(
        "fit {} to {} on {}: {} = {:.6e} ({} starts, {} evaluations, {:.2} s)",
        r.model,
        r.data,
        r.device,
        metric.name(),
        r.error,
        r.starts,
        r.evaluations,
        r.seconds
    );
    for (k, v) in &r.params {
        let text: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
        say!("  {k:<12} {}", text.join(", "));
    }
    for (k, v) in &r.errors {
        say!("  error {k:<8} {v:.6e}");
    }
    for n in &r.notes {
        say!("  note: {n}");
    }
    say!("  {}", r.command);
    Ok(())
}

/// The materials × models table of the minimised metric (the best per material in bold).
fn table(fits: &[vkbrdf::fit::FitResult], models: &[vkbrdf::Model], metric: Metric) -> String {
    let mut t = format!("| material ({}) |", metric.name());
    for m in models {
        t += &format!(" {} |", m.name);
    }
    t += "\n|---|";
    t += &"---|".repeat(models.len());
    t += "\n";
    for row in fits.chunks(models.len().max(1)) {
        let best = row.iter().map(|r| r.error).fold(f64::INFINITY, f64::min);
        let name = std::path::Path::new(&row[0].data)
            .file_name()
            .map_or(row[0].data.clone(), |n| n.to_string_lossy().into_owned());
        t += &format!("| {name} |");
        for r in row {
            if r.error == best {
                t += &format!(" **{:.4e}** |", r.error);
            } else {
                t += &format!(" {:.4e} |", r.error);
            }
        }
        t += "\n";
    }
    t
}

/// Runs the command.
pub fn run(a: &FitArgs) -> Result<ExitCode> {
    if a.list_metrics {
        for m in Metric::ALL {
            say!("{:<8} {}", m.name(), m.formula());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let Some(data_spec) = &a.data else {
        anyhow::bail!("give --data FILE|MODEL (a measured file or a model to fit to)");
    };
    anyhow::ensure!(
        (1..=1 << 22).contains(&a.samples),
        "--samples must be in 1..=4194304"
    );
    anyhow::ensure!(
        a.theta_max > 0.0 && a.theta_max <= 90.0,
        "--theta-max must be in (0, 90] degrees"
    );
    anyhow::ensure!(
        (1..=256).contains(&a.starts) && (1..=100_000).contains(&a.iterations),
        "--starts must be in 1..=256 and --iterations in 1..=100000"
    );
    anyhow::ensure!(
        (0.0..=1.0).contains(&a.data_roughness),
        "--data-roughness must be in [0, 1]"
    );
    let metric: Metric = a.metric.parse()?;
    check_outputs(a.json.iter().chain(&a.md))?;
    let sources = data_sources(data_spec)?;
    let models = a
        .models
        .iter()
        .map(|m| build_model(m, &a.set))
        .collect::<Result<Vec<_>>>()?;
    let frees = models
        .iter()
        .map(|m| Ok(vkbrdf::fit::free_set(m, a.free.as_deref())?))
        .collect::<Result<Vec<_>>>()?;
    let opts = FitOptions {
        metric,
        samples: a.samples,
        theta_max: a.theta_max,
        starts: a.starts,
        iterations: a.iterations,
        seed: 1,
    };
    let ev = a.d.open()?;
    let pairs = vkbrdf::fit::sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let mut fits = Vec::new();
    for src in &sources {
        let data = build_model(src, if sources.len() > 1 { &[] } else { &a.data_set })?;
        let values = vkbrdf::fit::data_values(&ev, &data, a.data_roughness, &pairs)?;
        for (model, (free, notes)) in models.iter().zip(&frees) {
            let d = vkbrdf::fit::Data {
                name: &data.name,
                values: &values,
                pairs: &pairs,
            };
            let r = vkbrdf::fit::fit(&ev, d, model, (free, notes.clone()), &opts)?;
            print_fit(&r, metric)?;
            fits.push(r);
        }
    }
    let table = table(&fits, &models, metric);
    if fits.len() > 1 {
        say!("\n{table}");
    }
    if let Some(p) = &a.md {
        vkbrdf::io::write_bytes(p, table.as_bytes())?;
    }
    if let Some(p) = &a.json {
        if fits.len() == 1 {
            vkbrdf::io::write_json(p, &fits[0])?;
        } else {
            vkbrdf::io::write_json(p, &serde_json::json!({ "fits": fits }))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
