//! Twin of `shaders/brdf/visibility.glsl`: V = G2 / (4 n·l n·v).

use super::common::erfc_;
use super::real::Real;

/// Twin of `mu_lambda_ggx` (Heitz 2014 eq. 72, times μ).
pub fn mu_lambda_ggx<T: Real>(mu: T, alpha: T) -> T {
    let a = alpha * alpha;
    let s2 = T::one() - mu * mu;
    a * s2 / (T::lit(2.0) * (mu + (mu * mu + a * s2).sqrt()))
}

/// Twin of `mu_lambda_beckmann` (Heitz 2014 eq. 80, times μ).
pub fn mu_lambda_beckmann<T: Real>(mu: T, alpha: T) -> T {
    let s = (T::one() - mu * mu).max(T::zero()).sqrt();
    if s == T::zero() {
        return T::zero();
    }
    let c = mu / (alpha * s);
    T::lit(0.5) * (alpha * s * (-c * c).exp() / T::PI().sqrt() - mu * erfc_(c))
}

/// Twin of `alpha_projected` (Heitz 2014 eq. 86).
pub fn alpha_projected<T: Real>(c: T, s: T, ax: T, ay: T) -> T {
    (c * c * ax * ax + s * s * ay * ay).sqrt()
}

/// Twin of `v_smith_correlated` (Heitz 2014 eq. 99).
pub fn v_smith_correlated<T: Real>(n_dot_l: T, n_dot_v: T, ml: T, mv: T) -> T {
    T::lit(0.25) / (n_dot_l * n_dot_v + n_dot_v * ml + n_dot_l * mv)
}

/// Twin of `v_smith_separable` (Heitz 2014 eq. 98).
pub fn v_smith_separable<T: Real>(n_dot_l: T, n_dot_v: T, ml: T, mv: T) -> T {
    T::lit(0.25) / ((n_dot_l + ml) * (n_dot_v + mv))
}

/// Twin of `v_schlick` (Schlick 1994, Karis 2013 eq. 4).
pub fn v_schlick<T: Real>(n_dot_l: T, n_dot_v: T, k: T) -> T {
    let one = T::one();
    T::lit(0.25) / ((n_dot_l * (one - k) + k) * (n_dot_v * (one - k) + k))
}

/// Twin of `v_smith_ggx_correlated_fast` (Hammon 2017).
pub fn v_smith_ggx_correlated_fast<T: Real>(n_dot_l: T, n_dot_v: T, alpha: T) -> T {
    let x = T::lit(2.0) * n_dot_l * n_dot_v;
    let y = n_dot_l + n_dot_v;
    T::lit(0.5) / (x + (y - x) * alpha)
}

/// Twin of `v_cook_torrance` (Cook & Torrance 1982 V-cavity).
pub fn v_cook_torrance<T: Real>(n_dot_l: T, n_dot_v: T, n_dot_h: T, v_dot_h: T) -> T {
    let lo = n_dot_l.min(n_dot_v);
    let hi = n_dot_l.max(n_dot_v);
    if v_dot_h >= T::lit(2.0) * lo * n_dot_h {
        return n_dot_h / (T::lit(2.0) * v_dot_h * hi);
    }
    T::lit(0.25) / (n_dot_l * n_dot_v)
}
