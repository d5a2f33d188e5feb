//! Twin of `shaders/brdf/ndf.glsl`: normal distribution functions, ∫ D (n·m) dω = 1.

use super::common::{a_minus_1_over_log_a, atan2_, expm1_over_x, sq};
use super::real::Real;

/// Twin of `d_gaussian` (Cook & Torrance 1982): `norm` · exp(-(θh/α)²), `norm` from [`gaussian_norm`].
pub fn d_gaussian<T: Real>(n_dot_h: T, n_cross_h2: T, alpha: T, norm: T) -> T {
    let theta = atan2_(n_cross_h2.sqrt(), n_dot_h);
    norm * (-sq(theta / alpha)).exp()
}

/// Twin of `d_beckmann` (Walter et al. 2007 eq. 25).
pub fn d_beckmann<T: Real>(n_dot_h: T, n_cross_h2: T, alpha: T) -> T {
    let a = alpha * alpha;
    let c2 = n_dot_h * n_dot_h;
    let x = n_cross_h2 / (c2 * a);
    if x > T::lit(T::EXP_UNDERFLOW) {
        return T::zero();
    }
    (-x).exp() * T::FRAC_1_PI() / (a * c2 * c2)
}

/// Twin of `d_beckmann_aniso` (Walter et al. 2007 eq. 25 with α_x, α_y; Heitz 2014 eq. 84).
pub fn d_beckmann_aniso<T: Real>(h_x: T, h_y: T, n_dot_h: T, ax: T, ay: T) -> T {
    let (u, w) = (h_x / ax, h_y / ay);
    let c2 = n_dot_h * n_dot_h;
    let x = (u * u + w * w) / c2;
    if x > T::lit(T::EXP_UNDERFLOW) {
        return T::zero();
    }
    (-x).exp() * T::FRAC_1_PI() / (ax * ay * c2 * c2)
}

/// Twin of `d_ggx_aniso` (Walter et al. 2007 eq. 33 with α_x, α_y; Heitz 2014 eq. 85).
pub fn d_ggx_aniso<T: Real>(h_x: T, h_y: T, n_dot_h: T, ax: T, ay: T) -> T {
    let (u, w) = (h_x / ax, h_y / ay);
    let s = T::one() / (u * u + w * w + n_dot_h * n_dot_h);
    T::FRAC_1_PI() / (ax * ay) * s * s
}

/// Twin of `d_berry` (Burley 2012 appendix B.2, GTR with γ = 1).
pub fn d_berry<T: Real>(n_dot_h: T, n_cross_h2: T, alpha: T) -> T {
    let a = alpha * alpha;
    let den = a * n_dot_h * n_dot_h + n_cross_h2;
    T::FRAC_1_PI() * a_minus_1_over_log_a(a) / den
}

/// Twin of `d_ggx` (Walter et al. 2007 eq. 33).
pub fn d_ggx<T: Real>(n_dot_h: T, n_cross_h2: T, alpha: T) -> T {
    let a = alpha * alpha;
    let den = a * n_dot_h * n_dot_h + n_cross_h2;
    let q = a / den;
    T::FRAC_1_PI() * q * q / a
}

/// Twin of `d_gtr` (Burley 2012 appendix B.2, continuous normalisation).
pub fn d_gtr<T: Real>(n_dot_h: T, n_cross_h2: T, alpha: T, gamma: T) -> T {
    let a = alpha * alpha;
    let den = a * n_dot_h * n_dot_h + n_cross_h2;
    let k = a_minus_1_over_log_a(a) / expm1_over_x((gamma - T::one()) * a.ln());
    k * T::FRAC_1_PI() / a * (a / den).powf(gamma)
}

/// Normalisation of the Cook-Torrance Gaussian: 1 / (2π ∫₀^{π/2} exp(-(θ/α)²) cos θ sin θ dθ),
/// by composite Gauss-Legendre quadrature in f64 (host precompute, no shader twin).
pub fn gaussian_norm(alpha: f64) -> f64 {
    // The integrand is negligible past 9α (exp(-81)); integrate to min(π/2, 9α).
    let hi = (9.0 * alpha).min(std::f64::consts::FRAC_PI_2);
    let panels = 64;
    let h = hi / f64::from(panels);
    // 5-point Gauss-Legendre nodes and weights on [-1, 1].
    const X: [f64; 5] = [
        0.0,
        0.538_469_310_105_683_1,
        -0.538_469_310_105_683_1,
        0.906_179_845_938_664,
        -0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = (f64::from(p) + 0.5) * h;
        for (x, w) in X.iter().zip(W) {
            let t = mid + 0.5 * h * x;
            sum += w * 0.5 * h * (-(t / alpha).powi(2)).exp() * t.cos() * t.sin();
        }
    }
    1.0 / (2.0 * std::f64::consts::PI * sum)
}
