//! Twin of `shaders/brdf/phong.glsl`.

use super::common::log1p_;
use super::real::Real;

/// Twin of `cos_pow`: x^n with d = 1 - x, via log1p(-d) for d < 1/2 and log x beyond.
pub fn cos_pow<T: Real>(x: T, d: T, n: T) -> T {
    if n == T::zero() {
        return T::one();
    }
    if x <= T::zero() {
        return T::zero();
    }
    let l = if d < T::lit(0.5) { log1p_(-d) } else { x.ln() };
    (n * l).exp()
}

/// Twin of `fs_phong`.
pub fn fs_phong<T: Real>(r_dot_v: T, one_minus_r_dot_v: T, n: T) -> T {
    cos_pow(r_dot_v, one_minus_r_dot_v, n)
}

/// Twin of `fs_phong_normalized`: (n+2)/(2π) (r·v)^n.
pub fn fs_phong_normalized<T: Real>(r_dot_v: T, one_minus_r_dot_v: T, n: T) -> T {
    (n + T::lit(2.0)) / (T::lit(2.0) * T::PI()) * cos_pow(r_dot_v, one_minus_r_dot_v, n)
}

/// Twin of `fs_blinn_phong`.
pub fn fs_blinn_phong<T: Real>(n_dot_h: T, one_minus_n_dot_h: T, n: T) -> T {
    cos_pow(n_dot_h, one_minus_n_dot_h, n)
}

/// Twin of `blinn_phong_norm` (0: exact, 1: (n+8)/(8π), 2: the seed's lobe normalisation).
pub fn blinn_phong_norm<T: Real>(n: T, mode: T) -> T {
    let pi = T::PI();
    if mode < T::lit(0.5) {
        return (n + T::lit(2.0))
            * ((n + T::lit(4.0)) / (T::lit(8.0) * pi * ((T::lit(-0.5) * n).exp2() + n)));
    }
    if mode < T::lit(1.5) {
        return (n + T::lit(8.0)) / (T::lit(8.0) * pi);
    }
    (n + T::lit(2.0)) / (T::lit(4.0) * pi * (T::lit(2.0) - (T::lit(-0.5) * n).exp2()))
}

/// Twin of `fs_blinn_phong_normalized`.
pub fn fs_blinn_phong_normalized<T: Real>(n_dot_h: T, one_minus_n_dot_h: T, n: T, mode: T) -> T {
    blinn_phong_norm(n, mode) * cos_pow(n_dot_h, one_minus_n_dot_h, n)
}

/// Twin of `blinn_exponent_from_alpha` (Walter et al. 2007 §5.2).
pub fn blinn_exponent_from_alpha<T: Real>(alpha: T) -> T {
    (T::lit(2.0) / (alpha * alpha) - T::lit(2.0)).max(T::zero())
}

/// Twin of `phong_exponent_from_alpha`.
pub fn phong_exponent_from_alpha<T: Real>(alpha: T) -> T {
    T::lit(0.25) * blinn_exponent_from_alpha(alpha)
}

/// Twin of `fs_ashikhmin_shirley` (Ashikhmin & Shirley 2000 eq. 4 without F).
#[allow(clippy::too_many_arguments)]
pub fn fs_ashikhmin_shirley<T: Real>(
    n_dot_l: T,
    n_dot_v: T,
    n_dot_h: T,
    l_dot_h: T,
    n_cross_h2: T,
    e_num: T,
    nu: T,
    nv: T,
) -> T {
    let s = n_cross_h2;
    let ln = if s < T::lit(0.5) {
        T::lit(-0.5) * e_num * super::common::log1p_over_x(-s)
    } else {
        e_num / s * n_dot_h.ln()
    };
    (nu + T::one()).sqrt() * (nv + T::one()).sqrt() / (T::lit(8.0) * T::PI()) * ln.exp()
        / (l_dot_h * n_dot_l.max(n_dot_v))
}
