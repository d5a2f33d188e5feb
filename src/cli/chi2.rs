//! `vkbrdf chi2`: Pearson's χ² of a sampler's samples against its density, over θi and roughness,
//! Šidák-corrected over the run; exit 1 on any failure.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use vkbrdf::analysis::chi2::{Chi2Options, Sampler, run_at as chi2, test_params};
use vkbrdf::grid::parse_values;

use super::{DeviceArgs, check_outputs, verdict};

/// Chi-square test of importance samplers against their densities, samples drawn on the GPU.
#[derive(Args, Debug)]
pub struct Chi2Args {
    /// Sampler(s): cosine, ggx-ndf, ggx-vndf, ggx-caps, ggx-bounded, beckmann-ndf, beckmann-vndf,
    /// ggx-vndf-aniso, beckmann-ndf-aniso, phong, blinn-phong, berry, gtr, mix (repeatable).
    #[arg(long = "sampler", required = true)]
    samplers: Vec<String>,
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
    /// Write the rows as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &Chi2Args) -> Result<ExitCode> {
    let samplers = a
        .samplers
        .iter()
        .map(|s| s.parse::<Sampler>())
        .collect::<vkbrdf::Result<Vec<_>>>()?;
    let thetas: Vec<f64> = a
        .theta_i
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .ok_or_else(|| anyhow::anyhow!("--theta-i `{t}` is not a number"))
        })
        .collect::<Result<_>>()?;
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
    check_outputs(&a.json)?;
    let tests = dirs.len() * pairs.iter().map(|(_, p)| p.len()).sum::<usize>();
    let o = Chi2Options {
        samples: a.samples,
        res: a.res,
        seed: a.seed,
        significance: 0.01,
        tests,
    };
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
    let mut rows = Vec::new();
    for (s, ps) in &pairs {
        let s = *s;
        for &wi in &dirs {
            for &al in ps {
                let r = chi2(&ev, s, wi, al, &o, None)?;
                say!(
                    "{:<14} {:>7.2} {:>7.4} {:>7.4} {:>12.1} {:>6} {:>10.3e} {:>9.5} {:>9.5} {:>10.3e}  {}",
                    s.name(),
                    r.theta_i,
                    al[0],
                    al[1],
                    r.chi2,
                    r.dof,
                    r.p_value,
                    r.pdf_integral,
                    r.acceptance,
                    r.samples_per_s,
                    r.failure.as_deref().unwrap_or("pass")
                );
                rows.push(r);
            }
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let pass = rows.iter().all(|r| r.pass);
    say!(
        "{} of {} pass in {secs:.1} s",
        rows.iter().filter(|r| r.pass).count(),
        rows.len()
    );
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(
            j,
            &json!({"device": ev.device().name, "seconds": secs, "rows": rows}),
        )?;
    }
    Ok(verdict(pass))
}
