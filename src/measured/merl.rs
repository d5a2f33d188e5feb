//! A MERL file (Matusik et al. 2003) as a model: three int32 dimensions (90, 90, 180), then f64
//! values, channel-planar R, G, B over (θh, θd, φd), stored divided by the per-channel scales
//! 1/1500, 1.15/1500, 1.66/1500 (MERL's reference reader, `BRDFRead.cpp`). The table goes to the
//! device as f32 and is looked up at the (θh, θd, φd) bin of each direction pair: the nearest bin
//! as the reference reader does, or trilinear in the bin coordinates.
//! Bins MERL marks unmeasured (negative) read as 0. The twin takes the bin with f32 arithmetic, as
//! the kernel does, so a pair on a bin edge lands in the same bin.

// Channel and index loops mirror the file layout.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use super::Lookup;
use crate::error::{Error, Result};
use crate::model::measured::Tabulated;

/// θh bins.
pub const N_TH: usize = 90;
/// θd bins.
pub const N_TD: usize = 90;
/// φd bins over [0, π).
pub const N_PD: usize = 180;
/// Values per channel.
pub const N: usize = N_TH * N_TD * N_PD;

/// Per-channel factors: stored value × scale = BRDF value.
pub const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

/// θh of index i: the reader maps θh to sqrt(θh/90°)·90, so sample i sits at θh = 90° (i/90)².
pub fn theta_h(i: usize) -> f64 {
    let x = i as f64 / N_TH as f64;
    x * x * FRAC_PI_2
}

/// θd of index j.
pub fn theta_d(j: usize) -> f64 {
    j as f64 / N_TD as f64 * FRAC_PI_2
}

/// φd of index k.
pub fn phi_d(k: usize) -> f64 {
    k as f64 / N_PD as f64 * PI
}

/// Flat index within one channel.
pub fn index(i: usize, j: usize, k: usize) -> usize {
    k + j * N_PD + i * N_PD * N_TD
}

/// Checks the three dimensions of a MERL header.
pub(crate) fn check_dims(header: &[u8]) -> std::result::Result<(), String> {
    let dim = |k: usize| {
        i32::from_le_bytes([
            header[4 * k],
            header[4 * k + 1],
            header[4 * k + 2],
            header[4 * k + 3],
        ])
    };
    let dims = [dim(0), dim(1), dim(2)];
    if dims != [N_TH as i32, N_TD as i32, N_PD as i32] {
        return Err(format!(
            "not a MERL file: dimensions {dims:?}, expected [90, 90, 180]"
        ));
    }
    Ok(())
}

/// Reads and validates a file: dimensions 90 × 90 × 180, exact length, no NaN or Inf. Negative
/// values are kept: MERL uses them to mark samples without a measurement. The header and (for a
/// regular file) the size are judged before the body is read, and then exactly the expected
/// bytes are read: a device or a huge file is refused without reading it through.
pub fn read_values(path: &Path) -> Result<Vec<f64>> {
    use std::io::Read;
    let want = 12 + 3 * N * 8;
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = f.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::io(path, "is a folder, not a MERL file"));
    }
    if meta.is_file() && meta.len() < 12 {
        return Err(Error::io(
            path,
            format!(
                "not a MERL file: {} bytes, shorter than its header",
                meta.len()
            ),
        ));
    }
    if meta.is_file() && meta.len() != want as u64 {
        return Err(Error::io(
            path,
            format!(
                "MERL file is {} bytes, expected {want} (truncated, padded or not a MERL file)",
                meta.len()
            ),
        ));
    }
    let mut header = [0u8; 12];
    f.read_exact(&mut header).map_err(|e| {
        Error::io(
            path,
            format!("not a MERL file: cannot read its header: {e}"),
        )
    })?;
    check_dims(&header).map_err(|m| Error::io(path, m))?;
    // At most one byte past the expected end: enough to tell a padded stream.
    let mut bytes = Vec::with_capacity(want);
    bytes.extend_from_slice(&header);
    f.take((want - 12 + 1) as u64)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    values_from_bytes(&bytes).map_err(|m| Error::io(path, m))
}

/// Parses the bytes of a MERL file (what [`read_values`] reads), checking everything.
pub fn values_from_bytes(bytes: &[u8]) -> std::result::Result<Vec<f64>, String> {
    let want = 12 + 3 * N * 8;
    let header = bytes.get(..12).ok_or_else(|| {
        format!(
            "not a MERL file: {} bytes, shorter than its header",
            bytes.len()
        )
    })?;
    check_dims(header)?;
    if bytes.len() != want {
        return Err(format!(
            "MERL file is {}{} bytes, expected {want} (truncated or padded)",
            bytes.len().min(want + 1),
            if bytes.len() > want { " or more" } else { "" }
        ));
    }
    let mut values = Vec::with_capacity(3 * N);
    for c in 0..3 {
        for k in 0..N {
            let o = 12 + (c * N + k) * 8;
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[o..o + 8]);
            let v = f64::from_le_bytes(b);
            if !v.is_finite() {
                return Err(format!("MERL value {k} of channel {c} is {v}"));
            }
            values.push(v * SCALE[c]);
        }
    }
    Ok(values)
}

/// The (ωi, ωo) pair of Rusinkiewicz coordinates (θh, θd, φd in radians, φh = 0), as in the MERL
/// reader: ωi is the difference vector rotated by θh about y; ωo its mirror about h.
pub fn rusinkiewicz(theta_h: f64, theta_d: f64, phi_d: f64) -> (glam::DVec3, glam::DVec3) {
    let d = glam::DVec3::new(
        theta_d.sin() * phi_d.cos(),
        theta_d.sin() * phi_d.sin(),
        theta_d.cos(),
    );
    let (s, c) = theta_h.sin_cos();
    // Rotation about y by θh maps the half-frame z axis to h = (sin θh, 0, cos θh).
    let wi = glam::DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
    let h = glam::DVec3::new(s, 0.0, c);
    let wo = 2.0 * wi.dot(h) * h - wi;
    (wi, wo)
}

/// (ω_i, ω_o) of each bin's sampling point (its lower edge in θh, θd, φd), in file order (θh
/// slowest, φd fastest): where an exporter evaluates a model.
pub fn sample_pairs() -> Vec<(glam::DVec3, glam::DVec3)> {
    let mut out = Vec::with_capacity(N);
    for i in 0..N_TH {
        for j in 0..N_TD {
            for k in 0..N_PD {
                out.push(rusinkiewicz(theta_h(i), theta_d(j), phi_d(k)));
            }
        }
    }
    out
}

/// [`sample_pairs`] as vectors, 6 f32 a bin.
pub fn sample_vectors() -> Vec<f32> {
    sample_pairs()
        .into_iter()
        .flat_map(|(wi, wo)| crate::grid::pair_f32(wi, wo))
        .collect()
}

/// `material` resampled to MERL's bins on the device (0 where either direction is below the
/// horizon): what `export-merl` writes, as a table in memory.
pub fn resample(
    ev: &crate::Evaluator,
    material: &crate::Material,
    lookup: Lookup,
) -> Result<MerlTable> {
    let v = sample_vectors();
    let rt = [[0.0f32; 4]];
    let rgb = ev.eval_vectors(material, &v, &rt)?.values;
    let mut values = vec![0.0f64; 3 * N];
    for k in 0..N {
        for c in 0..3 {
            values[c * N + k] = f64::from(rgb[3 * k + c]);
        }
    }
    Ok(MerlTable::from_values(&values, lookup))
}

/// A MERL table on its way to the device.
#[derive(Clone, Debug)]
pub struct MerlTable {
    /// How values between bins are read.
    pub lookup: Lookup,
    /// `[θh][θd][φd][channel]` BRDF values as f32 (the file's values times its scales).
    pub data: Vec<f32>,
    /// Bins marked unmeasured (negative in any channel).
    pub unmeasured: usize,
}

impl MerlTable {
    /// Reads a MERL `.binary` file (every check of [`crate::io::merl::Merl::read`]).
    pub fn read(path: &Path, lookup: Lookup) -> Result<MerlTable> {
        let values = read_values(path)?;
        Ok(MerlTable::from_values(&values, lookup))
    }

    /// A table from BRDF values `[channel][θh][θd][φd]` (f64, scaled).
    pub fn from_values(values: &[f64], lookup: Lookup) -> MerlTable {
        let unmeasured = (0..N)
            .filter(|&k| (0..3).any(|c| values[c * N + k] < 0.0))
            .count();
        // RGB of a bin side by side: a lookup reads one cache line, not three tables.
        let data = (0..N)
            .flat_map(|k| (0..3).map(move |c| values[c * N + k] as f32))
            .collect();
        MerlTable {
            lookup,
            data,
            unmeasured,
        }
    }

    fn at(&self, c: usize, i: usize, j: usize, k: usize) -> f64 {
        f64::from(self.data[index(i, j, k) * 3 + c]).max(0.0)
    }
}

/// Rusinkiewicz coordinates (θh, θd, φd) of a pair, in f32 as `merl.glsl` forms them (its atan
/// polynomial, [`super::atan2_f32`]).
pub fn half_diff_f32(wi: [f32; 3], wo: [f32; 3]) -> (f32, f32, f32) {
    half_diff_with(wi, wo, super::atan2_f32)
}

/// The steps of `merl.glsl`'s Rusinkiewicz coordinates in any precision: the half vector, then
/// ω_i turned by −φh about z and by −θh about y.
fn half_diff_with<T: num_traits::Float>(
    wi: [T; 3],
    wo: [T; 3],
    atan2: impl Fn(T, T) -> T,
) -> (T, T, T) {
    let (zero, one) = (T::zero(), T::one());
    let h = [wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]];
    let l = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    let h = h.map(|c| c / l);
    let sh = (h[0] * h[0] + h[1] * h[1]).sqrt();
    let th = atan2(sh, h[2]);
    let (cp, sp) = if sh > zero {
        (h[0] / sh, h[1] / sh)
    } else {
        (one, zero)
    };
    let (ct, st) = (h[2], sh);
    let x1 = wi[0] * cp + wi[1] * sp;
    let y1 = -wi[0] * sp + wi[1] * cp;
    let z1 = wi[2];
    let dx = x1 * ct - z1 * st;
    let dz = x1 * st + z1 * ct;
    let sd = (dx * dx + y1 * y1).sqrt();
    let td = atan2(sd, dz);
    let pd = if sd > zero { atan2(y1, dx) } else { zero };
    (th, td, pd)
}

/// The bin coordinates of (θh, θd, φd): θh on MERL's square-root axis, θd and φd linear, φd folded
/// into [0, π) by reciprocity.
pub fn bin_coords(th: f32, td: f32, pd: f32) -> [f32; 3] {
    let pi = std::f32::consts::PI;
    let half = std::f32::consts::FRAC_PI_2;
    let p = if pd < 0.0 { pd + pi } else { pd };
    [
        (th.max(0.0) / half * (N_TH * N_TH) as f32).sqrt(),
        td.max(0.0) / half * N_TD as f32,
        p.max(0.0) / pi * N_PD as f32,
    ]
}

impl Tabulated for MerlTable {
    fn format(&self) -> &'static str {
        "merl"
    }

    fn define(&self) -> &'static str {
        "MEASURED_MERL"
    }

    fn flags(&self) -> Vec<&'static str> {
        match self.lookup {
            Lookup::Nearest => Vec::new(),
            Lookup::Trilinear => vec!["MERL_TRILINEAR"],
        }
    }

    /// θd's bin edges every 10 bins (θd is the angle of ω_i from the half vector, not θi; these
    /// reach the θd = 90° edge).
    fn theta_nodes(&self) -> Vec<f64> {
        (0..=9)
            .map(|k| (k * 10) as f64 / N_TD as f64 * FRAC_PI_2)
            .collect()
    }

    /// One bin per channel, or 8 corners per channel (trilinear).
    fn gathered_bytes(&self) -> u32 {
        match self.lookup {
            Lookup::Nearest => 3 * 4,
            Lookup::Trilinear => 3 * 8 * 4,
        }
    }

    /// Bins per axis.
    fn header(&self) -> Vec<f32> {
        vec![N_TH as f32, N_TD as f32, N_PD as f32, 0.0]
    }

    fn data(&self) -> &[f32] {
        &self.data
    }

    fn eval(&self, wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        if wi[2] <= 0.0 || wo[2] <= 0.0 {
            return [0.0; 3];
        }
        match self.lookup {
            Lookup::Nearest => {
                let f = |v: [f64; 3]| v.map(|c| c as f32);
                let (th, td, pd) = half_diff_f32(f(wi), f(wo));
                let b = bin_coords(th, td, pd);
                let i = (b[0] as usize).min(N_TH - 1);
                let j = (b[1] as usize).min(N_TD - 1);
                let k = (b[2] as usize).min(N_PD - 1);
                [0, 1, 2].map(|c| self.at(c, i, j, k))
            }
            Lookup::Trilinear => {
                let (th, td, pd) = half_diff_f64(wi, wo);
                let p = if pd < 0.0 { pd + PI } else { pd };
                let x = [
                    (th.max(0.0) / FRAC_PI_2 * (N_TH * N_TH) as f64).sqrt(),
                    td.max(0.0) / FRAC_PI_2 * N_TD as f64,
                    p.max(0.0) / PI * N_PD as f64,
                ];
                trilinear(x, |c, i, j, k| self.at(c, i, j, k))
            }
        }
    }

    fn describe(&self) -> Vec<(String, String)> {
        vec![
            (
                "format".into(),
                "MERL binary (Matusik et al. 2003), isotropic, RGB".into(),
            ),
            (
                "bins".into(),
                format!("{N_TH} θh (square-root) × {N_TD} θd × {N_PD} φd"),
            ),
            (
                "lookup".into(),
                match self.lookup {
                    Lookup::Nearest => "nearest bin (MERL's reference reader)".into(),
                    Lookup::Trilinear => "trilinear in the bin coordinates".into(),
                },
            ),
            (
                "unmeasured bins".into(),
                format!("{} (read as 0)", self.unmeasured),
            ),
            ("channels".into(), "3 (R, G, B)".into()),
            (
                "device memory".into(),
                format!("{} bytes (f32; the file holds f64)", self.data.len() * 4),
            ),
        ]
    }
}

/// Rusinkiewicz coordinates in f64 (the same steps as [`half_diff_f32`]).
pub fn half_diff_f64(wi: [f64; 3], wo: [f64; 3]) -> (f64, f64, f64) {
    half_diff_with(wi, wo, f64::atan2)
}

/// Trilinear interpolation at bin coordinates `x` (a bin's value sits at its lower edge, where the
/// exporter samples it): θh and θd clamped to their last bin, φd wrapping at π (its period by
/// reciprocity).
pub fn trilinear(x: [f64; 3], at: impl Fn(usize, usize, usize, usize) -> f64) -> [f64; 3] {
    let lo = |v: f64, n: usize| -> (usize, usize, f64) {
        let v = v.clamp(0.0, (n - 1) as f64);
        let i = (v as usize).min(n - 2);
        (i, i + 1, v - i as f64)
    };
    let (i0, i1, fi) = lo(x[0], N_TH);
    let (j0, j1, fj) = lo(x[1], N_TD);
    let kf = x[2].clamp(0.0, N_PD as f64);
    let k0 = (kf as usize).min(N_PD - 1);
    let k1 = (k0 + 1) % N_PD;
    let fk = kf - k0 as f64;
    [0, 1, 2].map(|c| {
        let e = |i, j| at(c, i, j, k0) * (1.0 - fk) + at(c, i, j, k1) * fk;
        let a = e(i0, j0) * (1.0 - fj) + e(i0, j1) * fj;
        let b = e(i1, j0) * (1.0 - fj) + e(i1, j1) * fj;
        a * (1.0 - fi) + b * fi
    })
}
