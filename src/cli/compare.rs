//! `vkbrdf compare`: a model against a MERL file: relative-error statistics and an EXR of the
//! (θh, θd) difference.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use vkbrdf::Backend;
use vkbrdf::io::merl::{Merl, compare, difference_slice};

use super::export_merl::merl_values;
use super::{DeviceArgs, ModelArgs, check_io};

/// Compare a model with a MERL file: relative-error statistics and an EXR of the (theta_h, theta_d) difference.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// MERL .binary file.
    #[arg(long)]
    merl: PathBuf,
    #[command(flatten)]
    m: ModelArgs,
    /// Perceptual roughness r (alpha = r^2).
    #[arg(long, default_value_t = 0.5)]
    roughness: f64,
    /// Write the statistics as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write |model - merl| on the (theta_h, theta_d) slice at phi_d = 90 deg, with merl.* and model.* layers.
    #[arg(long)]
    exr: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &CompareArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    check_io(&[a.merl.as_path()], a.json.iter().chain(&a.exr))?;
    let table = Merl::read(&a.merl)?;
    let values = merl_values(&model, a.roughness, Backend::Gpu, &a.d)?;
    let c = compare(&model.name, &values, &table)?;
    say!(
        "{} vs {}: {} samples ({} skipped: unmeasured or below a horizon); relative error median {:.3e}, p90 {:.3e}, p99 {:.3e}; rms log ratio {:.3e}; max abs {:.3e}",
        c.model,
        a.merl.display(),
        c.samples,
        c.skipped,
        c.rel_median,
        c.rel_p90,
        c.rel_p99,
        c.rms_log,
        c.max_abs
    );
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(j, &c)?;
    }
    if let Some(e) = &a.exr {
        difference_slice(&model.name, &a.merl.display().to_string(), &table, &values).write(e)?;
    }
    Ok(ExitCode::SUCCESS)
}
