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
    /// User files (.brdf/.glsl, repeatable): their precision rows (f32 build vs f64 build, time
    /// and error) instead of the catalogue's report.
    #[arg(long = "model")]
    models: Vec<String>,
    /// Parameter NAME=V[,V,V] of the --model files (repeatable).
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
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
    let rows = if a.models.is_empty() {
        vkbrdf::analysis::cost::report(&ev, &g, a.quick)?
    } else {
        let mut rows = Vec::new();
        for spec in &a.models {
            let m = super::build_model(spec, &a.set)?;
            anyhow::ensure!(
                m.is_user() || m.is_measured(),
                "cost --model takes user and measured files; the catalogue's report covers every preset and term (run cost without --model)"
            );
            let gm = g.clone().with_sweep(&[0.0])?;
            let reps = if a.quick { 3 } else { 5 };
            let mat = ev.prepare(&m)?;
            rows.extend(if m.is_measured() {
                vkbrdf::analysis::cost::measured_rows(&ev, &mat, &gm, reps)?
            } else {
                vkbrdf::analysis::cost::file_rows(&ev, &mat, &gm, reps)?
            });
        }
        rows
    };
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
