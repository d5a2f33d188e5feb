//! `vkbrdf models`: every term family with its citation and parameters, the parameters with their
//! ranges, and the presets.

use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use vkbrdf::model::{Output, PARAMS, PRESETS, TermEnum};

/// List every term, parameter and preset.
#[derive(Args, Debug)]
pub struct ModelsArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Describe a file instead: a user file's parameters (.brdf or .glsl), or a measured file's
    /// tables (.bsdf RGL-EPFL, .binary MERL).
    #[arg(long)]
    pub file: Option<std::path::PathBuf>,
}

/// `models --file`: the parameters a user file declares, and what its loading changed.
fn file(path: &std::path::Path, json_out: bool) -> Result<ExitCode> {
    use vkbrdf::model::user::UserKind;
    let spec = path.to_string_lossy();
    if vkbrdf::measured::is_measured_spec(&spec) {
        let m = vkbrdf::measured::load(&spec, &[])?;
        let t = &m.measured.as_ref().context("a measured file")?.table;
        let lines = t.describe();
        if json_out {
            let fields: serde_json::Map<String, serde_json::Value> =
                lines.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
            let v = json!({"file": spec, "format": t.format(), "fields": fields,
                           "device_bytes": m.measured.as_ref().map(|x| x.device_bytes())});
            say!("{}", serde_json::to_string_pretty(&v)?);
            return Ok(ExitCode::SUCCESS);
        }
        say!("{spec}:");
        for (k, v) in lines {
            say!("  {k:<16} {v}");
        }
        say!("  a model in every command: --model {spec} (no parameters, no roughness axis)");
        return Ok(ExitCode::SUCCESS);
    }
    let m = vkbrdf::io::brdf::read(path)?;
    let u = m.user.as_ref().context("a user file")?;
    let renamed =
        vkbrdf::shader::user::translate(&u.brdf, None, vkbrdf::shader::user::Precision::F32)?
            .renamed;
    if json_out {
        let v = json!({"file": u.path, "params": u.brdf.params, "renamed_builtins": renamed,
                       "tolerance": m.tolerance()});
        say!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("{} (shader from line {}):", u.path, u.brdf.first_line);
    if u.brdf.params.is_empty() {
        say!("  no parameters");
    }
    for p in &u.brdf.params {
        let (kind, range) = match p.kind {
            UserKind::Float { min, max } => ("float", format!("[{min}, {max}]")),
            UserKind::Color => ("color", "[0, 1] per channel".to_string()),
            UserKind::Bool => ("bool", "0 or 1".to_string()),
        };
        say!(
            "  {:<20} {kind:<5} {range:<24} default {:?}",
            p.name,
            p.default
        );
    }
    if !renamed.is_empty() {
        say!(
            "  helpers that redefine a built-in, renamed u_NAME with their calls: {}",
            renamed.join(", ")
        );
    }
    say!(
        "  --set NAME=V[,V,V] sets one; --sweep NAME=LIST|START:END:COUNT puts a float on the roughness axis"
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs the command.
pub fn run(a: &ModelsArgs) -> Result<ExitCode> {
    let json_out = a.json;
    if let Some(p) = &a.file {
        return file(p, json_out);
    }
    use vkbrdf::model::{Diffuse, Fresnel, Geometry, MultiScatter, Ndf, Specular, Weighting};
    if json_out {
        say!(
            "{}",
            serde_json::to_string_pretty(&vkbrdf::analysis::catalogue())?
        );
        return Ok(ExitCode::SUCCESS);
    }
    fn list<E: TermEnum>(title: &str) -> Result<()> {
        say!("{title} ({}=):", E::KEY);
        for v in E::ALL {
            let p = v.params();
            let ps = if p.is_empty() {
                String::new()
            } else {
                format!("  [params: {}]", p.join(", "))
            };
            let samplers: Vec<&str> = vkbrdf::analysis::chi2::samplers_of(E::KEY, v.name())
                .iter()
                .map(|s| s.name())
                .collect();
            let ss = if samplers.is_empty() {
                String::new()
            } else {
                format!("  [samplers: {}]", samplers.join(", "))
            };
            say!("  {:<24} {}{}{}", v.name(), v.citation(), ps, ss);
        }
        Ok(())
    }
    list::<Diffuse>("diffuse lobes")?;
    list::<Specular>("specular lobes (specular=microfacet is implied by d=/g=/f=)")?;
    list::<Ndf>("microfacet distributions")?;
    list::<Geometry>("masking-shadowing (as visibility V = G/(4 n.l n.v))")?;
    list::<Fresnel>("Fresnel")?;
    list::<Weighting>("composition")?;
    list::<MultiScatter>("multiple scattering (on the microfacet lobe)")?;
    list::<Output>("one term alone (slice --term)")?;
    say!("samplers (chi2 --sampler):");
    for (_, n, c) in vkbrdf::analysis::chi2::SAMPLERS {
        say!("  {n:<24} {c}");
    }
    say!("parameters (--set NAME=V[,V,V]):");
    for p in PARAMS {
        let lo = if p.min_exclusive { "(" } else { "[" };
        say!(
            "  {:<14} {} {lo}{}, {}]  {}",
            p.name,
            if p.channels == 3 { "rgb   " } else { "scalar" },
            p.min,
            p.max,
            p.help
        );
    }
    say!(
        "roughness is a grid axis: --roughness r (alpha = r^2) or --alpha; alpha below {} is evaluated at {}",
        vkbrdf::grid::ALPHA_MIN,
        vkbrdf::grid::ALPHA_MIN
    );
    say!("presets (--model NAME):");
    for p in PRESETS {
        let sets: Vec<String> = p.sets.iter().map(|(k, v)| format!("{k}={v:?}")).collect();
        say!(
            "  {:<18} {}\n  {:<18} terms: {} {}",
            p.name,
            p.what,
            "",
            p.spec,
            sets.join(" ")
        );
    }
    Ok(ExitCode::SUCCESS)
}
