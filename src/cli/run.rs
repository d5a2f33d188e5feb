//! `vkbrdf run`: every material of a scene file: parity, optional culling under an accuracy budget,
//! its outputs, and a JSON report.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde_json::json;

use vkbrdf::Backend;
use vkbrdf::engine::tuning::variant_preamble;
use vkbrdf::grid::CONVENTIONS;
use vkbrdf::io::scene::{Scene, SliceKind, explain_roles};
use vkbrdf::io::sidecar::{npy_shape, sidecar, terms};
use vkbrdf::io::{write_json, write_npy_with_sidecar};

use super::slice::standard_slice;
use super::{DeviceArgs, check_io, verdict};

/// The file stem of a material's slice.
fn slice_stem(material: &str, rusinkiewicz: bool) -> String {
    let kind = if rusinkiewicz {
        "rusinkiewicz"
    } else {
        "theta-o-phi"
    };
    format!("{material}-{kind}")
}

/// Evaluate every material of a scene file and write its outputs and a JSON report.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scene file (TOML; see examples/scene.toml).
    scene: PathBuf,
    /// Print, per material, the terms compiled in and why, and the functions in its SPIR-V.
    #[arg(long)]
    explain: bool,
    /// Accuracy budget for automatic culling (overrides the scene's [budget] tolerance).
    #[arg(long)]
    tolerance: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "vkbrdf-run")]
    out: PathBuf,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &RunArgs) -> Result<ExitCode> {
    let (path, out) = (&a.scene, &a.out);
    let scene = Scene::load(path)?;
    if let Some(t) = a.tolerance
        && !(t.is_finite() && t > 0.0 && t < 1.0)
    {
        bail!("--tolerance {t} must be in (0, 1)");
    }
    let tolerance = a.tolerance.or(scene.tolerance);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    // Every file the run will write, checked writable and distinct (a material named `report`
    // would replace the report with its sidecar) before any work.
    let mut planned = vec![out.join("report.json")];
    for mat in &scene.materials {
        if scene.npy {
            planned.push(out.join(format!("{}.npy", mat.name)));
            planned.push(out.join(format!("{}.json", mat.name)));
        }
        for s in &scene.slices {
            let stem = slice_stem(&mat.name, *s == SliceKind::Rusinkiewicz);
            planned.push(out.join(format!("{stem}.exr")));
            planned.push(out.join(format!("{stem}.png")));
        }
    }
    check_io(&[path.as_path()], &planned)?;
    let ev = a.d.open()?;
    let grid = &scene.grid;
    say!(
        "scene {}: {} materials, {} points each, on {}",
        path.display(),
        scene.materials.len(),
        grid.points(),
        ev.device().name
    );
    let mut report = Vec::new();
    let mut all_pass = true;
    for mat in &scene.materials {
        let key = mat.model.variant_key();
        if mat.model.is_user() {
            say!("material {} ({}) [user file]", mat.name, mat.spec);
        } else {
            say!("material {} ({}) [{key}]", mat.name, mat.spec);
        }
        if a.explain && !mat.model.is_user() {
            for (role, term, why) in explain_roles(&mat.spec, &mat.model) {
                say!("  {role:<8} {term:<22} {why}");
            }
            let preamble = variant_preamble(&key);
            let label = key.to_string();
            let spirv = vkbrdf::shader::compile("eval.comp", &preamble, &label, false, None)?;
            let fns = vkbrdf::shader::function_names(&spirv)?;
            let opt = ev.compile("eval.comp", &preamble, &label)?;
            say!(
                "  SPIR-V: {} words optimised ({} unoptimised); functions compiled in: {}",
                opt.len(),
                spirv.len(),
                fns.join(", ")
            );
        }
        let mut decisions = Vec::new();
        let m = match tolerance {
            // A user file is one function: nothing to cull.
            Some(t) if !mat.model.is_user() => {
                let (chosen, ds) = vkbrdf::analysis::cull::cull(&ev, &mat.model, grid, t)?;
                for dcs in &ds {
                    say!(
                        "  cull [{}] {}: error {:.2e} -> {} ({})",
                        dcs.axis,
                        dcs.change,
                        dcs.error,
                        if dcs.kept { "kept" } else { "not kept" },
                        dcs.why
                    );
                }
                decisions = ds;
                chosen
            }
            _ => ev.prepare(&mat.model)?,
        };
        let rep = vkbrdf::analysis::parity::run(&ev, &m, grid)?;
        all_pass &= rep.pass;
        say!(
            "  [{}] max rel err {:.2e} (tol {:.0e}), kernel {:.1} ms, {:.3e} evals/s: {}",
            rep.variant,
            rep.max_rel_err,
            rep.tolerance,
            rep.gpu_kernel_s * 1e3,
            grid.points() as f64 / rep.gpu_kernel_s.max(1e-12),
            if rep.pass { "PASS" } else { "FAIL" }
        );
        let mut files = Vec::new();
        if scene.npy {
            let run = ev.eval(&m, grid)?;
            let npy = out.join(format!("{}.npy", mat.name));
            write_npy_with_sidecar(
                &npy,
                &npy_shape(grid),
                &run.values,
                Some(&npy.with_extension("json")),
                sidecar(
                    &m,
                    grid,
                    Backend::Gpu,
                    Some(&ev.device().name),
                    json!({"gpu_kernel_s": run.kernel_s, "material": mat.name}),
                ),
            )?;
            files.push(npy.display().to_string());
        }
        for s in &scene.slices {
            let rus = *s == SliceKind::Rusinkiewicz;
            let stem = slice_stem(&mat.name, rus);
            let mid_r = grid.roughness[grid.roughness.len() / 2].r;
            let written = standard_slice(&ev, &m, rus, mid_r, out, &stem)?;
            files.push(written.display().to_string());
        }
        report.push(json!({
            "material": mat.name,
            "model": mat.spec,
            "variant": rep.variant,
            "terms": terms(&m),
            "params": m.model().params,
            "parity": {"max_rel_err": rep.max_rel_err, "ulp_p99": rep.ulp_p99, "tolerance": rep.tolerance, "pass": rep.pass},
            "gpu_kernel_s": rep.gpu_kernel_s,
            "gpu_evals_per_s": grid.points() as f64 / rep.gpu_kernel_s.max(1e-12),
            "culling": decisions,
            "outputs": files,
        }));
    }
    if scene.report {
        write_json(
            &out.join("report.json"),
            &json!({"scene": path.display().to_string(), "device": ev.device().name, "grid": grid, "tolerance": tolerance, "materials": report, "conventions": CONVENTIONS}),
        )?;
    }
    say!("outputs in {}/", out.display());
    Ok(verdict(all_pass))
}
