// Samplers and their densities. A sampler maps a uniform u ∈ [0,1)² to a direction; each density
// is in solid-angle measure of the sampled direction l given v (local frame, z = normal), and is 0
// where the sampler puts nothing. Microfacet samplers draw a half vector h and reflect v about it.
#ifndef BRDF_SAMPLE_GLSL
#define BRDF_SAMPLE_GLSL
#include "common.glsl"
#include "ndf.glsl"
#include "visibility.glsl"
#include "phong.glsl"

// The mirror of v about h: l = 2 (v·h) h - v.
vec3 reflect_about(vec3 v, vec3 h) {
    return 2.0 * dot(v, h) * h - v;
}

// Cosine-weighted hemisphere, Malley's method (Pharr et al. 2016, §13.6.3): pdf cos θ / π.
vec3 sample_cosine(vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
}

// Density of sample_cosine.
float pdf_cosine(float n_dot_l) {
    return max(n_dot_l, 0.0) * INV_PI;
}

// GGX normals by D(h) cos θh, Walter et al. 2007 eqs. (35)-(36): tan²θh = α² u / (1 - u); cos θh
// from tan² without forming 1 - cos² (sin θh = tan θh cos θh).
vec3 sample_ggx_ndf(float alpha, vec2 u) {
    float t2 = alpha * alpha * u.x / (1.0 - u.x);
    float c = inversesqrt(1.0 + t2);
    float s = sqrt(t2) * c;
    float phi = 2.0 * PI * u.y;
    return vec3(s * cos(phi), s * sin(phi), c);
}

// Beckmann normals by D(h) cos θh, Walter et al. 2007 eqs. (28)-(29): tan²θh = -α² ln(1 - u).
vec3 sample_beckmann_ndf(float alpha, vec2 u) {
    float t2 = -alpha * alpha * log(1.0 - u.x);
    float c = inversesqrt(1.0 + t2);
    float s = sqrt(t2) * c;
    float phi = 2.0 * PI * u.y;
    return vec3(s * cos(phi), s * sin(phi), c);
}

// Density of l = reflect(v, h) with h drawn by D(h) cos θh, given D(h) = d: D cos θh / (4 |v·h|)
// (Walter et al. 2007 eqs. (14), (38)); 0 where l is below the horizon or h faces away from v.
float pdf_reflected_ndf(float n_dot_l, float d, float n_dot_h, float v_dot_h) {
    if (n_dot_l <= 0.0 || v_dot_h <= 0.0) {
        return 0.0;
    }
    return d * n_dot_h / (4.0 * v_dot_h);
}

// GGX's.
float pdf_ggx_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha) {
    return pdf_reflected_ndf(n_dot_l, d_ggx(n_dot_h, n_cross_h2, alpha), n_dot_h, v_dot_h);
}

// Beckmann's.
float pdf_beckmann_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha) {
    return pdf_reflected_ndf(n_dot_l, d_beckmann(n_dot_h, n_cross_h2, alpha), n_dot_h, v_dot_h);
}

// What Heitz 2018's listing 1 needs of ω_i and (α_x, α_y) alone: the stretched view and the frame
// about it (two square roots and two divisions a test draws once instead of once a sample).
struct GgxVndf {
    vec3 vh, t1, t2;
    vec2 a;
    float s;
};

GgxVndf ggx_vndf_setup(vec3 v, vec2 a) {
    GgxVndf g;
    g.vh = normalize(vec3(a.x * v.x, a.y * v.y, v.z));
    float lensq = g.vh.x * g.vh.x + g.vh.y * g.vh.y;
    g.t1 = lensq > 0.0 ? vec3(-g.vh.y, g.vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    g.t2 = cross(g.vh, g.t1);
    g.s = 0.5 * (1.0 + g.vh.z);
    g.a = a;
    return g;
}

// A visible normal of the hemisphere seen from the prepared view, unstretched.
vec3 sample_ggx_vndf_setup(GgxVndf g, vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    p2 = (1.0 - g.s) * sqrt(max(0.0, 1.0 - p1 * p1)) + g.s * p2;
    vec3 nh = p1 * g.t1 + p2 * g.t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * g.vh;
    return normalize(vec3(g.a.x * nh.x, g.a.y * nh.y, max(0.0, nh.z)));
}

// Heitz 2018 listing 1 with α_x ≠ α_y (the listing's general form): v stretched by (α_x, α_y, 1),
// a visible normal of the hemisphere, unstretched. v and the normal in the tangent frame.
vec3 sample_ggx_vndf_aniso(vec3 v, vec2 a, vec2 u) {
    return sample_ggx_vndf_setup(ggx_vndf_setup(v, a), u);
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), listing 1 (isotropic):
// the anisotropic listing at α_x = α_y, the same operations.
vec3 sample_ggx_vndf(vec3 v, float alpha, vec2 u) {
    return sample_ggx_vndf_aniso(v, vec2(alpha), u);
}

// Density of l = reflect(v, h), h from sample_ggx_vndf_aniso: G1(v) D(h) / (4 n·v), with D the
// anisotropic GGX at the unit h and G1's Λ at v's projected roughness (Heitz 2014 eq. 86).
float pdf_ggx_vndf_aniso(vec3 v, vec3 h, vec2 a) {
    float d = d_ggx_aniso(h.x, h.y, h.z, a.x, a.y);
    float sv = length(v.xy);
    float c = sv > 0.0 ? v.x / sv : 1.0, s = sv > 0.0 ? v.y / sv : 0.0;
    float g1 = v.z / (v.z + mu_lambda_ggx(v.z, alpha_projected(c, s, a.x, a.y)));
    return g1 * d / (4.0 * v.z);
}

// Eto & Tokuyoshi 2023, "Bounded VNDF Sampling for Smith-GGX Reflections" (SIGGRAPH Asia TC),
// listing 1: the shrink factor k of the spherical cap, which then leaves out (isotropic) the
// normals whose reflection of v falls below the horizon.
float bounded_vndf_k(float n_dot_v, float v_xy_len, float alpha) {
    float a = clamp(alpha, 0.0, 1.0);
    float s = 1.0 + v_xy_len;
    float a2 = a * a;
    float s2 = s * s;
    return (1.0 - a2) * s2 / (s2 + a2 * n_dot_v * n_dot_v);
}

// The spherical-cap sampler with the cap's lower end shrunk from -v.z to -k v.z (k = 1: the caps).
vec3 sample_ggx_bounded(vec3 v, float alpha, float k, vec2 u) {
    vec3 vs = normalize(vec3(alpha * v.x, alpha * v.y, v.z));
    float phi = 2.0 * PI * u.x;
    float b = v.z > 0.0 ? k * vs.z : vs.z;
    float z = (1.0 - u.y) * (1.0 + b) - b;
    // Rounding can push 1 - z² a hair below 0 at the cap's ends, and sqrt would give NaN.
    float st = sqrt(clamp(1.0 - z * z, 0.0, 1.0));
    vec3 hs = vec3(st * cos(phi), st * sin(phi), z) + vs;
    // A normal that rounds below the horizon (hs.z < 0 by an ulp) is put on it, as in Heitz 2018.
    return normalize(vec3(alpha * hs.x, alpha * hs.y, max(hs.z, 0.0)));
}

// Dupuy & Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps" (CGF 42(8)), listing 3
// (isotropic): the visible normal of the stretched view is the view plus a point of the spherical
// cap z ∈ [-v.z, 1], the bounded cap at k = 1. Same density as sample_ggx_vndf.
vec3 sample_ggx_caps(vec3 v, float alpha, vec2 u) {
    return sample_ggx_bounded(v, alpha, 1.0, u);
}

// Density of the bounded sampler's reflection, Eto & Tokuyoshi 2023 listing 2:
// D / (2 (k n·v + t)) with t = |(α v.xy, v.z)|; at k = 1 it is G1(v) D / (4 n·v), the VNDF's.
float pdf_ggx_bounded(float n_dot_v, float v_xy_len, float n_dot_h, float n_cross_h2, float alpha, float k) {
    float d = d_ggx(n_dot_h, n_cross_h2, alpha);
    float t = sqrt(alpha * alpha * v_xy_len * v_xy_len + n_dot_v * n_dot_v);
    return d / (2.0 * (k * n_dot_v + t));
}

// Density of l = reflect(v, h) with h from the GGX VNDF: G1(v) D(h) / (4 n·v) (Heitz 2018 eq. 17
// with the reflection Jacobian 1/(4 v·h)). D is evaluated from the same geometry (n·h, |n×h|²) the
// BRDF sees, so narrow lobes do not see two different D's. The caller zeroes l below the horizon.
float pdf_ggx_vndf(float n_dot_v, float n_dot_h, float n_cross_h2, float alpha) {
    float d = d_ggx(n_dot_h, n_cross_h2, alpha);
    float g1 = n_dot_v / (n_dot_v + mu_lambda_ggx(n_dot_v, alpha));
    return g1 * d / (4.0 * n_dot_v);
}

// Density of l = reflect(v, h) with h from the Beckmann VNDF: G1(v) D(h) / (4 n·v).
float pdf_beckmann_vndf(float n_dot_v, float n_dot_h, float n_cross_h2, float alpha) {
    float d = d_beckmann(n_dot_h, n_cross_h2, alpha);
    float g1 = n_dot_v / (n_dot_v + mu_lambda_beckmann(n_dot_v, alpha));
    return g1 * d / (4.0 * n_dot_v);
}

// erf⁻¹ in single precision: Giles 2010, "Approximating the erfinv function" (GPU Gems 4).
float erfinv_(float x) {
    float w = -log(max((1.0 - x) * (1.0 + x), 1e-30));
    float p;
    if (w < 5.0) {
        w -= 2.5;
        p = 2.81022636e-08;
        p = 3.43273939e-07 + p * w;
        p = -3.5233877e-06 + p * w;
        p = -4.39150654e-06 + p * w;
        p = 0.00021858087 + p * w;
        p = -0.00125372503 + p * w;
        p = -0.00417768164 + p * w;
        p = 0.246640727 + p * w;
        p = 1.50140941 + p * w;
    } else {
        w = sqrt(w) - 3.0;
        p = -0.000200214257;
        p = 0.000100950558 + p * w;
        p = 0.00134934322 + p * w;
        p = -0.00367342844 + p * w;
        p = 0.00573950773 + p * w;
        p = -0.0076224613 + p * w;
        p = 0.00943887047 + p * w;
        p = 1.00167406 + p * w;
        p = 2.83297682 + p * w;
    }
    return p * x;
}

// erf from the twin-checked erfc_ (exact to its precision on both sides of 0).
float erf_(float x) {
    return x >= 0.0 ? 1.0 - erfc_(x) : erfc_(-x) - 1.0;
}

// What beckmann_sample11 needs of the view alone (cos θ, tan θ, the largest visible slope's erf c,
// the first guess's exponent and the CDF's normalisation): made once per ω_i where the samples of
// one view are many (the χ² kernel; llvmpipe hoists nothing out of a loop).
struct BeckmannView {
    float cos_t, tan_t, c, fit, norm;
};

BeckmannView beckmann_view(float cos_t) {
    BeckmannView w;
    w.cos_t = cos_t;
    float sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
    w.tan_t = sin_t / cos_t;
    float cot_t = 1.0 / w.tan_t;
    w.c = erf_(cot_t);
    float theta = atan2_(sin_t, cos_t);
    w.fit = 1.0 + theta * (-0.876 + theta * (0.4265 - 0.0594 * theta));
    w.norm = 1.0 / (1.0 + w.c + w.tan_t * exp(-cot_t * cot_t) / SQRT_PI);
    return w;
}

// Visible slopes of the unit Beckmann distribution seen from cos θ (Heitz & d'Eon 2014,
// "Importance Sampling Microfacet-Based BSDFs using the Distribution of Visible Normals"; the
// inversion with a fitted first guess and safeguarded Newton steps of pbrt-v3's BeckmannSample11),
// the view's parts from beckmann_view.
vec2 beckmann_sample11_view(BeckmannView w, vec2 u) {
    // Normal incidence only: pbrt-v3's shortcut below cos θ = 0.9999 skewed the visible slopes
    // (the χ² test rejects it at θi = 15°, α = 0.05, where the stretched view is at 0.77°), and
    // the general inversion is exact up to cos θ = 1.
    if (w.cos_t >= 1.0) {
        float r = sqrt(-log(max(1.0 - u.x, 1e-30)));
        return r * vec2(cos(2.0 * PI * u.y), sin(2.0 * PI * u.y));
    }
    float tan_t = w.tan_t, c = w.c, norm = w.norm;
    float a = -1.0;
    // u = 0 (one 24-bit value in 2^24) to the middle of its bin, 2^-25: the inverse CDF is -inf at 0.
    float sx = max(u.x, 2.98023224e-8);
    float b = c - (1.0 + c) * pow(1.0 - sx, w.fit);
    // At most 9 steps (llvmpipe's loop limiter counts these with the sample loop).
    for (int it = 0; it < 9; ++it) {
        if (!(b >= a && b <= c)) {
            b = 0.5 * (a + c);
        }
        float ie = erfinv_(b);
        float value = norm * (1.0 + b + tan_t * exp(-ie * ie) / SQRT_PI) - sx;
        float deriv = norm * (1.0 - ie * tan_t);
        // 1e-7 of the CDF: pbrt-v3's 1e-5 exceeds the mass of the lobe's outer cells, which the
        // χ² test at 1e8 samples saw over-filled (θi = 15°, α = 0.125).
        if (abs(value) < 1e-7) {
            break;
        }
        if (value > 0.0) {
            c = b;
        } else {
            a = b;
        }
        b -= value / deriv;
    }
    // The lower tail: next to -1, f32 resolves 1 + b = 1 + erf(x) only in steps of 6e-8, too
    // coarse below 1e-3 of the CDF (the χ² test at 1e8 saw the tail cut at θi = 89°, α = 0.05),
    // so x is refined by Newton on ln C(x) with erfc, which keeps its relative precision there.
    // C is log-concave (the visible slope density exp(-x²)(1 - x tan θ) is), so ln C's Newton
    // steps converge from either side.
    // clamp: the last Newton step can leave [-1, c], where erfinv is undefined (or past the
    // largest visible slope c).
    float x = erfinv_(clamp(b, -1.0 + 1.2e-7, c));
    if (sx < 1e-3) {
        for (int it = 0; it < 4; ++it) {
            float e = exp(-x * x);
            float cdf = norm * (erfc_(-x) + tan_t * e / SQRT_PI);
            float dcdf = norm * 2.0 / SQRT_PI * e * (1.0 - x * tan_t);
            x -= log(cdf / sx) * cdf / dcdf;
        }
    }
    // u.y as u.x: erfinv(-1) is -inf.
    return vec2(x, erfinv_(2.0 * max(u.y, 2.98023224e-8) - 1.0));
}

vec2 beckmann_sample11(float cos_t, vec2 u) {
    return beckmann_sample11_view(beckmann_view(cos_t), u);
}

// What sample_beckmann_vndf needs of ω_i and α alone: the stretched view's slope sampler and the
// rotation back to its azimuth.
struct BeckmannVndf {
    BeckmannView w;
    float cp, sp, alpha;
};

BeckmannVndf beckmann_vndf_setup(vec3 v, float alpha) {
    BeckmannVndf s;
    vec3 vs = normalize(vec3(alpha * v.x, alpha * v.y, v.z));
    s.w = beckmann_view(vs.z);
    float sl = sqrt(vs.x * vs.x + vs.y * vs.y);
    s.cp = sl > 0.0 ? vs.x / sl : 1.0;
    s.sp = sl > 0.0 ? vs.y / sl : 0.0;
    s.alpha = alpha;
    return s;
}

// A Beckmann visible normal for a prepared view (sample the unit slopes, rotate, unstretch).
vec3 sample_beckmann_vndf_setup(BeckmannVndf b, vec2 u) {
    vec2 s = beckmann_sample11_view(b.w, u);
    vec2 r = vec2(b.cp * s.x - b.sp * s.y, b.sp * s.x + b.cp * s.y) * b.alpha;
    return normalize(vec3(-r.x, -r.y, 1.0));
}

// A Beckmann visible normal for direction v (stretch, sample the unit slopes, rotate, unstretch).
vec3 sample_beckmann_vndf(vec3 v, float alpha, vec2 u) {
    return sample_beckmann_vndf_setup(beckmann_vndf_setup(v, alpha), u);
}

// Anisotropic Beckmann normals by D(h) cos θh (Walter 2005, "Notes on the Ward BRDF", the sampler of
// Ward's lobe; Walter et al. 2007 eqs. 28-29 with α_x ≠ α_y): Beckmann slopes are Gaussian with
// σ = α/√2 per axis, so a slope is sqrt(−ln(1 − u₁)) (α_x cos 2πu₂, α_y sin 2πu₂) and h = (−slope, 1)
// normalised. Tangent frame.
vec3 sample_beckmann_ndf_aniso(vec2 a, vec2 u) {
    float r = sqrt(-log1p_(-u.x));
    float phi = 2.0 * PI * u.y;
    return normalize(vec3(-r * a.x * cos(phi), -r * a.y * sin(phi), 1.0));
}

// Density of l = reflect(v, h), h from sample_beckmann_ndf_aniso: D(h) cos θh / (4 v·h), D the
// anisotropic Beckmann at the unit h (tangent frame); 0 below the horizon or for h facing away.
float pdf_beckmann_ndf_aniso(float n_dot_l, vec3 h, float v_dot_h, vec2 a) {
    return pdf_reflected_ndf(n_dot_l, d_beckmann_aniso(h.x, h.y, h.z, a.x, a.y), h.z, v_dot_h);
}

// The unit direction at cosine c (sine sn) from the unit axis w, at azimuth φ about it, in the
// basis of Duff et al. 2017 ("Building an Orthonormal Basis, Revisited", JCGT 6(1)).
vec3 around(vec3 w, float c, float sn, float phi) {
    float sgn = w.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sgn + w.z);
    float b = w.x * w.y * a;
    vec3 t = vec3(1.0 + sgn * w.x * w.x * a, sgn * b, -sgn * w.x);
    vec3 bt = vec3(b, sgn + w.y * w.y * a, -w.y);
    return sn * cos(phi) * t + sn * sin(phi) * bt + c * w;
}

// Phong lobes about the mirror direction r of v, density (n+1)/(2π) (r·l)^n (Lafortune & Willems
// 1994, "Using the modified Phong reflectance model for physically based rendering", §4):
// cos = (1 − u₁)^(1/(n+1)) as exp(log1p(−u₁)/(n+1)), and 1 − cos² as −expm1(2 ln cos) (no
// cancellation for the narrow lobes, where cos → 1). Directions below the horizon are rejected.
// (The sampler of the Phong lobes.)
vec3 sample_phong(vec3 v, float n, vec2 u) {
    float lc = log1p_(-u.x) / (n + 1.0);
    float c = exp(lc);
    // max: lc ≤ 0 makes the product ≥ 0 exactly; it only keeps a rounding's −0 out of sqrt.
    float sn = sqrt(max(0.0, -2.0 * lc * expm1_over_x(2.0 * lc)));
    return around(vec3(-v.x, -v.y, v.z), c, sn, 2.0 * PI * u.y);
}

// Density of sample_phong at r·l = 1 − d (d given without cancellation): (n+1)/(2π) (r·l)^n on
// the hemisphere about r (at n = 0 too, where cos_pow's 0^0 = 1 would spread it past r's horizon).
float pdf_phong(float n_dot_l, float r_dot_l, float one_minus_r_dot_l, float n) {
    if (n_dot_l <= 0.0 || r_dot_l <= 0.0) {
        return 0.0;
    }
    return (n + 1.0) / (2.0 * PI) * cos_pow(r_dot_l, one_minus_r_dot_l, n);
}

// Blinn-Phong normals by D(h) cos θh with D = (n+2)/(2π) cos^n θh: cos θh = (1 − u₁)^(1/(n+2)),
// as sample_phong's cosine; reflected. (The sampler of the Blinn-Phong and Ashikhmin-Shirley lobes.)
vec3 sample_blinn_phong(float n, vec2 u) {
    float lc = log1p_(-u.x) / (n + 2.0);
    float c = exp(lc);
    float sn = sqrt(max(0.0, -2.0 * lc * expm1_over_x(2.0 * lc))); // as sample_phong's
    float phi = 2.0 * PI * u.y;
    return vec3(sn * cos(phi), sn * sin(phi), c);
}

// Density of l = reflect(v, h), h from sample_blinn_phong: (n+2)/(2π) cos^(n+1) θh / (4 v·h).
float pdf_blinn_phong(float n_dot_l, float n_dot_h, float one_minus_n_dot_h, float v_dot_h, float n) {
    if (n_dot_l <= 0.0 || v_dot_h <= 0.0) {
        return 0.0;
    }
    return (n + 2.0) / (2.0 * PI) * cos_pow(n_dot_h, one_minus_n_dot_h, n + 1.0) / (4.0 * v_dot_h);
}

// GTR normals by inversion (Burley 2012 appendix B.2, eqs. 6-7, for any γ > 0): with
// s = α² cos²θh + sin²θh, D cos θh dω ∝ s^(−γ) d(cos²θh), so s^(1−γ) is uniform between α^(2(1−γ))
// and 1. Both cos²θh = (1 − s)/(1 − α²) and sin²θh = (s − α²)/(1 − α²) are formed from logarithms,
// ln s = log1p((1 − u₁) expm1(qL))/q and ln(s/α²) = log1p(u₁ expm1(−qL))/q (q = 1 − γ, L = ln α²),
// as ratios of expm1: neither cancels at the peak, at the horizon or at α → 1 (L → 0, where
// cos²θh → 1 − u₁), and q = 0 is Berry's (1 − u₁) L and −u₁ L.
vec3 sample_gtr_ndf(float alpha, float gamma, vec2 u) {
    float l = 2.0 * log(alpha);
    float q = 1.0 - gamma;
    float c2, s2;
    if (l == 0.0) {
        c2 = 1.0 - u.x;
        s2 = u.x;
    } else {
        float ln_s, ln_r;
        if (q == 0.0) {
            ln_s = (1.0 - u.x) * l;
            ln_r = -u.x * l;
        } else {
            ln_r = log1p_(-u.x * q * l * expm1_over_x(-q * l)) / q;
            // For γ > 1, expm1(qL) overflows f32 once (γ − 1)|L| > 88; ln s = L + ln(s/α²) there
            // (the sum loses ulps of L only where s → 1, a region of no mass at that γ).
            ln_s = q * l > 0.0 ? l + ln_r : log1p_((1.0 - u.x) * q * l * expm1_over_x(q * l)) / q;
        }
        float em = l * expm1_over_x(l); // expm1(L) = α² − 1 < 0
        c2 = ln_s * expm1_over_x(ln_s) / em;
        s2 = -alpha * alpha * (ln_r * expm1_over_x(ln_r)) / em;
    }
    // max: both ratios are ≥ 0 in exact arithmetic; a rounding at the ends (u₁ → 0 or 1) must
    // not give sqrt a negative.
    float c = sqrt(max(c2, 0.0)), sn = sqrt(max(s2, 0.0));
    float phi = 2.0 * PI * u.y;
    return vec3(sn * cos(phi), sn * sin(phi), c);
}

// Density of l = reflect(v, h), h from sample_gtr_ndf: D_GTR cos θh / (4 v·h).
float pdf_gtr_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha, float gamma) {
    return pdf_reflected_ndf(n_dot_l, d_gtr(n_dot_h, n_cross_h2, alpha, gamma), n_dot_h, v_dot_h);
}

// The same with Berry's D (γ = 1; sample_gtr_ndf at γ = 1).
float pdf_berry_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha) {
    return pdf_reflected_ndf(n_dot_l, d_berry(n_dot_h, n_cross_h2, alpha), n_dot_h, v_dot_h);
}

// Normals for the Gaussian of the angle (Cook & Torrance 1982's D = c exp(−(θh/α)²)): D cos θh
// sin θh has no closed-form inverse, so θh is drawn from exp(−θh²/α²) with the small-angle measure
// θh dθh on [0, π/2], which inverts: θh = α sqrt(−ln(1 − u Z)), Z = 1 − exp(−(π/2α)²) (no
// cancellation: (π/2α)² ≥ 2.47 for α ≤ 1). Its weight D cos θh / p(h) = c π α² Z cos θh sin θh/θh
// stays below c π α² Z, so it is an importance sampler of the Gaussian lobe, exact for its own
// density (pdf_gaussian_ndf).
vec3 sample_gaussian_ndf(float alpha, vec2 u) {
    float z = 1.0 - exp(-sq(0.5 * PI / alpha));
    // min: rounding could carry θh past the horizon, where h would face away.
    float th = min(alpha * sqrt(-log1p_(-u.x * z)), 0.5 * PI);
    float phi = 2.0 * PI * u.y;
    float s = sin(th);
    return vec3(s * cos(phi), s * sin(phi), cos(th));
}

// Density of l = reflect(v, h), h from sample_gaussian_ndf: p(h) / (4 v·h), p(h) = θh exp(−θh²/α²)
// / (π α² Z sin θh) in solid angle (θh / sin θh → 1 at the pole).
float pdf_gaussian_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha) {
    if (n_dot_l <= 0.0 || v_dot_h <= 0.0 || n_dot_h <= 0.0) {
        return 0.0;
    }
    float s = sqrt(n_cross_h2);
    float th = atan2_(s, n_dot_h);
    float ratio = s > 0.0 ? th / s : 1.0;
    float z = 1.0 - exp(-sq(0.5 * PI / alpha));
    return ratio * exp(-sq(th / alpha)) / (PI * alpha * alpha * z) / (4.0 * v_dot_h);
}

#endif
