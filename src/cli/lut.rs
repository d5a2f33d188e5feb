//! `vkbrdf lut`: the albedo tables E(μ, α) and E_avg(α) of a microfacet D × G pair (F = 1), as
//! EXR and `.npy`, with their interpolation error on request.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;

use vkbrdf::engine::tables::{LutSpec, build, single_scatter};
use vkbrdf::model::Specular;

use super::{DeviceArgs, ModelArgs, check_outputs};

/// Albedo tables E(mu, alpha) and E_avg(alpha) of a microfacet D x G pair (F = 1), as EXR and .npy.
#[derive(Args, Debug)]
pub struct LutArgs {
    /// Model whose d= and g= (and gamma) are tabulated, e.g. d=ggx,g=smith-correlated.
    #[arg(long, default_value = "d=ggx,g=smith-correlated")]
    model: String,
    /// Parameter NAME=V (gamma matters for d=gtr).
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
    /// Nodes per axis (mu and alpha) [default: 32; 128 with --dfg].
    #[arg(long)]
    size: Option<usize>,
    /// The split-sum DFG table instead (GGX, height-correlated Smith; Karis 2013 in Filament's
    /// multiple-scattering form) by deterministic quadrature on the device: R = DFG.x, G = DFG.y.
    #[arg(long)]
    dfg: bool,
    /// --dfg: quadrature panels per axis and piece (8 × 8 Gauss–Legendre points each).
    #[arg(long, default_value_t = 8, requires = "dfg")]
    panels: usize,
    /// --dfg: write the EXR as 16-bit floats (what engines ship) instead of 32-bit.
    #[arg(long, requires = "dfg")]
    half: bool,
    /// mu axis: masking (t = mu/(mu + alpha sin theta)), sqrt or linear.
    #[arg(long, default_value = "masking")]
    mu_axis: String,
    /// alpha axis uniform in alpha instead of r = sqrt(alpha).
    #[arg(long)]
    linear_alpha: bool,
    /// Monte Carlo samples per node (for the lobes the quadrature does not cover, or with
    /// --monte-carlo).
    #[arg(long, default_value_t = 1 << 14)]
    samples: u32,
    /// Build E by the white furnace's Monte Carlo even where the quadrature applies (GGX, Beckmann,
    /// Gaussian D with a smooth G).
    #[arg(long)]
    monte_carlo: bool,
    /// Measure the bilinear interpolation error at every cell centre against a direct estimate.
    #[arg(long)]
    measure: bool,
    /// Output EXR (R = E, G = E_avg).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Output .npy (E, float32 [alpha, mu]) with a JSON sidecar.
    #[arg(long)]
    npy: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// `lut --dfg`: the split-sum table by quadrature, with its checks on request.
fn dfg(a: &LutArgs) -> Result<ExitCode> {
    if a.model != "d=ggx,g=smith-correlated" || !a.set.is_empty() {
        bail!(
            "--dfg tabulates GGX with height-correlated Smith (Filament's DFG); drop --model and --set"
        );
    }
    let side = a.npy.as_ref().map(|p| p.with_extension("json"));
    check_outputs(a.out.iter().chain(&a.npy).chain(&side))?;
    let n = a.size.unwrap_or(128);
    let ev = a.d.open()?;
    let t0 = Instant::now();
    let t = vkbrdf::analysis::dfg::gpu(&ev, n, a.panels)?;
    say!(
        "DFG {n}x{n} (GGX, height-correlated Smith), {} x {} Gauss-Legendre points per texel, on {} in {:.2} s (kernel {:.3} s)",
        2 * 8 * a.panels,
        8 * a.panels,
        ev.device().name,
        t0.elapsed().as_secs_f64(),
        t.gpu_s
    );
    if a.measure {
        let r = vkbrdf::analysis::dfg::measure(&ev, &t)?;
        say!(
            "  GPU f32 against the same rule in f64: max |diff| {:.2e}; the rule from {} to {} panels: max change {:.2e}",
            r.max_abs_vs_f64,
            r.panels,
            2 * r.panels,
            r.rule_change
        );
        say!(
            "  {:.3e} quadrature points/s, {:.0} counted flops a point: {:.3} of the FMA roofline",
            r.points_per_s,
            r.flops_per_point,
            r.fraction_of_roofline
        );
        for row in &r.interpolation {
            say!(
                "  bilinear from {s}x{s} at the centres of 256x256: max {:.2e} (inside its texel centres {:.2e}), rms {:.2e}",
                row.max_abs,
                row.max_abs_inside,
                row.rms,
                s = row.size
            );
        }
    }
    vkbrdf::io::lut::write_dfg(&t, a.out.as_deref(), a.half, a.npy.as_deref())?;
    Ok(ExitCode::SUCCESS)
}

/// Runs the command.
pub fn run(a: &LutArgs) -> Result<ExitCode> {
    if a.dfg {
        return dfg(a);
    }
    let size = a.size.unwrap_or(32);
    let m = ModelArgs {
        model: a.model.clone(),
        set: a.set.clone(),
        sweep: None,
    }
    .build()?;
    if m.is_user() {
        bail!(
            "lut tabulates a catalogue microfacet lobe (d=, g=); a user file has no separable terms"
        );
    }
    if m.specular != Specular::Microfacet {
        bail!("lut tabulates a microfacet lobe: give d= and g=");
    }
    let side = a.npy.as_ref().map(|p| p.with_extension("json"));
    check_outputs(a.out.iter().chain(&a.npy).chain(&side))?;
    if !(2..=1024).contains(&size) || !(16..=1 << 24).contains(&a.samples) {
        bail!("--size must be in 2..=1024 and --samples in 16..=2^24");
    }
    let spec = LutSpec {
        n_mu: size,
        n_alpha: size,
        mu_axis: a.mu_axis.parse()?,
        alpha_r: !a.linear_alpha,
        samples: a.samples,
        quadrature: !a.monte_carlo,
    };
    let ev = a.d.open()?;
    let t0 = Instant::now();
    let t = build(&ev, &m, spec)?;
    let ss = single_scatter(&m).variant_key();
    let quad = spec.quadrature && vkbrdf::engine::tables::quadrature_applies(&ss);
    say!(
        "{} [{}]: {s}x{s} table ({} mu axis, alpha axis uniform in {}; E by {}) in {:.2} s",
        m.name,
        ss,
        a.mu_axis,
        if a.linear_alpha {
            "alpha"
        } else {
            "r = sqrt(alpha)"
        },
        if quad {
            "quadrature, 16 panels".to_string()
        } else {
            format!("Monte Carlo, {} samples a node", a.samples)
        },
        t0.elapsed().as_secs_f64(),
        s = size,
    );
    if a.measure {
        let e =
            vkbrdf::analysis::lut::interpolation_error(&ev, &m, &t, (a.samples * 4).min(1 << 24))?;
        say!(
            "  bilinear interpolation error at cell centres (mu >= 1e-3): max {:.2e} at mu {:.3e} alpha {:.3e}, rms {:.2e} ({})",
            e.max,
            e.worst_mu,
            e.worst_alpha,
            e.rms,
            if e.mc_sigma == 0.0 {
                "against the quadrature there".to_string()
            } else {
                format!("direct estimate 1 sigma <= {:.1e}", e.mc_sigma)
            }
        );
    }
    vkbrdf::io::lut::write(&t, &m, a.out.as_deref(), a.npy.as_deref())?;
    Ok(ExitCode::SUCCESS)
}
