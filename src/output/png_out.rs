//! Tone-mapped PNG previews of float images (Reinhard on exposure-scaled values, sRGB encoded).

use std::path::Path;

use crate::error::{Error, Result};

fn srgb(x: f32) -> u8 {
    let x = x.clamp(0.0, 1.0);
    let y = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (y * 255.0 + 0.5) as u8
}

/// Writes RGB f32 (row-major, width×height×3) as an 8-bit sRGB PNG: v·exposure, Reinhard v/(1+v).
pub fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[f32],
    exposure: f32,
) -> Result<()> {
    if rgb.len() != width * height * 3 {
        return Err(Error::invalid("PNG data size does not match the image"));
    }
    let bytes: Vec<u8> = rgb
        .iter()
        .map(|&v| {
            let v = if v.is_finite() {
                (v * exposure).max(0.0)
            } else {
                0.0
            };
            srgb(v / (1.0 + v))
        })
        .collect();
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| Error::io(path, e))?;
        w.write_image_data(&bytes).map_err(|e| Error::io(path, e))?;
    }
    super::write_bytes(path, &out)
}
