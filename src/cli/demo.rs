//! `vkbrdf demo`: the main job on an embedded default: `ue4` and `frostbite` parity and throughput
//! on a 46 × 46 × 73 × 8 grid, with `.npy`, EXR slices, PNG previews and lit spheres.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use vkbrdf::io::sidecar::{npy_shape, sidecar};
use vkbrdf::io::{write_json, write_npy_with_sidecar};
use vkbrdf::{Backend, Grid, Model, rounded_dirs, try_eval_cpu};

use super::print::print_parity;
use super::slice::standard_slice;
use super::sphere::{View, render};
use super::{DeviceArgs, verdict};

/// The main job on an embedded default: ue4 and frostbite parity, throughput, EXR/.npy outputs.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "vkbrdf-out")]
    out: PathBuf,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &DemoArgs) -> Result<ExitCode> {
    let out = &a.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let ev = a.d.open()?;
    let dev = ev.device().clone();
    say!("vkbrdf demo on {} ({}, {})", dev.name, dev.kind, dev.driver);
    let grid = Grid::whole_domain(46, 46, 73, 0.01, 8)?;
    say!(
        "grid: theta_i 0:90:46, theta_o 0:90:46, phi 0:360:73, r 0.01:1:8 = {} points",
        grid.points()
    );
    let mut all_pass = true;
    let mut summary = Vec::new();
    for name in ["ue4", "frostbite"] {
        let m = ev.prepare(&Model::preset(name)?)?;
        let rep = vkbrdf::analysis::parity::run(&ev, &m, &grid)?;
        print_parity(&rep)?;
        all_pass &= rep.pass;
        // Throughput of each backend on the same grid, side by side.
        let run = ev.eval(&m, &grid)?;
        let t = Instant::now();
        let _f32: Vec<f32> = try_eval_cpu(&m, &grid, &rounded_dirs(&grid))?;
        let cpu32 = t.elapsed().as_secs_f64();
        let n = grid.points() as f64;
        say!(
            "  throughput: gpu kernel {:.3e}/s, gpu end-to-end {:.3e}/s, cpu f32 {:.3e}/s ({} threads), cpu f64 {:.3e}/s",
            n / run.kernel_s,
            n / run.wall_s,
            n / cpu32,
            rayon::current_num_threads(),
            n / rep.cpu_f64_s
        );
        let npy = out.join(format!("{name}.npy"));
        write_npy_with_sidecar(
            &npy,
            &npy_shape(&grid),
            &run.values,
            Some(&npy.with_extension("json")),
            sidecar(
                &m,
                &grid,
                Backend::Gpu,
                Some(&dev.name),
                json!({"gpu_kernel_s": run.kernel_s}),
            ),
        )?;
        write_json(&out.join(format!("{name}-parity.json")), &rep)?;
        for (suffix, rus) in [("rusinkiewicz", true), ("theta-o-phi", false)] {
            standard_slice(&ev, &m, rus, 0.5, out, &format!("{name}-{suffix}"))?;
        }
        let view = View {
            light_theta: 45.0,
            light_phi: 0.0,
            roughness: 0.5,
            size: 256,
        };
        render(
            &ev,
            &m,
            &view,
            &out.join(format!("{name}-sphere.exr")),
            Some(&out.join(format!("{name}-sphere.png"))),
        )?;
        summary.push(json!({"model": name, "pass": rep.pass, "max_rel_err": rep.max_rel_err, "gpu_kernel_evals_per_s": n / run.kernel_s, "cpu_f64_evals_per_s": n / rep.cpu_f64_s}));
    }
    write_json(
        &out.join("summary.json"),
        &json!({"device": dev.name, "models": summary}),
    )?;
    say!("outputs in {}/", out.display());
    Ok(verdict(all_pass))
}
