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

/// Writes 8-bit sRGB RGB bytes as a PNG, atomically.
pub fn write_rgb8(path: &Path, width: usize, height: usize, bytes: &[u8]) -> Result<()> {
    if bytes.len() != width * height * 3 {
        return Err(Error::invalid("PNG data size does not match the image"));
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| Error::io(path, e))?;
        w.write_image_data(bytes).map_err(|e| Error::io(path, e))?;
    }
    crate::io::write_bytes(path, &out)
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
    write_rgb8(path, width, height, &bytes)
}

/// Viridis at 5 stops (matplotlib's colormap), interpolated linearly.
fn viridis(t: f32) -> [u8; 3] {
    const S: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f32;
    let mut o = [0u8; 3];
    for c in 0..3 {
        o[c] = (S[i][c] + (S[i + 1][c] - S[i][c]) * f).round() as u8;
    }
    o
}

/// Writes the luminance of RGB f32 data as a false-colour PNG on a log scale spanning `decades`
/// below the maximum (viridis; zero and values below the range are the darkest colour).
pub fn write_png_log(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[f32],
    decades: f32,
) -> Result<()> {
    if rgb.len() != width * height * 3 {
        return Err(Error::invalid("PNG data size does not match the image"));
    }
    let lum: Vec<f32> = rgb
        .chunks(3)
        .map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2])
        .collect();
    let max = lum
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0f32, f32::max);
    let lo = (max.max(1e-30)).log10() - decades;
    let bytes: Vec<u8> = lum
        .iter()
        .flat_map(|&v| {
            let t = if v > 0.0 && v.is_finite() {
                (v.log10() - lo) / decades
            } else {
                0.0
            };
            viridis(t)
        })
        .collect();
    write_rgb8(path, width, height, &bytes)
}

/// Writes RGB f32 radiance clamped to [0, 1] and sRGB-encoded (no tone curve).
pub fn write_png_clamped(path: &Path, width: usize, height: usize, rgb: &[f32]) -> Result<()> {
    if rgb.len() != width * height * 3 {
        return Err(Error::invalid("PNG data size does not match the image"));
    }
    let bytes: Vec<u8> = rgb
        .iter()
        .map(|&v| srgb(if v.is_finite() { v } else { 0.0 }))
        .collect();
    write_rgb8(path, width, height, &bytes)
}
