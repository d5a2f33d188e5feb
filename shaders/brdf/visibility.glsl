// Visibility terms V = G2 / (4 n·l n·v), each written so that nothing is divided by n·l or n·v
// (finite at grazing angles without a max(…, eps) guard).
#ifndef BRDF_VISIBILITY_GLSL
#define BRDF_VISIBILITY_GLSL
#include "common.glsl"

// μ Λ(μ) for GGX, Heitz 2014 eq. (72): Λ = (-1 + sqrt(1 + α² tan²θ)) / 2, multiplied by μ and
// rationalised so the small-α case does not cancel.
float mu_lambda_ggx(float mu, float alpha) {
    float a = alpha * alpha;
    float s2 = 1.0 - mu * mu;
    return a * s2 / (2.0 * (mu + sqrt(mu * mu + a * s2)));
}

// μ Λ(μ) for Beckmann, Heitz 2014 eq. (80) / Walter et al. 2007 eq. (27):
// Λ = (erf(c) - 1)/2 + exp(-c²)/(2c√π), c = μ / (α sqrt(1-μ²)); μΛ is finite at μ = 0.
float mu_lambda_beckmann(float mu, float alpha) {
    float s = sqrt(max(1.0 - mu * mu, 0.0));
    if (s == 0.0) {
        return 0.0; // normal incidence: no masking (c = ∞)
    }
    float c = mu / (alpha * s);
    return 0.5 * (alpha * s * exp(-c * c) / SQRT_PI - mu * erfc_(c));
}

// The projected roughness of a direction at azimuth (cos, sin) = (c, s) in the tangent frame,
// Heitz 2014 eq. (86): α₀ = sqrt(cos²φ α_x² + sin²φ α_y²), the α its Λ takes.
float alpha_projected(float c, float s, float ax, float ay) {
    return sqrt(c * c * ax * ax + s * s * ay * ay);
}

// Height-correlated Smith, Heitz 2014 eq. (99): G2 = 1 / (1 + Λ(l) + Λ(v)), so
// V = 1 / (4 (n·l n·v + n·v μlΛl + n·l μvΛv)).
float v_smith_correlated(float n_dot_l, float n_dot_v, float ml, float mv) {
    return 0.25 / (n_dot_l * n_dot_v + n_dot_v * ml + n_dot_l * mv);
}

// Separable Smith, Heitz 2014 eq. (98): G2 = G1(l) G1(v), G1 = 1/(1+Λ), so
// V = 1 / (4 (n·l + μlΛl)(n·v + μvΛv)).
float v_smith_separable(float n_dot_l, float n_dot_v, float ml, float mv) {
    return 0.25 / ((n_dot_l + ml) * (n_dot_v + mv));
}

// Schlick 1994 G1 = μ / (μ(1-k) + k), both directions (Karis 2013 eq. (4) with its k):
// V = 1 / (4 (n·l(1-k)+k)(n·v(1-k)+k)).
float v_schlick(float n_dot_l, float n_dot_v, float k) {
    return 0.25 / ((n_dot_l * (1.0 - k) + k) * (n_dot_v * (1.0 - k) + k));
}

// Hammon 2017 ("PBR Diffuse Lighting for GGX+Smith Microsurfaces", GDC), the approximation of the
// height-correlated GGX term: V = 0.5 / mix(2 n·l n·v, n·l + n·v, α).
float v_smith_ggx_correlated_fast(float n_dot_l, float n_dot_v, float alpha) {
    return 0.5 / mix(2.0 * n_dot_l * n_dot_v, n_dot_l + n_dot_v, alpha);
}

// Cook & Torrance 1982 V-cavity G = min(1, 2 n·h n·v / v·h, 2 n·h n·l / v·h), over 4 n·l n·v:
// V = min(1/(4 n·l n·v), n·h / (2 v·h max(n·l, n·v))), picked without forming 1/0.
float v_cook_torrance(float n_dot_l, float n_dot_v, float n_dot_h, float v_dot_h) {
    float lo = min(n_dot_l, n_dot_v);
    float hi = max(n_dot_l, n_dot_v);
    if (v_dot_h >= 2.0 * lo * n_dot_h) {
        return n_dot_h / (2.0 * v_dot_h * hi);
    }
    return 0.25 / (n_dot_l * n_dot_v);
}

#endif
