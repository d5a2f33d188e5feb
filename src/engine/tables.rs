//! Albedo tables E(μ, α) and E_avg(α) of a microfacet D × G pair (F = 1), computed on the GPU by
//! deterministic quadrature where its rule converges, else by the white-furnace integrator
//! ([`super::albedo`]), and the Fresnel averages the multiple-scattering terms need: what
//! [`Evaluator::prepare`] resolves for a multiple-scattering model.

use serde::Serialize;

use super::Evaluator;
use super::albedo::{Sampling, albedo_gpu, albedo_quad_gpu};
use crate::cpu::fresnel;
use crate::cpu::lut::{LutView, lut_c};
use crate::error::{Error, Result};
use crate::grid::rough_values;
use crate::model::{Diffuse, Fresnel, Model, MultiScatter, Weighting};

/// How μ maps to the table's x axis (nodes uniform in x, endpoints included).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MuAxis {
    /// x = μ.
    Linear,
    /// x = √μ.
    Sqrt,
    /// x = √t, t = μ / (μ + α sin θ): Smith masking's own variable (per-row μ nodes), square-rooted
    /// like MERL's θh so the steep grazing end of rough lobes gets nodes too.
    Masking,
}

impl MuAxis {
    /// Shader code of the mapping (`lut_mu_axis`).
    pub fn code(self) -> u32 {
        match self {
            MuAxis::Linear => 0,
            MuAxis::Sqrt => 1,
            MuAxis::Masking => 2,
        }
    }
    /// μ of the node at x for a row of α.
    pub fn mu(self, x: f64, alpha: f64) -> f64 {
        match self {
            MuAxis::Linear => x,
            MuAxis::Sqrt => x * x,
            MuAxis::Masking => {
                let a = alpha.max(super::albedo::ALBEDO_ALPHA_MIN);
                let t = x * x;
                t * a / ((1.0 - t).powi(2) + t * t * a * a).sqrt()
            }
        }
    }
}

impl std::str::FromStr for MuAxis {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "linear" => Ok(MuAxis::Linear),
            "sqrt" => Ok(MuAxis::Sqrt),
            "masking" => Ok(MuAxis::Masking),
            _ => Err(Error::invalid(format!(
                "unknown mu axis `{s}`; choose linear, sqrt or masking"
            ))),
        }
    }
}

/// Table resolution and axis mapping.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LutSpec {
    /// Nodes on the μ axis (endpoints included).
    pub n_mu: usize,
    /// Nodes on the α axis (endpoints included).
    pub n_alpha: usize,
    /// μ axis mapping.
    pub mu_axis: MuAxis,
    /// α nodes uniform in r = √α (else in α).
    pub alpha_r: bool,
    /// Monte Carlo samples per node (where the quadrature does not apply, or is turned off).
    pub samples: u32,
    /// E by deterministic quadrature where its rule converges ([`quadrature_applies`]); else,
    /// and when false, by the white furnace's Monte Carlo.
    pub quadrature: bool,
}

impl Default for LutSpec {
    fn default() -> Self {
        LutSpec {
            n_mu: 32,
            n_alpha: 32,
            mu_axis: MuAxis::Masking,
            alpha_r: true,
            samples: 1 << 14,
            quadrature: true,
        }
    }
}

/// Whether the albedo quadrature (`albedo_quad.comp`, its change of variables GGX's NDF) converges
/// for a lobe: D GGX, Beckmann or Gaussian (tails no heavier than the map's) with a smooth G. Its
/// rule moves by at most 4.5e-6 from 16 to 32 panels there; Berry's and GTR's heavier tails (the
/// ratio D/D_GGX spans 1/α² at small α) and the V-cavity's kinks (5.5e-5) keep the Monte Carlo.
///
/// ```
/// use vkbrdf::{Model, engine::tables::quadrature_applies};
/// assert!(quadrature_applies(&Model::parse("d=beckmann,g=smith-separable").unwrap().variant_key()));
/// assert!(!quadrature_applies(&Model::parse("d=berry,g=smith-correlated").unwrap().variant_key()));
/// ```
pub fn quadrature_applies(key: &crate::model::VariantKey) -> bool {
    use crate::model::{Geometry, Ndf};
    matches!(key.ndf, Ndf::Ggx | Ndf::Beckmann | Ndf::Gaussian)
        && key.geometry != Geometry::CookTorrance
}

/// Smallest μ a table node is integrated at: f_r is 0 at μ = 0 by the horizon contract, and the
/// table wants the limit there.
pub const MU_MIN: f64 = 1e-5;

/// The quadrature's smallest μ node: on the masking axis a row's nodes sit at μ = t α / … down
/// to 1e-7 α, and the rule resolves them there; clamped at MU_MIN, the first nodes of the
/// small-α rows all fall on one μ (row α = 1e-5: nodes up to x ≈ 0.3), and those rows no longer
/// follow the masking coordinate.
pub const MU_MIN_QUADRATURE: f64 = 1e-20;

pub(crate) fn axis(n: usize, squared: bool) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let x = k as f64 / (n - 1) as f64;
            if squared { x * x } else { x }
        })
        .collect()
}

/// The single-scattering, F = 1 version of a model's microfacet lobe (what the table tabulates).
pub fn single_scatter(model: &Model) -> Model {
    let mut m = model.clone();
    m.diffuse = Diffuse::None;
    m.fresnel = Fresnel::None;
    m.ms = MultiScatter::None;
    m.weighting = Weighting::Sum;
    m
}

/// C = 1 - E on the table's nodes (`[n_alpha][n_mu]`), the complement formed in f64.
pub(crate) fn table_values(ev: &Evaluator, model: &Model, spec: LutSpec) -> Result<Vec<f32>> {
    if spec.n_mu < 2 || spec.n_alpha < 2 || spec.n_mu > 4096 || spec.n_alpha > 4096 {
        return Err(Error::invalid("albedo table sizes must be in 2..=4096"));
    }
    let m = super::Material::new(&single_scatter(model))?;
    let xs = axis(spec.n_mu, false);
    let alphas = axis(spec.n_alpha, spec.alpha_r);
    let quadrature = spec.quadrature && quadrature_applies(&m.key());
    let s = Sampling {
        samples: spec.samples,
        replicas: 16,
        seed: 0x1a7e,
    };
    // C at the μ nodes of a row of α `a` for the roughness values `rows` (`[rows][mu]`).
    let row_values = |a: f64, rows: &[f64]| -> Result<Vec<f32>> {
        let rough = rough_values(rows, true);
        let mu = |x: f64, lo: f64| spec.mu_axis.mu(x, a).clamp(lo, 1.0);
        let e: Vec<f64> = if quadrature {
            let nodes: Vec<[f64; 2]> = xs
                .iter()
                .map(|&x| {
                    let c = mu(x, MU_MIN_QUADRATURE);
                    [c, (1.0 - c * c).sqrt()]
                })
                .collect();
            albedo_quad_gpu(ev, &m, &nodes, &rough, super::albedo::QUAD_PANELS)?
        } else {
            let thetas: Vec<f64> = xs
                .iter()
                .map(|&x| mu(x, MU_MIN).acos().to_degrees())
                .collect();
            albedo_gpu(ev, &m, &thetas, &rough, s)?
                .iter()
                .map(|r| r.albedo[0])
                .collect()
        };
        Ok(e.iter().map(|&e| (1.0 - e) as f32).collect())
    };
    if spec.mu_axis != MuAxis::Masking {
        // One pass: every row shares its μ nodes.
        return row_values(0.0, &alphas);
    }
    let mut out = Vec::with_capacity(spec.n_mu * spec.n_alpha);
    for &a in &alphas {
        out.extend(row_values(a, &[a])?);
    }
    Ok(out)
}

/// C_avg(α_j) = 2∫ C(μ) μ dμ = 1 - E_avg of the table's own interpolant along each α row: cell
/// by cell of the table's μ axis (within one the interpolant is smooth in μ), 8-point
/// Gauss–Legendre in μ over each cell's [μ_k, μ_k+1], so a row's narrow grazing cells count as
/// much as its wide ones.
pub(crate) fn c_avg_rows(view: &LutView, axis: MuAxis, alphas: &[f64]) -> Vec<f32> {
    let cells = view.n_mu - 1;
    alphas
        .iter()
        .map(|&a| {
            let mut s = 0.0f64;
            for c in 0..cells {
                let m0 = axis.mu(c as f64 / cells as f64, a);
                let m1 = axis.mu((c + 1) as f64 / cells as f64, a);
                for &(g, w) in &crate::cpu::dfg::GL8 {
                    let mu = m0 + (m1 - m0) * g;
                    s += w * (m1 - m0) * lut_c(view, mu, a) * mu;
                }
            }
            (2.0 * s) as f32
        })
        .collect()
}

/// F_avg = 2∫F(μ)μ dμ and F(1) of a model's Fresnel term, per channel (f64, rounded once).
pub fn fresnel_averages(model: &Model) -> ([f32; 3], [f32; 3]) {
    let p = crate::cpu::brdf::Params::<f64>::from_gpu(&model.gpu_params());
    let f = |u: f64| -> [f64; 3] {
        match model.variant_key().fresnel {
            Fresnel::None => [1.0; 3],
            Fresnel::Schlick => fresnel::f_schlick(p.f0, p.f90, u).0,
            Fresnel::Dielectric => [fresnel::f_dielectric(u, p.ior); 3],
            Fresnel::Conductor => fresnel::f_conductor(u, p.eta, p.k).0,
        }
    };
    let avg = match model.variant_key().fresnel {
        // Closed form: 2∫(1-μ)^5 μ dμ = 1/21, so F_avg = F0 + (F90 - F0)/21.
        Fresnel::Schlick => p.f0.map(|f0| f0 + (p.f90 - f0) / 21.0).0,
        _ => {
            let n = 4096;
            let mut s = [0.0f64; 3];
            for k in 0..n {
                let mu = (k as f64 + 0.5) / n as f64;
                let v = f(mu);
                for c in 0..3 {
                    s[c] += 2.0 * v[c] * mu / n as f64;
                }
            }
            s
        }
    };
    let f1 = f(1.0);
    (avg.map(|x| x as f32), f1.map(|x| x as f32))
}

/// A complete table for a model: E (cached per D × G × γ on the evaluator), E_avg, and the model's
/// Fresnel averages.
pub fn build(ev: &Evaluator, model: &Model, spec: LutSpec) -> Result<LutView> {
    let e = table_values(ev, model, spec)?;
    let mut view = LutView {
        n_mu: spec.n_mu,
        n_alpha: spec.n_alpha,
        mu_axis: spec.mu_axis.code(),
        alpha_r: spec.alpha_r,
        f_avg: [1.0; 3],
        f0: [1.0; 3],
        data: e,
    };
    view.data.extend(std::iter::repeat_n(0.0, spec.n_alpha));
    // At each row's integrated α (row 0's is ALBEDO_ALPHA_MIN, as its nodes'), which lut_c_avg's
    // C_avg/α interpolation divides by.
    let row_alphas: Vec<f64> = (0..spec.n_alpha)
        .map(|j| crate::cpu::lut::lut_row_alpha::<f64>(&view, j))
        .collect();
    let avg = c_avg_rows(&view, spec.mu_axis, &row_alphas);
    let base = spec.n_alpha * spec.n_mu;
    view.data[base..].copy_from_slice(&avg);
    let (fa, f0) = fresnel_averages(model);
    view.f_avg = fa;
    view.f0 = f0;
    Ok(view)
}

/// The table a multiple-scattering model needs, at the default resolution.
pub(crate) fn for_model(ev: &Evaluator, model: &Model) -> Result<LutView> {
    let k = model.variant_key();
    let key = format!("{}|{}|{}", k.ndf, k.geometry, model.gpu_params().gamma);
    let spec = LutSpec::default();
    let cached = ev.cached_table(&key, || {
        let mut v = build(ev, model, spec)?;
        v.f_avg = [1.0; 3];
        v.f0 = [1.0; 3];
        Ok(v)
    })?;
    let mut v = (*cached).clone();
    let (fa, f0) = fresnel_averages(model);
    v.f_avg = fa;
    v.f0 = f0;
    Ok(v)
}

/// The std430 bytes of `LutBuf` in shaders/brdf/lut.glsl.
pub(crate) fn lut_bytes(t: &LutView) -> Vec<u8> {
    let mut b = Vec::with_capacity(48 + t.data.len() * 4);
    for x in [
        t.n_mu as u32,
        t.n_alpha as u32,
        t.mu_axis,
        u32::from(t.alpha_r),
    ] {
        b.extend_from_slice(&x.to_le_bytes());
    }
    for v in [t.f_avg, t.f0] {
        for x in [v[0], v[1], v[2], 0.0] {
            b.extend_from_slice(&x.to_le_bytes());
        }
    }
    b.extend_from_slice(bytemuck::cast_slice(&t.data));
    b
}
