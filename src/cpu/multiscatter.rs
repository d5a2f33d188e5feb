//! Twin of `shaders/brdf/multiscatter.glsl`.

use super::real::{Real, Rgb};

/// Twin of `f_ms_kulla_conty` (Kulla & Conty 2017), from the complements c = 1 - E.
pub fn f_ms_kulla_conty<T: Real>(c_o: T, c_i: T, c_avg: T, f_avg: Rgb<T>) -> Rgb<T> {
    let one = T::one();
    if c_avg < T::lit(1e-6) {
        return Rgb::splat(T::zero());
    }
    let lobe = c_o.max(T::zero()) * c_i.max(T::zero()) / (T::PI() * c_avg);
    f_avg.map(|f| lobe * (f * f * (one - c_avg) / (one - f * c_avg)))
}

/// Twin of `ms_turquin_factor` (Turquin 2019), from c_o = 1 - E(μo).
pub fn ms_turquin_factor<T: Real>(c_o: T, f0: Rgb<T>) -> Rgb<T> {
    let one = T::one();
    f0.map(|f| one + f * c_o / (one - c_o).max(T::lit(1e-4)))
}
