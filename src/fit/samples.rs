//! The sample sets a fit compares the model and the data at: pairs uniform in solid angle (R2
//! points), or MERL's own bins.

use serde::Serialize;

/// Direction pairs (ω_i then ω_o, 6 floats a pair) uniform in solid angle on the upper hemisphere
/// within `theta_max_deg` of the normal, from the 4-D R2 sequence (Roberts 2018) shifted by
/// `seed`: deterministic, and evenly spread for any count.
///
/// ```
/// let p = vkbrdf::fit::sample_pairs(1000, 80.0, 1);
/// assert_eq!(p.len(), 6000);
/// let c80 = 80f32.to_radians().cos();
/// assert!(p.chunks(3).all(|v| v[2] >= c80 - 1e-6));
/// ```
pub fn sample_pairs(n: usize, theta_max_deg: f64, seed: u32) -> Vec<f32> {
    // φ_4: the root of x⁵ = x + 1, R2's generator in four dimensions.
    let g = 1.167_303_978_261_418_7_f64;
    let a = [
        1.0 / g,
        1.0 / (g * g),
        1.0 / (g * g * g),
        1.0 / (g * g * g * g),
    ];
    let shift = (f64::from(seed) * 0.618_033_988_749_894_9).fract();
    let zmin = theta_max_deg.to_radians().cos().clamp(0.0, 1.0);
    let dir = |u: f64, v: f64| {
        let z = 1.0 - u * (1.0 - zmin);
        let s = (1.0 - z * z).max(0.0).sqrt();
        let p = std::f64::consts::TAU * v;
        [s * p.cos(), s * p.sin(), z]
    };
    let mut out = Vec::with_capacity(n * 6);
    for k in 0..n {
        let u: Vec<f64> = a
            .iter()
            .map(|ai| (0.5 + shift + ai * (k as f64 + 1.0)).fract())
            .collect();
        let (wi, wo) = (dir(u[0], u[1]), dir(u[2], u[3]));
        out.extend([wi[0], wi[1], wi[2], wo[0], wo[1], wo[2]].map(|x| x as f32));
    }
    out
}

/// Which pairs a fit compares the model and the data at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleSet {
    /// [`sample_pairs`]: uniform in solid angle, so each metric is the plain mean.
    Uniform,
    /// [`merl_bin_pairs`]: MERL's own bins, each counted once (MERL's measure, as bbm's metrics
    /// on MERL files), not solid angle.
    MerlBins,
}

impl SampleSet {
    /// The set's pairs (`n` and `seed` apply to the uniform set only).
    pub fn pairs(self, n: usize, theta_max_deg: f64, seed: u32) -> Vec<f32> {
        match self {
            SampleSet::Uniform => sample_pairs(n, theta_max_deg, seed),
            SampleSet::MerlBins => merl_bin_pairs(theta_max_deg),
        }
    }
}

/// How far inside its bin ([`merl_bin_pairs`]) a bin's sample point is taken, in bins.
pub const BIN_INSIDE: f64 = 0.02;

/// MERL's bins as a sample set (`fit --samples bins`): each bin at its sampling point (its index
/// coordinates in θh, θd and φd, the lower edge, where an exporter evaluates a model and MERL's
/// reader places the value) moved [`BIN_INSIDE`] of a bin inwards, so a nearest-bin lookup in f32
/// returns that bin and not its neighbour; the bins with both
/// directions within `theta_max_deg` of the normal, in an order whose every prefix is spread over
/// the table (a stride of about the golden ratio through them), so the probes' share of it stays
/// representative.
///
/// ```
/// let p = vkbrdf::fit::merl_bin_pairs(80.0);
/// let n = p.len() / 6;
/// assert!(n > 500_000 && n < vkbrdf::measured::merl::N);
/// ```
pub fn merl_bin_pairs(theta_max_deg: f64) -> Vec<f32> {
    use crate::measured::merl::{N_PD, N_TD, N_TH, rusinkiewicz};
    use std::f64::consts::{FRAC_PI_2, PI};
    let zmin = theta_max_deg.to_radians().cos().max(1e-6);
    let mut bins = Vec::new();
    for i in 0..N_TH {
        let th = ((i as f64 + BIN_INSIDE) / N_TH as f64).powi(2) * FRAC_PI_2;
        for j in 0..N_TD {
            let td = (j as f64 + BIN_INSIDE) / N_TD as f64 * FRAC_PI_2;
            for k in 0..N_PD {
                let pd = (k as f64 + BIN_INSIDE) / N_PD as f64 * PI;
                let (wi, wo) = rusinkiewicz(th, td, pd);
                if wi.z >= zmin && wo.z >= zmin {
                    bins.push(crate::grid::pair_f32(wi, wo));
                }
            }
        }
    }
    let n = bins.len().max(1);
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut stride = ((n as f64 * 0.618_033_988_749_894_9) as usize).max(1);
    while gcd(stride, n) != 1 {
        stride += 1;
    }
    (0..bins.len())
        .flat_map(|t| bins[(t * stride) % n])
        .collect()
}
