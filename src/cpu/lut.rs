//! Twin of `shaders/brdf/lut.glsl`: bilinear lookups in an albedo table.

use super::real::Real;

/// The table as both backends read it (f32 data, the same layout as the shader's `LutBuf`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LutView {
    /// Nodes on the μ axis.
    pub n_mu: usize,
    /// Nodes on the α axis.
    pub n_alpha: usize,
    /// μ axis: 0 uniform in μ, 1 in √μ, 2 in √t with the masking coordinate t (`lut_x_end`).
    pub mu_axis: u32,
    /// α axis uniform in r = √α.
    pub alpha_r: bool,
    /// Hemispherical average of the Fresnel term, per channel.
    pub f_avg: [f32; 3],
    /// Normal-incidence Fresnel, per channel.
    pub f0: [f32; 3],
    /// C = 1 - E: `C[n_alpha][n_mu]` then `C_avg[n_alpha]`.
    pub data: Vec<f32>,
}

/// Twin of `lut_coord`.
pub fn lut_coord<T: Real>(x: T, n: usize) -> (usize, T) {
    let t = x.max(T::zero()).min(T::one()) * T::lit((n - 1) as f64);
    let f = t.floor().min(T::lit((n - 2) as f64));
    (f.to_f64() as usize, t - f)
}

/// Twin of `lut_x_end`: 1 - x, with 1 - t = α sin θ / (μ + α sin θ) formed directly on the
/// masking axis x = √t, t = μ / (μ + α sin θ).
pub fn lut_x_end<T: Real>(t: &LutView, mu: T, alpha: T) -> T {
    match t.mu_axis {
        2 => {
            let m = mu.max(T::zero());
            let a = alpha * (T::one() - m * m).max(T::zero()).sqrt();
            let den = (m + a).max(T::lit(1e-30));
            (a / den) / (T::one() + (m / den).sqrt())
        }
        1 => T::one() - mu.max(T::zero()).sqrt(),
        _ => T::one() - mu,
    }
}

/// Twin of `lut_coord_end`: the cell's lower node and its weight 1 - w, from x_end = 1 - x.
pub fn lut_coord_end<T: Real>(x_end: T, n: usize) -> (usize, T) {
    let pe = x_end.max(T::zero()).min(T::one()) * T::lit((n - 1) as f64);
    let f = pe.floor().min(T::lit((n - 2) as f64));
    (n - 2 - f.to_f64() as usize, pe - f)
}

fn mix<T: Real>(a: T, b: T, w: T) -> T {
    a + (b - a) * w
}

/// Twin of `lut_c`: bilinear 1 - E(μ, α), each μ pair as its upper node plus the lower node's
/// share.
pub fn lut_c<T: Real>(t: &LutView, mu: T, alpha: T) -> T {
    let y = if t.alpha_r { alpha.sqrt() } else { alpha };
    let (i, wc) = lut_coord_end(lut_x_end(t, mu, alpha), t.n_mu);
    let (j, wj) = lut_coord(y, t.n_alpha);
    let n = t.n_mu;
    let d = |k: usize| T::from_f32(t.data[k]);
    let e0 = d(j * n + i + 1) + wc * (d(j * n + i) - d(j * n + i + 1));
    let e1 = d((j + 1) * n + i + 1) + wc * (d((j + 1) * n + i) - d((j + 1) * n + i + 1));
    mix(e0, e1, wj)
}

/// Twin of `lut_row_alpha`: the α row j was integrated at (at least 1e-5).
pub fn lut_row_alpha<T: Real>(t: &LutView, j: usize) -> T {
    let y = T::lit(j as f64) / T::lit((t.n_alpha - 1) as f64);
    let a = if t.alpha_r { y * y } else { y };
    a.max(T::lit(1e-5))
}

/// Twin of `lut_c_avg`: 1 − E_avg(α), C_avg/α interpolated on the masking axis.
pub fn lut_c_avg<T: Real>(t: &LutView, alpha: T) -> T {
    let y = if t.alpha_r { alpha.sqrt() } else { alpha };
    let (j, wj) = lut_coord(y, t.n_alpha);
    let base = t.n_alpha * t.n_mu;
    let (c0, c1) = (
        T::from_f32(t.data[base + j]),
        T::from_f32(t.data[base + j + 1]),
    );
    if t.mu_axis != 2 {
        return mix(c0, c1, wj);
    }
    let (a0, a1) = (lut_row_alpha::<T>(t, j), lut_row_alpha::<T>(t, j + 1));
    let k1 = c1 / a1;
    alpha * if j == 0 { k1 } else { mix(c0 / a0, k1, wj) }
}
