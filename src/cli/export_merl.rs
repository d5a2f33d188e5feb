//! `vkbrdf export-merl`: any model as a MERL measured-BRDF file (90 × 90 × 180, f64,
//! channel-planar, scaled).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

use vkbrdf::engine::{Layout, try_eval_cpu_at};
use vkbrdf::grid::{rough_table, rough_values};
use vkbrdf::io::merl::{Merl, sample_records};
use vkbrdf::model::MultiScatter;
use vkbrdf::{Backend, Material, Model};

use super::{DeviceArgs, ModelArgs, check_outputs};

/// Write a model in the MERL measured-BRDF format (90x90x180, f64, channel-planar, scaled).
#[derive(Args, Debug)]
pub struct ExportMerlArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Perceptual roughness r (alpha = r^2).
    #[arg(long, default_value_t = 0.5)]
    roughness: f64,
    /// Who evaluates: gpu, cpu or cpu-f64.
    #[arg(long, default_value = "gpu")]
    backend: Backend,
    /// Output .binary.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &ExportMerlArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    check_outputs([&a.out])?;
    let values = merl_values(&model, a.roughness, a.backend, &a.d)?;
    let merl = Merl {
        values: (0..3)
            .flat_map(|c| values.chunks(3).map(move |p| f64::from(p[c])))
            .collect(),
    };
    merl.write(&a.out)?;
    say!(
        "{}: MERL 90x90x180 ({}) -> {}",
        model.name,
        a.backend,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// A model's values at the MERL sample directions, RGB interleaved.
pub fn merl_values(
    model: &Model,
    roughness: f64,
    backend: Backend,
    d: &DeviceArgs,
) -> Result<Vec<f32>> {
    if !(0.0..=1.0).contains(&roughness) {
        bail!("--roughness must be in [0, 1]");
    }
    let recs = sample_records();
    let pts: Vec<f32> = recs.iter().flat_map(|r| r.map(|x| x as f32)).collect();
    let rt = rough_table(&rough_values(&[roughness], false));
    // Multiple-scattering models need their albedo table, which the GPU integrates.
    let needs_table = model.variant_key().ms != MultiScatter::None;
    let ev = if matches!(backend, Backend::Gpu | Backend::GpuF64) || needs_table {
        Some(d.open()?)
    } else {
        None
    };
    let m = match &ev {
        Some(ev) => ev.prepare(model)?,
        None => Material::new(model)?,
    };
    Ok(match (backend, &ev) {
        (Backend::Gpu, Some(ev)) => ev.eval_points(&m, &pts, &rt)?.values,
        (Backend::GpuF64, Some(ev)) => ev
            .eval_f64_vectors(&m, &vkbrdf::engine::records_to_vectors(&pts), &rt)?
            .values
            .into_iter()
            .map(|x| x as f32)
            .collect(),
        _ => {
            let p64: Vec<f64> = pts.iter().map(|&x| f64::from(x)).collect();
            let layout = Layout::Points(recs.len());
            if backend == Backend::Cpu {
                try_eval_cpu_at::<f32>(&m, &p64, layout, &rt)?
            } else {
                let v: Vec<f64> = try_eval_cpu_at(&m, &p64, layout, &rt)?;
                v.into_iter().map(|x| x as f32).collect()
            }
        }
    })
}
