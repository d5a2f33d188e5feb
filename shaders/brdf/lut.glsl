// Albedo table lookups (binding 4 of the kernels that evaluate multiple-scattering terms). The table
// holds the complement C = 1 - E(μ, α) of the single-scattering lobe's albedo with F = 1 (the terms
// need 1 - E, which would cancel in f32 as E → 1), on an endpoint grid over √μ (or μ) × r = √α (or
// α), and C_avg(α) = 2∫C(μ)μ dμ = 1 - E_avg of the same interpolant, so a compensated white furnace
// closes exactly up to the table's own interpolation error. Layout: src/lut.rs (`lut_bytes`).
#ifndef BRDF_LUT_GLSL
#define BRDF_LUT_GLSL
#include "common.glsl"
// floor_index: the table cell as vector instructions (an f32 kernel only: no f64 build has ms=).
#include "../cell.glsl"

layout(std430, set = 0, binding = 4) readonly buffer LutBuf {
    uint lut_n_mu;
    uint lut_n_alpha;
    uint lut_mu_axis;   // 0: uniform in μ, 1: in √μ, 2: in √t, t = μ / (μ + α sin θ) (see lut_x_end)
    uint lut_alpha_r;   // 1: the α axis is uniform in r = √α
    vec4 lut_f_avg;     // hemispherical average of the model's Fresnel, per channel
    vec4 lut_f0;        // its normal-incidence value (Turquin's F0)
    float lut_data[];   // C[n_alpha][n_mu], then C_avg[n_alpha]
};

// Continuous table coordinate of x in [0, 1] on an n-node endpoint axis: index and weight.
void lut_coord(float x, uint n, out uint i0, out float w) {
    float t = clamp(x, 0.0, 1.0) * float(n - 1u);
    float f = min(floor(t), float(n - 2u));
    i0 = floor_index(f, n - 1u);
    w = t - f;
}

// The μ-axis coordinate's distance from the axis' end, 1 - x. The masking axis is x = √t with
// t = a / (1 + a), a = μ / (α sin θ) = cot θ / α: Smith's Λ for GGX is a function of a alone, so C
// varies smoothly in (t, α) where it is steep in (μ, α) near μ ~ α; t = μ / (μ + α sin θ) (no 1/0
// at α → 0: t → 1). There C ∝ 1 - t as t → 1 (μ ≫ α), and 1 - x formed from an f32 x near 1 keeps
// only x's absolute precision: C lost 2e-3 of itself at α 1e-4, μ 0.9. So 1 - t = α sin θ /
// (μ + α sin θ) is formed directly and 1 - √t = (1 - t) / (1 + √t).
float lut_x_end(float mu, float alpha) {
    if (lut_mu_axis == 2u) {
        float m = max(mu, 0.0);
        float a = alpha * sqrt(max(1.0 - m * m, 0.0));
        float den = max(m + a, 1e-30);
        return (a / den) / (1.0 + sqrt(m / den));
    }
    return 1.0 - (lut_mu_axis == 1u ? sqrt(max(mu, 0.0)) : mu);
}
// lut_coord counted from the axis' end (x_end = 1 - x): the cell's lower node and that node's
// weight 1 - w, which keeps its digits as x → 1 where lut_coord's w would round to 1.
void lut_coord_end(float x_end, uint n, out uint i0, out float wc) {
    float pe = clamp(x_end, 0.0, 1.0) * float(n - 1u);
    float f = min(floor(pe), float(n - 2u));
    i0 = n - 2u - floor_index(f, n - 1u);
    wc = pe - f;
}
// Bilinear C(μ, α) = 1 - E(μ, α), each μ pair as its upper node plus the lower node's share.
float lut_c(float mu, float alpha) {
    uint i, j;
    float wc, wj;
    lut_coord_end(lut_x_end(mu, alpha), lut_n_mu, i, wc);
    lut_coord(lut_alpha_r == 1u ? sqrt(alpha) : alpha, lut_n_alpha, j, wj);
    uint n = lut_n_mu;
    float e00 = lut_data[j * n + i];
    float e01 = lut_data[j * n + i + 1u];
    float e10 = lut_data[(j + 1u) * n + i];
    float e11 = lut_data[(j + 1u) * n + i + 1u];
    return mix(e01 + wc * (e00 - e01), e11 + wc * (e10 - e11), wj);
}
// The α of table row j, as its nodes were integrated (at least 1e-5, the albedo integrators'
// smallest α: engine::albedo::ALBEDO_ALPHA_MIN).
float lut_row_alpha(uint j) {
    float y = float(j) / float(lut_n_alpha - 1u);
    return max(lut_alpha_r == 1u ? y * y : y, 1e-5);
}

// C_avg(α) = 1 - E_avg(α), between rows as the lookup's own μ-integral behaves: on the masking
// axis C is a function of μ/α at small α with an α/μ tail, so 2∫C(μ)μ dμ grows as α there and
// C_avg/α is what is interpolated (a plain lerp in r = √α overstated it 3x at α = 1e-4, between
// the rows at 1e-5 and 1e-3, and a compensated furnace lost 3.7e-3 at grazing); on the other
// axes C_avg itself.
float lut_c_avg(float alpha) {
    uint j;
    float wj;
    lut_coord(lut_alpha_r == 1u ? sqrt(alpha) : alpha, lut_n_alpha, j, wj);
    uint base = lut_n_alpha * lut_n_mu;
    float c0 = lut_data[base + j], c1 = lut_data[base + j + 1u];
    if (lut_mu_axis != 2u) {
        return mix(c0, c1, wj);
    }
    // Below the first row past 0, that row's C_avg/α: it changes little down to α ~ 1e-4 (GGX:
    // 0.065 to 0.066) and rises only below (0.078 at the 1e-5 row), where C is nonzero only at
    // μ ≲ 1e-3.
    float k1 = c1 / lut_row_alpha(j + 1u);
    return alpha * (j == 0u ? k1 : mix(c0 / lut_row_alpha(j), k1, wj));
}
#endif
