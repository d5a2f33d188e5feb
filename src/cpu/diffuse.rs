//! Twin of `shaders/brdf/diffuse.glsl`.

use super::common::{atan2_, one_minus_cos, pow5, pow5_complement, sq};
use super::real::Real;

/// Twin of `schlick_scalar`: F_Schlick(1, f90, u) without cancellation.
pub fn schlick_scalar<T: Real>(f90: T, u: T) -> T {
    pow5_complement(u) + f90 * pow5(T::one() - u)
}

/// Twin of `fd_lambert`.
pub fn fd_lambert<T: Real>() -> T {
    T::FRAC_1_PI()
}

/// Twin of `fd_burley` (Burley 2012 §5.3 eq. 3).
pub fn fd_burley<T: Real>(n_dot_l: T, n_dot_v: T, l_dot_h: T, roughness: T) -> T {
    let fd90 = T::lit(0.5) + T::lit(2.0) * roughness * l_dot_h * l_dot_h;
    let fl = schlick_scalar(fd90, n_dot_l);
    let fv = schlick_scalar(fd90, n_dot_v);
    T::FRAC_1_PI() * fl * fv
}

/// Twin of `fd_frostbite` (Lagarde & de Rousiers 2014 listing 1).
pub fn fd_frostbite<T: Real>(n_dot_l: T, n_dot_v: T, l_dot_h: T, linear_roughness: T) -> T {
    let one = T::one();
    let r = linear_roughness;
    let energy_bias = T::lit(0.5) * r;
    let energy_factor = one + (one / T::lit(1.51) - one) * r;
    let fd90 = energy_bias + T::lit(2.0) * r * l_dot_h * l_dot_h;
    let fl = schlick_scalar(fd90, n_dot_l);
    let fv = schlick_scalar(fd90, n_dot_v);
    T::FRAC_1_PI() * fl * fv * energy_factor
}

fn wider<T: Real>(n_dot_l: T, sin_l: T, n_dot_v: T, sin_v: T) -> (T, T, T, T) {
    if n_dot_l < n_dot_v {
        (n_dot_l, sin_l, n_dot_v, sin_v)
    } else {
        (n_dot_v, sin_v, n_dot_l, sin_l)
    }
}

/// Twin of `fd_oren_nayar` (Oren & Nayar 1994 eq. 30-32, L1 term, stable form).
pub fn fd_oren_nayar<T: Real>(
    n_dot_l: T,
    sin_l: T,
    n_dot_v: T,
    sin_v: T,
    cos_phi: T,
    sigma: T,
) -> T {
    let s2 = sigma * sigma;
    let (cos_a, sin_a, cos_b, sin_b) = wider(n_dot_l, sin_l, n_dot_v, sin_v);
    let alpha = atan2_(sin_a, cos_a);
    let beta = atan2_(sin_b, cos_b);
    let pi = T::PI();
    let c1 = T::one() - T::lit(0.5) * s2 / (s2 + T::lit(0.33));
    let b_frac = s2 / (s2 + T::lit(0.09));
    let c2 = if cos_phi >= T::zero() {
        T::lit(0.45) * b_frac * sin_a
    } else {
        let da = atan2_(cos_a, sin_a);
        let u = T::lit(2.0) * atan2_(cos_b, sin_b) / pi;
        T::lit(0.45) * b_frac * (-one_minus_cos(da) + u * (T::lit(3.0) + u * (T::lit(-3.0) + u)))
    };
    let c3 = T::lit(0.125) * b_frac * sq(T::lit(4.0) * alpha * beta / (pi * pi));
    let tan_b = sin_b / cos_b;
    let tan_ab2 = (sin_a + sin_b) / (cos_a + cos_b);
    let l1 = c1 + cos_phi * c2 * tan_b + (T::one() - cos_phi.abs()) * c3 * tan_ab2;
    T::FRAC_1_PI() * l1.max(T::zero())
}

/// Twin of `fd_oren_nayar_l2` (Oren & Nayar 1994 eq. 39, stable form).
pub fn fd_oren_nayar_l2<T: Real>(
    n_dot_l: T,
    sin_l: T,
    n_dot_v: T,
    sin_v: T,
    cos_phi: T,
    sigma: T,
) -> T {
    let s2 = sigma * sigma;
    let (_, _, cos_b, sin_b) = wider(n_dot_l, sin_l, n_dot_v, sin_v);
    let u = T::lit(2.0) * atan2_(cos_b, sin_b) / T::PI();
    T::FRAC_1_PI() * T::lit(0.17) * s2 / (s2 + T::lit(0.13))
        * ((T::one() - cos_phi) + cos_phi * u * (T::lit(2.0) - u))
}

/// Twin of `fd_oren_nayar_fast` (the seed's sample b).
pub fn fd_oren_nayar_fast<T: Real>(s: T, n_dot_l: T, n_dot_v: T, sigma: T) -> T {
    T::FRAC_1_PI() * oren_nayar_fast_factor(s, n_dot_l, n_dot_v, sigma)
}

/// Twin of `oren_nayar_fast_one_minus_fd`: sample b's weight 1 - n·l (A + B s/t), stably.
pub fn oren_nayar_fast_one_minus_fd<T: Real>(s: T, n_dot_l: T, n_dot_v: T, sigma: T) -> T {
    let s2 = sigma * sigma;
    let one_minus_a = T::lit(0.5) * s2 / (s2 + T::lit(0.33));
    let b = T::lit(0.45) * s2 / (s2 + T::lit(0.09));
    let t = if s >= T::zero() {
        n_dot_l.max(n_dot_v)
    } else {
        T::one()
    };
    (T::one() - n_dot_l) + n_dot_l * (one_minus_a - b * s / t)
}

/// Twin of `oren_nayar_fast_factor`: A + B s / t.
pub fn oren_nayar_fast_factor<T: Real>(s: T, n_dot_l: T, n_dot_v: T, sigma: T) -> T {
    let s2 = sigma * sigma;
    let a = T::one() - T::lit(0.5) * s2 / (s2 + T::lit(0.33));
    let b = T::lit(0.45) * s2 / (s2 + T::lit(0.09));
    let t = if s >= T::zero() {
        n_dot_l.max(n_dot_v)
    } else {
        T::one()
    };
    a + b * s / t
}

/// Twin of `fd_ashikhmin_shirley` (Ashikhmin & Shirley 2000 eq. 5 without ρ_d (1 − R_s)).
pub fn fd_ashikhmin_shirley<T: Real>(n_dot_l: T, n_dot_v: T) -> T {
    let h = T::lit(0.5);
    T::lit(28.0) / (T::lit(23.0) * T::PI())
        * pow5_complement(h * n_dot_l)
        * pow5_complement(h * n_dot_v)
}
