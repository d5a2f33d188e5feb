//! `vkbrdf chi2`: Pearson's χ² of a sampler's samples against its density, over θi and roughness,
//! Šidák-corrected over the run; exit 1 on any failure.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use vkbrdf::analysis::chi2::{Chi2Options, Chi2Test, Sampler, run_batch_with, test_params};
use vkbrdf::grid::parse_values;

use super::{DeviceArgs, check_outputs, verdict};

/// `--roughness`'s default (`chi2 --model` of a catalogue model).
const DEFAULT_ROUGHNESS: &str = "0.35,0.7";

/// Chi-square test of importance samplers against their densities, samples drawn on the GPU.
#[derive(Args, Debug)]
pub struct Chi2Args {
    /// Sampler(s): cosine, ggx-ndf, ggx-vndf, ggx-caps, ggx-bounded, beckmann-ndf, beckmann-vndf,
    /// ggx-vndf-aniso, beckmann-ndf-aniso, phong, blinn-phong, berry, gtr, mix, gaussian
    /// (repeatable).
    #[arg(long = "sampler", required_unless_present = "model")]
    samplers: Vec<String>,
    /// Test a catalogue model's whole-model sampler instead: its specular lobe's sampler with
    /// probability E_s/(E_s + E_rest) (the lobes' albedos at ω_i), the cosine otherwise.
    #[arg(long, conflicts_with_all = ["samplers", "alpha", "alpha_y", "gamma", "weight", "wi"])]
    model: Option<String>,
    /// The model's parameter NAME=V[,V,V] (repeatable; with --model).
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
    /// The model's perceptual roughness r (α = r²), a list or START:END:COUNT (with --model).
    #[arg(long, default_value = DEFAULT_ROUGHNESS, allow_hyphen_values = true)]
    roughness: String,
    /// θi values in degrees, a list (0 <= θi < 90).
    #[arg(long, default_value = "15,30,80", allow_hyphen_values = true)]
    theta_i: String,
    /// α values, a list or START:END:COUNT (α_x for ggx-vndf-aniso).
    #[arg(long, default_value = "0.125,0.5", allow_hyphen_values = true)]
    alpha: String,
    /// α_y of ggx-vndf-aniso and beckmann-ndf-aniso, one per --alpha value (paired in order);
    /// default α_y = α_x.
    #[arg(long, allow_hyphen_values = true)]
    alpha_y: Option<String>,
    /// γ of the gtr sampler (default 2).
    #[arg(long, allow_hyphen_values = true)]
    gamma: Option<f64>,
    /// The mix sampler's probability of its specular strategy (default 0.5).
    #[arg(long, allow_hyphen_values = true)]
    weight: Option<f64>,
    /// ω_i as X,Y,Z in the tangent frame (normalised; z the normal) instead of --theta-i.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "theta_i")]
    wi: Option<String>,
    /// Samples per test.
    #[arg(long, default_value_t = 1_000_000)]
    samples: u64,
    /// Cells per axis of the (cos θ, φ) histogram (odd).
    #[arg(long, default_value_t = 101)]
    res: usize,
    /// Seed of the sample hash.
    #[arg(long, default_value_t = 7)]
    seed: u32,
    /// Each cell's integral of the density to 1e-7 (the certified path) instead of to a hundredth
    /// of the cell's sampling noise at --samples (docs/sampling.md).
    #[arg(long)]
    exact_integrals: bool,
    /// Write the rows as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw each test's observed and expected counts and their normalised difference (.png or
    /// .svg; with several tests, PATH's stem gets -1, -2, … in the order of the rows).
    #[arg(long)]
    png: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &Chi2Args) -> Result<ExitCode> {
    if let Some(spec) = &a.model {
        return run_model(a, spec);
    }
    if !a.set.is_empty() {
        anyhow::bail!("--set sets a model's parameter: it goes with --model");
    }
    let samplers = a
        .samplers
        .iter()
        .map(|s| s.parse::<Sampler>())
        .collect::<vkbrdf::Result<Vec<_>>>()?;
    // A flag that applies to none of the run's samplers is refused.
    vkbrdf::analysis::chi2::check_second_params(
        &samplers,
        &[
            ("--alpha-y", "alpha_y", a.alpha_y.is_some()),
            ("--gamma", "gamma", a.gamma.is_some()),
            ("--weight", "weight", a.weight.is_some()),
        ],
    )?;
    let thetas = theta_list(&a.theta_i)?;
    let alphas = parse_values("alpha", &a.alpha)?;
    if alphas.iter().any(|&x| x <= 0.0) {
        anyhow::bail!("--alpha values must be in (0, 1]");
    }
    let ys = a
        .alpha_y
        .as_deref()
        .map(|s| parse_values("alpha-y", s))
        .transpose()?;
    let pairs: Vec<(Sampler, Vec<[f64; 2]>)> = samplers
        .iter()
        .map(|&s| {
            Ok((
                s,
                test_params(s, &alphas, ys.as_deref(), a.gamma, a.weight)?,
            ))
        })
        .collect::<vkbrdf::Result<_>>()?;
    // ω_i: each θi in the x-z plane, or the one vector --wi gives.
    let dirs: Vec<[f64; 3]> = match &a.wi {
        Some(w) => {
            let v: Vec<f64> = w
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .ok()
                .filter(|v: &Vec<f64>| v.len() == 3 && v.iter().all(|x| x.is_finite()))
                .ok_or_else(|| anyhow::anyhow!("--wi `{w}` is not X,Y,Z"))?;
            vec![[v[0], v[1], v[2]]]
        }
        None => thetas
            .iter()
            .map(|&t| vkbrdf::analysis::chi2::incident(t))
            .collect::<vkbrdf::Result<_>>()?,
    };
    let tests = dirs.len() * pairs.iter().map(|(_, p)| p.len()).sum::<usize>();
    check_outputs(&outputs(a, tests))?;
    let o = options(a, tests);
    let ev = a.d.open()?;
    let t0 = Instant::now();
    say!(
        "chi2 on {}: {} samples per test, {r}x{r} (cos theta, phi) cells, {tests} tests at 0.01 (Sidak)",
        ev.device().name,
        a.samples,
        r = a.res
    );
    say!(
        "{:<14} {:>7} {:>7} {:>7} {:>12} {:>6} {:>10} {:>9} {:>9} {:>10}  result",
        "sampler",
        "theta_i",
        "alpha",
        "a_y|gam",
        "chi2",
        "dof",
        "p",
        "pdf int",
        "accepted",
        "samples/s"
    );
    let batch: Vec<Chi2Test> = pairs
        .iter()
        .flat_map(|(s, ps)| {
            dirs.iter().flat_map(move |&wi| {
                ps.iter().map(move |&params| Chi2Test {
                    sampler: *s,
                    wi,
                    params,
                })
            })
        })
        .collect();
    // A bar over the tests' sampling, drawn only where stderr is a terminal.
    let bar = (batch.len() > 1)
        .then(|| super::stderr_bar(batch.len() as u64, "tests [{bar:30}] {pos}/{len} eta {eta}"));
    let rows = run_batch_with(&ev, &batch, &o, &|k| {
        if let Some(b) = &bar {
            b.set_position(k as u64);
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut rows = rows?;
    for (k, (r, t)) in rows.iter_mut().zip(&batch).enumerate() {
        say!(
            "{:<14} {:>7.2} {:>7.4} {:>7.4} {:>12.1} {:>6} {:>10.3e} {:>9.5} {:>9.5} {:>10.3e}  {}",
            t.sampler.name(),
            r.theta_i,
            t.params[0],
            t.params[1],
            r.chi2,
            r.dof,
            r.p_value,
            r.pdf_integral,
            r.acceptance,
            r.samples_per_s,
            r.failure.as_deref().unwrap_or("pass")
        );
        let label = format!(
            "{} theta_i {:.2} alpha {}",
            t.sampler.name(),
            r.theta_i,
            t.params[0]
        );
        picture(a, tests, k, &label, r)?;
    }
    finish(a, &ev, t0, &rows)
}

/// `--theta-i` as numbers.
fn theta_list(s: &str) -> Result<Vec<f64>> {
    s.split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .ok_or_else(|| anyhow::anyhow!("--theta-i `{t}` is not a number"))
        })
        .collect()
}

/// `chi2 --model`: the model's sampler at each roughness and θi.
fn run_model(a: &Chi2Args, spec: &str) -> Result<ExitCode> {
    let model = super::build_model(spec, &a.set)?;
    let material = vkbrdf::Material::new(&model)?;
    let thetas = theta_list(&a.theta_i)?;
    for &t in &thetas {
        vkbrdf::analysis::chi2::incident(t)?;
    }
    if model.is_measured() {
        return run_measured(a, &material, &thetas);
    }
    let rs = parse_values("roughness", &a.roughness)?;
    if rs.iter().any(|&r| !(r > 0.0 && r <= 1.0)) {
        anyhow::bail!("--roughness values must be in (0, 1]");
    }
    let rough = vkbrdf::grid::rough_values(&rs, false);
    let tests = thetas.len() * rough.len();
    check_outputs(&outputs(a, tests))?;
    let o = options(a, tests);
    let ev = a.d.open()?;
    let t0 = Instant::now();
    say!(
        "chi2 of {}'s sampler on {}: {} samples per test, {r}x{r} (cos theta, phi) cells, {tests} tests at 0.01 (Sidak)",
        model.name,
        ev.device().name,
        a.samples,
        r = a.res
    );
    say!(
        "{:<14} {:>5} {:>7} {:>7} {:>7} {:>8} {:>8} {:>12} {:>6} {:>10} {:>9}  result",
        "lobe",
        "r",
        "theta_i",
        "alpha",
        "weight",
        "E_spec",
        "E_rest",
        "chi2",
        "dof",
        "p",
        "pdf int"
    );
    let mut rows = Vec::new();
    for rv in &rough {
        for &t in &thetas {
            let mut r = vkbrdf::analysis::chi2::run_model(&ev, &material, *rv, t, &o, None)?;
            let ms = r
                .model_sampler
                .ok_or_else(|| anyhow::anyhow!("a model row without its sampler"))?;
            say!(
                "{:<14} {:>5.3} {:>7.2} {:>7.4} {:>7.4} {:>8.5} {:>8.5} {:>12.1} {:>6} {:>10.3e} {:>9.5}  {}",
                ms.lobe.sampler.name(),
                rv.r,
                t,
                ms.alpha,
                ms.weight,
                ms.albedo_specular,
                ms.albedo_rest,
                r.chi2,
                r.dof,
                r.p_value,
                r.pdf_integral,
                r.failure.as_deref().unwrap_or("pass")
            );
            let label = format!(
                "{} ({} w {:.4}) r {} theta_i {t}",
                model.name,
                ms.lobe.sampler.name(),
                ms.weight,
                rv.r
            );
            picture(a, tests, rows.len(), &label, &mut r)?;
            rows.push(r);
        }
    }
    finish(a, &ev, t0, &rows)
}

/// `chi2 --model FILE.bsdf`: a measured file's own sampler at each θi.
fn run_measured(a: &Chi2Args, m: &vkbrdf::Material, thetas: &[f64]) -> Result<ExitCode> {
    anyhow::ensure!(
        a.roughness == DEFAULT_ROUGHNESS,
        "{}: a measured file has no roughness: drop --roughness",
        m.label()
    );
    let tests = thetas.len();
    check_outputs(&outputs(a, tests))?;
    let o = options(a, tests);
    let ev = a.d.open()?;
    let t0 = Instant::now();
    say!(
        "chi2 of {}'s own sampler on {}: {} samples per test, {r}x{r} (cos theta, phi) cells, {tests} tests at 0.01 (Sidak)",
        m.label(),
        ev.device().name,
        a.samples,
        r = a.res
    );
    say!(
        "{:>7} {:>12} {:>6} {:>10} {:>9}  result",
        "theta_i",
        "chi2",
        "dof",
        "p",
        "pdf int"
    );
    let mut rows = Vec::new();
    for &th in thetas {
        let mut r = vkbrdf::analysis::chi2::run_measured(&ev, m, th, &o)?;
        say!(
            "{:>7.2} {:>12.1} {:>6} {:>10.3e} {:>9.5}  {}",
            th,
            r.chi2,
            r.dof,
            r.p_value,
            r.pdf_integral,
            r.failure.as_deref().unwrap_or("pass")
        );
        let label = format!("{} theta_i {th}", m.label());
        picture(a, tests, rows.len(), &label, &mut r)?;
        rows.push(r);
    }
    finish(a, &ev, t0, &rows)
}

/// Writes row `k`'s picture where `--png` asks (PATH itself for a one-test run, PATH's stem with
/// -k+1 otherwise) and drops its cells.
fn picture(
    a: &Chi2Args,
    tests: usize,
    k: usize,
    label: &str,
    r: &mut vkbrdf::analysis::chi2::Chi2Row,
) -> Result<()> {
    let (Some(base), Some(cells)) = (&a.png, r.cells.take()) else {
        return Ok(());
    };
    let path = png_path(base, tests, k);
    let verdict = r.failure.as_deref().unwrap_or("pass");
    let title = format!(
        "{label}: {} samples, chi2 {:.1} ({} dof), p = {:.3e}: {verdict}",
        r.samples, r.chi2, r.dof, r.p_value
    );
    vkbrdf::plot::chi2_plot(&path, &title, &cells)?;
    say!("  wrote {}", path.display());
    Ok(())
}

/// The picture of test `k` of `tests`: `--png` itself for one test, numbered `c-1.png`, `c-2.png`,
/// … for several.
fn png_path(base: &Path, tests: usize, k: usize) -> PathBuf {
    if tests == 1 {
        return base.to_path_buf();
    }
    let stem = base.file_stem().and_then(|s| s.to_str()).unwrap_or("chi2");
    let ext = base.extension().and_then(|s| s.to_str()).unwrap_or("png");
    base.with_file_name(format!("{stem}-{}.{ext}", k + 1))
}

/// Every output of a run of `tests` tests, the numbered pictures expanded: what is checked
/// distinct and writable before any work.
fn outputs(a: &Chi2Args, tests: usize) -> Vec<PathBuf> {
    let pngs = a
        .png
        .iter()
        .flat_map(|b| (0..tests).map(move |k| png_path(b, tests, k)));
    a.json.iter().cloned().chain(pngs).collect()
}

/// The run's summary line, its JSON and its exit code.
fn finish(
    a: &Chi2Args,
    ev: &vkbrdf::Evaluator,
    t0: Instant,
    rows: &[vkbrdf::analysis::chi2::Chi2Row],
) -> Result<ExitCode> {
    let secs = t0.elapsed().as_secs_f64();
    let pass = rows.iter().all(|r| r.pass);
    say!(
        "{} of {} pass in {secs:.1} s ({:.1} ms per test; {:.1} ms sampling on the device, {:.1} ms integrals on the host)",
        rows.iter().filter(|r| r.pass).count(),
        rows.len(),
        1e3 * secs / rows.len().max(1) as f64,
        1e3 * mean(rows.iter().map(|r| r.gpu_s)),
        1e3 * mean(rows.iter().map(|r| r.integrals_s)),
    );
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(
            j,
            &json!({"device": ev.device().name, "seconds": secs, "rows": rows}),
        )?;
    }
    Ok(verdict(pass))
}

/// The mean of some seconds (0 for none).
fn mean(xs: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = xs.len().max(1) as f64;
    xs.sum::<f64>() / n
}

/// The run's options for `tests` tests at 0.01.
fn options(a: &Chi2Args, tests: usize) -> Chi2Options {
    Chi2Options {
        samples: a.samples,
        res: a.res,
        seed: a.seed,
        significance: 0.01,
        tests,
        keep_cells: a.png.is_some(),
        exact_integrals: a.exact_integrals,
    }
}
