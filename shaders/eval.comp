#version 450
// Grid evaluation. Each invocation takes EVAL_DIRS (8) consecutive direction pairs of the chunk,
// computes their geometry once and loops over the chunk's roughness values; per roughness it
// writes the 8 × RGB = 24 floats as six 16-byte stores (store.glsl). Small read-only inputs live
// in uniform buffers. Why: llvmpipe compiles every storage-buffer access lane by lane (a loop in
// Mesa 22, scatters in Mesa 25) and pays a fixed cost per invocation, so few, wide stores, many
// pairs per invocation and no storage-buffer loads in the loop are what make it fast (measured in
// benches/NOTES.md); on GPUs this is the usual coalesced pattern.
#extension GL_GOOGLE_include_directive : require
#include "brdf/brdf.glsl"

#ifndef EVAL_LOCAL_SIZE
#define EVAL_LOCAL_SIZE 64
#endif
layout(local_size_x = EVAL_LOCAL_SIZE) in;

// Capacity of the uniform blocks in vec4s (the host pads each uniform buffer to exactly this).
#ifndef UBO_VEC4S
#define UBO_VEC4S 4096
#endif

// std140 here equals the std430 layout of the Rust twin (tests/layout.rs).
layout(std140, set = 0, binding = 0) uniform ParamsBuf { Params params; };
// grid: cos θi[n_ti], sin θi[n_ti], cos θo[n_to], sin θo[n_to], cos φ[n_phi], sin φ[n_phi];
// POINT_LIST: 6 floats per direction pair (large, so a storage buffer).
#if defined(POINT_LIST) || defined(TABLES_SSBO)
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
#define TABLE(i) tables[i]
#else
layout(std140, set = 0, binding = 1) uniform TablesBuf { vec4 tables4[UBO_VEC4S]; };
#define TABLE(i) tables4[(i) >> 2u][(i) & 3u]
#endif
#ifdef ROUGH_SSBO
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { Rough rough[]; };
#else
layout(std140, set = 0, binding = 2) uniform RoughBuf { Rough rough[UBO_VEC4S]; };
#endif
// [rough_count][dir_stride][3] floats, dir_stride = dir_count rounded up to EVAL_DIRS (the host
// skips the padding); viewed as vec4s: an invocation's 24 floats are 6 aligned vec4s.
#include "store.glsl"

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

#define EVAL_DIRS 8u

#ifdef POINT_LIST
// Per-point directions: tables[6 d ..] = cos θi, sin θi, cos θo, sin θo, cos φ, sin φ.
Geom geom_at(uint d) {
    uint b = 6u * d;
    return make_geom(TABLE(b), TABLE(b + 1u), TABLE(b + 2u), TABLE(b + 3u), TABLE(b + 4u),
                     TABLE(b + 5u));
}
#else
// Direction pair d is (θi, θo, φ) = (iti, ito, iphi) with φ fastest.
// (cos θi, sin θi, cos θo, sin θo) of a pair.
vec4 theta_at(uint iti, uint ito) {
    uint o_to = 2u * pc.n_ti;
    return vec4(TABLE(iti), TABLE(pc.n_ti + iti), TABLE(o_to + ito), TABLE(o_to + pc.n_to + ito));
}

// The geometry at θ = theta_at(…) and φ index iphi.
Geom geom_phi(vec4 th, uint iphi) {
    uint o_phi = 2u * (pc.n_ti + pc.n_to);
    return make_geom(th.x, th.y, th.z, th.w, TABLE(o_phi + iphi), TABLE(o_phi + pc.n_phi + iphi));
}

Geom geom_grid(uint iti, uint ito, uint iphi) {
    return geom_phi(theta_at(iti, ito), iphi);
}

// The next direction pair's indices (one integer division per invocation instead of four).
void step_dir(inout uint iti, inout uint ito, inout uint iphi) {
    iphi += 1u;
    if (iphi == pc.n_phi) {
        iphi = 0u;
        ito += 1u;
        if (ito == pc.n_to) {
            ito = 0u;
            iti += 1u;
        }
    }
}
#endif

void main() {
    uint inv = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    uint local0 = inv * EVAL_DIRS;
    if (local0 >= pc.dir_count) {
        return;
    }
    // The last invocation's lanes past the chunk repeat its last direction into the padding.
    uint last = pc.dir_count - 1u;
#ifdef POINT_LIST
    Geom g0 = geom_at(pc.dir_offset + local0);
    Geom g1 = geom_at(pc.dir_offset + min(local0 + 1u, last));
    Geom g2 = geom_at(pc.dir_offset + min(local0 + 2u, last));
    Geom g3 = geom_at(pc.dir_offset + min(local0 + 3u, last));
    Geom g4 = geom_at(pc.dir_offset + min(local0 + 4u, last));
    Geom g5 = geom_at(pc.dir_offset + min(local0 + 5u, last));
    Geom g6 = geom_at(pc.dir_offset + min(local0 + 6u, last));
    Geom g7 = geom_at(pc.dir_offset + min(local0 + 7u, last));
#else
    uint d = pc.dir_offset + local0;
    uint iphi = d % pc.n_phi;
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    Geom g0, g1, g2, g3, g4, g5, g6, g7;
    if (pc.n_phi % 4u == 0u) {
        // φ is fastest and a row of φ holds whole quads of pairs (chunks start on multiples of
        // EVAL_DIRS): each quad shares θi and θo, so its tables are read once (and the θ-only
        // parts of make_geom are common subexpressions).
        vec4 th = theta_at(iti, ito);
        g0 = geom_phi(th, iphi);
        g1 = geom_phi(th, iphi + 1u);
        g2 = geom_phi(th, iphi + 2u);
        g3 = geom_phi(th, iphi + 3u);
        if (local0 + 4u <= last) {
            // The second quad starts 4 pairs on: the same row, or the next one at φ index 0.
            iphi += 4u;
            if (iphi == pc.n_phi) {
                iphi = 0u;
                ito += 1u;
                if (ito == pc.n_to) {
                    ito = 0u;
                    iti += 1u;
                }
            }
            th = theta_at(iti, ito);
            g4 = geom_phi(th, iphi);
            g5 = geom_phi(th, iphi + 1u);
            g6 = geom_phi(th, iphi + 2u);
            g7 = geom_phi(th, iphi + 3u);
        } else {
            g4 = g3; // past the chunk: padding
            g5 = g3;
            g6 = g3;
            g7 = g3;
        }
    } else {
        g0 = geom_grid(iti, ito, iphi);
        if (local0 + 1u <= last) {
            step_dir(iti, ito, iphi);
        }
        g1 = geom_grid(iti, ito, iphi);
        if (local0 + 2u <= last) {
            step_dir(iti, ito, iphi);
        }
        g2 = geom_grid(iti, ito, iphi);
        if (local0 + 3u <= last) {
            step_dir(iti, ito, iphi);
        }
        g3 = geom_grid(iti, ito, iphi);
        if (local0 + 4u <= last) {
            step_dir(iti, ito, iphi);
        }
        g4 = geom_grid(iti, ito, iphi);
        if (local0 + 5u <= last) {
            step_dir(iti, ito, iphi);
        }
        g5 = geom_grid(iti, ito, iphi);
        if (local0 + 6u <= last) {
            step_dir(iti, ito, iphi);
        }
        g6 = geom_grid(iti, ito, iphi);
        if (local0 + 7u <= last) {
            step_dir(iti, ito, iphi);
        }
        g7 = geom_grid(iti, ito, iphi);
    }
#endif
    uint stride4 = (pc.dir_count + EVAL_DIRS - 1u) / EVAL_DIRS * (3u * EVAL_DIRS / 4u); // vec4s per plane
    Params p = params;
    DirTerms t0 = dir_terms(g0, p), t1 = dir_terms(g1, p), t2 = dir_terms(g2, p),
             t3 = dir_terms(g3, p), t4 = dir_terms(g4, p), t5 = dir_terms(g5, p),
             t6 = dir_terms(g6, p), t7 = dir_terms(g7, p);
    for (uint j = 0u; j < pc.rough_count; ++j) {
        Rough re = rough[pc.rough_offset + j];
        vec3 f0 = eval_brdf_dir(g0, t0, re, p);
        vec3 f1 = eval_brdf_dir(g1, t1, re, p);
        vec3 f2 = eval_brdf_dir(g2, t2, re, p);
        vec3 f3 = eval_brdf_dir(g3, t3, re, p);
        vec3 f4 = eval_brdf_dir(g4, t4, re, p);
        vec3 f5 = eval_brdf_dir(g5, t5, re, p);
        vec3 f6 = eval_brdf_dir(g6, t6, re, p);
        vec3 f7 = eval_brdf_dir(g7, t7, re, p);
        uint o = j * stride4 + inv * 6u;
        store_vec4(o, vec4(f0, f1.r));
        store_vec4(o + 1u, vec4(f1.gb, f2.rg));
        store_vec4(o + 2u, vec4(f2.b, f3));
        store_vec4(o + 3u, vec4(f4, f5.r));
        store_vec4(o + 4u, vec4(f5.gb, f6.rg));
        store_vec4(o + 5u, vec4(f6.b, f7));
    }
}
