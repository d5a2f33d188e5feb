// Multiple-scattering compensation of microfacet lobes from the albedo tables.
#ifndef BRDF_MULTISCATTER_GLSL
#define BRDF_MULTISCATTER_GLSL
#include "common.glsl"

// Kulla & Conty 2017 ("Revisiting Physically Based Shading at Imageworks", SIGGRAPH course), the
// energy-compensation lobe f_ms = (1 - E(μo))(1 - E(μi)) / (π (1 - E_avg)) times the Fresnel factor
// F_avg² E_avg / (1 - F_avg (1 - E_avg)) (the sum over bounces k ≥ 2 of F_avg^k (1-E_avg)^(k-1) E_avg).
// Arguments are the complements c = 1 - E from the table. Symmetric in μi, μo: reciprocal. As α → 0
// the complements vanish and so does the lobe: below c_avg = 1e-6 it is 0 (the table's noise would
// otherwise divide 0 by 0).
vec3 f_ms_kulla_conty(float c_o, float c_i, float c_avg, vec3 f_avg) {
    if (c_avg < 1e-6) {
        return vec3(0.0);
    }
    float lobe = max(c_o, 0.0) * max(c_i, 0.0) / (PI * c_avg);
    vec3 fms = f_avg * f_avg * (1.0 - c_avg) / (vec3(1.0) - f_avg * c_avg);
    return lobe * fms;
}

// Turquin 2019 ("Practical multiple scattering compensation for microfacet models", Ubisoft
// technical report): the single-scattering lobe scaled by 1 + F0 (1 - E(μo)) / E(μo), c_o = 1 - E(μo).
// Depends on μo only: not reciprocal. max: E(μo) ≥ 1e-4 keeps the factor finite at the horizon.
vec3 ms_turquin_factor(float c_o, vec3 f0) {
    return vec3(1.0) + f0 * c_o / max(1.0 - c_o, 1e-4);
}

#endif
