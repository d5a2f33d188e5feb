#version 450
// A user BRDF file over a grid or a list of direction pairs, in f32, or in f64 with USER_F64 (the
// same source promoted by shader::user, with math64.glsl for the functions GLSL lacks at f64).
// The interface is eval.comp's: params, direction tables, row table, output, (unused) albedo
// table; each invocation takes EVAL_DIRS consecutive pairs and, in f32, writes them with
// eval.comp's wide stores (store.glsl) from uniform-block tables, which is what makes llvmpipe
// fast (benches/NOTES.md). Each row of the row table is one (sweep value, φ_i) pair.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#if defined(USER_F64) || defined(MEASURED_F64)
#extension GL_ARB_gpu_shader_fp64 : require
#endif

#ifndef EVAL_LOCAL_SIZE
#define EVAL_LOCAL_SIZE 64
#endif
#ifndef EVAL_DIRS
#define EVAL_DIRS 8u
#endif
#ifndef UBO_VEC4S
#define UBO_VEC4S 4096
#endif
layout(local_size_x = EVAL_LOCAL_SIZE) in;

// The file's parameters in file order (a colour is 3 floats), read once by vkb_load_params().
layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { float uparams[]; };
#ifdef PARAMS_ROWS
// A batch of candidates (Evaluator::eval_batch): row j reads block j, PARAMS_STRIDE floats each.
uint vkb_row_base = 0u;
#define VKB_UP(i) uparams[vkb_row_base + (i)]
#else
#define VKB_UP(i) uparams[i]
#endif
// Grid: cos θi[n_ti], sin θi[n_ti], cos θo[n_to], sin θo[n_to], cos φ[n_phi], sin φ[n_phi],
// then the parts the catalogue's well-conditioned differences read, then (cos φi, sin φi) pairs
// (grid::Tables::dirs). POINT_LIST: ω_i then ω_o, 6 floats per pair.
#ifdef USER_TABLES64
// Exact f64 direction tables (the f64 build compared with another model's f64 reference).
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { double tables[]; };
#define TABLE(i) tables[i]
#elif defined(POINT_LIST) || defined(TABLES_SSBO) || defined(USER_F64)
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
#define TABLE(i) tables[i]
#else
layout(std140, set = 0, binding = 1) uniform TablesBuf { vec4 tables4[UBO_VEC4S]; };
#define TABLE(i) tables4[(i) >> 2u][(i) & 3u]
#endif
// Per row: (the swept parameter's value, -, -, 1 + the φ_i index, or 0 for φ_i = 0).
#if defined(ROUGH_SSBO) || defined(USER_F64)
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { vec4 rows[]; };
#else
layout(std140, set = 0, binding = 2) uniform RoughBuf { vec4 rows[UBO_VEC4S]; };
#endif
#ifdef USER_F64
#define REAL double
#define VEC3 dvec3
// [rows][dir_count][3] doubles.
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { double outv[]; };
#define VKB_P(i) double(VKB_UP(i))
#include "math64.glsl"
#else
#define REAL float
#define VEC3 vec3
// [rows][dir_stride][3] floats as eval.comp writes them.
#include "store.glsl"
#define VKB_P(i) VKB_UP(i)
#endif

// Rust twin: kernels::EvalPush.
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

#if defined(MEASURED_F64) && !defined(USER_F64)
#include "math64.glsl"
#endif
#if defined(MEASURED_RGL)
#include "measured/rgl.glsl"
#elif defined(MEASURED_MERL)
#include "measured/merl.glsl"
#else
#include "user/brdf.glsl"
#endif

#define T(i) REAL(TABLE(i))

// One pair's inputs: grid cos/sin of θi, θo, φ, or the two vectors of a point.
struct Pair {
    REAL cti, sti, cto, sto, cph, sph;
};

void main() {
    uint inv = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    uint local0 = inv * EVAL_DIRS;
    if (local0 >= pc.dir_count) {
        return;
    }
    vkb_load_params();
    const VEC3 N = VEC3(0.0, 0.0, 1.0);
    const VEC3 X = VEC3(1.0, 0.0, 0.0);
    const VEC3 Y = VEC3(0.0, 1.0, 0.0);
    uint last = pc.dir_count - 1u;
    uint o_phi_i = 4u * (pc.n_ti + pc.n_to) + 3u * pc.n_phi; // grid::table_phi_i_offset
    // Pairs past the chunk repeat its last one into the padding (the host skips it).
    Pair q[EVAL_DIRS];
    [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
        uint d = pc.dir_offset + min(local0 + k, last);
#ifdef POINT_LIST
        // L in (cti, sti, cto), V in (sto, cph, sph): the vectors as given.
        uint b = 6u * d;
        q[k] = Pair(T(b), T(b + 1u), T(b + 2u), T(b + 3u), T(b + 4u), T(b + 5u));
#else
        uint iphi = d % pc.n_phi;
        uint ito = (d / pc.n_phi) % pc.n_to;
        uint iti = d / (pc.n_phi * pc.n_to);
        uint o_to = 2u * pc.n_ti;
        uint o_phi = o_to + 2u * pc.n_to;
        q[k] = Pair(T(iti), T(pc.n_ti + iti), T(o_to + ito), T(o_to + pc.n_to + ito),
                    T(o_phi + iphi), T(o_phi + pc.n_phi + iphi));
#endif
    }
#ifdef USER_F64
    uint plane = pc.dir_count;
#else
    uint plane = plane_words(pc.dir_count);
#endif
    for (uint j = 0u; j < pc.rough_count; ++j) {
        vec4 row = rows[pc.rough_offset + j];
#ifdef PARAMS_ROWS
        vkb_row_base = (pc.rough_offset + j) * PARAMS_STRIDE;
        vkb_load_params();
#endif
        vkb_set_sweep(REAL(row.x));
        REAL cpi = 1.0, spi = 0.0;
        if (row.w >= 0.5) {
            uint ip = uint(row.w) - 1u;
            cpi = T(o_phi_i + 4u * ip);
            spi = T(o_phi_i + 4u * ip + 1u);
        }
#ifndef USER_F64
        float f[3u * EVAL_DIRS];
#endif
        [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
            Pair p = q[k];
#ifdef POINT_LIST
            VEC3 L = VEC3(p.cti, p.sti, p.cto);
            VEC3 V = VEC3(p.sto, p.cph, p.sph);
#else
            // ω_i at azimuth φ_i, ω_o at φ_i + φ (cos and sin of the sum from the tables).
            REAL co = cpi * p.cph - spi * p.sph, so = spi * p.cph + cpi * p.sph;
            VEC3 L = VEC3(p.sti * cpi, p.sti * spi, p.cti);
            VEC3 V = VEC3(p.sto * co, p.sto * so, p.cto);
#endif
            VEC3 v = BRDF(L, V, N, X, Y);
#ifdef USER_F64
            if (local0 + k <= last) {
                uint o = (j * plane + local0 + k) * 3u;
                outv[o] = v.r;
                outv[o + 1u] = v.g;
                outv[o + 2u] = v.b;
            }
#else
            f[3u * k] = v.r;
            f[3u * k + 1u] = v.g;
            f[3u * k + 2u] = v.b;
#endif
        }
#ifndef USER_F64
        store_pairs(j * plane + inv * PAIR_WORDS, f);
#endif
    }
}
