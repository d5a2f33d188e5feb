//! `vkbrdf cost`: what accuracy costs in time: the error against f64 and the GPU time of every
//! approximation axis, as a Markdown table, JSON and a Pareto plot.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use super::{DeviceArgs, GridArgs, GridDefaults, ReportArgs, check_outputs};

/// The cost report's grid: 31 × 31 × 61 × 8.
const COST_GRID: GridDefaults = GridDefaults {
    theta_i: "0:90:31",
    theta_o: "0:90:31",
    phi: "0:360:61",
    roughness: "0.05:1:8",
};

/// What accuracy costs in time: error vs f64 and GPU time for every approximation axis.
#[derive(Args, Debug)]
pub struct CostArgs {
    #[command(flatten)]
    g: GridArgs,
    /// Smaller table and sample-count sweeps.
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    r: ReportArgs,
    /// Write the Markdown table to a file (it is printed either way).
    #[arg(long)]
    md: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &CostArgs) -> Result<ExitCode> {
    let g = a.g.build(&COST_GRID)?;
    check_outputs(a.r.json.iter().chain(&a.md).chain(&a.r.plot))?;
    let ev = a.d.open()?;
    let rows = vkbrdf::analysis::cost::report(&ev, &g, a.quick)?;
    let table = vkbrdf::analysis::cost::markdown(&rows);
    say!(
        "cost report on {} ({} points per model evaluation)\n\n{table}",
        ev.device().name,
        g.points()
    );
    if let Some(p) = &a.r.json {
        vkbrdf::io::write_json(p, &rows)?;
    }
    if let Some(p) = &a.md {
        vkbrdf::io::write_bytes(p, table.as_bytes())?;
    }
    if let Some(p) = &a.r.plot {
        vkbrdf::plot::cost_plot(p, &rows)?;
    }
    Ok(ExitCode::SUCCESS)
}
