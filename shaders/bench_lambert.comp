#version 450
// A minimal hand-written Lambert kernel with eval.comp's interface, for the specialisation
// benchmark: what a user would write by hand for ρ/π over the same grid and layout.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x = 64) in;

struct Params {
    vec4 albedo;
    vec4 f0;
    vec4 specular;
    vec4 eta;
    vec4 k;
    float f90;
    float metallic;
    float ior;
    float exponent;
    float gamma;
    float oren_nayar_l2;
    float blinn_norm;
    float pad0;
};
#ifndef UBO_VEC4S
#define UBO_VEC4S 4096
#endif
layout(std140, set = 0, binding = 0) uniform ParamsBuf { Params params; };
#ifdef TABLES_SSBO
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
#define TABLE(i) tables[i]
#else
layout(std140, set = 0, binding = 1) uniform TablesBuf { vec4 tables4[UBO_VEC4S]; };
#define TABLE(i) tables4[(i) >> 2u][(i) & 3u]
#endif
// [rough][dir_stride][3], dir_stride = dir_count rounded up to EVAL_DIRS (eval.comp's layout and
// store form).
#include "store.glsl"
layout(push_constant) uniform Push {
    uint dir_offset;
    uint dir_count;
    uint rough_offset;
    uint rough_count;
    uint n_ti;
    uint n_to;
    uint n_phi;
    uint row_invocations;
} pc;

bool lit(uint d) {
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    return TABLE(iti) > 0.0 && TABLE(2u * pc.n_ti + ito) > 0.0;
}

// EVAL_DIRS consecutive direction pairs per invocation, as eval.comp (the host defines it).
void main() {
    uint inv = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    uint local0 = inv * EVAL_DIRS;
    if (local0 >= pc.dir_count) {
        return;
    }
    uint last = pc.dir_count - 1u;
    vec3 rho = params.albedo.rgb * (0.31830988618379067154 * (1.0 - params.metallic));
    float f[3u * EVAL_DIRS];
    [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
        // Pairs past the chunk repeat its last direction into the padding.
        vec3 v = lit(pc.dir_offset + min(local0 + k, last)) ? rho : vec3(0.0);
        f[3u * k] = v.r;
        f[3u * k + 1u] = v.g;
        f[3u * k + 2u] = v.b;
    }
    uint plane = plane_words(pc.dir_count);
    for (uint j = 0u; j < pc.rough_count; ++j) {
        store_pairs(j * plane + inv * PAIR_WORDS, f);
    }
}
