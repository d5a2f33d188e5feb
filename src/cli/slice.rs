//! `vkbrdf slice`: a 2-D slice (any two grid axes, or the Rusinkiewicz (θh, θd) slice) as EXR, with
//! the f64 reference and the difference as extra layers, and a PNG preview.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;

use vkbrdf::engine::{Layout, try_eval_cpu_at};
use vkbrdf::grid::{CONVENTIONS, rough_table};
use vkbrdf::io::exr::Slice;
use vkbrdf::io::png;
use vkbrdf::model::{Output, TermEnum};
use vkbrdf::views::{Fixed, SliceAxis, SlicePlan};
use vkbrdf::{Evaluator, Material};

use super::{DeviceArgs, EVAL_GRID, GridArgs, ImageArgs, ModelArgs};

/// Write a 2-D slice as EXR (any two axes, or the Rusinkiewicz (θh, θd) slice).
#[derive(Args, Debug)]
pub struct SliceArgs {
    #[command(flatten)]
    m: ModelArgs,
    #[command(flatten)]
    g: GridArgs,
    /// Horizontal axis: theta-i, theta-o, phi or roughness (its samples come from the grid flags).
    #[arg(long, default_value = "theta-o")]
    x: String,
    /// Vertical axis (bottom row = first sample; y grows upwards).
    #[arg(long, default_value = "phi")]
    y: String,
    /// Fixed value of another axis, AXIS=VALUE (degrees, or r for roughness); repeatable.
    /// Defaults: theta-i=45, theta-o=45, phi=180, roughness=0.5.
    #[arg(long = "fix", value_name = "AXIS=VALUE")]
    fix: Vec<String>,
    /// The Rusinkiewicz (θh across, θd down) slice at --phi-d, as BRDF Explorer shows it.
    #[arg(long)]
    rusinkiewicz: bool,
    /// φd of the Rusinkiewicz slice, degrees.
    #[arg(long, default_value_t = 90.0)]
    phi_d: f64,
    /// φh of the Rusinkiewicz slice, degrees: the half vector's azimuth from the tangent (what an
    /// anisotropic model sees; an isotropic one is the same at every φh).
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        requires = "rusinkiewicz"
    )]
    phi_h: f64,
    /// Samples per axis of the Rusinkiewicz slice.
    #[arg(long, default_value_t = 256)]
    size: usize,
    /// One term alone: d, g, f, diffuse or specular (default: the full BRDF).
    #[arg(long)]
    term: Option<String>,
    /// Add layers cpu.* (f64 reference) and diff.* (|gpu - cpu|).
    #[arg(long)]
    layers: bool,
    #[command(flatten)]
    o: ImageArgs,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command.
pub fn run(a: &SliceArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    let output = match &a.term {
        Some(t) => vkbrdf::model::terms::parse_term::<Output>(t)?,
        None => Output::Brdf,
    };
    model.variant_key().with_output(output)?;
    a.o.check()?;
    let mut fixed = Fixed::default();
    for f in &a.fix {
        fixed.set(f)?;
    }
    // A slice is at one φ_i: `--phi-i DEG` turns both directions by it (a user file may be
    // anisotropic; a catalogue model is not, and refuses it).
    let phi_i = match &a.g.phi_i {
        Some(s) => {
            let v: f64 = s
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .with_context(|| {
                    format!("--phi-i of a slice is one angle in degrees, not `{s}`")
                })?;
            anyhow::ensure!(
                model.is_user() || model.variant_key().aniso,
                "--phi-i turns the frame of an anisotropic model (a user file, or anisotropy/alpha_x set); this model is isotropic"
            );
            v
        }
        None => 0.0,
    };
    let grid_args = super::GridArgs {
        phi_i: None,
        ..a.g.clone()
    };
    let plan = if a.rusinkiewicz {
        SlicePlan::rusinkiewicz(a.size, a.phi_d, a.phi_h, fixed.0[3])?
    } else {
        let (x, y): (SliceAxis, SliceAxis) = (a.x.parse()?, a.y.parse()?);
        SlicePlan::axes(
            &a.m.fit_grid(
                &model,
                &grid_args,
                grid_args.build(&EVAL_GRID)?,
                a.term.as_deref(),
            )?,
            x,
            y,
            fixed,
        )?
    };
    let ev = a.d.open()?;
    let m = ev.prepare(&model)?;
    write_slice(
        &ev,
        &m,
        &plan,
        phi_i,
        output,
        a.layers,
        &a.o.out,
        a.o.png.as_deref(),
    )?;
    Ok(ExitCode::SUCCESS)
}

/// Evaluates a slice on the device (and the f64 reference for the layers) and writes its EXR and
/// PNG preview.
#[allow(clippy::too_many_arguments)]
pub fn write_slice(
    ev: &Evaluator,
    m: &Material,
    plan: &SlicePlan,
    phi_i_deg: f64,
    output: Output,
    layers: bool,
    out: &Path,
    png_out: Option<&Path>,
) -> Result<()> {
    let m = m.with_output(output)?;
    let rt = rough_table(&plan.rough);
    let (run, vectors) = vkbrdf::views::slice_run(ev, &m, plan, phi_i_deg)?;
    let reference: Vec<f64> = match &vectors {
        // No twin: the file's own f64 build at the same pairs.
        Some(v) if m.is_user() => ev.eval_f64_vectors(&m, v, &rt)?.values,
        Some(v) => vkbrdf::engine::try_eval_cpu_vectors(&m, v, &rt)?,
        None => {
            let p64: Vec<f64> = plan.points.iter().map(|&x| f64::from(x)).collect();
            try_eval_cpu_at(&m, &p64, Layout::Points(plan.pairs()), &rt)?
        }
    };
    let gpu_img = plan.image(|k| run.values[k]);
    let mut img_layers = vec![(String::new(), gpu_img.clone())];
    if layers {
        img_layers.push(("cpu".into(), plan.image(|k| reference[k] as f32)));
        img_layers.push((
            "diff".into(),
            plan.image(|k| (f64::from(run.values[k]) - reference[k]).abs() as f32),
        ));
    }
    let model = m.model();
    let attributes = vec![
        ("axes".to_string(), plan.axes.clone()),
        ("model".into(), model.name.clone()),
        ("variant".into(), m.label()),
        ("params".into(), serde_json::to_string(&model.params)?),
        ("conventions".into(), CONVENTIONS.into()),
        ("device".into(), ev.device().name.clone()),
        (
            "value".into(),
            format!("{} ({})", output.name(), output.citation()),
        ),
    ];
    Slice {
        width: plan.width,
        height: plan.height,
        layers: img_layers,
        attributes,
    }
    .write(out)?;
    if let Some(p) = png_out {
        png::write_png_log(p, plan.width, plan.height, &gpu_img, 4.0)?;
    }
    say!(
        "{} [{}]: {}x{} slice -> {}",
        model.name,
        m.label(),
        plan.width,
        plan.height,
        out.display()
    );
    Ok(())
}

/// The two slices demo and scene runs write: the Rusinkiewicz (θh, θd) slice at φd = 90° (256²),
/// or θo × φ at θi = 45° (181 × 361), at roughness `r`, as `<stem>.exr` (with cpu and diff
/// layers) and `<stem>.png`.
pub fn standard_slice(
    ev: &Evaluator,
    m: &Material,
    rusinkiewicz: bool,
    r: f64,
    dir: &Path,
    stem: &str,
) -> Result<PathBuf> {
    let plan = if rusinkiewicz {
        SlicePlan::rusinkiewicz(256, 90.0, 0.0, r)?
    } else {
        let grid = vkbrdf::Grid::parse("0:90:91", "0:90:181", "0:360:361", &format!("{r}"))?;
        let mut fixed = Fixed::default();
        fixed.0[0] = 45.0;
        fixed.0[3] = r;
        SlicePlan::axes(&grid, SliceAxis::ThetaO, SliceAxis::Phi, fixed)?
    };
    let out = dir.join(format!("{stem}.exr"));
    let png_out = dir.join(format!("{stem}.png"));
    write_slice(ev, m, &plan, 0.0, Output::Brdf, true, &out, Some(&png_out))?;
    Ok(out)
}
