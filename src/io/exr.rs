//! EXR slices: float RGB channels (plus optional named layers) and header attributes naming the
//! model, parameters, axes and conventions.

use std::path::Path;

use exr::prelude::*;

use crate::error::{Error, Result};

/// A float RGB image with optional extra layers (`cpu.R`, `diff.G`, …).
pub struct Slice {
    /// Width (x axis samples).
    pub width: usize,
    /// Height (y axis samples).
    pub height: usize,
    /// Layers: (prefix, row-major RGB f32 width×height×3). Prefix "" is the main R, G, B.
    pub layers: Vec<(String, Vec<f32>)>,
    /// Header attributes (ASCII).
    pub attributes: Vec<(String, String)>,
}

fn text(s: &str) -> Text {
    let ascii: String = s
        .chars()
        .map(|c| if c.is_ascii() { c } else { '?' })
        .collect();
    Text::new_or_none(ascii.as_str()).unwrap_or_else(|| Text::from("?"))
}

impl Slice {
    /// Writes the slice atomically as a single-part EXR, 32-bit float, ZIP compression.
    pub fn write(&self, path: &Path) -> Result<()> {
        let n = self.width * self.height;
        let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
        for (prefix, data) in &self.layers {
            if data.len() != n * 3 {
                return Err(Error::invalid("EXR layer size does not match the slice"));
            }
            for (c, name) in ["R", "G", "B"].iter().enumerate() {
                let full = if prefix.is_empty() {
                    name.to_string()
                } else {
                    format!("{prefix}.{name}")
                };
                let samples: Vec<f32> = (0..n).map(|i| data[i * 3 + c]).collect();
                channels.push(AnyChannel::new(text(&full), FlatSamples::F32(samples)));
            }
        }
        write_layer(path, (self.width, self.height), channels, &self.attributes)
    }
}

/// One ZIP-compressed layer of `channels` with `vkbrdf:`-prefixed text attributes, written
/// atomically.
fn write_layer(
    path: &Path,
    size: (usize, usize),
    channels: Vec<AnyChannel<FlatSamples>>,
    attributes: &[(String, String)],
) -> Result<()> {
    let mut attrs = LayerAttributes::named(text("vkbrdf"));
    for (k, v) in attributes {
        attrs
            .other
            .insert(text(&format!("vkbrdf:{k}")), AttributeValue::Text(text(v)));
    }
    let encoding = Encoding {
        compression: Compression::ZIP16,
        ..Encoding::default()
    };
    let layer = Layer::new(size, attrs, encoding, AnyChannels::sort(channels.into()));
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    crate::io::write_bytes(path, bytes.get_ref())
}

/// Writes named channels (row-major, width × height each) as a single-part EXR, f32 or f16
/// (`half`), ZIP compression, atomically.
pub fn write_channels(
    path: &Path,
    width: usize,
    height: usize,
    channels: &[(&str, &[f32])],
    half: bool,
    attributes: &[(String, String)],
) -> Result<()> {
    let n = width * height;
    let mut list: Vec<AnyChannel<FlatSamples>> = Vec::new();
    for (name, data) in channels {
        if data.len() != n {
            return Err(Error::invalid("EXR channel size does not match the image"));
        }
        let samples = if half {
            FlatSamples::F16(data.iter().map(|&x| f16::from_f32(x)).collect())
        } else {
            FlatSamples::F32(data.to_vec())
        };
        list.push(AnyChannel::new(text(name), samples));
    }
    write_layer(path, (width, height), list, attributes)
}

/// Reads back the main RGB channels of an EXR written by [`Slice::write`] (for tests and tools).
pub fn read_rgb(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                res.height(),
                vec![0f32; res.width() * res.height() * 3],
            )
        },
        |(w, _, v), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let i = (pos.y() * *w + pos.x()) * 3;
            v[i] = r;
            v[i + 1] = g;
            v[i + 2] = b;
        },
    )
    .map_err(|e| Error::io(path, e))?;
    let (w, h, v) = img.layer_data.channel_data.pixels;
    Ok((w, h, v))
}
