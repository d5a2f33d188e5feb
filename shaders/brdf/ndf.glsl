// Normal distribution functions D(m), each normalised so that ∫ D(m) (n·m) dω_m = 1.
// Arguments: n_dot_h = cos θh, n_cross_h2 = sin²θh (computed without cancellation), alpha.
#ifndef BRDF_NDF_GLSL
#define BRDF_NDF_GLSL
#include "common.glsl"

// Cook & Torrance 1982, eq. (the Gaussian of the angle): D = c exp(-(θh/α)²), α = RMS slope angle
// in radians. c normalises ∫ D cos θh dω = 1; it has no closed form and is precomputed per α
// by quadrature on the host (gaussian_norm) and passed in `norm`.
float d_gaussian(float n_dot_h, float n_cross_h2, float alpha, float norm) {
    float theta = atan2_(sqrt(n_cross_h2), n_dot_h);
    return norm * exp(-sq(theta / alpha));
}

// Beckmann 1963 as normalised in Walter et al. 2007, eq. (25):
// D = exp(-tan²θh/α²) / (π α² cos⁴θh).
float d_beckmann(float n_dot_h, float n_cross_h2, float alpha) {
    float a = alpha * alpha;
    float c2 = n_dot_h * n_dot_h;
    float x = n_cross_h2 / (c2 * a);
    // exp(-x) underflows past x ≈ 87 while cos⁴ may underflow too: return the limit 0, not 0/0.
    if (x > EXP_UNDERFLOW) {
        return 0.0;
    }
    return exp(-x) * INV_PI / (a * c2 * c2);
}

// Berry / GTR1, Burley 2012, appendix B.2, eq. (4) with γ = 1:
// D = (α²-1) / (π ln(α²) (α² cos²θh + sin²θh)); the constant is 0/0 at α = 1, so it is written
// as a continuous ratio.
float d_berry(float n_dot_h, float n_cross_h2, float alpha) {
    float a = alpha * alpha;
    float den = a * n_dot_h * n_dot_h + n_cross_h2;
    return INV_PI * a_minus_1_over_log_a(a) / den;
}

// GGX / Trowbridge-Reitz (GTR2), Walter et al. 2007 eq. (33), Burley 2012 eq. (8):
// D = α² / (π (α² cos²θh + sin²θh)²), written as (a/den)²/(π a) so that nothing overflows or
// underflows for tiny α (den ≥ a, so a/den ≤ 1).
float d_ggx(float n_dot_h, float n_cross_h2, float alpha) {
    float a = alpha * alpha;
    float den = a * n_dot_h * n_dot_h + n_cross_h2;
    float q = a / den;
    return INV_PI * q * q / a;
}

// Anisotropic GGX, Walter et al. 2007 eq. 33 with α_x, α_y (Heitz 2014 §5.2 eq. 85):
// D = 1 / (π α_x α_y ((h_x/α_x)² + (h_y/α_y)² + (n·h)²)²), h in the tangent frame; written with
// 1/S so nothing overflows for tiny α (S ≥ (n·h)², and 1/S ≤ 1/(n·h)²).
float d_ggx_aniso(float h_x, float h_y, float n_dot_h, float ax, float ay) {
    float u = h_x / ax;
    float w = h_y / ay;
    float s = 1.0 / (u * u + w * w + n_dot_h * n_dot_h);
    return INV_PI / (ax * ay) * s * s;
}

// Anisotropic Beckmann, Walter et al. 2007 eq. 25 with α_x, α_y (Heitz 2014 eq. 84):
// D = exp(−(u² + w²)/cos²θh) / (π α_x α_y cos⁴θh), u = h_x/α_x, w = h_y/α_y; the limit 0 where exp
// underflows (cos⁴ may underflow too: not 0/0).
float d_beckmann_aniso(float h_x, float h_y, float n_dot_h, float ax, float ay) {
    float u = h_x / ax;
    float w = h_y / ay;
    float c2 = n_dot_h * n_dot_h;
    float x = (u * u + w * w) / c2;
    if (x > EXP_UNDERFLOW) {
        return 0.0;
    }
    return exp(-x) * INV_PI / (ax * ay * c2 * c2);
}

// Generalised Trowbridge-Reitz, Burley 2012 appendix B.2, eq. (4)/(5):
// D = c / (α² cos²θh + sin²θh)^γ with c = (γ-1)(α²-1) / (π (1 - (α²)^(1-γ))).
// Rewritten as D = K/(π a) (a/den)^γ, K = [(a-1)/ln a] / φ((γ-1) ln a), φ(x) = expm1(x)/x,
// which is continuous at γ = 1 (Berry) and at α = 1 (K = 1, D = 1/π) and overflows nowhere.
float d_gtr(float n_dot_h, float n_cross_h2, float alpha, float gamma) {
    float a = alpha * alpha;
    float den = a * n_dot_h * n_dot_h + n_cross_h2;
    float k = a_minus_1_over_log_a(a) / expm1_over_x((gamma - 1.0) * log(a));
    return k * INV_PI / a * pow(a / den, gamma);
}

#endif
