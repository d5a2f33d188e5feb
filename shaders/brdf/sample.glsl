// Samplers and their densities. A sampler maps a uniform u ∈ [0,1)² to a direction; each density
// is in solid-angle measure of the sampled direction l given v (local frame, z = normal), and is 0
// where the sampler puts nothing. Microfacet samplers draw a half vector h and reflect v about it.
#ifndef BRDF_SAMPLE_GLSL
#define BRDF_SAMPLE_GLSL
#include "common.glsl"
#include "ndf.glsl"
#include "visibility.glsl"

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

// Density of l = reflect(v, h) with h from D(h) cos θh: D cos θh / (4 |v·h|) (Walter et al. 2007
// eqs. (14), (38)); 0 where l is below the horizon or h faces away from v.
float pdf_ggx_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha) {
    if (n_dot_l <= 0.0 || v_dot_h <= 0.0) {
        return 0.0;
    }
    return d_ggx(n_dot_h, n_cross_h2, alpha) * n_dot_h / (4.0 * v_dot_h);
}

// The same for Beckmann.
float pdf_beckmann_ndf(float n_dot_l, float n_dot_h, float n_cross_h2, float v_dot_h, float alpha) {
    if (n_dot_l <= 0.0 || v_dot_h <= 0.0) {
        return 0.0;
    }
    return d_beckmann(n_dot_h, n_cross_h2, alpha) * n_dot_h / (4.0 * v_dot_h);
}

// Heitz 2018 listing 1 with α_x ≠ α_y (the listing's general form): v stretched by (α_x, α_y, 1),
// a visible normal of the hemisphere, unstretched. v and the normal in the tangent frame.
vec3 sample_ggx_vndf_aniso(vec3 v, vec2 a, vec2 u) {
    vec3 vh = normalize(vec3(a.x * v.x, a.y * v.y, v.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = lensq > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(a.x * nh.x, a.y * nh.y, max(0.0, nh.z)));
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

// Visible slopes of the unit Beckmann distribution seen from cos θ (Heitz & d'Eon 2014,
// "Importance Sampling Microfacet-Based BSDFs using the Distribution of Visible Normals"; the
// inversion with a fitted first guess and safeguarded Newton steps of pbrt-v3's BeckmannSample11).
vec2 beckmann_sample11(float cos_t, vec2 u) {
    // Normal incidence only: pbrt-v3's shortcut below cos θ = 0.9999 skewed the visible slopes
    // (the χ² test rejects it at θi = 15°, α = 0.05, where the stretched view is at 0.77°), and
    // the general inversion is exact up to cos θ = 1.
    if (cos_t >= 1.0) {
        float r = sqrt(-log(max(1.0 - u.x, 1e-30)));
        return r * vec2(cos(2.0 * PI * u.y), sin(2.0 * PI * u.y));
    }
    float sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
    float tan_t = sin_t / cos_t;
    float cot_t = 1.0 / tan_t;
    float a = -1.0;
    float c = erf_(cot_t);
    float sx = max(u.x, 1e-6);
    float theta = atan2_(sin_t, cos_t);
    float fit = 1.0 + theta * (-0.876 + theta * (0.4265 - 0.0594 * theta));
    float b = c - (1.0 + c) * pow(1.0 - sx, fit);
    float norm = 1.0 / (1.0 + c + tan_t * exp(-cot_t * cot_t) / SQRT_PI);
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
    return vec2(erfinv_(b), erfinv_(2.0 * max(u.y, 1e-6) - 1.0));
}

// A Beckmann visible normal for direction v (stretch, sample the unit slopes, rotate, unstretch).
vec3 sample_beckmann_vndf(vec3 v, float alpha, vec2 u) {
    vec3 vs = normalize(vec3(alpha * v.x, alpha * v.y, v.z));
    vec2 s = beckmann_sample11(vs.z, u);
    float sl = sqrt(vs.x * vs.x + vs.y * vs.y);
    float cp = sl > 0.0 ? vs.x / sl : 1.0;
    float sp = sl > 0.0 ? vs.y / sl : 0.0;
    vec2 r = vec2(cp * s.x - sp * s.y, sp * s.x + cp * s.y) * alpha;
    return normalize(vec3(-r.x, -r.y, 1.0));
}

#endif
