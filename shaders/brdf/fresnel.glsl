// Fresnel reflectance at the microfacet, u = l·h = v·h.
#ifndef BRDF_FRESNEL_GLSL
#define BRDF_FRESNEL_GLSL
#include "common.glsl"

// Schlick 1994 eq. (15) with F90 (Lagarde & de Rousiers 2014 listing 1): F0 + (F90-F0)(1-u)^5,
// evaluated as F0 (1 - (1-u)^5) + F90 (1-u)^5 so that F90 < F0 does not cancel near grazing.
// u is clamped to [0,1]: rounding can give u slightly above 1, and (1-u)^5 < 0 would flip the sign.
vec3 f_schlick(vec3 f0, float f90, float u) {
    float c = clamp(u, 0.0, 1.0);
    return f0 * pow5_complement(c) + vec3(f90 * pow5(1.0 - c));
}

// 1 - f_schlick, as (1-F0)(1 - (1-u)^5) + (1-F90)(1-u)^5: the weights sum to 1, so no term cancels
// where F → 1 at grazing (1 - F computed from F loses every digit there; the kD of seed sample d).
vec3 one_minus_f_schlick(vec3 f0, float f90, float u) {
    float c = clamp(u, 0.0, 1.0);
    return (vec3(1.0) - f0) * pow5_complement(c) + vec3((1.0 - f90) * pow5(1.0 - c));
}

// Exact unpolarised Fresnel for a dielectric of relative IOR eta, Cook & Torrance 1982 eq. (not
// numbered, p. 10) / Walter et al. 2007 eq. (22), written so no digit cancels over the documented
// range η ∈ [1e-6, 100]. g² = η² - 1 + c² is formed as (η-1)(η+1) + c² for η² ≥ 1/2 (exact as
// IOR → 1) and as η² - sin²θ with sin²θ = (1-c)(1+c) below (η² - 1 rounds to -1 for small η, and
// at normal incidence g² became 0 and the quotient b 0/0); g - c = (η²-1)/(g+c); and
// b = (c(g+c) - 1)/(c(g-c) + 1) = (cg - sin²θ)/(cg + sin²θ), whose denominator is 0 only at η = 0.
float f_dielectric(float u, float eta) {
    float c = clamp(u, 0.0, 1.0);
    float s2 = (1.0 - c) * (1.0 + c);
    float e21 = (eta - 1.0) * (eta + 1.0);
    float g2 = eta * eta < 0.5 ? eta * eta - s2 : e21 + c * c;
    if (g2 < 0.0) {
        return 1.0; // total internal reflection (eta < 1)
    }
    float g = sqrt(g2);
    float gpc = g + c;
    if (gpc == 0.0) {
        return 0.0; // eta = 1 at grazing: no interface
    }
    float gmc = e21 / gpc;
    float a = gmc / gpc;
    float cg = c * g;
    float b = (cg - s2) / (cg + s2);
    return 0.5 * a * a * (1.0 + b * b);
}

// Exact Fresnel for a conductor with complex IOR η + iκ per channel (Born & Wolf; the form of
// Lagarde 2013, "Memo on Fresnel equations"), numerators written as sums of squares:
// Rs = ((a-c)² + b²) / ((a+c)² + b²), Rp = Rs ((ac - s²)² + b²c²) / ((ac + s²)² + b²c²).
vec3 f_conductor(float u, vec3 eta, vec3 k) {
    float c = clamp(u, 0.0, 1.0);
    float c2 = c * c;
    float s2 = 1.0 - c2;
    vec3 e2 = eta * eta;
    vec3 k2 = k * k;
    vec3 e21 = (eta - 1.0) * (eta + 1.0);
    vec3 t0 = e21 - k2 + vec3(c2); // η² - κ² - sin²θ
    vec3 a2pb2 = sqrt(t0 * t0 + 4.0 * e2 * k2);
    // a² = (|z| + t0)/2 and b² = (|z| - t0)/2, the one that would cancel rationalised by 4η²κ²;
    // max: rounding can push them a hair below 0, and sqrt would give NaN.
    vec3 a2, b2;
    for (int i = 0; i < 3; ++i) {
        float pos = a2pb2[i] + abs(t0[i]);
        float other = pos > 0.0 ? 2.0 * e2[i] * k2[i] / pos : 0.0;
        a2[i] = t0[i] >= 0.0 ? 0.5 * pos : other;
        b2[i] = t0[i] >= 0.0 ? other : 0.5 * pos;
    }
    vec3 a = sqrt(max(a2, vec3(0.0)));
    b2 = max(b2, vec3(0.0));
    // a - c = (a² - c²)/(a + c) with a² - c² = b² + η² - 1 - κ²: exact 0 at η = 1, κ = 0.
    vec3 apc0 = a + vec3(c);
    vec3 amc = mix((b2 + e21 - k2) / max(apc0, vec3(1e-30)), a - vec3(c), lessThan(apc0, vec3(1e-30)));
    vec3 apc = a + vec3(c);
    vec3 rs = (amc * amc + b2) / (apc * apc + b2);
    vec3 acm = a * c - vec3(s2);
    vec3 acp = a * c + vec3(s2);
    vec3 rp = rs * (acm * acm + b2 * c2) / (acp * acp + b2 * c2);
    return 0.5 * (rs + rp);
}

#endif
