#version 450
// Directional albedo E(μo) = ∫ f_r(l, v) cos θl dωl by deterministic quadrature, for any
// microfacet D × G with F = 1 (the multiple-scattering tables): the DFG table's rule
// (brdf/dfg.glsl) with its change of variables, half vectors by GGX's D(h) cos θh at the node's α
// (u = 1 − t², φh over the arc whose reflection stays above the horizon, t split where that arc
// begins and ends), and the integrand f cos θl over the map's density. The geometry is built
// from the map's own half vector (n·h, |n×h|² exact in t), not recomputed from l + v: at α = 1e-5
// f32 directions do not resolve the lobe. One invocation per (μ, roughness) node; twin:
// engine::albedo::albedo_quad_cpu.
#extension GL_GOOGLE_include_directive : require
#include "brdf/brdf.glsl"
#include "brdf/dfg.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { Params params; };
// cos θo, sin θo per μ node
layout(std430, set = 0, binding = 1) readonly buffer MuBuf { vec2 mus[]; };
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { Rough rough[]; };
// [rough][mu]
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { float outv[]; };

layout(push_constant) uniform Push {
    uint n_mu;
    uint n_rough;
    uint panels;
    uint count;           // nodes in this dispatch
    uint row_invocations; // invocations per workgroup row
    uint first;           // first node of this dispatch
} pc;

// f cos θl / (the map's density of l) · 2t φmax/π at (t, u2), 0 where l is below the horizon.
float albedo_quad_term(float mu, float sv, float t, float u2, Rough re, Params p) {
    float alpha = re.alpha;
    float pm = dfg_phi_max(mu, alpha, t);
    if (!(pm > 0.0)) {
        return 0.0;
    }
    float s2 = dfg_sin2_h(alpha, t);
    float ch = sqrt(dfg_cos2_h(alpha, t));
    float sh = sqrt(s2);
    float ph = pm * u2;
    float cph = cos(ph), sph = sin(ph);
    float vh = sv * sh * cph + mu * ch;
    // l = 2 (v·h) h − v with v = (sin θo, 0, cos θo).
    float lx = 2.0 * vh * sh * cph - sv, ly = 2.0 * vh * sh * sph, lz = 2.0 * vh * ch - mu;
    if (!(lz > 0.0) || !(vh > 0.0)) {
        return 0.0;
    }
    float sl = sqrt(lx * lx + ly * ly);
    Geom g;
    g.n_dot_l = lz;
    g.n_dot_v = mu;
    g.sin_l = sl;
    g.sin_v = sv;
    g.cos_phi = sl > 0.0 ? lx / sl : 1.0;
    g.n_dot_h = ch;
    g.n_cross_h2 = s2;
    g.l_dot_h = vh;
    g.one_minus_n_dot_h = s2 / (1.0 + ch);
    g.r_dot_v = lz * mu - sl * sv * g.cos_phi;
    // |r − v|²/2 with r = reflect(l) = (−l_x, −l_y, l_z): no cancellation at the mirror.
    g.one_minus_r_dot_v = 0.5 * ((lx + sv) * (lx + sv) + ly * ly + (lz - mu) * (lz - mu));
    g.s_on = sl * sv * g.cos_phi;
    float f = eval_brdf(g, re, p).r;
    float density = d_ggx(ch, s2, alpha) * ch / (4.0 * vh);
    return f * lz / density * (2.0 * t * pm * INV_PI);
}

void main() {
    uint id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (id >= pc.count) {
        return;
    }
    uint node = pc.first + id;
    uint imu = node % pc.n_mu;
    uint ir = node / pc.n_mu;
    Params p = params;
    Rough re = rough[ir];
    float mu = mus[imu].x, sv = mus[imu].y;
    float t1 = dfg_split(mu, re.alpha, 1.0);
    float t2 = dfg_split(mu, re.alpha, -1.0);
    float hp = 1.0 / float(pc.panels);
    precise float sum = 0.0;
    precise float comp = 0.0;
    for (uint piece = 0u; piece < 2u; ++piece) {
        for (uint p1 = 0u; p1 < pc.panels; ++p1) {
            for (uint k1 = 0u; k1 < 8u; ++k1) {
                vec2 tm = dfg_map(t1, t2, piece, (float(p1) + GL_X[k1]) * hp);
                for (uint p2 = 0u; p2 < pc.panels; ++p2) {
                    for (uint k2 = 0u; k2 < 8u; ++k2) {
                        float u2 = (float(p2) + GL_X[k2]) * hp;
                        float w = GL_W[k1] * GL_W[k2] * hp * hp * tm.y;
                        precise float y = w * albedo_quad_term(mu, sv, tm.x, u2, re, p) - comp;
                        precise float s = sum + y;
                        comp = (s - sum) - y;
                        sum = s;
                    }
                }
            }
        }
    }
    outv[id] = sum;
}
