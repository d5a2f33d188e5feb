//! `vkbrdf stress`: the stability suite: hard cases on the GPU (f32) against the CPU (f64), with
//! the properties each must keep; exit 1 on any failure.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use super::print::print_stress;
use super::{DeviceArgs, ModelArgs, check_outputs, verdict};

/// The stability suite: hard cases on the GPU (f32) against the CPU (f64), with properties.
#[derive(Args, Debug)]
pub struct StressArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Every term and preset instead of --model.
    #[arg(long)]
    all: bool,
    /// Write the report as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Print every row, not only the failures and a per-model summary.
    #[arg(long)]
    verbose: bool,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &StressArgs) -> Result<ExitCode> {
    check_outputs(&a.json)?;
    let models = if a.all {
        vkbrdf::analysis::stress::all_models()
    } else {
        vec![a.m.build()?]
    };
    let ev = a.d.open()?;
    let rep = vkbrdf::analysis::stress::run(&ev, &models, a.all)?;
    print_stress(&rep, a.verbose)?;
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(j, &rep)?;
    }
    Ok(verdict(rep.failures == 0))
}
