// The split-sum DFG table by deterministic quadrature: Karis 2013 ("Real Shading in Unreal Engine
// 4", the environment BRDF) in Filament's multiple-scattering form (Filament's documentation,
// §5.3.4.7, after Lagarde & de Rousiers 2014 and Kulla & Conty 2017): for GGX with height-correlated
// Smith, DFG.x = ∫ Fc Gv and DFG.y = ∫ Gv over half vectors drawn by D(h) cos θh, with
// Gv = G2(l, v) (v·h) / ((n·h)(n·v)) and Fc = (1 − v·h)⁵. DFG.y is the single-scattering albedo
// E(μ) with F = 1, and Schlick's specular albedo is mix(DFG.x, DFG.y, f0).
#ifndef BRDF_DFG_GLSL
#define BRDF_DFG_GLSL
#include "common.glsl"
#include "visibility.glsl"

// Gauss–Legendre nodes and weights on [0, 1], 8 points (cpu::dfg::GL8).
const float GL_X[8] = float[8](0.019855071751231912, 0.10166676129318664, 0.2372337950418355,
                               0.4082826787521751, 0.5917173212478248, 0.7627662049581645,
                               0.8983332387068134, 0.9801449282487681);
const float GL_W[8] = float[8](0.050614268145188344, 0.11119051722668717, 0.15685332293894352,
                               0.18134189168918088, 0.18134189168918088, 0.15685332293894352,
                               0.11119051722668717, 0.050614268145188344);

// The half vector that D(h) cos θh puts at CDF value u = 1 − t² (Walter et al. 2007 eq. 35,
// tan²θh = α² u / (1 − u)). The rule runs over t: the integrand's 1/cos θh ~ (1 − u)^(−1/2) at
// θh → 90° becomes smooth (du = 2t dt), and 1 − u = t² is exact.
// sin²θh = α² (1 − t²) / (t² + α² (1 − t²)).
float dfg_sin2_h(float alpha, float t) {
    float a2 = alpha * alpha;
    float u = 1.0 - t * t;
    return a2 * u / (t * t + a2 * u);
}

// cos²θh = t² / (t² + α² (1 − t²)).
float dfg_cos2_h(float alpha, float t) {
    float a2 = alpha * alpha;
    return t * t / (t * t + a2 * (1.0 - t * t));
}

// The azimuth of h beyond which l falls below the horizon: n·l > 0 is cos φh > c* with
// c* = μ (sin²θh − cos²θh) / (2 cos θh sin θv sin θh); the integrand meets 0 there continuously,
// so the rule over [0, φmax] sees no step. π when the whole circle is above, 0 when none is.
// c*(t) itself (±large where q = 0): it falls from +∞ at t = 0 to −∞ at t = 1, so the rule splits
// t at c* = 1 (below it nothing is above the horizon) and c* = −1 (above it all of the circle is).
float dfg_edge(float n_dot_v, float alpha, float t) {
    float a2 = alpha * alpha;
    float u = 1.0 - t * t;
    float den = t * t + a2 * u;
    float ch = t / sqrt(den);
    float sh = sqrt(a2 * u / den);
    float sv = sqrt(max(0.0, 1.0 - n_dot_v * n_dot_v)); // rounding may make 1 − μ² < 0 at μ = 1
    float num = n_dot_v * (a2 * u - t * t) / den;
    float q = 2.0 * ch * sv * sh;
    return q > 0.0 ? num / q : (num < 0.0 ? -1e30 : 1e30);
}

// The t where c*(t) = c, by bisection on [0, 1] (c* falls through it once).
float dfg_split(float n_dot_v, float alpha, float c) {
    float lo = 0.0, hi = 1.0;
    for (int k = 0; k < 40; ++k) {
        float mid = 0.5 * (lo + hi);
        if (dfg_edge(n_dot_v, alpha, mid) > c) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return 0.5 * (lo + hi);
}

// t and dt/ds at s ∈ [0, 1] of piece 0 ([t₁, t₂] by smoothstep: φmax goes from 0 to π like a
// square root at both ends, and 6s(1 − s) smooths both) or piece 1 ([t₂, 1], linear).
vec2 dfg_map(float t1, float t2, uint piece, float s) {
    if (piece == 0u) {
        float d = t2 - t1;
        return vec2(t1 + d * s * s * (3.0 - 2.0 * s), d * 6.0 * s * (1.0 - s));
    }
    float d = 1.0 - t2;
    return vec2(t2 + d * s, d);
}

float dfg_phi_max(float n_dot_v, float alpha, float t) {
    float c = dfg_edge(n_dot_v, alpha, t);
    return c <= -1.0 ? PI : (c >= 1.0 ? 0.0 : acos(c));
}

// (Fc Gv, Gv) at (t, u2) times 2t φmax / π: θh from u = 1 − t², φh = φmax u2 over the part of the
// half circle whose reflection is above the horizon (v lies in the x-z plane, so the integrand is
// even in φh and half the circle is the whole average).
vec2 dfg_integrand(float n_dot_v, float alpha, float t, float u2) {
    float pm = dfg_phi_max(n_dot_v, alpha, t);
    if (!(pm > 0.0)) {
        return vec2(0.0);
    }
    float s2 = dfg_sin2_h(alpha, t);
    float ch = sqrt(dfg_cos2_h(alpha, t));
    float sh = sqrt(s2);
    float ph = pm * u2;
    float sv = sqrt(max(0.0, 1.0 - n_dot_v * n_dot_v));
    float v_dot_h = sv * sh * cos(ph) + n_dot_v * ch;
    float n_dot_l = 2.0 * v_dot_h * ch - n_dot_v;
    if (!(n_dot_l > 0.0) || !(v_dot_h > 0.0)) {
        return vec2(0.0);
    }
    float ml = mu_lambda_ggx(n_dot_l, alpha);
    float mv = mu_lambda_ggx(n_dot_v, alpha);
    // Gv = G2 (v·h) / ((n·h)(n·v)) with G2 = 4 (n·l)(n·v) V.
    float vis = v_smith_correlated(n_dot_l, n_dot_v, ml, mv);
    float gv = 4.0 * n_dot_l * vis * v_dot_h / ch * (2.0 * t * pm * INV_PI);
    float c = 1.0 - v_dot_h;
    float c2 = c * c;
    return vec2(c2 * c2 * c * gv, gv);
}

#endif
