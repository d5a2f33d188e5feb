//! `vkbrdf probe`: every GLSL term alone on the device against its Rust twin in f64.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use super::{DeviceArgs, check_outputs, verdict};

/// Probe every GLSL term alone against its Rust twin.
#[derive(Args, Debug)]
pub struct ProbeArgs {
    /// Write the table as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &ProbeArgs) -> Result<ExitCode> {
    check_outputs(&a.json)?;
    let ev = a.d.open()?;
    let reps = vkbrdf::analysis::probe::run(&ev)?;
    say!(
        "per-term probe on {} (GPU f32 vs Rust twin f64)",
        ev.device().name
    );
    say!(
        "{:<30} {:>8} {:>12} {:>8} {:>10}  ok",
        "term",
        "samples",
        "max_rel",
        "ulp_p99",
        "tolerance"
    );
    for r in &reps {
        say!(
            "{:<30} {:>8} {:>12.3e} {:>8} {:>10.1e}  {}",
            r.term,
            r.samples,
            r.max_rel_err,
            r.ulp_p99,
            r.tolerance,
            if r.pass { "yes" } else { "NO" }
        );
    }
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(j, &reps)?;
    }
    Ok(verdict(reps.iter().all(|r| r.pass)))
}
