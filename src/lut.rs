//! Albedo tables E(μ, α) and E_avg(α) of a microfacet D × G pair (F = 1), computed on the GPU by the
//! white-furnace integrator, and the Fresnel averages the multiple-scattering terms need.

use serde::Serialize;

use crate::cpu::fresnel;
use crate::cpu::lut::{LutView, lut_c};
use crate::error::{Error, Result};
use crate::eval::Evaluator;
use crate::grid::rough_values;
use crate::model::{Diffuse, Fresnel, Model, MultiScatter, Weighting};
use crate::physics::{Sampling, albedo_gpu};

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
                let a = alpha.max(crate::physics::ALBEDO_ALPHA_MIN);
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
    /// Monte Carlo samples per node.
    pub samples: u32,
}

impl Default for LutSpec {
    fn default() -> Self {
        LutSpec {
            n_mu: 32,
            n_alpha: 32,
            mu_axis: MuAxis::Masking,
            alpha_r: true,
            samples: 1 << 14,
        }
    }
}

/// Smallest μ a table node is integrated at: f_r is 0 at μ = 0 by the horizon contract, and the
/// table wants the limit there.
pub const MU_MIN: f64 = 1e-5;

fn axis(n: usize, squared: bool) -> Vec<f64> {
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
    m.lut = None;
    m
}

/// C = 1 - E on the table's nodes (`[n_alpha][n_mu]`), the complement formed in f64.
pub fn table_values(ev: &Evaluator, model: &Model, spec: LutSpec) -> Result<Vec<f32>> {
    if spec.n_mu < 2 || spec.n_alpha < 2 || spec.n_mu > 4096 || spec.n_alpha > 4096 {
        return Err(Error::invalid("albedo table sizes must be in 2..=4096"));
    }
    let m = single_scatter(model);
    let xs = axis(spec.n_mu, false);
    let alphas = axis(spec.n_alpha, spec.alpha_r);
    let mut out = Vec::with_capacity(spec.n_mu * spec.n_alpha);
    let uniform = spec.mu_axis != MuAxis::Masking;
    let all_thetas = |a: f64| -> Vec<f64> {
        xs.iter()
            .map(|&x| spec.mu_axis.mu(x, a).clamp(MU_MIN, 1.0).acos().to_degrees())
            .collect()
    };
    let s = Sampling {
        samples: spec.samples,
        replicas: 16,
        seed: 0x1a7e,
    };
    if uniform {
        // One dispatch: every row shares its μ nodes.
        let rows = albedo_gpu(ev, &m, &all_thetas(0.0), &rough_values(&alphas, true), s)?;
        out.extend(rows.iter().map(|r| (1.0 - r.albedo[0]) as f32));
    } else {
        for &a in &alphas {
            let rows = albedo_gpu(ev, &m, &all_thetas(a), &rough_values(&[a], true), s)?;
            out.extend(rows.iter().map(|r| (1.0 - r.albedo[0]) as f32));
        }
    }
    Ok(out)
}

/// C_avg(α_j) = 2∫ C(μ) μ dμ = 1 - E_avg of the table's own interpolant along each α row.
pub fn c_avg_rows(view: &LutView, alphas: &[f64]) -> Vec<f32> {
    let n = 8192;
    alphas
        .iter()
        .map(|&a| {
            let mut s = 0.0f64;
            for k in 0..n {
                let mu = (k as f64 + 0.5) / n as f64;
                s += lut_c(view, mu, a) * mu;
            }
            (2.0 * s / n as f64) as f32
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
    let avg = c_avg_rows(&view, &axis(spec.n_alpha, spec.alpha_r));
    let base = spec.n_alpha * spec.n_mu;
    view.data[base..].copy_from_slice(&avg);
    let (fa, f0) = fresnel_averages(model);
    view.f_avg = fa;
    view.f0 = f0;
    Ok(view)
}

/// The table a multiple-scattering model needs, at the default resolution.
pub fn for_model(ev: &Evaluator, model: &Model) -> Result<LutView> {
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
pub fn lut_bytes(t: &LutView) -> Vec<u8> {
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

/// Interpolation error of a table: at the centre of every cell (in the axis coordinates), the
/// bilinear lookup against a direct estimate with `samples` samples.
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
        let rows = albedo_gpu(
            ev,
            &single_scatter(model),
            &thetas,
            &rough_values(&[a], true),
            Sampling {
                samples,
                replicas: 16,
                seed: 0xc0ffee,
            },
        )?;
        for r in &rows {
            let d = (1.0 - lut_c::<f64>(t, r.mu, r.alpha) - r.albedo[0]).abs();
            if d > max {
                max = d;
                at = (r.mu, r.alpha);
            }
            sum2 += d * d;
            err = err.max(r.albedo_err[0]);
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
    /// Largest 1σ of the direct estimates.
    pub mc_sigma: f64,
    /// Where the largest error is.
    pub worst_mu: f64,
    /// Where the largest error is.
    pub worst_alpha: f64,
}

/// Writes a table: EXR (R = E(μ, α), G = E_avg(α); x = μ node, y = α node, bottom row α = 0) and/or
/// `.npy` (float32 [n_alpha, n_mu]) with a JSON sidecar naming the axes and E_avg.
pub fn write(
    t: &LutView,
    model: &Model,
    exr: Option<&std::path::Path>,
    npy: Option<&std::path::Path>,
) -> Result<()> {
    let (nm, na) = (t.n_mu, t.n_alpha);
    let x_nodes = axis(nm, false);
    let alpha_nodes = axis(na, t.alpha_r);
    let axes = format!(
        "x: mu nodes {} ({} endpoints in {}); y: alpha nodes ({} endpoints in {}), bottom row alpha = 0; R = E(mu, alpha) with F = 1, G = E_avg(alpha)",
        nm,
        nm,
        ["mu", "sqrt(mu)", "sqrt(t), t = mu/(mu + alpha sin(theta))"][t.mu_axis.min(2) as usize],
        na,
        if t.alpha_r {
            "r = sqrt(alpha)"
        } else {
            "alpha"
        }
    );
    if let Some(p) = exr {
        let mut rgb = vec![0f32; nm * na * 3];
        for j in 0..na {
            let row = na - 1 - j;
            for i in 0..nm {
                rgb[(row * nm + i) * 3] = 1.0 - t.data[j * nm + i];
                rgb[(row * nm + i) * 3 + 1] = 1.0 - t.data[na * nm + j];
            }
        }
        crate::output::exr_out::Slice {
            width: nm,
            height: na,
            layers: vec![(String::new(), rgb)],
            attributes: vec![
                (
                    "model".into(),
                    single_scatter(model).variant_key().to_string(),
                ),
                ("axes".into(), axes.clone()),
                ("mu_min".into(), MU_MIN.to_string()),
            ],
        }
        .write(p)?;
    }
    if let Some(p) = npy {
        let e: Vec<f32> = t.data[..na * nm].iter().map(|c| 1.0 - c).collect();
        crate::output::write_npy(p, &[na as u64, nm as u64], &e)?;
        let mu_axis_doc = [
            "x = mu",
            "x = sqrt(mu)",
            "x = sqrt(t), t = mu / (mu + alpha sqrt(1 - mu^2)), mu nodes per alpha row",
        ][t.mu_axis.min(2) as usize];
        let side = serde_json::json!({
            "model": single_scatter(model).variant_key().to_string(),
            "shape": [na, nm],
            "layout": "E[alpha_index][mu_index], float32, C order",
            "x_nodes": x_nodes,
            "alpha_nodes": alpha_nodes,
            "mu_axis": mu_axis_doc,
            "alpha_axis": if t.alpha_r { "uniform in r = sqrt(alpha), endpoints" } else { "uniform in alpha, endpoints" },
            "mu_min_integrated": MU_MIN,
            "e_avg": t.data[na * nm..].iter().map(|c| 1.0 - c).collect::<Vec<f32>>(),
            "interpolation": "bilinear in (axis coordinate of mu, axis coordinate of alpha)",
        });
        crate::output::write_json(&p.with_extension("json"), &side)?;
    }
    Ok(())
}

/// Expected Fresnel average of Schlick with F90 = 1, from the closed form (for tests and docs).
pub fn schlick_f_avg(f0: f64) -> f64 {
    20.0 / 21.0 * f0 + 1.0 / 21.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::Rgb;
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
