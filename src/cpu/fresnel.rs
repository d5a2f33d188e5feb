//! Twin of `shaders/brdf/fresnel.glsl`.

use super::common::{pow5, pow5_complement};
use super::real::{Real, Rgb};

fn clamp01<T: Real>(u: T) -> T {
    u.max(T::zero()).min(T::one())
}

/// Twin of `f_schlick` (Schlick 1994 eq. 15 with F90).
pub fn f_schlick<T: Real>(f0: Rgb<T>, f90: T, u: T) -> Rgb<T> {
    let c = clamp01(u);
    let (wc, w) = (pow5_complement(c), pow5(T::one() - c));
    f0.map(|x| x * wc + f90 * w)
}

/// Twin of `one_minus_f_schlick` (1 - F without cancellation at grazing).
pub fn one_minus_f_schlick<T: Real>(f0: Rgb<T>, f90: T, u: T) -> Rgb<T> {
    let c = clamp01(u);
    let one = T::one();
    let (wc, w) = (pow5_complement(c), pow5(one - c));
    f0.map(|x| (one - x) * wc + (one - f90) * w)
}

/// Twin of `f_dielectric` (exact, Walter et al. 2007 eq. 22; the same cancellation-free form).
pub fn f_dielectric<T: Real>(u: T, eta: T) -> T {
    let c = clamp01(u);
    let one = T::one();
    let s2 = (one - c) * (one + c);
    let e21 = (eta - one) * (eta + one);
    let g2 = if eta * eta < T::lit(0.5) {
        eta * eta - s2
    } else {
        e21 + c * c
    };
    if g2 < T::zero() {
        return one;
    }
    let g = g2.sqrt();
    let gpc = g + c;
    if gpc == T::zero() {
        return T::zero();
    }
    let gmc = e21 / gpc;
    let a = gmc / gpc;
    let cg = c * g;
    let b = (cg - s2) / (cg + s2);
    T::lit(0.5) * a * a * (one + b * b)
}

/// Twin of `f_conductor` (exact complex-IOR Fresnel per channel).
pub fn f_conductor<T: Real>(u: T, eta: Rgb<T>, k: Rgb<T>) -> Rgb<T> {
    let c = clamp01(u);
    let c2 = c * c;
    let s2 = T::one() - c2;
    let zero = T::zero();
    eta.zip(k, |e, k| {
        let e2 = e * e;
        let k2 = k * k;
        let e21 = (e - T::one()) * (e + T::one());
        let t0 = e21 - k2 + c2;
        let a2pb2 = (t0 * t0 + T::lit(4.0) * e2 * k2).sqrt();
        let pos = a2pb2 + t0.abs();
        let other = if pos > zero {
            T::lit(2.0) * e2 * k2 / pos
        } else {
            zero
        };
        let (a2, b2) = if t0 >= zero {
            (T::lit(0.5) * pos, other)
        } else {
            (other, T::lit(0.5) * pos)
        };
        let a = a2.max(zero).sqrt();
        let b2 = b2.max(zero);
        let apc0 = a + c;
        let tiny = T::lit(1e-30);
        let amc = if apc0 < tiny {
            a - c
        } else {
            (b2 + e21 - k2) / apc0.max(tiny)
        };
        let apc = a + c;
        let rs = (amc * amc + b2) / (apc * apc + b2);
        let acm = a * c - s2;
        let acp = a * c + s2;
        let rp = rs * (acm * acm + b2 * c2) / (acp * acp + b2 * c2);
        T::lit(0.5) * (rs + rp)
    })
}
