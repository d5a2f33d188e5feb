// The Phong family. Lobes are x^n with x = r·v or n·h, given together with d = 1 - x, each computed
// without cancellation by the geometry: x^n = exp(n log1p(-d)) while d < 1/2, exp(n log x) beyond.
// The relative error then stays near |n log x| ulp, where pow(x, n) on a rounded x loses n ulp
// (1e4 ulp at n = 1e4), and neither 1 - x nor 1 - d cancels.
#ifndef BRDF_PHONG_GLSL
#define BRDF_PHONG_GLSL
#include "common.glsl"

// x^n for x = 1 - d; 0 past the lobe's horizon (x ≤ 0). n = 0 gives 1 (pow(0,0) := 1).
// The horizon test is on x alone: d rounds to 1 in f32 for x ≲ 3e-8, where a small-n lobe is still
// large (x^0.05 = 0.4 at x = 1e-8), so testing d as well cut the lobe off too early.
float cos_pow(float x, float d, float n) {
    if (n == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return exp(n * (d < 0.5 ? log1p_(-d) : log(x)));
}

// Phong 1975, the unnormalised lobe (r·v)^n, r = reflect(l).
float fs_phong(float r_dot_v, float one_minus_r_dot_v, float n) { return cos_pow(r_dot_v, one_minus_r_dot_v, n); }

// Energy-conserving Phong (Lewis 1994): (n+2)/(2π) (r·v)^n; albedo 1 at normal incidence.
// (The seed's (n+1)/(2π) normalises the lobe alone, without the cosine.)
float fs_phong_normalized(float r_dot_v, float one_minus_r_dot_v, float n) {
    return (n + 2.0) / (2.0 * PI) * cos_pow(r_dot_v, one_minus_r_dot_v, n);
}

// Blinn 1977, the unnormalised lobe (n·h)^n.
float fs_blinn_phong(float n_dot_h, float one_minus_n_dot_h, float n) { return cos_pow(n_dot_h, one_minus_n_dot_h, n); }

// Normalisation of the Blinn-Phong BRDF. mode 0: exact energy conservation at normal incidence,
// (n+2)(n+4) / (8π (2^(-n/2) + n)) (Giesen 2009, "The Blinn-Phong normalization zoo");
// mode 1: the common approximation (n+8)/(8π) (Akenine-Möller et al., RTR); mode 2: the seed's
// (n+2) / (4π (2 - 2^(-n/2))), which normalises the lobe without the cosine factor.
float blinn_phong_norm(float n, float mode) {
    if (mode < 0.5) {
        // (n+2) ((n+4)/(…)): the product (n+2)(n+4) overflows f32 for n ≳ 1.8e19 (α ≲ 3e-10).
        return (n + 2.0) * ((n + 4.0) / (8.0 * PI * (exp2(-0.5 * n) + n)));
    }
    if (mode < 1.5) {
        return (n + 8.0) / (8.0 * PI);
    }
    return (n + 2.0) / (4.0 * PI * (2.0 - exp2(-0.5 * n)));
}

float fs_blinn_phong_normalized(float n_dot_h, float one_minus_n_dot_h, float n, float mode) {
    return blinn_phong_norm(n, mode) * cos_pow(n_dot_h, one_minus_n_dot_h, n);
}

// Walter et al. 2007 §5.2: Blinn-Phong exponent matching Beckmann of width α, n = 2/α² - 2.
float blinn_exponent_from_alpha(float alpha) { return max(2.0 / (alpha * alpha) - 2.0, 0.0); }

// Phong exponent ≈ a quarter of the Blinn-Phong one (r·v falls off twice as fast in angle as n·h).
float phong_exponent_from_alpha(float alpha) { return 0.25 * blinn_exponent_from_alpha(alpha); }

// Ashikhmin & Shirley 2000 eq. 4, the lobe without its Fresnel factor:
// sqrt((n_u+1)(n_v+1)) / (8π) · (n·h)^E / ((l·h) max(n·l, n·v)), E = (n_u h_x² + n_v h_y²) / |n×h|².
// With e_num = n_u h_x² + n_v h_y² and s = |n×h|², ln (n·h)^E is −½ e_num log1p_over_x(−s) while
// s < ½ (finite at the peak, where E alone is 0/0) and (e_num/s) log(n·h) beyond (near the horizon
// 1 − s cancels, n·h does not), as cos_pow does; no pow on a rounded n·h.
// The square root is taken per factor: (n_u+1)(n_v+1) overflows f32 for n ≳ 1.8e19 (α ≲ 3e-10).
float fs_ashikhmin_shirley(float n_dot_l, float n_dot_v, float n_dot_h, float l_dot_h, float n_cross_h2, float e_num, float nu, float nv) {
    float s = n_cross_h2;
    float ln = s < 0.5 ? -0.5 * e_num * log1p_over_x(-s) : e_num / s * log(n_dot_h);
    return sqrt(nu + 1.0) * sqrt(nv + 1.0) / (8.0 * PI) * exp(ln) / (l_dot_h * max(n_dot_l, n_dot_v));
}

#endif
