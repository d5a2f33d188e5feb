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
    /// Direction pairs in the sample set (uniform in solid angle), or `bins`: MERL's own bins at
    /// their centres, each counted once.
    #[arg(long, default_value = "8192")]
    samples: String,
    /// Polar cut-off of both directions in degrees (Ngan et al. 2005 fit below 80).
    #[arg(long, default_value_t = 90.0)]
    theta_max: f64,
    /// Starts of the local optimiser (the best of 16 × as many points, screened in one batch).
    #[arg(long, default_value_t = FitOptions::default().starts)]
    starts: usize,
    /// Evaluations per start (Levenberg-Marquardt), iterations per start (Nelder-Mead).
    #[arg(long, default_value_t = 400)]
    iterations: u64,
    /// The local optimiser: lm (Levenberg-Marquardt, the default) or nelder-mead.
    #[arg(long, default_value = "lm")]
    optimiser: String,
    /// Print each metric's formula and stop.
    #[arg(long)]
    list_metrics: bool,
    /// Write the result as JSON (`{"fits": [...]}` for several).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the materials × models table as Markdown.
    #[arg(long)]
    md: Option<PathBuf>,
    /// Write the materials × models table as a heatmap (.png or .svg).
    #[arg(long)]
    heatmap: Option<PathBuf>,
    /// Write the residual as a Rusinkiewicz (θh, θd) EXR at φd 90° (128², θh with MERL's
    /// square-root spacing): RGB fit − data, layers data.* and fit.* (one fit only).
    #[arg(long)]
    exr: Option<PathBuf>,
    /// Write lit spheres side by side, data | fit | |fit − data| (light at 45°, 256² each;
    /// one fit only).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Plot θh slices of data (solid) and fit (dashed) at θd 5°, 30°, 60°, φd 90°: f_r's
    /// luminance, log scale, .png or .svg (one fit only).
    #[arg(long)]
    plot: Option<PathBuf>,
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
        "fit {} to {} on {}: {} = {:.6e} ({} {} starts, {} evaluations in {} dispatches, {:.2} s)",
        r.model,
        r.data,
        r.device,
        metric.name(),
        r.error,
        r.starts,
        r.optimiser.name(),
        r.evaluations,
        r.dispatches,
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

/// A data spec's file name (a model spec as it is): what a table or a title shows.
fn file_name(spec: &str) -> String {
    std::path::Path::new(spec)
        .file_name()
        .map_or(spec.to_string(), |n| n.to_string_lossy().into_owned())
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
        t += &format!("| {} |", file_name(&row[0].data));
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

/// The pairs of a (θh, θd) image at φd 90° (`n`², θh with square-root spacing) as vectors.
fn rusinkiewicz_vectors(n: usize) -> Result<Vec<f32>> {
    Ok(vkbrdf::views::rusinkiewicz_pairs(n, n, 90.0, 0.0, true)?
        .into_iter()
        .flat_map(|(i, o)| vkbrdf::grid::pair_f32(i, o))
        .collect())
}

/// `--exr`, `--png` and `--plot` of one fit.
fn show(
    a: &FitArgs,
    ev: &vkbrdf::Evaluator,
    (data, data_r): (&vkbrdf::Model, f64),
    model: &vkbrdf::Model,
    r: &vkbrdf::fit::FitResult,
) -> Result<()> {
    let (fm, fr) = vkbrdf::fit::fitted(model, r)?;
    let values = |v: &[f32]| -> Result<(Vec<f32>, Vec<f32>)> {
        Ok((
            vkbrdf::fit::data_values(ev, data, data_r, v)?,
            vkbrdf::fit::data_values(ev, &fm, fr, v)?,
        ))
    };
    if let Some(p) = &a.exr {
        let n = 128;
        let (d, f) = values(&rusinkiewicz_vectors(n)?)?;
        let residual: Vec<f32> = f.iter().zip(&d).map(|(f, d)| f - d).collect();
        vkbrdf::io::exr::Slice {
            width: n,
            height: n,
            layers: vec![("".into(), residual), ("data".into(), d), ("fit".into(), f)],
            attributes: vec![
                ("data".into(), r.data.clone()),
                ("model".into(), r.model.clone()),
                ("command".into(), r.command.clone()),
                (
                    "axes".into(),
                    "x: theta_h 0..90 deg, square-root spacing; y: theta_d 0..90 deg (top 0); phi_d 90 deg; RGB fit - data".into(),
                ),
            ],
        }
        .write(p)?;
    }
    if let Some(p) = &a.png {
        let view = vkbrdf::views::SphereView {
            light_theta: 45.0,
            light_phi: 0.0,
            roughness: fr,
            size: 256,
        };
        let ds = vkbrdf::views::sphere_image(
            ev,
            &ev.prepare(data)?,
            &vkbrdf::views::SphereView {
                roughness: data_r,
                ..view
            },
        )?;
        let fs = vkbrdf::views::sphere_image(ev, &ev.prepare(&fm)?, &view)?;
        let n = view.size;
        let mut img = vec![0f32; 3 * n * n * 3];
        for y in 0..n {
            for x in 0..n {
                let s = 3 * (y * n + x);
                for c in 0..3 {
                    let row = 3 * (y * 3 * n);
                    img[row + 3 * x + c] = ds[s + c];
                    img[row + 3 * (n + x) + c] = fs[s + c];
                    img[row + 3 * (2 * n + x) + c] = (fs[s + c] - ds[s + c]).abs();
                }
            }
        }
        vkbrdf::io::png::write_png(p, 3 * n, n, &img, 1.0)?;
    }
    if let Some(p) = &a.plot {
        let n = 181;
        let th: Vec<f64> = (0..n).map(|k| 90.0 * k as f64 / (n - 1) as f64).collect();
        let mut curves = Vec::new();
        for td in [5.0f64, 30.0, 60.0] {
            // The θh where both directions are above the horizon at this θd, and their pairs.
            let (th, v): (Vec<f64>, Vec<[f32; 6]>) = th
                .iter()
                .filter_map(|&h| {
                    let (i, o) = vkbrdf::measured::merl::rusinkiewicz(
                        h.to_radians(),
                        td.to_radians(),
                        std::f64::consts::FRAC_PI_2,
                    );
                    (i.z > 1e-6 && o.z > 1e-6).then(|| (h, vkbrdf::grid::pair_f32(i, o)))
                })
                .unzip();
            let (d, f) = values(v.as_flattened())?;
            // Each value's luminance: one curve per θd for data and for fit.
            let lum = |v: &[f32]| -> Vec<(f64, f64)> {
                v.chunks_exact(3)
                    .zip(&th)
                    .map(|(c, &h)| {
                        let c = [c[0], c[1], c[2]].map(f64::from);
                        (h, vkbrdf::analysis::chi2::luminance(c))
                    })
                    .collect()
            };
            curves.push(vkbrdf::plot::Curve {
                label: format!("data, theta_d {td} deg"),
                points: lum(&d),
                dashed: false,
            });
            curves.push(vkbrdf::plot::Curve {
                label: format!("fit, theta_d {td} deg"),
                points: lum(&f),
                dashed: true,
            });
        }
        vkbrdf::plot::lines_plot(
            p,
            &format!(
                "{} fitted to {} (phi_d 90 deg)",
                r.model,
                file_name(&r.data)
            ),
            ("theta_h (degrees)", "f_r, luminance (log)"),
            true,
            &curves,
        )?;
    }
    Ok(())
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
    let (set, samples) = match a.samples.as_str() {
        "bins" => (vkbrdf::fit::SampleSet::MerlBins, 0),
        n => match n.parse::<usize>() {
            Ok(n) if (1..=1 << 22).contains(&n) => (vkbrdf::fit::SampleSet::Uniform, n),
            _ => anyhow::bail!("--samples must be in 1..=4194304, or `bins`"),
        },
    };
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
    check_outputs(
        a.json
            .iter()
            .chain(&a.md)
            .chain(&a.heatmap)
            .chain(&a.exr)
            .chain(&a.png)
            .chain(&a.plot),
    )?;
    let sources = data_sources(data_spec)?;
    let views = a.exr.is_some() || a.png.is_some() || a.plot.is_some();
    anyhow::ensure!(
        !views || sources.len() * a.models.len() == 1,
        "--exr, --png and --plot show one fit: give one --data file and one --model"
    );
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
        samples,
        theta_max: a.theta_max,
        starts: a.starts,
        iterations: a.iterations,
        seed: 1,
        optimiser: a.optimiser.parse()?,
        sample_set: set,
    };
    let ev = a.d.open()?;
    let pairs = set.pairs(opts.samples, opts.theta_max, opts.seed);
    let mut fits = Vec::new();
    let total = (sources.len() * models.len()) as u64;
    // A bar over the fits of a table, drawn only where stderr is a terminal.
    let bar = (total > 1)
        .then(|| super::stderr_bar(total, "fits [{bar:30}] {pos}/{len} eta {eta} {msg}"));
    for src in &sources {
        let data = build_model(src, if sources.len() > 1 { &[] } else { &a.data_set })?;
        let values = vkbrdf::fit::data_values(&ev, &data, a.data_roughness, &pairs)?;
        for (model, (free, notes)) in models.iter().zip(&frees) {
            let d = vkbrdf::fit::Data {
                name: &data.name,
                values: &values,
                pairs: &pairs,
            };
            if let Some(b) = &bar {
                b.set_message(format!("{} × {}", data.name, model.name));
            }
            let r = vkbrdf::fit::fit(&ev, d, model, (free, notes.clone()), &opts)?;
            if let Some(b) = &bar {
                b.suspend(|| print_fit(&r, metric))?;
                b.inc(1);
            } else {
                print_fit(&r, metric)?;
            }
            if views {
                show(a, &ev, (&data, a.data_roughness), model, &r)?;
            }
            fits.push(r);
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let table = table(&fits, &models, metric);
    if fits.len() > 1 {
        say!("\n{table}");
    }
    if let Some(p) = &a.md {
        vkbrdf::io::write_bytes(p, table.as_bytes())?;
    }
    if let Some(p) = &a.heatmap {
        let rows: Vec<String> = fits
            .chunks(models.len().max(1))
            .map(|row| file_name(&row[0].data))
            .collect();
        let cols: Vec<String> = models.iter().map(|m| m.name.clone()).collect();
        let values: Vec<f64> = fits.iter().map(|r| r.error).collect();
        vkbrdf::plot::heatmap(
            p,
            &format!("fitted {} (materials x models)", metric.name()),
            &rows,
            &cols,
            &values,
        )?;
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
