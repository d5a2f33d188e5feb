//! `vkbrdf eval`: a model over a grid into a `.npy` with its JSON sidecar, in memory or streamed.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde_json::json;

use vkbrdf::io::sidecar::{npy_shape, sidecar};
use vkbrdf::io::write_npy_with_sidecar;
use vkbrdf::model::MultiScatter;
use vkbrdf::{Backend, Grid, Material, rounded_dirs, try_eval_cpu};

use super::{DeviceArgs, EVAL_GRID, GridArgs, ModelArgs, checked_sidecar, sidecar_note};

/// Evaluate a model over a grid and write a .npy with a JSON sidecar.
#[derive(Args, Debug)]
pub struct EvalArgs {
    #[command(flatten)]
    m: ModelArgs,
    #[command(flatten)]
    g: GridArgs,
    /// Who evaluates: gpu, cpu (f32), cpu-f64 (the catalogue's twin) or gpu-f64 (the f64 build on
    /// the device: a user file's, or the catalogue's terms promoted; not ms= variants).
    #[arg(long, default_value = "gpu")]
    backend: Backend,
    /// Evaluate at these direction pairs instead of a grid: an N×6 .npy (f32 or f64), ω_i then
    /// ω_o in the local frame (z = normal); the output is N×3 (× the roughness axis).
    #[arg(long, conflicts_with = "stream")]
    points: Option<PathBuf>,
    /// One term alone: d, g, f, diffuse, specular, or pdf (the density of the sampler
    /// `--set sampler=N` picks, pdf(wo | wi)); default: the full BRDF.
    #[arg(long)]
    term: Option<String>,
    /// Output .npy (float32, shape [roughness, theta_i, theta_o, phi, 3]; with --phi-i
    /// [roughness, phi_i, theta_i, theta_o, phi, 3]).
    #[arg(long)]
    out: PathBuf,
    /// Stream the grid to the file chunk by chunk (bounded memory; GPU backend).
    #[arg(long)]
    stream: bool,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &EvalArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    let grid = a.m.fit_grid(
        &model,
        &a.g,
        a.g.build_with_phi_i(&EVAL_GRID)?,
        a.term.as_deref(),
    )?;
    if let Some(p) = &a.points {
        return points(a, &model, &grid, p.as_path());
    }
    if a.stream {
        if a.backend != Backend::Gpu {
            bail!(
                "--stream evaluates on the GPU; drop --backend {} or --stream",
                a.backend
            );
        }
        return stream(&model, &grid, &a.out, &a.d);
    }
    let side = checked_sidecar(&a.out)?;
    let (ev, m) = open_for(a, &model)?;
    let t0 = Instant::now();
    let (values, device, extra) = match a.backend {
        Backend::Gpu => {
            let ev = ev.as_ref().context("no device")?;
            let run = ev.eval(&m, &grid)?;
            let extra = json!({"gpu_kernel_s": run.kernel_s, "gpu_wall_s": run.wall_s, "chunks": run.chunks, "alloc_retries": run.alloc_retries});
            (run.values, Some(ev.device().name.clone()), extra)
        }
        Backend::Cpu => (
            try_eval_cpu::<f32>(&m, &grid, &rounded_dirs(&grid))?,
            None,
            json!({}),
        ),
        Backend::CpuF64 => {
            let v: Vec<f64> = try_eval_cpu(&m, &grid, &rounded_dirs(&grid))?;
            (v.into_iter().map(|x| x as f32).collect(), None, json!({}))
        }
        Backend::GpuF64 => {
            let ev = ev.as_ref().context("no device")?;
            let run = ev.eval_f64(&m, &grid)?;
            let extra = json!({"gpu_kernel_s": run.kernel_s, "chunks": run.chunks, "computed_in": "f64, rounded to f32 on output"});
            (
                run.values.into_iter().map(|x| x as f32).collect(),
                Some(ev.device().name.clone()),
                extra,
            )
        }
    };
    let secs = t0.elapsed().as_secs_f64();
    let bad = values.iter().filter(|v| !v.is_finite()).count();
    let mut extra = extra;
    extra["non_finite_values"] = bad.into();
    write_npy_with_sidecar(
        &a.out,
        &npy_shape(&grid),
        &values,
        side.as_deref(),
        sidecar(&m, &grid, a.backend, device.as_deref(), extra),
    )?;
    say!(
        "{}: {} points by {} in {:.3} s ({:.3e} evals/s) -> {} ({})",
        model.name,
        grid.points(),
        a.backend,
        secs,
        grid.points() as f64 / secs,
        a.out.display(),
        sidecar_note(side.as_deref())
    );
    non_finite(bad)
}

/// `eval --points`: the values at a list of direction pairs, `[roughness, N, 3]` (or `[N, 3]`
/// with one roughness value).
fn points(
    a: &EvalArgs,
    model: &vkbrdf::Model,
    grid: &Grid,
    path: &std::path::Path,
) -> Result<ExitCode> {
    anyhow::ensure!(
        grid.phi_i.is_none(),
        "--points carries its own directions: drop --phi-i"
    );
    let side = checked_sidecar(&a.out)?;
    super::check_io(&[path], std::iter::once(&a.out))?;
    let pts = vkbrdf::io::read_direction_pairs(path)?;
    let (ev, m) = open_for(a, model)?;
    let rough = grid.tables().rough;
    let t0 = Instant::now();
    let values: Vec<f32> = match (a.backend, &ev) {
        (Backend::Gpu, Some(ev)) => ev.eval_vectors(&m, &pts.vectors, &rough)?.values,
        // The f64 backends at the exact records of the given vectors (the end-to-end reference).
        (Backend::GpuF64, Some(ev)) => ev
            .eval_f64_vectors_exact(&m, &wide(&pts.vectors), &rough)?
            .values
            .into_iter()
            .map(|x| x as f32)
            .collect(),
        (Backend::Cpu, _) => vkbrdf::engine::try_eval_cpu_vectors::<f32>(&m, &pts.vectors, &rough)?,
        _ => vkbrdf::engine::try_eval_cpu_vectors_exact::<f64>(&m, &wide(&pts.vectors), &rough)?
            .into_iter()
            .map(|x| x as f32)
            .collect(),
    };
    let secs = t0.elapsed().as_secs_f64();
    let n = pts.vectors.len() / 6;
    let shape: Vec<u64> = if grid.roughness.len() == 1 {
        vec![n as u64, 3]
    } else {
        vec![grid.roughness.len() as u64, n as u64, 3]
    };
    let bad = values.iter().filter(|v| !v.is_finite()).count();
    let mut side_json = sidecar(
        &m,
        grid,
        a.backend,
        ev.as_ref().map(|e| e.device().name.as_str()),
        json!({
        "points_file": path.display().to_string(), "normalised": pts.normalised, "non_finite_values": bad}),
    );
    side_json["shape"] = json!(shape);
    side_json["axes"] = json!(if shape.len() == 2 {
        vec!["pair", "rgb"]
    } else {
        vec!["roughness", "pair", "rgb"]
    });
    write_npy_with_sidecar(&a.out, &shape, &values, side.as_deref(), side_json)?;
    if pts.normalised > 0 {
        say!(
            "{}: {} of the {n} pairs had a non-unit vector; they were normalised",
            path.display(),
            pts.normalised
        );
    }
    say!(
        "{}: {n} pairs × {} by {} in {:.3} s -> {} ({})",
        model.name,
        grid.roughness.len(),
        a.backend,
        secs,
        a.out.display(),
        sidecar_note(side.as_deref())
    );
    non_finite(bad)
}

/// f32 values widened to f64.
fn wide(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| f64::from(x)).collect()
}

/// The device when the backend or the model needs one (a multiple-scattering model's albedo
/// table is integrated on the GPU), and the material.
fn open_for(a: &EvalArgs, model: &vkbrdf::Model) -> Result<(Option<vkbrdf::Evaluator>, Material)> {
    let needs_table = model.variant_key().ms != MultiScatter::None;
    let ev = if matches!(a.backend, Backend::Gpu | Backend::GpuF64) || needs_table {
        Some(a.d.open()?)
    } else {
        None
    };
    let m = match &ev {
        Some(ev) => ev.prepare(model)?,
        None => Material::new(model)?,
    };
    let m = match &a.term {
        Some(t) => m.with_output(vkbrdf::model::terms::parse_term(t)?)?,
        None => m,
    };
    Ok((ev, m))
}

/// A result with NaN or Inf is written (the sidecar counts them) but the run says so and fails.
fn non_finite(bad: usize) -> Result<ExitCode> {
    if bad > 0 {
        bail!("{bad} of the values written are NaN or Inf (the sidecar records non_finite_values)");
    }
    Ok(ExitCode::SUCCESS)
}

/// `eval --stream`: the .npy is written chunk by chunk as the GPU produces it (memory bounded by one
/// chunk), atomically like every output.
fn stream(model: &vkbrdf::Model, grid: &Grid, out: &PathBuf, d: &DeviceArgs) -> Result<ExitCode> {
    use npyz::WriterBuilder;
    let side = checked_sidecar(out)?;
    // 64 MiB chunks: the output buffer and the file writer's buffer are all the memory this needs.
    let ev =
        d.open_with(|o| o.chunk_bytes = Some(o.chunk_bytes.unwrap_or(usize::MAX).min(64 << 20)))?;
    let m = ev.prepare(model)?;
    let shape = npy_shape(grid);
    let t0 = Instant::now();
    let mut run = None;
    let mut bad = 0usize;
    let staged = vkbrdf::io::stage(out, |w| {
        let mut npy = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(&shape)
            .writer(w)
            .begin_nd()?;
        let r = ev
            .stream(&m, grid, &mut |vals| {
                // stage names the file once, around whatever this returns.
                bad += vals.iter().filter(|v| !v.is_finite()).count();
                npy.extend(vals.iter().copied())
                    .map_err(|e| vkbrdf::Error::invalid(e.to_string()))
            })
            .map_err(std::io::Error::other)?;
        run = Some(r);
        npy.finish()
    })?;
    let run = run.context("stream produced no run")?;
    let secs = t0.elapsed().as_secs_f64();
    let extra = json!({"gpu_kernel_s": run.kernel_s, "gpu_wall_s": run.wall_s, "chunks": run.chunks, "alloc_retries": run.alloc_retries, "streamed": true, "non_finite_values": bad});
    vkbrdf::io::commit_with_sidecar(
        staged,
        side.as_deref(),
        sidecar(&m, grid, Backend::Gpu, Some(&ev.device().name), extra),
    )?;
    say!(
        "{}: {} points streamed by gpu in {:.3} s ({:.3e} evals/s, {} chunks) -> {} ({})",
        model.name,
        grid.points(),
        secs,
        grid.points() as f64 / secs,
        run.chunks,
        out.display(),
        sidecar_note(side.as_deref())
    );
    non_finite(bad)
}
