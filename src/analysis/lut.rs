//! The albedo tables as a product: their interpolation error against direct estimates, and their
//! files (EXR and `.npy`). Building them is the engine's ([`crate::engine::tables`]).

use crate::cpu::lut::{LutView, lut_c};
use crate::engine::Evaluator;
use crate::engine::albedo::{QUAD_PANELS, Sampling, albedo_gpu, albedo_quad_gpu};
#[cfg(test)]
use crate::engine::tables::fresnel_averages;
use crate::engine::tables::{MuAxis, quadrature_applies, single_scatter};
use crate::error::Result;
use crate::grid::rough_values;
use crate::model::Model;
use serde::Serialize;

/// Interpolation error of a table: at the centre of every cell (in the axis coordinates), the
/// bilinear lookup against a direct value: the albedo quadrature where it applies
/// ([`crate::engine::tables::quadrature_applies`]; `mc_sigma` is then 0), else the white furnace
/// with `samples` samples.
pub fn interpolation_error(
    ev: &Evaluator,
    model: &Model,
    t: &LutView,
    samples: u32,
) -> Result<InterpError> {
    let mu_axis = match t.mu_axis {
        0 => MuAxis::Linear,
        1 => MuAxis::Sqrt,
        _ => MuAxis::Masking,
    };
    let mid = |n: usize| -> Vec<f64> {
        (0..n - 1)
            .map(|k| (k as f64 + 0.5) / (n - 1) as f64)
            .collect()
    };
    let alphas: Vec<f64> = mid(t.n_alpha)
        .into_iter()
        .map(|y| if t.alpha_r { y * y } else { y })
        .collect();
    let (mut max, mut sum2, mut err, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    let mut at = (0.0, 0.0);
    for &a in &alphas {
        // Cell centres in the axis coordinate, at μ ≥ 1e-3 (the compensation's stated range).
        let thetas: Vec<f64> = mid(t.n_mu)
            .into_iter()
            .map(|x| mu_axis.mu(x, a).clamp(1e-3, 1.0).acos().to_degrees())
            .collect();
        let material = crate::Material::new(&single_scatter(model))?;
        let rough = rough_values(&[a], true);
        // (μ, α, E, its 1σ) at each centre.
        let direct: Vec<(f64, f64, f64, f64)> = if quadrature_applies(&material.key()) {
            let nodes: Vec<[f64; 2]> = thetas
                .iter()
                .map(|&t| {
                    let (c, s) = crate::grid::cos_sin_deg(t);
                    [c, s]
                })
                .collect();
            albedo_quad_gpu(ev, &material, &nodes, &rough, QUAD_PANELS)?
                .into_iter()
                .zip(&nodes)
                .map(|(e, n)| (f64::from(n[0] as f32), a, e, 0.0))
                .collect()
        } else {
            let s = Sampling {
                samples,
                replicas: 16,
                seed: 0xc0ffee,
            };
            albedo_gpu(ev, &material, &thetas, &rough, s)?
                .iter()
                .map(|r| (r.mu, r.alpha, r.albedo[0], r.albedo_err[0]))
                .collect()
        };
        for (mu, alpha, e, sigma) in direct {
            let d = (1.0 - lut_c::<f64>(t, mu, alpha) - e).abs();
            if d > max {
                max = d;
                at = (mu, alpha);
            }
            sum2 += d * d;
            err = err.max(sigma);
            n += 1;
        }
    }
    Ok(InterpError {
        max,
        rms: (sum2 / n.max(1) as f64).sqrt(),
        mc_sigma: err,
        worst_mu: at.0,
        worst_alpha: at.1,
    })
}

/// A table's measured interpolation error.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct InterpError {
    /// Largest |lookup − direct|.
    pub max: f64,
    /// RMS over the cell centres.
    pub rms: f64,
    /// Largest 1σ of the direct estimates (0 for the quadrature).
    pub mc_sigma: f64,
    /// Where the largest error is.
    pub worst_mu: f64,
    /// Where the largest error is.
    pub worst_alpha: f64,
}

/// Expected Fresnel average of Schlick with F90 = 1, from the closed form (for tests and docs).
pub fn schlick_f_avg(f0: f64) -> f64 {
    20.0 / 21.0 * f0 + 1.0 / 21.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::{Rgb, fresnel};
    #[test]
    fn schlick_average_closed_form_matches_quadrature() {
        let mut m = Model::parse("d=ggx,f=schlick").unwrap();
        m.set("f0", &[0.04, 0.5, 0.9]).unwrap();
        let (fa, f0) = fresnel_averages(&m);
        for (c, &x) in [0.04f64, 0.5, 0.9].iter().enumerate() {
            assert!((f64::from(fa[c]) - schlick_f_avg(x)).abs() < 1e-6);
            assert!((f64::from(f0[c]) - x).abs() < 1e-6);
        }
        // The same by integration of the exact twin.
        let n = 100_000;
        let s: f64 = (0..n)
            .map(|k| {
                let mu = (k as f64 + 0.5) / n as f64;
                2.0 * fresnel::f_schlick(Rgb([0.5; 3]), 1.0, mu).0[0] * mu / n as f64
            })
            .sum();
        assert!((s - schlick_f_avg(0.5)).abs() < 1e-8);
    }
}
