//! `vkbrdf parity`: GPU f32 against the CPU f64 reference over a grid; exit 1 on failure.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use super::print::print_parity;
use super::{DeviceArgs, EVAL_GRID, GridArgs, ModelArgs, check_outputs, verdict};

/// Compare GPU f32 against the CPU f64 reference over a grid.
#[derive(Args, Debug)]
pub struct ParityArgs {
    #[command(flatten)]
    m: ModelArgs,
    #[command(flatten)]
    g: GridArgs,
    /// Write the report as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// One term alone (d, g, f, diffuse, specular, pdf), as `eval --term`.
    #[arg(long)]
    term: Option<String>,
    /// The tolerance on max_rel_err instead of the model's documented one.
    #[arg(long)]
    tolerance: Option<f64>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &ParityArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    let grid = a.m.fit_grid(
        &model,
        &a.g,
        a.g.build_with_phi_i(&EVAL_GRID)?,
        a.term.as_deref(),
    )?;
    check_outputs(&a.json)?;
    let ev = a.d.open()?;
    let mut m = ev.prepare(&model)?;
    if let Some(t) = &a.term {
        m = m.with_output(vkbrdf::model::terms::parse_term(t)?)?;
    }
    let mut rep = vkbrdf::analysis::parity::run(&ev, &m, &grid)?;
    if let Some(t) = a.tolerance {
        rep.tolerance = t;
        rep.pass = rep.pass_at(t);
    }
    print_parity(&rep)?;
    if let Some(j) = &a.json {
        vkbrdf::io::write_json(j, &rep)?;
    }
    Ok(verdict(rep.pass))
}
