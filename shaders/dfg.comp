#version 450
// The split-sum DFG table by deterministic quadrature (brdf/dfg.glsl): one invocation per texel,
// μ = (i + 0.5) / n_mu, perceptual r = (j + 0.5) / n_r, α = r². The rule (cpu::dfg::dfg_node's):
// t split where the reflection's horizon cut starts and ends, each piece in `panels` × `panels`
// cells of 8 × 8 Gauss–Legendre points (brdf/dfg.glsl), summed with Kahan's compensation
// (`precise`: no reassociation), so the f32 sum of 4096+ terms keeps its last bits.
#extension GL_GOOGLE_include_directive : require
#include "brdf/dfg.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) buffer Out { vec2 dfg[]; };

layout(push_constant) uniform Push {
    uint n_mu;
    uint n_r;
    uint panels;
    uint count;           // texels in this dispatch
    uint row_invocations; // invocations per workgroup row
    uint first;           // first texel of this dispatch
} pc;

void main() {
    uint id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (id >= pc.count) {
        return;
    }
    uint t = pc.first + id;
    uint i = t % pc.n_mu;
    uint j = t / pc.n_mu;
    float mu = (float(i) + 0.5) / float(pc.n_mu);
    float r = (float(j) + 0.5) / float(pc.n_r);
    float alpha = r * r;
    float t1 = dfg_split(mu, alpha, 1.0);
    float t2 = dfg_split(mu, alpha, -1.0);
    float hp = 1.0 / float(pc.panels);
    precise vec2 sum = vec2(0.0);
    precise vec2 comp = vec2(0.0);
    for (uint piece = 0u; piece < 2u; ++piece) {
        for (uint p1 = 0u; p1 < pc.panels; ++p1) {
            for (uint k1 = 0u; k1 < 8u; ++k1) {
                vec2 tm = dfg_map(t1, t2, piece, (float(p1) + GL_X[k1]) * hp);
                for (uint p2 = 0u; p2 < pc.panels; ++p2) {
                    for (uint k2 = 0u; k2 < 8u; ++k2) {
                        float u2 = (float(p2) + GL_X[k2]) * hp;
                        float w = GL_W[k1] * GL_W[k2] * hp * hp * tm.y;
                        precise vec2 y = w * dfg_integrand(mu, alpha, tm.x, u2) - comp;
                        precise vec2 s = sum + y;
                        comp = (s - sum) - y;
                        sum = s;
                    }
                }
            }
        }
    }
    dfg[id] = sum;
}
