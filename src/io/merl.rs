//! The MERL measured-BRDF format (Matusik et al. 2003, "A Data-Driven Reflectance Model"): three
//! int32 dimensions (90, 90, 180), then f64 values, channel-planar R, G, B, each over
//! (θh, θd, φd) with θh on MERL's square-root index mapping, θd and φd linear (φd over [0, π) by
//! reciprocity), stored divided by the per-channel scales 1/1500, 1.15/1500, 1.66/1500. Index and
//! scale conventions follow MERL's reference reader (BRDFRead.cpp).

// Channel and index loops mirror the file layout.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};

pub use crate::measured::merl::{N, N_PD, N_TD, N_TH, SCALE, index, phi_d, theta_d, theta_h};

/// Index of θh, as the reference reader computes it.
pub fn theta_h_index(th: f64) -> usize {
    if th <= 0.0 {
        return 0;
    }
    let r = (th / FRAC_PI_2 * N_TH as f64 * N_TH as f64).sqrt();
    (r as usize).min(N_TH - 1)
}

/// Index of θd.
pub fn theta_d_index(td: f64) -> usize {
    ((td / FRAC_PI_2 * N_TD as f64).max(0.0) as usize).min(N_TD - 1)
}

/// Index of φd (negative φd folded by reciprocity).
pub fn phi_d_index(pd: f64) -> usize {
    let p = if pd < 0.0 { pd + PI } else { pd };
    ((p / PI * N_PD as f64).max(0.0) as usize).min(N_PD - 1)
}

/// A MERL table: BRDF values (already multiplied by the scales), channel-planar.
#[derive(Clone, Debug)]
pub struct Merl {
    /// `[channel][θh][θd][φd]`.
    pub values: Vec<f64>,
}

/// The (ωi, ωo) record of every sample, in file order (θh slowest, φd fastest).
pub fn sample_records() -> Vec<crate::grid::Record> {
    crate::measured::merl::sample_pairs()
        .into_iter()
        .map(|(wi, wo)| crate::views::record(wi, wo))
        .collect()
}

impl Merl {
    /// Writes the file atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        if self.values.len() != 3 * N {
            return Err(Error::invalid("MERL table has the wrong size"));
        }
        let mut bytes = Vec::with_capacity(12 + 3 * N * 8);
        for d in [N_TH as i32, N_TD as i32, N_PD as i32] {
            bytes.extend_from_slice(&d.to_le_bytes());
        }
        for c in 0..3 {
            for v in &self.values[c * N..(c + 1) * N] {
                bytes.extend_from_slice(&(v / SCALE[c]).to_le_bytes());
            }
        }
        crate::io::write_bytes(path, &bytes)
    }

    /// Reads and validates a file ([`crate::measured::merl::read_values`]).
    pub fn read(path: &Path) -> Result<Merl> {
        Ok(Merl {
            values: crate::measured::merl::read_values(path)?,
        })
    }

    /// Parses the bytes of a MERL file ([`crate::measured::merl::values_from_bytes`]).
    pub fn from_bytes(bytes: &[u8]) -> std::result::Result<Merl, String> {
        Ok(Merl {
            values: crate::measured::merl::values_from_bytes(bytes)?,
        })
    }

    /// The reference reader's nearest-bin lookup at (ωi, ωo) (unit vectors, local frame).
    pub fn lookup(&self, wi: glam::DVec3, wo: glam::DVec3) -> [f64; 3] {
        let (th, td, pd) = half_diff(wi, wo);
        let idx = index(theta_h_index(th), theta_d_index(td), phi_d_index(pd));
        [
            self.values[idx],
            self.values[idx + N],
            self.values[idx + 2 * N],
        ]
    }
}

/// Rusinkiewicz coordinates (θh, θd, φd) of a pair of directions (MERL's std_coords_to_half_diff;
/// [`crate::measured::merl::half_diff_f64`]).
pub fn half_diff(wi: glam::DVec3, wo: glam::DVec3) -> (f64, f64, f64) {
    crate::measured::merl::half_diff_f64(wi.to_array(), wo.to_array())
}

/// How far a model is from a MERL file.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Model.
    pub model: String,
    /// Samples compared (measured, above both horizons).
    pub samples: usize,
    /// Samples skipped (negative = no measurement, or below a horizon).
    pub skipped: usize,
    /// Relative error |model − merl| / merl (where merl > 0): median.
    pub rel_median: f64,
    /// 90th percentile.
    pub rel_p90: f64,
    /// 99th percentile.
    pub rel_p99: f64,
    /// RMS of log(model / merl) (cosine-independent, the usual fitting metric).
    pub rms_log: f64,
    /// Max absolute error.
    pub max_abs: f64,
}

/// Compares model values (at [`sample_records`], RGB interleaved) with a MERL table; an error when
/// the table measures nothing above both horizons (every sample negative): there is nothing to
/// compare, and no statistic may pass for a match.
pub fn compare(model_name: &str, model: &[f32], merl: &Merl) -> Result<Comparison> {
    let recs = sample_records();
    let mut rels = Vec::new();
    let (mut log2, mut max_abs, mut skipped) = (0.0f64, 0.0f64, 0usize);
    for (p, r) in recs.iter().enumerate() {
        if r[0] <= 0.0 || r[2] <= 0.0 {
            skipped += 3;
            continue;
        }
        for c in 0..3 {
            let m = merl.values[c * N + p];
            let f = f64::from(model[p * 3 + c]);
            if m < 0.0 {
                skipped += 1;
                continue;
            }
            max_abs = max_abs.max((f - m).abs());
            if m > 0.0 {
                rels.push((f - m).abs() / m);
                if f > 0.0 {
                    log2 += (f / m).ln().powi(2);
                }
            }
        }
    }
    if rels.is_empty() {
        return Err(Error::invalid(
            "the MERL table has no measured sample above both horizons (every value is negative or 0): nothing to compare",
        ));
    }
    rels.sort_by(f64::total_cmp);
    let q = |x: f64| crate::analysis::stats::quantile(&rels, x);
    Ok(Comparison {
        model: model_name.to_string(),
        samples: rels.len(),
        skipped,
        rel_median: q(0.5),
        rel_p90: q(0.9),
        rel_p99: q(0.99),
        rms_log: (log2 / rels.len().max(1) as f64).sqrt(),
        max_abs,
    })
}

/// The (θh, θd) slice at φd = 90° of a model against a MERL table: |model − merl| as the main
/// layer (0 where MERL has no measurement), `merl.*` and `model.*` as the others. `values` are the
/// model's RGB at [`sample_records`]' directions.
pub fn difference_slice(
    model_name: &str,
    merl_label: &str,
    table: &Merl,
    values: &[f32],
) -> crate::io::exr::Slice {
    let k = N_PD / 2;
    let size = N_TH * N_TD * 3;
    let (mut diff, mut mv, mut fv) = (vec![0f32; size], vec![0f32; size], vec![0f32; size]);
    for j in 0..N_TD {
        for i in 0..N_TH {
            let p = index(i, j, k);
            let o = ((N_TD - 1 - j) * N_TH + i) * 3;
            for ch in 0..3 {
                let a = table.values[ch * N + p];
                let b = f64::from(values[p * 3 + ch]);
                mv[o + ch] = a as f32;
                fv[o + ch] = b as f32;
                diff[o + ch] = if a >= 0.0 { (b - a).abs() as f32 } else { 0.0 };
            }
        }
    }
    crate::io::exr::Slice {
        width: N_TH,
        height: N_TD,
        layers: vec![(String::new(), diff), ("merl".into(), mv), ("model".into(), fv)],
        attributes: vec![
            ("model".into(), model_name.to_string()),
            ("merl".into(), merl_label.to_string()),
            ("axes".into(), "x = theta_h index (theta_h = 90 deg (i/90)^2), y = theta_d index (bottom row 0), phi_d = 90 deg; main layer |model - merl|".into()),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn the_difference_slice_is_zero_where_merl_has_no_measurement() {
        let mut table = Merl {
            values: vec![0.5; 3 * N],
        };
        let p = index(10, 20, N_PD / 2);
        table.values[p] = -1.0; // red unmeasured at (θh 10, θd 20)
        let values = vec![0.75f32; 3 * N];
        let s = difference_slice("m", "x.binary", &table, &values);
        assert_eq!((s.width, s.height, s.layers.len()), (N_TH, N_TD, 3));
        // Row 0 is the top: θd index N_TD − 1; pixel (10, 20) is row N_TD − 1 − 20.
        let o = ((N_TD - 1 - 20) * N_TH + 10) * 3;
        assert_eq!(s.layers[0].1[o], 0.0);
        assert_eq!(s.layers[0].1[o + 1], 0.25);
        assert_eq!(s.layers[1].1[o + 1], 0.5);
        assert_eq!(s.layers[2].1[o + 1], 0.75);
    }

    #[test]
    fn indices_invert_the_sample_positions() {
        for i in 0..N_TH {
            assert_eq!(theta_h_index(theta_h(i) + 1e-12), i);
        }
        for j in 0..N_TD {
            assert_eq!(theta_d_index(theta_d(j) + 1e-12), j);
        }
        for k in 0..N_PD {
            assert_eq!(phi_d_index(phi_d(k) + 1e-12), k);
        }
    }
    #[test]
    fn half_diff_inverts_rusinkiewicz() {
        let (wi, wo) = crate::views::rusinkiewicz(0.4, 0.9, 1.3);
        let (th, td, pd) = half_diff(wi, wo);
        assert!((th - 0.4).abs() < 1e-12 && (td - 0.9).abs() < 1e-12 && (pd - 1.3).abs() < 1e-12);
    }
}
