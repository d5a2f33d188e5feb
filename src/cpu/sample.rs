//! Twin of `shaders/brdf/sample.glsl`: samplers (uniform u → direction) and their densities in
//! solid-angle measure of l given v. Directions are `[x, y, z]` in the local frame, z = normal.

use super::common::{atan2_, erfc_, expm1_over_x, log1p_, sq};
use super::ndf::{d_beckmann, d_beckmann_aniso, d_berry, d_ggx, d_gtr};
use super::phong::cos_pow;
use super::real::Real;
use super::visibility::{mu_lambda_beckmann, mu_lambda_ggx};

fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize<T: Real>(a: [T; 3]) -> [T; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Twin of `reflect_about`: l = 2 (v·h) h − v.
pub fn reflect_about<T: Real>(v: [T; 3], h: [T; 3]) -> [T; 3] {
    let k = T::lit(2.0) * dot(v, h);
    [k * h[0] - v[0], k * h[1] - v[1], k * h[2] - v[2]]
}

/// Twin of `sample_cosine` (Malley's method).
pub fn sample_cosine<T: Real>(u: [T; 2]) -> [T; 3] {
    let r = u[0].sqrt();
    let phi = T::lit(2.0) * T::PI() * u[1];
    [
        r * phi.cos(),
        r * phi.sin(),
        (T::one() - u[0]).max(T::zero()).sqrt(),
    ]
}

/// Twin of `pdf_cosine`.
pub fn pdf_cosine<T: Real>(n_dot_l: T) -> T {
    n_dot_l.max(T::zero()) * T::FRAC_1_PI()
}

/// The half vector of tan²θh = `t2` at azimuth 2π u.
fn from_tan2<T: Real>(t2: T, u: T) -> [T; 3] {
    let c = T::one() / (T::one() + t2).sqrt();
    at_azimuth(c, t2.sqrt() * c, u)
}

/// Twin of `sample_ggx_ndf` (Walter et al. 2007 eqs. 35-36).
pub fn sample_ggx_ndf<T: Real>(alpha: T, u: [T; 2]) -> [T; 3] {
    from_tan2(alpha * alpha * u[0] / (T::one() - u[0]), u[1])
}

/// Twin of `sample_beckmann_ndf` (Walter et al. 2007 eqs. 28-29).
pub fn sample_beckmann_ndf<T: Real>(alpha: T, u: [T; 2]) -> [T; 3] {
    from_tan2(-alpha * alpha * (T::one() - u[0]).ln(), u[1])
}

/// Twin of `pdf_reflected_ndf`: D cos θh / (4 v·h) given D(h) = `d`, 0 below the horizon or for h
/// facing away.
pub fn pdf_reflected_ndf<T: Real>(n_dot_l: T, d: T, n_dot_h: T, v_dot_h: T) -> T {
    if n_dot_l <= T::zero() || v_dot_h <= T::zero() {
        return T::zero();
    }
    d * n_dot_h / (T::lit(4.0) * v_dot_h)
}

/// Twin of `pdf_ggx_ndf`.
pub fn pdf_ggx_ndf<T: Real>(n_dot_l: T, n_dot_h: T, n_cross_h2: T, v_dot_h: T, alpha: T) -> T {
    pdf_reflected_ndf(n_dot_l, d_ggx(n_dot_h, n_cross_h2, alpha), n_dot_h, v_dot_h)
}

/// Twin of `pdf_beckmann_ndf`.
pub fn pdf_beckmann_ndf<T: Real>(n_dot_l: T, n_dot_h: T, n_cross_h2: T, v_dot_h: T, alpha: T) -> T {
    pdf_reflected_ndf(
        n_dot_l,
        d_beckmann(n_dot_h, n_cross_h2, alpha),
        n_dot_h,
        v_dot_h,
    )
}

/// Twin of `sample_ggx_vndf` (Heitz 2018, listing 1).
pub fn sample_ggx_vndf<T: Real>(v: [T; 3], alpha: T, u: [T; 2]) -> [T; 3] {
    sample_ggx_vndf_aniso(v, [alpha, alpha], u)
}

/// Twin of `sample_ggx_caps` (Dupuy & Benyoub 2023, listing 3).
pub fn sample_ggx_caps<T: Real>(v: [T; 3], alpha: T, u: [T; 2]) -> [T; 3] {
    sample_ggx_bounded(v, alpha, T::one(), u)
}

/// Twin of `bounded_vndf_k` (Eto & Tokuyoshi 2023, listing 1).
pub fn bounded_vndf_k<T: Real>(n_dot_v: T, v_xy_len: T, alpha: T) -> T {
    let one = T::one();
    let a = alpha.max(T::zero()).min(one);
    let s = one + v_xy_len;
    let (a2, s2) = (a * a, s * s);
    (one - a2) * s2 / (s2 + a2 * n_dot_v * n_dot_v)
}

/// Twin of `sample_ggx_bounded`.
pub fn sample_ggx_bounded<T: Real>(v: [T; 3], alpha: T, k: T, u: [T; 2]) -> [T; 3] {
    let (zero, one) = (T::zero(), T::one());
    let vs = normalize([alpha * v[0], alpha * v[1], v[2]]);
    let phi = T::lit(2.0) * T::PI() * u[0];
    let b = if v[2] > zero { k * vs[2] } else { vs[2] };
    let z = (one - u[1]) * (one + b) - b;
    let st = (one - z * z).max(zero).min(one).sqrt();
    let hs = [st * phi.cos() + vs[0], st * phi.sin() + vs[1], z + vs[2]];
    normalize([alpha * hs[0], alpha * hs[1], hs[2].max(zero)])
}

/// Twin of `pdf_ggx_bounded` (Eto & Tokuyoshi 2023, listing 2).
pub fn pdf_ggx_bounded<T: Real>(
    n_dot_v: T,
    v_xy_len: T,
    n_dot_h: T,
    n_cross_h2: T,
    alpha: T,
    k: T,
) -> T {
    let d = d_ggx(n_dot_h, n_cross_h2, alpha);
    let t = (alpha * alpha * v_xy_len * v_xy_len + n_dot_v * n_dot_v).sqrt();
    d / (T::lit(2.0) * (k * n_dot_v + t))
}

/// Twin of `pdf_ggx_vndf`: G1(v) D(h) / (4 n·v).
pub fn pdf_ggx_vndf<T: Real>(n_dot_v: T, n_dot_h: T, n_cross_h2: T, alpha: T) -> T {
    let d = d_ggx(n_dot_h, n_cross_h2, alpha);
    let g1 = n_dot_v / (n_dot_v + mu_lambda_ggx(n_dot_v, alpha));
    g1 * d / (T::lit(4.0) * n_dot_v)
}

/// Twin of `GgxVndf`: what [`sample_ggx_vndf_aniso`] needs of ω_i and (α_x, α_y) alone.
#[derive(Clone, Copy, Debug)]
pub struct GgxVndf<T> {
    /// The stretched view (unit).
    pub vh: [T; 3],
    /// The frame about it: `t1` ⊥ `vh` in the tangent plane, `t2` = `vh` × `t1`.
    pub t1: [T; 3],
    /// See `t1`.
    pub t2: [T; 3],
    /// (α_x, α_y).
    pub a: [T; 2],
    /// (1 + vh.z) / 2, the share of the projected disc the view sees.
    pub s: T,
}

/// Twin of `ggx_vndf_setup`.
pub fn ggx_vndf_setup<T: Real>(v: [T; 3], a: [T; 2]) -> GgxVndf<T> {
    let (zero, one) = (T::zero(), T::one());
    let vh = normalize([a[0] * v[0], a[1] * v[1], v[2]]);
    let lensq = vh[0] * vh[0] + vh[1] * vh[1];
    let t1 = if lensq > zero {
        let k = one / lensq.sqrt();
        [-vh[1] * k, vh[0] * k, zero]
    } else {
        [one, zero, zero]
    };
    let t2 = [
        vh[1] * t1[2] - vh[2] * t1[1],
        vh[2] * t1[0] - vh[0] * t1[2],
        vh[0] * t1[1] - vh[1] * t1[0],
    ];
    GgxVndf {
        vh,
        t1,
        t2,
        a,
        s: T::lit(0.5) * (one + vh[2]),
    }
}

/// Twin of `sample_ggx_vndf_setup`: a visible normal for a prepared view, unstretched.
pub fn sample_ggx_vndf_setup<T: Real>(g: GgxVndf<T>, u: [T; 2]) -> [T; 3] {
    let (zero, one) = (T::zero(), T::one());
    let r = u[0].sqrt();
    let phi = T::lit(2.0) * T::PI() * u[1];
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    p2 = (one - g.s) * (one - p1 * p1).max(zero).sqrt() + g.s * p2;
    let p3 = (one - p1 * p1 - p2 * p2).max(zero).sqrt();
    let nh: [T; 3] = std::array::from_fn(|i| p1 * g.t1[i] + p2 * g.t2[i] + p3 * g.vh[i]);
    normalize([g.a[0] * nh[0], g.a[1] * nh[1], nh[2].max(zero)])
}

/// Twin of `sample_ggx_vndf_aniso` (Heitz 2018 listing 1, α_x ≠ α_y; tangent frame).
pub fn sample_ggx_vndf_aniso<T: Real>(v: [T; 3], a: [T; 2], u: [T; 2]) -> [T; 3] {
    sample_ggx_vndf_setup(ggx_vndf_setup(v, a), u)
}

/// Twin of `pdf_ggx_vndf_aniso`: G1(v) D(h) / (4 n·v) with α_x, α_y (tangent frame, h unit).
pub fn pdf_ggx_vndf_aniso<T: Real>(v: [T; 3], h: [T; 3], a: [T; 2]) -> T {
    let d = crate::cpu::ndf::d_ggx_aniso(h[0], h[1], h[2], a[0], a[1]);
    let sv = (v[0] * v[0] + v[1] * v[1]).sqrt();
    let (c, s) = if sv > T::zero() {
        (v[0] / sv, v[1] / sv)
    } else {
        (T::one(), T::zero())
    };
    let ap = crate::cpu::visibility::alpha_projected(c, s, a[0], a[1]);
    let g1 = v[2] / (v[2] + mu_lambda_ggx(v[2], ap));
    g1 * d / (T::lit(4.0) * v[2])
}

/// Twin of `pdf_beckmann_vndf`.
pub fn pdf_beckmann_vndf<T: Real>(n_dot_v: T, n_dot_h: T, n_cross_h2: T, alpha: T) -> T {
    let d = d_beckmann(n_dot_h, n_cross_h2, alpha);
    let g1 = n_dot_v / (n_dot_v + mu_lambda_beckmann(n_dot_v, alpha));
    g1 * d / (T::lit(4.0) * n_dot_v)
}

/// Twin of `erfinv_` (Giles 2010, single-precision coefficients, as the GPU evaluates them).
pub fn erfinv_<T: Real>(x: T) -> T {
    let one = T::one();
    let mut w = -((one - x) * (one + x)).max(T::lit(1e-30)).ln();
    let horner = |w: T, c: &[f64]| c.iter().fold(T::zero(), |p, &k| T::lit(k) + p * w);
    let p = if w < T::lit(5.0) {
        w = w - T::lit(2.5);
        horner(
            w,
            &[
                2.81022636e-08,
                3.43273939e-07,
                -3.5233877e-06,
                -4.39150654e-06,
                0.00021858087,
                -0.00125372503,
                -0.00417768164,
                0.246640727,
                1.50140941,
            ],
        )
    } else {
        w = w.sqrt() - T::lit(3.0);
        horner(
            w,
            &[
                -0.000200214257,
                0.000100950558,
                0.00134934322,
                -0.00367342844,
                0.00573950773,
                -0.0076224613,
                0.00943887047,
                1.00167406,
                2.83297682,
            ],
        )
    };
    p * x
}

/// Twin of `erf_`.
pub fn erf_<T: Real>(x: T) -> T {
    if x >= T::zero() {
        T::one() - erfc_(x)
    } else {
        erfc_(-x) - T::one()
    }
}

/// Twin of `BeckmannView`: what [`beckmann_sample11`] needs of the view alone.
#[derive(Clone, Copy, Debug)]
pub struct BeckmannView<T> {
    /// cos θ of the view.
    pub cos_t: T,
    /// tan θ.
    pub tan_t: T,
    /// erf(cot θ): the largest visible slope's CDF bound.
    pub c: T,
    /// The first guess's exponent (a cubic in θ).
    pub fit: T,
    /// The visible slopes' CDF normalisation.
    pub norm: T,
}

/// Twin of `beckmann_view`.
pub fn beckmann_view<T: Real>(cos_t: T) -> BeckmannView<T> {
    let one = T::one();
    let sin_t = (one - cos_t * cos_t).max(T::zero()).sqrt();
    let tan_t = sin_t / cos_t;
    let cot_t = one / tan_t;
    let c = erf_(cot_t);
    let theta = atan2_(sin_t, cos_t);
    let fit = one + theta * (T::lit(-0.876) + theta * (T::lit(0.4265) - T::lit(0.0594) * theta));
    let norm = one / (one + c + tan_t * (-cot_t * cot_t).exp() / T::PI().sqrt());
    BeckmannView {
        cos_t,
        tan_t,
        c,
        fit,
        norm,
    }
}

/// Twin of `beckmann_sample11_view` (Heitz & d'Eon 2014; pbrt-v3's inversion).
pub fn beckmann_sample11_view<T: Real>(w: BeckmannView<T>, u: [T; 2]) -> [T; 2] {
    let (zero, one, two) = (T::zero(), T::one(), T::lit(2.0));
    let sqrt_pi = T::PI().sqrt();
    if w.cos_t >= one {
        let r = (-(one - u[0]).max(T::lit(1e-30)).ln()).sqrt();
        let phi = two * T::PI() * u[1];
        return [r * phi.cos(), r * phi.sin()];
    }
    let (tan_t, norm) = (w.tan_t, w.norm);
    let mut c = w.c;
    let mut a = -one;
    let sx = u[0].max(T::lit(2.98023224e-8));
    let mut b = c - (one + c) * (one - sx).powf(w.fit);
    for _ in 0..9 {
        if !(b >= a && b <= c) {
            b = T::lit(0.5) * (a + c);
        }
        let ie = erfinv_(b);
        let value = norm * (one + b + tan_t * (-ie * ie).exp() / sqrt_pi) - sx;
        let deriv = norm * (one - ie * tan_t);
        if value.abs() < T::lit(1e-7) {
            break;
        }
        if value > zero {
            c = b;
        } else {
            a = b;
        }
        b = b - value / deriv;
    }
    let mut x = erfinv_(b.max(T::lit(-1.0 + 1.2e-7)).min(c));
    if sx < T::lit(1e-3) {
        for _ in 0..4 {
            let e = (-x * x).exp();
            let cdf = norm * (erfc_(-x) + tan_t * e / sqrt_pi);
            let dcdf = norm * two / sqrt_pi * e * (one - x * tan_t);
            x = x - (cdf / sx).ln() * cdf / dcdf;
        }
    }
    [x, erfinv_(two * u[1].max(T::lit(2.98023224e-8)) - one)]
}

/// Twin of `beckmann_sample11`.
pub fn beckmann_sample11<T: Real>(cos_t: T, u: [T; 2]) -> [T; 2] {
    beckmann_sample11_view(beckmann_view(cos_t), u)
}

/// Twin of `BeckmannVndf`: what [`sample_beckmann_vndf`] needs of ω_i and α alone.
#[derive(Clone, Copy, Debug)]
pub struct BeckmannVndf<T> {
    /// The stretched view's slope sampler.
    pub w: BeckmannView<T>,
    /// cos and sin of the stretched view's azimuth.
    pub cp: T,
    /// See `cp`.
    pub sp: T,
    /// α.
    pub alpha: T,
}

/// Twin of `beckmann_vndf_setup`.
pub fn beckmann_vndf_setup<T: Real>(v: [T; 3], alpha: T) -> BeckmannVndf<T> {
    let (zero, one) = (T::zero(), T::one());
    let vs = normalize([alpha * v[0], alpha * v[1], v[2]]);
    let sl = (vs[0] * vs[0] + vs[1] * vs[1]).sqrt();
    let (cp, sp) = if sl > zero {
        (vs[0] / sl, vs[1] / sl)
    } else {
        (one, zero)
    };
    BeckmannVndf {
        w: beckmann_view(vs[2]),
        cp,
        sp,
        alpha,
    }
}

/// Twin of `sample_beckmann_vndf_setup` (sample the unit slopes, rotate, unstretch).
pub fn sample_beckmann_vndf_setup<T: Real>(b: BeckmannVndf<T>, u: [T; 2]) -> [T; 3] {
    let s = beckmann_sample11_view(b.w, u);
    let r = [
        (b.cp * s[0] - b.sp * s[1]) * b.alpha,
        (b.sp * s[0] + b.cp * s[1]) * b.alpha,
    ];
    normalize([-r[0], -r[1], T::one()])
}

/// Twin of `sample_beckmann_vndf` (stretch, sample the unit slopes, rotate, unstretch).
pub fn sample_beckmann_vndf<T: Real>(v: [T; 3], alpha: T, u: [T; 2]) -> [T; 3] {
    sample_beckmann_vndf_setup(beckmann_vndf_setup(v, alpha), u)
}

/// Twin of `sample_beckmann_ndf_aniso` (Walter 2005; the sampler of Ward's lobe).
pub fn sample_beckmann_ndf_aniso<T: Real>(a: [T; 2], u: [T; 2]) -> [T; 3] {
    let r = (-log1p_(-u[0])).sqrt();
    let phi = T::lit(2.0) * T::PI() * u[1];
    normalize([-r * a[0] * phi.cos(), -r * a[1] * phi.sin(), T::one()])
}

/// Twin of `pdf_beckmann_ndf_aniso`: D(h) cos θh / (4 v·h), h in the tangent frame.
pub fn pdf_beckmann_ndf_aniso<T: Real>(n_dot_l: T, h: [T; 3], v_dot_h: T, a: [T; 2]) -> T {
    let d = d_beckmann_aniso(h[0], h[1], h[2], a[0], a[1]);
    pdf_reflected_ndf(n_dot_l, d, h[2], v_dot_h)
}

/// Twin of `around`: the direction at cosine `c` (sine `sn`) from `w`, azimuth `phi` about it.
pub fn around<T: Real>(w: [T; 3], c: T, sn: T, phi: T) -> [T; 3] {
    let one = T::one();
    let sgn = if w[2] >= T::zero() { one } else { -one };
    let a = -one / (sgn + w[2]);
    let b = w[0] * w[1] * a;
    let t = [one + sgn * w[0] * w[0] * a, sgn * b, -sgn * w[0]];
    let bt = [b, sgn + w[1] * w[1] * a, -w[1]];
    let (x, y) = (sn * phi.cos(), sn * phi.sin());
    [
        x * t[0] + y * bt[0] + c * w[0],
        x * t[1] + y * bt[1] + c * w[1],
        x * t[2] + y * bt[2] + c * w[2],
    ]
}

/// The cosine and sine of (1 − u)^(1/k) as `sample_phong` forms them.
fn power_cosine<T: Real>(u: T, k: T) -> (T, T) {
    let lc = log1p_(-u) / k;
    let s2 = -T::lit(2.0) * lc * expm1_over_x(T::lit(2.0) * lc);
    (lc.exp(), s2.max(T::zero()).sqrt())
}

/// Twin of `sample_phong` (Lafortune & Willems 1994 §4).
pub fn sample_phong<T: Real>(v: [T; 3], n: T, u: [T; 2]) -> [T; 3] {
    let (c, sn) = power_cosine(u[0], n + T::one());
    around([-v[0], -v[1], v[2]], c, sn, T::lit(2.0) * T::PI() * u[1])
}

/// Twin of `pdf_phong`: (n+1)/(2π) (r·l)^n above the horizon.
pub fn pdf_phong<T: Real>(n_dot_l: T, r_dot_l: T, one_minus_r_dot_l: T, n: T) -> T {
    if n_dot_l <= T::zero() || r_dot_l <= T::zero() {
        return T::zero();
    }
    (n + T::one()) / (T::lit(2.0) * T::PI()) * cos_pow(r_dot_l, one_minus_r_dot_l, n)
}

/// Twin of `sample_blinn_phong`.
pub fn sample_blinn_phong<T: Real>(n: T, u: [T; 2]) -> [T; 3] {
    let (c, sn) = power_cosine(u[0], n + T::lit(2.0));
    at_azimuth(c, sn, u[1])
}

/// The unit vector at cosine `c` (sine `sn`) from the normal, azimuth 2π `u`.
fn at_azimuth<T: Real>(c: T, sn: T, u: T) -> [T; 3] {
    let phi = T::lit(2.0) * T::PI() * u;
    [sn * phi.cos(), sn * phi.sin(), c]
}

/// Twin of `pdf_blinn_phong`: (n+2)/(2π) cos^(n+1) θh / (4 v·h).
pub fn pdf_blinn_phong<T: Real>(
    n_dot_l: T,
    n_dot_h: T,
    one_minus_n_dot_h: T,
    v_dot_h: T,
    n: T,
) -> T {
    if n_dot_l <= T::zero() || v_dot_h <= T::zero() {
        return T::zero();
    }
    (n + T::lit(2.0)) / (T::lit(2.0) * T::PI()) * cos_pow(n_dot_h, one_minus_n_dot_h, n + T::one())
        / (T::lit(4.0) * v_dot_h)
}

/// Twin of `sample_gtr_ndf` (Burley 2012 appendix B.2, by logarithms).
pub fn sample_gtr_ndf<T: Real>(alpha: T, gamma: T, u: [T; 2]) -> [T; 3] {
    let (zero, one) = (T::zero(), T::one());
    let l = T::lit(2.0) * alpha.ln();
    let q = one - gamma;
    let (c2, s2) = if l == zero {
        (one - u[0], u[0])
    } else {
        let (ln_s, ln_r) = if q == zero {
            ((one - u[0]) * l, -u[0] * l)
        } else {
            let ln_r = log1p_(-u[0] * q * l * expm1_over_x(-q * l)) / q;
            let ln_s = if q * l > zero {
                l + ln_r
            } else {
                log1p_((one - u[0]) * q * l * expm1_over_x(q * l)) / q
            };
            (ln_s, ln_r)
        };
        let em = l * expm1_over_x(l);
        (
            ln_s * expm1_over_x(ln_s) / em,
            -alpha * alpha * (ln_r * expm1_over_x(ln_r)) / em,
        )
    };
    at_azimuth(c2.max(zero).sqrt(), s2.max(zero).sqrt(), u[1])
}

/// Twin of `pdf_gtr_ndf`: D_GTR cos θh / (4 v·h).
pub fn pdf_gtr_ndf<T: Real>(
    n_dot_l: T,
    n_dot_h: T,
    n_cross_h2: T,
    v_dot_h: T,
    alpha: T,
    gamma: T,
) -> T {
    let d = d_gtr(n_dot_h, n_cross_h2, alpha, gamma);
    pdf_reflected_ndf(n_dot_l, d, n_dot_h, v_dot_h)
}

/// Twin of `pdf_berry_ndf`.
pub fn pdf_berry_ndf<T: Real>(n_dot_l: T, n_dot_h: T, n_cross_h2: T, v_dot_h: T, alpha: T) -> T {
    pdf_reflected_ndf(
        n_dot_l,
        d_berry(n_dot_h, n_cross_h2, alpha),
        n_dot_h,
        v_dot_h,
    )
}

/// Twin of `sample_gaussian_ndf`: θh = α sqrt(−ln(1 − u Z)) from the Gaussian of the angle with
/// the small-angle measure, Z = 1 − exp(−(π/2α)²).
pub fn sample_gaussian_ndf<T: Real>(alpha: T, u: [T; 2]) -> [T; 3] {
    let half_pi = T::lit(0.5) * T::PI();
    let z = T::one() - (-sq(half_pi / alpha)).exp();
    let th = (alpha * (-log1p_(-u[0] * z)).sqrt()).min(half_pi);
    at_azimuth(th.cos(), th.sin(), u[1])
}

/// Twin of `pdf_gaussian_ndf`: θh exp(−θh²/α²) / (π α² Z sin θh) / (4 v·h).
pub fn pdf_gaussian_ndf<T: Real>(n_dot_l: T, n_dot_h: T, n_cross_h2: T, v_dot_h: T, alpha: T) -> T {
    let zero = T::zero();
    if n_dot_l <= zero || v_dot_h <= zero || n_dot_h <= zero {
        return zero;
    }
    let s = n_cross_h2.sqrt();
    let th = atan2_(s, n_dot_h);
    let ratio = if s > zero { th / s } else { T::one() };
    let z = T::one() - (-sq(T::lit(0.5) * T::PI() / alpha)).exp();
    ratio * (-sq(th / alpha)).exp() / (T::PI() * alpha * alpha * z) / (T::lit(4.0) * v_dot_h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samplers_give_unit_directions_on_their_side() {
        let v = [0.6f64, 0.0, 0.8];
        for k in 0..64 {
            let u = [(k as f64 + 0.5) / 64.0, (k * 37 % 64) as f64 / 64.0];
            for d in [
                sample_cosine(u),
                sample_ggx_ndf(0.3, u),
                sample_beckmann_ndf(0.3, u),
                sample_ggx_vndf(v, 0.3, u),
                sample_ggx_caps(v, 0.3, u),
                sample_beckmann_vndf(v, 0.3, u),
                sample_ggx_bounded(v, 0.3, bounded_vndf_k(0.8, 0.6, 0.3), u),
            ] {
                assert!((dot(d, d) - 1.0).abs() < 1e-12 && d[2] >= 0.0, "{d:?}");
            }
        }
        assert_eq!(reflect_about(v, [0.0, 0.0, 1.0]), [-0.6, 0.0, 0.8]);
    }

    #[test]
    fn bounded_vndf_at_k_1_is_the_vndf() {
        // Eto & Tokuyoshi's density with k = 1 against Heitz's G1 D / (4 n·v), over geometries.
        for &alpha in &[1e-3f64, 0.05, 0.3, 1.0] {
            for &tv in &[0.01f64, 0.5, 1.0, 1.4, 1.55] {
                let (nv, sv) = (tv.cos(), tv.sin());
                for k in 0..50 {
                    let th = 1.4 * k as f64 / 49.0;
                    let (nh, x2) = (th.cos(), th.sin() * th.sin());
                    let a = pdf_ggx_bounded(nv, sv, nh, x2, alpha, 1.0);
                    let b = pdf_ggx_vndf(nv, nh, x2, alpha);
                    assert!(
                        (a - b).abs() <= 1e-6 * b.abs(),
                        "{alpha} {tv} {th}: {a} vs {b}"
                    );
                }
            }
        }
        assert!(bounded_vndf_k(0.5, 0.75f64.sqrt(), 1.0) == 0.0);
        assert!(bounded_vndf_k(1.0, 0.0, 0.0) == 1.0);
    }

    #[test]
    fn the_gtr_inversion_is_continuous_and_exact_at_its_limits() {
        // cos² + sin² = 1 without forming 1 − cos², across γ (including Berry's and GGX's) and α.
        for &g in &[0.5f64, 1.0, 1.5, 2.0, 10.0, 50.0] {
            for &a in &[1e-6f64, 0.05, 0.5, 0.999, 1.0] {
                for &u in &[1e-9f64, 0.1, 0.5, 0.9, 1.0 - 1e-9] {
                    let h = sample_gtr_ndf(a, g, [u, 0.3]);
                    assert!((dot(h, h) - 1.0).abs() < 1e-12, "γ {g} α {a} u {u}: {h:?}");
                }
            }
        }
        // γ = 2 is GGX's inversion, tan²θh = α² u/(1 − u).
        for &u in &[0.01f64, 0.3, 0.7, 0.99] {
            let (a, b) = (
                sample_gtr_ndf(0.3, 2.0, [u, 0.2]),
                sample_ggx_ndf(0.3, [u, 0.2]),
            );
            assert!((a[2] - b[2]).abs() < 1e-12, "{a:?} vs {b:?}");
        }
        // Continuous through γ = 1 and α = 1 (where cos²θh = 1 − u).
        let at = |a: f64, g: f64| sample_gtr_ndf(a, g, [0.4, 0.0])[2];
        assert!((at(0.2, 1.0 + 1e-9) - at(0.2, 1.0)).abs() < 1e-8);
        assert!((at(0.2, 1.0 - 1e-9) - at(0.2, 1.0)).abs() < 1e-8);
        assert!((at(1.0 - 1e-12, 3.0) - 0.6f64.sqrt()).abs() < 1e-9);
        assert!((at(1.0, 3.0) - 0.6f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn the_beckmann_visible_slopes_invert_their_cdf_into_the_far_tail() {
        // C(x) = (1 + erf x + tan θ e^(−x²)/√π) / (1 + erf(cot θ) + tan θ e^(−cot²θ)/√π), the visible
        // slope CDF (Heitz & d'Eon 2014 eq. 4), evaluated with libm's erfc in f64; the f32 inversion
        // holds its relative precision down to the smallest u (2⁻²⁵), where 1 + b alone did not.
        let c_exact = |x: f64, cos_t: f64| {
            let tan_t = (1.0 - cos_t * cos_t).sqrt() / cos_t;
            let cot = 1.0 / tan_t;
            let sp = std::f64::consts::PI.sqrt();
            let top = libm::erfc(-x) + tan_t * (-x * x).exp() / sp;
            top / (1.0 + libm::erf(cot) + tan_t * (-cot * cot).exp() / sp)
        };
        for &(theta, alpha) in &[(89f64, 0.05f64), (80.0, 0.5), (30.0, 0.125), (5.0, 0.05)] {
            let (s, c) = (alpha * theta.to_radians().sin(), theta.to_radians().cos());
            let cos_t = c / s.hypot(c);
            for &u in &[2.98e-8f64, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 0.01, 0.5, 0.9] {
                let x = beckmann_sample11(cos_t as f32, [u as f32, 0.5])[0];
                let got = c_exact(f64::from(x), f64::from(cos_t as f32));
                let u = f64::from(u as f32);
                assert!(
                    (got / u - 1.0).abs() < 2e-4,
                    "θ {theta} α {alpha} u {u}: C(x) = {got}"
                );
            }
        }
    }

    #[test]
    fn the_phong_samplers_keep_their_cosines_without_cancellation() {
        // A narrow lobe: 1 − cos = −expm1(ln(1 − u)/(n + 1)) resolves to its own scale.
        let v = [0.6, 0.0, 0.8];
        let l = sample_phong(v, 1e8, [0.5, 0.25]);
        let r = [-0.6, 0.0, 0.8];
        let d = [l[0] - r[0], l[1] - r[1], l[2] - r[2]];
        let one_minus = 0.5 * dot(d, d);
        let want = -(0.5f64.ln() / (1e8 + 1.0)).exp_m1();
        assert!(
            (one_minus - want).abs() < 1e-6 * want,
            "{one_minus} vs {want}"
        );
        let h = sample_blinn_phong(0.0f64, [0.75, 0.0]);
        assert!((h[2] - 0.5).abs() < 1e-15, "{h:?}");
    }
}
