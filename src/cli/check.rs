//! `vkbrdf check`: the physical checks on the device: positivity census, reciprocity, and the white
//! furnace (directional albedo with its error bar).

use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use vkbrdf::analysis::physics::{Sampling, check};

use super::print::print_check;
use super::{DeviceArgs, EVAL_GRID, GridArgs, ModelArgs, ReportArgs, check_outputs, verdict};

/// Physical checks on the GPU: positivity census, reciprocity, white furnace (directional albedo).
#[derive(Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    m: ModelArgs,
    #[command(flatten)]
    g: GridArgs,
    /// Monte Carlo samples per albedo value.
    #[arg(long, default_value_t = 1 << 14)]
    samples: u32,
    /// Independently scrambled replicas (the error estimate's sample count).
    #[arg(long, default_value_t = 16)]
    replicas: u32,
    #[command(flatten)]
    r: ReportArgs,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &CheckArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    // φ_i: the furnace and reciprocity of an anisotropic lobe at each value.
    let grid =
        a.m.fit_grid(&model, &a.g, a.g.build_with_phi_i(&EVAL_GRID)?, None)?;
    anyhow::ensure!(
        grid.phi_i.is_none() || (!model.is_user() && model.variant_key().aniso),
        "check takes --phi-i for an anisotropic catalogue lobe (anisotropy or alpha_x/alpha_y set); other models are checked at φ_i = 0"
    );
    check_outputs(a.r.json.iter().chain(&a.r.plot))?;
    let s = Sampling {
        samples: a.samples,
        replicas: a.replicas,
        seed: 0x5eed,
    };
    s.validate().map_err(|_| {
        anyhow::anyhow!("--replicas must be at least 2 and --samples between --replicas and 2^26")
    })?;
    let ev = a.d.open()?;
    let rep = check(&ev, &ev.prepare(&model)?, &grid, s)?;
    print_check(&rep)?;
    if let Some(j) = &a.r.json {
        vkbrdf::io::write_json(j, &rep)?;
    }
    if let Some(p) = &a.r.plot {
        vkbrdf::plot::albedo_plot(p, &rep)?;
    }
    Ok(verdict(rep.pass))
}
