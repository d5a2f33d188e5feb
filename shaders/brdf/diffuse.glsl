// Diffuse lobes, without the albedo: the composition multiplies by albedo (and albedo² for
// Oren-Nayar's inter-reflection term).
#ifndef BRDF_DIFFUSE_GLSL
#define BRDF_DIFFUSE_GLSL
#include "common.glsl"

// F_Schlick(1, f90, u) = 1 + (f90-1)(1-u)^5, as (1-(1-u)^5) + f90 (1-u)^5: no cancellation when
// f90 ≈ 0 near grazing.
float schlick_scalar(float f90, float u) { return pow5_complement(u) + f90 * pow5(1.0 - u); }

// Lambert 1760: f = ρ/π.
float fd_lambert() { return INV_PI; }

// Burley 2012 §5.3 eq. (3): (1/π)(1 + (F_D90-1)(1-n·l)^5)(1 + (F_D90-1)(1-n·v)^5),
// F_D90 = 0.5 + 2 r (l·h)², r = perceptual roughness.
float fd_burley(float n_dot_l, float n_dot_v, float l_dot_h, float roughness) {
    float fd90 = 0.5 + 2.0 * roughness * l_dot_h * l_dot_h;
    float fl = schlick_scalar(fd90, n_dot_l);
    float fv = schlick_scalar(fd90, n_dot_v);
    return INV_PI * fl * fv;
}

// Lagarde & de Rousiers 2014 listing 1 (renormalised Disney diffuse): energyBias = 0.5 r,
// energyFactor = mix(1, 1/1.51, r), F_D90 = energyBias + 2 r (l·h)², r = linear (perceptual) roughness.
float fd_frostbite(float n_dot_l, float n_dot_v, float l_dot_h, float linear_roughness) {
    float r = linear_roughness;
    float energy_bias = 0.5 * r;
    float energy_factor = mix(1.0, 1.0 / 1.51, r);
    float fd90 = energy_bias + 2.0 * r * l_dot_h * l_dot_h;
    float fl = schlick_scalar(fd90, n_dot_l);
    float fv = schlick_scalar(fd90, n_dot_v);
    return INV_PI * fl * fv * energy_factor;
}

// Ashikhmin & Shirley 2000 eq. 5 without ρ_d (1 − R_s), which diffuse() applies:
// 28/(23π) (1 − (1 − n·l/2)⁵)(1 − (1 − n·v/2)⁵), the diffuse part of their coupled model; each
// factor by pow5_complement's polynomial, which does not cancel at grazing (where it is ≈ 5 n·l/2).
float fd_ashikhmin_shirley(float n_dot_l, float n_dot_v) {
    return 28.0 / (23.0 * PI) * pow5_complement(0.5 * n_dot_l) * pow5_complement(0.5 * n_dot_v);
}

// Oren & Nayar 1994 eq. (30)-(32), the full L1 term (C1, C2, C3), σ in radians:
// f1 = (1/π)[C1 + cos φ C2 tan β + (1 - |cos φ|) C3 tan((α+β)/2)], α = max(θi,θo), β = min(θi,θo).
// Stable forms: tan((α+β)/2) = (sin α + sin β)/(cos α + cos β); the C2 factor sin α - (2β/π)³, which
// cancels as both angles reach 90°, is written with the complements δ = π/2 - θ (from atan2(cos, sin))
// as -(1 - cos δa) + u(3 - 3u + u²), u = 2δb/π.
float fd_oren_nayar(float n_dot_l, float sin_l, float n_dot_v, float sin_v, float cos_phi, float sigma) {
    float s2 = sigma * sigma;
    bool l_wider = n_dot_l < n_dot_v; // θi > θo
    float cos_a = l_wider ? n_dot_l : n_dot_v;
    float sin_a = l_wider ? sin_l : sin_v;
    float cos_b = l_wider ? n_dot_v : n_dot_l;
    float sin_b = l_wider ? sin_v : sin_l;
    float alpha = atan2_(sin_a, cos_a);
    float beta = atan2_(sin_b, cos_b);
    float c1 = 1.0 - 0.5 * s2 / (s2 + 0.33);
    float b_frac = s2 / (s2 + 0.09);
    float c2;
    if (cos_phi >= 0.0) {
        c2 = 0.45 * b_frac * sin_a;
    } else {
        float da = atan2_(cos_a, sin_a);
        float u = 2.0 * atan2_(cos_b, sin_b) / PI;
        c2 = 0.45 * b_frac * (-one_minus_cos(da) + u * (3.0 + u * (-3.0 + u)));
    }
    float c3 = 0.125 * b_frac * sq(4.0 * alpha * beta / (PI * PI));
    float tan_b = sin_b / cos_b;
    float tan_ab2 = (sin_a + sin_b) / (cos_a + cos_b);
    float l1 = c1 + cos_phi * c2 * tan_b + (1.0 - abs(cos_phi)) * c3 * tan_ab2;
    // max: the fit goes negative for σ ≳ 0.7 rad in the forward plane near grazing (e.g. -0.052 at
    // σ = 1, θi = θo → 90°, φ = 180°); a BRDF cannot be negative.
    return INV_PI * max(l1, 0.0);
}

// Oren & Nayar 1994 eq. (39), the inter-reflection term L2 (multiplied by ρ² by the caller):
// f2 = (0.17/π) σ²/(σ²+0.13) (1 - cos φ (2β/π)²), with 1 - c x² = (1 - c) + c u(2 - u), x = 1 - u,
// u = 2δb/π, so it does not cancel at φ = 0, β → 90°.
float fd_oren_nayar_l2(float n_dot_l, float sin_l, float n_dot_v, float sin_v, float cos_phi, float sigma) {
    float s2 = sigma * sigma;
    bool l_wider = n_dot_l < n_dot_v;
    float cos_b = l_wider ? n_dot_v : n_dot_l;
    float sin_b = l_wider ? sin_v : sin_l;
    float u = 2.0 * atan2_(cos_b, sin_b) / PI;
    return INV_PI * 0.17 * s2 / (s2 + 0.13) * ((1.0 - cos_phi) + cos_phi * u * (2.0 - u));
}

// A + B s / t of the qualitative model (π f_d / ρ, dimensionless): sample b's weight 1 - Fd needs
// it without the 1/π round trip, which would leave 1 - Fd = ±1 ulp where it must be 0.
float oren_nayar_fast_factor(float s, float n_dot_l, float n_dot_v, float sigma) {
    float s2 = sigma * sigma;
    float a = 1.0 - 0.5 * s2 / (s2 + 0.33);
    float b = 0.45 * s2 / (s2 + 0.09);
    float t = s >= 0.0 ? max(n_dot_l, n_dot_v) : 1.0;
    return a + b * s / t;
}

// Sample b's specular weight 1 - Fd = 1 - n·l (A + B s/t), as (1 - n·l) + n·l (0.5σ²/(σ²+0.33) - B s/t):
// 1 - A is formed exactly, so the weight stays accurate where it is near 0 (smooth, normal incidence).
float oren_nayar_fast_one_minus_fd(float s, float n_dot_l, float n_dot_v, float sigma) {
    float s2 = sigma * sigma;
    float one_minus_a = 0.5 * s2 / (s2 + 0.33);
    float b = 0.45 * s2 / (s2 + 0.09);
    float t = s >= 0.0 ? max(n_dot_l, n_dot_v) : 1.0;
    return (1.0 - n_dot_l) + n_dot_l * (one_minus_a - b * s / t);
}

// The qualitative Oren-Nayar of the seed's sample b (Oren & Nayar 1994 eq. (30) simplified, in the
// dot-product form): (1/π)(A + B s / t), s = l·v - n·l n·v, t = max(n·l, n·v) if s ≥ 0 else 1,
// A = 1 - 0.5σ²/(σ²+0.33), B = 0.45σ²/(σ²+0.09). s is passed as sin θi sin θo cos φ (no cancellation).
float fd_oren_nayar_fast(float s, float n_dot_l, float n_dot_v, float sigma) {
    return INV_PI * oren_nayar_fast_factor(s, n_dot_l, n_dot_v, sigma);
}

#endif
