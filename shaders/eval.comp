#version 450
// Grid evaluation: one invocation per (θi, θo, φ) direction pair, looping over the chunk's
// roughness values (the geometry and the roughness-free terms are computed once).
#extension GL_GOOGLE_include_directive : require
#include "brdf/brdf.glsl"

#ifndef EVAL_LOCAL_SIZE
#define EVAL_LOCAL_SIZE 64
#endif
layout(local_size_x = EVAL_LOCAL_SIZE) in;

layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { Params params; };
// grid: cos θi[n_ti], sin θi[n_ti], cos θo[n_to], sin θo[n_to], cos φ[n_phi], sin φ[n_phi];
// POINT_LIST: 6 floats per direction pair
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { Rough rough[]; };
// [rough_count][dir_count][3]
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { float outv[]; };

// Rust twin: eval::DispatchPush.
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

#ifndef DIRS_PER_INVOCATION
#define DIRS_PER_INVOCATION 1u
#endif

void eval_dir(uint local) {
    uint d = pc.dir_offset + local;
#ifdef POINT_LIST
    // Per-point directions: tables[6 d ..] = cos θi, sin θi, cos θo, sin θo, cos φ, sin φ.
    uint b = 6u * d;
    Geom g = make_geom(tables[b], tables[b + 1u], tables[b + 2u], tables[b + 3u], tables[b + 4u],
                       tables[b + 5u]);
#else
    uint iphi = d % pc.n_phi;
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    uint o_to = 2u * pc.n_ti;
    uint o_phi = o_to + 2u * pc.n_to;
    Geom g = make_geom(tables[iti], tables[pc.n_ti + iti], tables[o_to + ito],
                       tables[o_to + pc.n_to + ito], tables[o_phi + iphi],
                       tables[o_phi + pc.n_phi + iphi]);
#endif
    Params p = params;
    for (uint j = 0u; j < pc.rough_count; ++j) {
        vec3 f = eval_brdf(g, rough[pc.rough_offset + j], p);
        uint o = (j * pc.dir_count + local) * 3u;
        outv[o] = f.r;
        outv[o + 1u] = f.g;
        outv[o + 2u] = f.b;
    }
}

void main() {
    // Each invocation takes DIRS_PER_INVOCATION direction pairs, strided by the invocation count so
    // neighbouring invocations still write neighbouring words (amortises llvmpipe's fixed
    // per-invocation cost; benches/NOTES.md).
    uint inv = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    uint total = (pc.dir_count + DIRS_PER_INVOCATION - 1u) / DIRS_PER_INVOCATION;
    if (inv >= total) {
        return;
    }
    for (uint q = 0u; q < DIRS_PER_INVOCATION; ++q) {
        uint local = inv + q * total;
        if (local >= pc.dir_count) {
            break;
        }
        eval_dir(local);
    }
}
