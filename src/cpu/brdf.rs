//! Twin of `shaders/brdf/brdf.glsl`: the dispatch layer and the composition. The shader picks terms
//! with `#if`; the twin with `match` on the same enums.

use super::diffuse::*;
use super::fresnel::*;
use super::geometry::Geom;
use super::lut::{LutView, lut_c, lut_c_avg};
use super::multiscatter::{f_ms_kulla_conty, ms_turquin_factor};
use super::ndf::*;
use super::phong::*;
use super::real::{Real, Rgb};
use super::visibility::*;
use crate::model::{
    Diffuse, Fresnel, Geometry, GpuParams, MultiScatter, Ndf, Output, Specular, VariantKey,
    Weighting,
};

/// Twin of GLSL `Params`, in T.
#[derive(Clone, Copy, Debug)]
pub struct Params<T> {
    /// ρ.
    pub albedo: Rgb<T>,
    /// F0.
    pub f0: Rgb<T>,
    /// Phong-family colour.
    pub specular: Rgb<T>,
    /// Conductor η.
    pub eta: Rgb<T>,
    /// Conductor κ.
    pub k: Rgb<T>,
    /// F90.
    pub f90: T,
    /// Metalness.
    pub metallic: T,
    /// Dielectric IOR.
    pub ior: T,
    /// Phong exponent (< 0: from α).
    pub exponent: T,
    /// GTR γ.
    pub gamma: T,
    /// Oren-Nayar L2 switch.
    pub oren_nayar_l2: T,
    /// Blinn-Phong normalisation mode.
    pub blinn_norm: T,
    /// The sampler of `Output::Pdf`.
    pub sampler_id: T,
    /// A, the map, cos and sin of the tangent rotation.
    pub aniso: [T; 4],
    /// α_x, α_y, 1 when given directly.
    pub alpha_xy: [T; 4],
}

impl<T: Real> Params<T> {
    /// From the f32 block the GPU reads, so both backends see identical inputs.
    pub fn from_gpu(p: &GpuParams) -> Self {
        let rgb = |v: [f32; 4]| Rgb::from_f32([v[0], v[1], v[2]]);
        Params {
            albedo: rgb(p.albedo),
            f0: rgb(p.f0),
            specular: rgb(p.specular),
            eta: rgb(p.eta),
            k: rgb(p.k),
            f90: T::from_f32(p.f90),
            metallic: T::from_f32(p.metallic),
            ior: T::from_f32(p.ior),
            exponent: T::from_f32(p.exponent),
            gamma: T::from_f32(p.gamma),
            oren_nayar_l2: T::from_f32(p.oren_nayar_l2),
            blinn_norm: T::from_f32(p.blinn_norm),
            sampler_id: T::from_f32(p.sampler_id),
            aniso: p.aniso.map(T::from_f32),
            alpha_xy: p.alpha_xy.map(T::from_f32),
        }
    }
}

/// Twin of GLSL `Rough`.
#[derive(Clone, Copy, Debug)]
pub struct Rough<T> {
    /// Perceptual roughness r.
    pub r: T,
    /// α.
    pub alpha: T,
    /// Gaussian D normalisation for this α.
    pub gauss_norm: T,
    /// The row's tangent frame (GLSL `aniso_frame`): cos, sin of φ_i − the tangent rotation.
    pub frame: [T; 2],
    /// The row's (α_x, α_y) (GLSL `aniso_a`).
    pub alphas: [T; 2],
}

impl<T: Real> Rough<T> {
    /// An isotropic row (the frame unused).
    pub fn iso(r: T, alpha: T, gauss_norm: T) -> Self {
        Rough {
            r,
            alpha,
            gauss_norm,
            frame: [T::one(), T::zero()],
            alphas: [alpha, alpha],
        }
    }
}

impl Rough<f64> {
    /// The isotropic f64 row of a roughness table's f32 row (`grid::rough_table`): r and α as the
    /// device sees them, the Gaussian's norm recomputed in f64.
    pub fn from_table_row(row: [f32; 4]) -> Self {
        let alpha = f64::from(row[1]);
        Rough::iso(f64::from(row[0]), alpha, super::ndf::gaussian_norm(alpha))
    }
}

/// Twin of `aniso_alphas`: (α_x, α_y) of a row from its α and the anisotropy parameters.
pub fn aniso_alphas<T: Real>(alpha: T, p: &Params<T>) -> [T; 2] {
    if p.alpha_xy[2] > T::lit(0.5) {
        return [p.alpha_xy[0], p.alpha_xy[1]];
    }
    let one = T::one();
    let a = p.aniso[0].abs();
    let mut xy = if p.aniso[1] < T::lit(0.5) {
        [alpha * (one + a), alpha * (one - a)]
    } else if p.aniso[1] < T::lit(1.5) {
        let aspect = (one - T::lit(0.9) * a).sqrt();
        [
            (alpha / aspect).max(T::lit(1e-3)),
            (alpha * aspect).max(T::lit(1e-3)),
        ]
    } else {
        let t = alpha * (T::lit(2.0) / (one + (one - a) * (one - a))).sqrt();
        [t, (one - a) * t]
    };
    xy = xy.map(|x| x.max(T::lit(1e-12)));
    if p.aniso[0] < T::zero() {
        xy.swap(0, 1);
    }
    xy
}

/// Twin of `aniso_row_lo`: the row's tangent frame from φ_i's (cos, sin) plus what their f32
/// rounding dropped, and (α_x, α_y).
pub fn aniso_row_lo<T: Real>(
    cos_phi_i: T,
    sin_phi_i: T,
    c_lo: T,
    s_lo: T,
    alpha: T,
    p: &Params<T>,
) -> ([T; 2], [T; 2]) {
    let (cr, sr) = (p.aniso[2], p.aniso[3]);
    let (c, s) = (cos_phi_i + c_lo, sin_phi_i + s_lo);
    ([c * cr + s * sr, s * cr - c * sr], aniso_alphas(alpha, p))
}

/// Twin of `aniso_row`: the row's tangent frame (cos, sin of ψ = φ_i − rotation) and (α_x, α_y).
pub fn aniso_row<T: Real>(cos_phi_i: T, sin_phi_i: T, alpha: T, p: &Params<T>) -> ([T; 2], [T; 2]) {
    aniso_row_lo(cos_phi_i, sin_phi_i, T::zero(), T::zero(), alpha, p)
}

/// Twin of `distribution`.
pub fn distribution<T: Real>(k: &VariantKey, g: &Geom<T>, re: &Rough<T>, p: &Params<T>) -> T {
    if k.aniso {
        let [ax, ay] = re.alphas;
        let [hx, hy] = turned_half(g, re);
        return if k.ndf == Ndf::Beckmann {
            crate::cpu::ndf::d_beckmann_aniso(hx, hy, g.n_dot_h, ax, ay)
        } else {
            d_ggx_aniso(hx, hy, g.n_dot_h, ax, ay)
        };
    }
    match k.ndf {
        Ndf::Gaussian => d_gaussian(g.n_dot_h, g.n_cross_h2, re.alpha, re.gauss_norm),
        Ndf::Beckmann => d_beckmann(g.n_dot_h, g.n_cross_h2, re.alpha),
        Ndf::Berry => d_berry(g.n_dot_h, g.n_cross_h2, re.alpha),
        Ndf::Ggx => d_ggx(g.n_dot_h, g.n_cross_h2, re.alpha),
        Ndf::Gtr => d_gtr(g.n_dot_h, g.n_cross_h2, re.alpha, p.gamma),
    }
}

/// Twin of `mu_lambda`.
pub fn mu_lambda<T: Real>(k: &VariantKey, mu: T, alpha: T) -> T {
    match k.ndf {
        Ndf::Beckmann | Ndf::Gaussian => mu_lambda_beckmann(mu, alpha),
        _ => mu_lambda_ggx(mu, alpha),
    }
}

/// Twin of `visibility`.
pub fn visibility<T: Real>(k: &VariantKey, g: &Geom<T>, re: &Rough<T>) -> T {
    let (nl, nv) = (g.n_dot_l, g.n_dot_v);
    if k.aniso {
        let [c, s] = re.frame;
        let [ax, ay] = re.alphas;
        let (cv, sv) = (c * g.cos_phi - s * g.sin_phi, s * g.cos_phi + c * g.sin_phi);
        let lam = |mu: T, a: T| {
            if k.ndf == Ndf::Beckmann {
                mu_lambda_beckmann(mu, a)
            } else {
                mu_lambda_ggx(mu, a)
            }
        };
        let ml = lam(nl, alpha_projected(c, s, ax, ay));
        let mv = lam(nv, alpha_projected(cv, sv, ax, ay));
        return if k.geometry == Geometry::SmithSeparable {
            v_smith_separable(nl, nv, ml, mv)
        } else {
            v_smith_correlated(nl, nv, ml, mv)
        };
    }
    match k.geometry {
        Geometry::CookTorrance => v_cook_torrance(nl, nv, g.n_dot_h, g.l_dot_h),
        Geometry::SmithSeparable => v_smith_separable(
            nl,
            nv,
            mu_lambda(k, nl, re.alpha),
            mu_lambda(k, nv, re.alpha),
        ),
        Geometry::Schlick => v_schlick(nl, nv, T::lit(0.5) * re.alpha),
        Geometry::SchlickUe4 => {
            let r1 = re.r + T::one();
            v_schlick(nl, nv, r1 * r1 / T::lit(8.0))
        }
        Geometry::SmithCorrelated => v_smith_correlated(
            nl,
            nv,
            mu_lambda(k, nl, re.alpha),
            mu_lambda(k, nv, re.alpha),
        ),
        Geometry::SmithCorrelatedFast => v_smith_ggx_correlated_fast(nl, nv, re.alpha),
    }
}

/// Twin of `fresnel`.
pub fn fresnel<T: Real>(k: &VariantKey, g: &Geom<T>, p: &Params<T>) -> Rgb<T> {
    match k.fresnel {
        Fresnel::Schlick => f_schlick(p.f0, p.f90, g.l_dot_h),
        Fresnel::Dielectric => Rgb::splat(f_dielectric(g.l_dot_h, p.ior)),
        Fresnel::Conductor => f_conductor(g.l_dot_h, p.eta, p.k),
        Fresnel::None => Rgb::splat(T::one()),
    }
}

/// Twin of `one_minus_fresnel`.
pub fn one_minus_fresnel<T: Real>(k: &VariantKey, g: &Geom<T>, p: &Params<T>, f: Rgb<T>) -> Rgb<T> {
    match k.fresnel {
        Fresnel::Schlick => one_minus_f_schlick(p.f0, p.f90, g.l_dot_h),
        _ => f.map(|x| (T::one() - x).max(T::zero())),
    }
}

/// Twin of `diffuse_lobe`.
pub fn diffuse_lobe<T: Real>(k: &VariantKey, g: &Geom<T>, re: &Rough<T>) -> T {
    match k.diffuse {
        Diffuse::Lambert => fd_lambert(),
        Diffuse::OrenNayar => {
            fd_oren_nayar(g.n_dot_l, g.sin_l, g.n_dot_v, g.sin_v, g.cos_phi, re.r)
        }
        Diffuse::OrenNayarFast => fd_oren_nayar_fast(g.s_on, g.n_dot_l, g.n_dot_v, re.r),
        Diffuse::Burley => fd_burley(g.n_dot_l, g.n_dot_v, g.l_dot_h, re.r),
        Diffuse::Frostbite => fd_frostbite(g.n_dot_l, g.n_dot_v, g.l_dot_h, re.r),
        Diffuse::AshikhminShirley => fd_ashikhmin_shirley(g.n_dot_l, g.n_dot_v),
        Diffuse::None => T::zero(),
    }
}

/// Twin of `diffuse`.
pub fn diffuse<T: Real>(
    k: &VariantKey,
    g: &Geom<T>,
    re: &Rough<T>,
    p: &Params<T>,
    lobe: T,
) -> Rgb<T> {
    let rho = p.albedo;
    let mut d = rho * lobe;
    if k.diffuse == Diffuse::AshikhminShirley {
        d = d * Rgb(p.specular.0.map(|s| T::one() - s));
    }
    if k.diffuse == Diffuse::OrenNayar && p.oren_nayar_l2 > T::lit(0.5) {
        let l2 = fd_oren_nayar_l2(g.n_dot_l, g.sin_l, g.n_dot_v, g.sin_v, g.cos_phi, re.r);
        d = d + rho * rho * l2;
    }
    d
}

/// Twin of `phong_exponent`.
pub fn phong_exponent<T: Real>(k: &VariantKey, re: &Rough<T>, p: &Params<T>) -> T {
    if p.exponent >= T::zero() {
        return p.exponent;
    }
    match k.specular {
        Specular::Phong | Specular::PhongNormalized => phong_exponent_from_alpha(re.alpha),
        _ => blinn_exponent_from_alpha(re.alpha),
    }
}

/// Twin of `ward_lobe`.
pub fn ward_lobe<T: Real>(k: &VariantKey, g: &Geom<T>, re: &Rough<T>) -> T {
    let ([ax, ay], t2) = if k.aniso {
        let [hx, hy] = turned_half(g, re);
        let [ax, ay] = re.alphas;
        (re.alphas, (hx / ax) * (hx / ax) + (hy / ay) * (hy / ay))
    } else {
        ([re.alpha; 2], g.n_cross_h2 / (re.alpha * re.alpha))
    };
    if k.specular == Specular::WardBounded {
        super::ward::fs_ward_bounded(g.n_dot_h, g.l_dot_h, t2, ax, ay)
    } else {
        super::ward::fs_ward(g.n_dot_l, g.n_dot_v, g.n_dot_h, t2, ax, ay)
    }
}

/// Twin of `ashikhmin_shirley_lobe`.
pub fn ashikhmin_shirley_lobe<T: Real>(
    k: &VariantKey,
    g: &Geom<T>,
    re: &Rough<T>,
    p: &Params<T>,
) -> T {
    let (nu, nv, e_num) = if k.aniso {
        let [hx, hy] = turned_half(g, re);
        let nu = blinn_exponent_from_alpha(re.alphas[0]);
        let nv = blinn_exponent_from_alpha(re.alphas[1]);
        (nu, nv, nu * hx * hx + nv * hy * hy)
    } else {
        let n = phong_exponent(k, re, p);
        (n, n, n * g.n_cross_h2)
    };
    fs_ashikhmin_shirley(
        g.n_dot_l,
        g.n_dot_v,
        g.n_dot_h,
        g.l_dot_h,
        g.n_cross_h2,
        e_num,
        nu,
        nv,
    )
}

/// The pair-frame half vector turned into the row's tangent frame (GLSL `aniso_half`, exact here).
fn turned_half<T: Real>(g: &Geom<T>, re: &Rough<T>) -> [T; 2] {
    let [c, s] = re.frame;
    [c * g.h_x - s * g.h_y, s * g.h_x + c * g.h_y]
}

/// Twin of `specular`. `lut` is the albedo table of multiple-scattering variants.
pub fn specular<T: Real>(
    k: &VariantKey,
    g: &Geom<T>,
    re: &Rough<T>,
    p: &Params<T>,
    f: Rgb<T>,
    lut: Option<&LutView>,
) -> Rgb<T> {
    let n = || phong_exponent(k, re, p);
    match k.specular {
        Specular::Microfacet => {
            let fss = f * (distribution(k, g, re, p) * visibility(k, g, re));
            match (k.ms, lut) {
                (MultiScatter::KullaConty, Some(t)) => {
                    let fa = Rgb::from_f32(t.f_avg);
                    let c_o = lut_c(t, g.n_dot_v, re.alpha);
                    let c_i = lut_c(t, g.n_dot_l, re.alpha);
                    fss + f_ms_kulla_conty(c_o, c_i, lut_c_avg(t, re.alpha), fa)
                }
                (MultiScatter::Turquin, Some(t)) => {
                    fss * ms_turquin_factor(lut_c(t, g.n_dot_v, re.alpha), Rgb::from_f32(t.f0))
                }
                _ => fss,
            }
        }
        Specular::Phong => p.specular * fs_phong(g.r_dot_v, g.one_minus_r_dot_v, n()),
        Specular::PhongNormalized => {
            p.specular * fs_phong_normalized(g.r_dot_v, g.one_minus_r_dot_v, n())
        }
        Specular::BlinnPhong => p.specular * fs_blinn_phong(g.n_dot_h, g.one_minus_n_dot_h, n()),
        Specular::BlinnPhongNormalized => {
            p.specular
                * fs_blinn_phong_normalized(g.n_dot_h, g.one_minus_n_dot_h, n(), p.blinn_norm)
        }
        Specular::Ward | Specular::WardBounded => p.specular * ward_lobe(k, g, re),
        Specular::AshikhminShirley => {
            f_schlick(p.specular, T::one(), g.l_dot_h) * ashikhmin_shirley_lobe(k, g, re, p)
        }
        Specular::None => Rgb::splat(T::zero()),
    }
}

/// The diffuse lobe does not depend on roughness (GLSL `DIFFUSE_ROUGHNESS_FREE`).
fn diffuse_roughness_free(k: &VariantKey) -> bool {
    matches!(k.diffuse, Diffuse::Lambert | Diffuse::None)
}

/// Twin of `diffuse_lobe_free`.
pub fn diffuse_lobe_free<T: Real>(k: &VariantKey) -> T {
    match k.diffuse {
        Diffuse::Lambert => fd_lambert(),
        _ => T::zero(),
    }
}

/// Twin of the GLSL `DirTerms`: the roughness-free part of f_r for one direction pair.
#[derive(Clone, Copy, Debug)]
pub struct DirTerms<T> {
    /// The Fresnel factor.
    pub f: Rgb<T>,
    /// The diffuse weight (for a roughness-free lobe, times the lobe and the albedo).
    pub kd: Rgb<T>,
}

/// Twin of `dir_terms`.
pub fn dir_terms<T: Real>(k: &VariantKey, g: &Geom<T>, p: &Params<T>) -> DirTerms<T> {
    let one = T::one();
    let f = fresnel(k, g, p);
    let mut kd = match k.weighting {
        Weighting::Ue4 => one_minus_fresnel(k, g, p, f) * (one - p.metallic),
        Weighting::OneMinusFd => Rgb::splat(one),
        Weighting::Sum => Rgb::splat(one - p.metallic),
    };
    if diffuse_roughness_free(k) {
        kd = p.albedo * diffuse_lobe_free::<T>(k) * kd;
    }
    DirTerms { f, kd }
}

/// Twin of `eval_brdf_dir`: f_r(l, v) for one roughness given `t = dir_terms(…)`; 0 at or below
/// either horizon. `lut` is needed by multiple-scattering variants (without it they evaluate single
/// scattering).
pub fn eval_brdf_dir<T: Real>(
    k: &VariantKey,
    g: &Geom<T>,
    t: &DirTerms<T>,
    re: &Rough<T>,
    p: &Params<T>,
    lut: Option<&LutView>,
) -> Rgb<T> {
    if g.n_dot_l.min(g.n_dot_v) > T::zero() {
        eval_brdf_lit(k, g, t, re, p, lut)
    } else {
        Rgb::splat(T::zero())
    }
}

/// Twin of `pdf_sampler`: the density of ω_o given ω_i under `p.sampler`.
pub fn pdf_sampler<T: Real>(k: &VariantKey, g: &Geom<T>, re: &Rough<T>, p: &Params<T>) -> T {
    use super::sample::{
        bounded_vndf_k, pdf_beckmann_ndf, pdf_beckmann_ndf_aniso, pdf_beckmann_vndf, pdf_berry_ndf,
        pdf_blinn_phong, pdf_cosine, pdf_gaussian_ndf, pdf_ggx_bounded, pdf_ggx_ndf, pdf_ggx_vndf,
        pdf_ggx_vndf_aniso, pdf_gtr_ndf, pdf_phong,
    };
    let a = re.alpha;
    match (p.sampler_id + T::lit(0.5)).to_f64() as u32 {
        0 => pdf_cosine(g.n_dot_v),
        1 => pdf_ggx_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, a),
        2 => pdf_ggx_vndf(g.n_dot_l, g.n_dot_h, g.n_cross_h2, a),
        3 => pdf_beckmann_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, a),
        4 => pdf_ggx_bounded(g.n_dot_l, g.sin_l, g.n_dot_h, g.n_cross_h2, a, T::one()),
        5 => {
            let k = bounded_vndf_k(g.n_dot_l, g.sin_l, a);
            pdf_ggx_bounded(g.n_dot_l, g.sin_l, g.n_dot_h, g.n_cross_h2, a, k)
        }
        9 => pdf_phong(
            g.n_dot_v,
            g.r_dot_v,
            g.one_minus_r_dot_v,
            phong_exponent_from_alpha(a),
        ),
        10 => pdf_blinn_phong(
            g.n_dot_v,
            g.n_dot_h,
            g.one_minus_n_dot_h,
            g.l_dot_h,
            blinn_exponent_from_alpha(a),
        ),
        11 => pdf_berry_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, a),
        12 => pdf_gtr_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, a, p.gamma),
        14 => pdf_gaussian_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, a),
        id @ (7 | 8) => {
            let zero = T::zero();
            let (h, v, al) = if k.aniso {
                let [hx, hy] = turned_half(g, re);
                (
                    [hx, hy, g.n_dot_h],
                    [re.frame[0] * g.sin_l, re.frame[1] * g.sin_l, g.n_dot_l],
                    re.alphas,
                )
            } else {
                (
                    [g.n_cross_h2.sqrt(), zero, g.n_dot_h],
                    [g.sin_l, zero, g.n_dot_l],
                    [a, a],
                )
            };
            if id == 7 {
                pdf_ggx_vndf_aniso(v, h, al)
            } else {
                pdf_beckmann_ndf_aniso(g.n_dot_v, h, g.l_dot_h, al)
            }
        }
        _ => pdf_beckmann_vndf(g.n_dot_l, g.n_dot_h, g.n_cross_h2, a),
    }
}

/// Twin of `eval_brdf_lit`: [`eval_brdf_dir`] above both horizons.
pub fn eval_brdf_lit<T: Real>(
    k: &VariantKey,
    g: &Geom<T>,
    t: &DirTerms<T>,
    re: &Rough<T>,
    p: &Params<T>,
    lut: Option<&LutView>,
) -> Rgb<T> {
    let zero = T::zero();
    let four = T::lit(4.0);
    match k.output {
        Output::D => return Rgb::splat(distribution(k, g, re, p)),
        Output::G => return Rgb::splat(visibility(k, g, re) * four * g.n_dot_l * g.n_dot_v),
        Output::F => return t.f,
        Output::Diffuse => return diffuse(k, g, re, p, diffuse_lobe(k, g, re)),
        Output::Specular => return specular(k, g, re, p, t.f, lut),
        Output::Pdf => return Rgb::splat(pdf_sampler(k, g, re, p)),
        Output::Brdf => {}
    }
    let mut fs = specular(k, g, re, p, t.f, lut);
    let fd = if diffuse_roughness_free(k) {
        t.kd
    } else {
        diffuse(k, g, re, p, diffuse_lobe(k, g, re)) * t.kd
    };
    if k.weighting == Weighting::OneMinusFd {
        fs = fs * oren_nayar_fast_one_minus_fd(g.s_on, g.n_dot_l, g.n_dot_v, re.r).max(zero);
    }
    fd + fs
}

/// Twin of `eval_brdf`: f_r(l, v) for one roughness; 0 at or below either horizon.
pub fn eval_brdf<T: Real>(
    k: &VariantKey,
    g: &Geom<T>,
    re: &Rough<T>,
    p: &Params<T>,
    lut: Option<&LutView>,
) -> Rgb<T> {
    eval_brdf_dir(k, g, &dir_terms(k, g, p), re, p, lut)
}
