//! `vkbrdf sphere`: a sphere lit by one directional light, as EXR and/or PNG.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use vkbrdf::io::exr::Slice;
use vkbrdf::io::png;
use vkbrdf::{Evaluator, Material};

use super::{DeviceArgs, ImageArgs, ModelArgs};

/// Render a sphere lit by one directional light (EXR and/or PNG).
#[derive(Args, Debug)]
pub struct SphereArgs {
    #[command(flatten)]
    m: ModelArgs,
    /// Light polar angle from the view axis, degrees.
    #[arg(long, default_value_t = 45.0)]
    light_theta: f64,
    /// Light azimuth, degrees.
    #[arg(long, default_value_t = 0.0)]
    light_phi: f64,
    /// Perceptual roughness.
    #[arg(long, default_value_t = 0.5)]
    roughness: f64,
    /// Image size in pixels.
    #[arg(long, default_value_t = 256)]
    size: usize,
    #[command(flatten)]
    o: ImageArgs,
    #[command(flatten)]
    d: DeviceArgs,
}

pub use vkbrdf::views::SphereView as View;

/// Runs the command.
pub fn run(a: &SphereArgs) -> Result<ExitCode> {
    let model = a.m.build()?;
    let view = View {
        light_theta: a.light_theta,
        light_phi: a.light_phi,
        roughness: a.roughness,
        size: a.size,
    };
    view.check()?;
    a.o.check()?;
    let ev = a.d.open()?;
    let m = ev.prepare(&model)?;
    render(&ev, &m, &view, &a.o.out, a.o.png.as_deref())?;
    Ok(ExitCode::SUCCESS)
}

/// Evaluates and writes a sphere: a `.png` `out` is the clamped preview alone; otherwise an EXR,
/// and the preview at `png` when given.
pub fn render(
    ev: &Evaluator,
    m: &Material,
    v: &View,
    out: &Path,
    png_out: Option<&Path>,
) -> Result<()> {
    let size = v.size;
    let img = vkbrdf::views::sphere_image(ev, m, v)?;
    let model = m.model();
    let is_png = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        png::write_png_clamped(out, size, size, &img)?;
    } else {
        Slice {
            width: size,
            height: size,
            layers: vec![(String::new(), img.clone())],
            attributes: vec![
                ("model".into(), model.name.clone()),
                ("variant".into(), m.label()),
                ("params".into(), serde_json::to_string(&model.params)?),
                ("view".into(), format!("orthographic camera on +z; directional light theta={} phi={} deg; L_o = f_r * pi * n.l; r = {}", v.light_theta, v.light_phi, v.roughness)),
                ("device".into(), ev.device().name.clone()),
            ],
        }
        .write(out)?;
        if let Some(p) = png_out {
            png::write_png_clamped(p, size, size, &img)?;
        }
    }
    say!("{}: sphere {size}x{size} -> {}", model.name, out.display());
    Ok(())
}
