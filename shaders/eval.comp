#version 450
// Grid evaluation. Each invocation takes EVAL_DIRS (8) consecutive direction pairs of the chunk,
// computes their geometry once and loops over the chunk's roughness values; per roughness it
// writes the 8 × RGB = 24 floats, 96 bytes, 32 at a time (store.glsl). Small read-only inputs live
// in uniform buffers. Why: llvmpipe compiles every storage-buffer access lane by lane (a loop in
// Mesa 22, unrolled in Mesa 25) and pays a fixed cost per invocation, so few, wide stores, many
// pairs per invocation and no storage-buffer loads in the loop are what make it fast (measured in
// benches/NOTES.md); on GPUs this is the usual coalesced pattern.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#ifdef POINT_VECTORS
#extension GL_ARB_gpu_shader_fp64 : require
#endif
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
#ifdef PARAMS_ROWS
// A batch of candidates of one variant (Evaluator::eval_batch, fit's batches): roughness row j
// evaluates with parameter block j, so one dispatch serves a whole set of parameter points.
layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { Params params_rows[]; };
#else
layout(std140, set = 0, binding = 0) uniform ParamsBuf { Params params; };
#endif
// grid: cos θi[n_ti], sin θi[n_ti], cos θo[n_to], sin θo[n_to], cos φ[n_phi], sin φ[n_phi], then
// what f32 dropped of the four θ tables and 1 + cos φ[n_phi], then φ_i's (cos, sin) pairs
// (grid::Tables::dirs); POINT_LIST: RECORD_WORDS floats per direction pair, or with POINT_VECTORS
// the pair's two vectors, 6 floats (large, so a storage buffer).
#if defined(POINT_VECTORS) && defined(POINT_SPLIT)
// The caller's two N × 3 arrays where they lie (host memory the device imports): ω_i at binding
// 1, ω_o at binding 5; an invocation's 8 pairs are 6 aligned vec4s of each.
layout(std430, set = 0, binding = 1) readonly buffer WiBuf { vec4 wi4[]; };
layout(std430, set = 0, binding = 5) readonly buffer WoBuf { vec4 wo4[]; };
#define WI(i) wi4[(i) >> 2u][(i) & 3u]
#define WO(i) wo4[(i) >> 2u][(i) & 3u]
#elif defined(POINT_VECTORS)
// As vec4s: an invocation's 8 pairs are 48 floats, 12 aligned vec4s, read in 12 loads instead of
// 48 (llvmpipe compiles each storage load lane by lane). The host pads the table to whole vec4s.
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { vec4 tables4v[]; };
#define TABLE(i) tables4v[(i) >> 2u][(i) & 3u]
#elif defined(POINT_LIST) || defined(TABLES_SSBO)
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
#define TABLE(i) tables[i]
#else
layout(std140, set = 0, binding = 1) uniform TablesBuf { vec4 tables4[UBO_VEC4S]; };
#define TABLE(i) tables4[(i) >> 2u][(i) & 3u]
#endif
#ifdef POINT_CHECK
// Vectors read where the caller holds them are checked here, not copied on the host: a pair that
// is not two finite unit vectors (|w|² within (1 ± 1e-6)², in f64 as the host's check computes it)
// sets this, and the host evaluates the pairs again through its checked copy, which normalises
// them or names the bad one. POINT_CHECK is the flag's binding.
layout(std430, set = 0, binding = POINT_CHECK) buffer CheckBuf { uint not_unit; };
bool g_not_unit = false;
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

// Pairs per invocation, a multiple of 8: eval::DIRS_PER_INVOCATION, which the host defines.
#ifndef EVAL_DIRS
#error "EVAL_DIRS is defined by the host (eval::kernel_defines)"
#endif

#ifdef POINT_LIST
#ifdef POINT_VECTORS
// The pair's two f32 vectors (ω_i then ω_o, 6 words); its record is made here, in f64, as
// grid::record makes it on the host, and rounded once to f32: the kernel reads 24 bytes a pair
// instead of a record's 44, and the host only checks the vectors.
// sin a − sin b without cancellation when a ≈ b (grid::diff_sin).
double diff_sin64(double ca, double sa, double cb, double sb) {
    return ca + cb < sa + sb ? (cb - ca) * (cb + ca) / (sa + sb) : sa - sb;
}

// A direction's cos θ, sin θ and unit azimuth (1, 0 on the normal): the azimuth from the vector
// as given (it does not depend on the length), θ from the length.
void polar64(dvec3 w, out double c, out double s, out dvec2 az) {
    double sxy2 = w.x * w.x + w.y * w.y;
    double s2 = sxy2 + w.z * w.z;
#ifdef POINT_CHECK
    // The products of f32 values are exact in f64, so a fused add gives the same sum.
    g_not_unit = g_not_unit || !(s2 >= (1.0lf - 1e-6lf) * (1.0lf - 1e-6lf) &&
                                 s2 <= (1.0lf + 1e-6lf) * (1.0lf + 1e-6lf));
#endif
    double r = 1.0lf / sqrt(s2);
    double sxy = sqrt(sxy2);
    az = sxy > 0.0lf ? w.xy * (1.0lf / sxy) : dvec2(1.0lf, 0.0lf);
    c = w.z * r;
    s = sxy * r;
}

// The record of ω_i = wi, ω_o = wo. The host passes finite, non-zero f32 vectors: their squares
// neither overflow nor vanish in f64.
Geom geom_vectors(vec3 wi, vec3 wo, out vec2 frame) {
    double ci, si, co, so;
    dvec2 ai, ao;
    polar64(dvec3(wi), ci, si, ai);
    polar64(dvec3(wo), co, so, ao);
    double cp = ao.x * ai.x + ao.y * ai.y;
    double sp = ao.y * ai.x - ao.x * ai.y;
    // 1 + cos φ by the Lagrange identity where cos φ < 0: no cancellation near the mirror.
    double opc = cp < 0.0lf ? sp * sp / (1.0lf - cp) : 1.0lf + cp;
    frame = vec2(ai);
    return make_geom_wc(float(ci), float(si), float(co), float(so), float(cp), float(sp),
                        float(opc), float(diff_sin64(ci, si, co, so)),
                        float(diff_sin64(si, ci, so, co)));
}

Geom geom_at(uint d, out vec2 frame) {
#ifdef POINT_SPLIT
    uint b = 3u * d;
    return geom_vectors(vec3(WI(b), WI(b + 1u), WI(b + 2u)), vec3(WO(b), WO(b + 1u), WO(b + 2u)),
                        frame);
#else
    uint b = 6u * d;
    return geom_vectors(vec3(TABLE(b), TABLE(b + 1u), TABLE(b + 2u)),
                        vec3(TABLE(b + 3u), TABLE(b + 4u), TABLE(b + 5u)), frame);
#endif
}
#else
// grid::RECORD_WORDS: cos θi, sin θi, cos θo, sin θo, cos φ, sin φ, 1 + cos φ, sin θi − sin θo,
// cos θi − cos θo, cos φ_i, sin φ_i.
#define RECORD_WORDS 11u
Geom geom_at(uint d, out vec2 frame) {
    uint b = RECORD_WORDS * d;
#if ANISO
    frame = vec2(TABLE(b + 9u), TABLE(b + 10u));
#else
    frame = vec2(1.0, 0.0);
#endif
    return make_geom_wc(TABLE(b), TABLE(b + 1u), TABLE(b + 2u), TABLE(b + 3u), TABLE(b + 4u),
                        TABLE(b + 5u), TABLE(b + 6u), TABLE(b + 7u), TABLE(b + 8u));
}
#endif
#else
// Direction pair d is (θi, θo, φ) = (iti, ito, iphi) with φ fastest.
// (cos θi, sin θi, cos θo, sin θo) of a pair.
vec4 theta_at(uint iti, uint ito) {
    uint o_to = 2u * pc.n_ti;
    return vec4(TABLE(iti), TABLE(pc.n_ti + iti), TABLE(o_to + ito), TABLE(o_to + pc.n_to + ito));
}

// (sin θi − sin θo, cos θi − cos θo, what f32 dropped of the first) of a pair from the tables' hi +
// lo parts: sin θi − sin θo is kept to ~2⁻⁴⁸ as hi + lo (error-free sums), so it keeps its digits
// however close the angles are, and the anisotropic half vector's sin θi + sin θo cos φ =
// (sin θi − sin θo) + sin θo (1 + cos φ) keeps them where it cancels. `precise`: the order of the
// sums is what makes it so.
// a + b = hi + lo exactly (Knuth's TwoSum; brdf.glsl's two_sum is compiled in with ANISO only).
vec2 sum_exact(float a, float b) {
    precise float s = a + b;
    precise float bb = s - a;
    precise float e = (a - (s - bb)) + (b - bb);
    return vec2(s, e);
}

vec3 theta_diff(uint iti, uint ito, vec4 th) {
#ifdef VKB_PLAIN_DIRECTIONS
    // The cost report's baseline: the f32 cosines and sines alone (no hi + lo parts read).
    return vec3(th.y - th.w, th.x - th.z, 0.0);
#endif
    uint e0 = 2u * (pc.n_ti + pc.n_to + pc.n_phi);
    uint e_to = e0 + 2u * pc.n_ti;
    vec2 hi = sum_exact(th.y, -th.w);
    precise float lo = hi.y + (TABLE(e0 + pc.n_ti + iti) - TABLE(e_to + pc.n_to + ito));
    vec2 ds = sum_exact(hi.x, lo);
    precise float dz = (th.x - th.z) + (TABLE(e0 + iti) - TABLE(e_to + ito));
    return vec3(ds.x, dz, ds.y);
}

// The geometry at θ = theta_at(…), its differences dd = theta_diff(…) and φ index iphi.
Geom geom_phi(vec4 th, vec3 dd, uint iphi) {
    uint o_phi = 2u * (pc.n_ti + pc.n_to);
    uint o_opc = 4u * (pc.n_ti + pc.n_to) + 2u * pc.n_phi;
    float cphi = TABLE(o_phi + iphi);
#ifdef VKB_PLAIN_DIRECTIONS
    float opc = 1.0 + cphi; // the baseline: 1 + cos φ from the f32 cos φ
#else
    float opc = TABLE(o_opc + iphi);
#endif
    Geom g = make_geom_wc(th.x, th.y, th.z, th.w, cphi, TABLE(o_phi + pc.n_phi + iphi), opc, dd.x,
                          dd.y);
#if ANISO
    g.ds_lo = dd.z;
#endif
    return g;
}

Geom geom_grid(uint iti, uint ito, uint iphi) {
    vec4 th = theta_at(iti, ito);
    return geom_phi(th, theta_diff(iti, ito, th), iphi);
}

// The indices n pairs on, for n ≤ n_phi - iphi (a step within the row or to the next row's start):
// the index division is done once per invocation, not once per pair.
void step_dir(inout uint iti, inout uint ito, inout uint iphi, uint n) {
    iphi += n;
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
    uint last = pc.dir_count - 1u;
    Geom g[EVAL_DIRS];
#ifdef POINT_LIST
    // Pairs past the chunk repeat its last direction into the padding. Each pair's own tangent
    // frame is ω_i's azimuth (cos φ_i, sin φ_i), read by the anisotropic lobes only.
    vec2 frame[EVAL_DIRS];
#ifdef POINT_VECTORS
    if (local0 + EVAL_DIRS <= pc.dir_count) {
        // A whole invocation's pairs (the point table starts at the chunk's first pair, and
        // local0 is a multiple of 8, so its 6 × 8 floats start on a vec4).
#ifdef POINT_SPLIT
        vec4 qi[3u * EVAL_DIRS / 4u];
        vec4 qo[3u * EVAL_DIRS / 4u];
        uint b4 = 3u * (pc.dir_offset + local0) / 4u;
        [[unroll]] for (uint i = 0u; i < 3u * EVAL_DIRS / 4u; ++i) {
            qi[i] = wi4[b4 + i];
            qo[i] = wo4[b4 + i];
        }
#define QI(i) qi[(i) >> 2u][(i) & 3u]
#define QO(i) qo[(i) >> 2u][(i) & 3u]
        [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
            uint w = 3u * k;
            g[k] = geom_vectors(vec3(QI(w), QI(w + 1u), QI(w + 2u)),
                                vec3(QO(w), QO(w + 1u), QO(w + 2u)), frame[k]);
        }
#else
        vec4 q[6u * EVAL_DIRS / 4u];
        uint b4 = 6u * (pc.dir_offset + local0) / 4u;
        [[unroll]] for (uint i = 0u; i < 6u * EVAL_DIRS / 4u; ++i) {
            q[i] = tables4v[b4 + i];
        }
#define QW(i) q[(i) >> 2u][(i) & 3u]
        [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
            uint w = 6u * k;
            g[k] = geom_vectors(vec3(QW(w), QW(w + 1u), QW(w + 2u)),
                                vec3(QW(w + 3u), QW(w + 4u), QW(w + 5u)), frame[k]);
        }
#endif
    } else
#endif
    [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
        g[k] = geom_at(pc.dir_offset + min(local0 + k, last), frame[k]);
    }
#ifdef POINT_CHECK
    if (g_not_unit) {
        atomicOr(not_unit, 1u);
    }
#endif
#else
    uint d = pc.dir_offset + local0;
    uint iphi = d % pc.n_phi;
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    // The quad (Q) and the pair (K) steps are written out with ANISO: spirv-opt's unroller drops
    // the NoContraction decorations of the copies it makes, and theta_diff's error-free sums need
    // them (what sin θi − sin θo keeps below f32's last digit is what the anisotropic half vector
    // reads where it cancels).
#define GRID_QUAD(Q)                                                                               \
    {                                                                                              \
        if ((Q) > 0u && local0 + 4u * (Q) <= last) {                                               \
            step_dir(iti, ito, iphi, 4u); /* the next quad: same row, or the next one's start */   \
        }                                                                                          \
        vec4 th = theta_at(iti, ito);                                                              \
        vec3 dd = theta_diff(iti, ito, th);                                                        \
        [[unroll]] for (uint k = 0u; k < 4u; ++k) {                                                \
            g[4u * (Q) + k] = geom_phi(th, dd, iphi + k);                                          \
        }                                                                                          \
    }
#define GRID_PAIR(K)                                                                               \
    {                                                                                              \
        if ((K) > 0u && local0 + (K) <= last) {                                                    \
            step_dir(iti, ito, iphi, 1u);                                                          \
        }                                                                                          \
        g[K] = geom_grid(iti, ito, iphi);                                                          \
    }
    if (pc.n_phi % 4u == 0u) {
        // φ is fastest and a row of φ holds whole quads of pairs (chunks start on multiples of
        // EVAL_DIRS): each quad shares θi and θo, so its tables are read once (and the θ-only
        // parts of make_geom are common subexpressions). A quad past the chunk repeats the one
        // before it into the padding.
#if ANISO
        GRID_QUAD(0u) GRID_QUAD(1u)
#else
        [[unroll]] for (uint q = 0u; q < EVAL_DIRS / 4u; ++q) GRID_QUAD(q)
#endif
    } else {
        // Pairs past the chunk repeat its last direction into the padding.
#if ANISO
        GRID_PAIR(0u) GRID_PAIR(1u) GRID_PAIR(2u) GRID_PAIR(3u) GRID_PAIR(4u) GRID_PAIR(5u)
        GRID_PAIR(6u) GRID_PAIR(7u)
#else
        [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) GRID_PAIR(k)
#endif
    }
#endif
    uint plane = plane_words(pc.dir_count);
#if ANISO && !defined(POINT_LIST)
    // The row's tangent frame: φ_i's (cos, sin, cos_lo, sin_lo) follow the tables (grid::Tables);
    // .pad0 is 1 + its index, 0 for φ_i = 0.
    uint o_phi_i = 4u * (pc.n_ti + pc.n_to) + 3u * pc.n_phi;
#define ANISO_ROW(RE)                                                                              \
    {                                                                                              \
        bool has = RE.pad0 >= 0.5;                                                                 \
        uint at = has ? o_phi_i + 4u * (uint(RE.pad0) - 1u) : 0u; /* index 0: always in range */  \
        aniso_row_lo(has ? TABLE(at) : 1.0, has ? TABLE(at + 1u) : 0.0,                            \
                     has ? TABLE(at + 2u) : 0.0, has ? TABLE(at + 3u) : 0.0, RE.alpha, p);         \
    }
#else
#define ANISO_ROW(RE)
#endif
#if ANISO && defined(POINT_LIST)
#define PAIR_FRAME(K) aniso_row(frame[K].x, frame[K].y, re.alpha, p);
#else
#define PAIR_FRAME(K)
#endif
#ifdef PARAMS_ROWS
    Params p = params_rows[pc.rough_offset];
#else
    Params p = params;
#endif
    DirTerms t[EVAL_DIRS];
    [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {
        t[k] = dir_terms(g[k], p);
    }
#ifdef PARAMS_ROWS
    // Row J's own parameters and the direction terms they give (row 0's are the ones above).
#define ROW_PARAMS(J)                                                                              \
    if ((J) > 0u) {                                                                                \
        p = params_rows[pc.rough_offset + (J)];                                                    \
        [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) {                                         \
            t[k] = dir_terms(g[k], p);                                                             \
        }                                                                                          \
    }
#else
#define ROW_PARAMS(J)
#endif
    // Pair K of row `re`: its RGB into f.
#define ROW_PAIR(K)                                                                                \
    {                                                                                              \
        PAIR_FRAME(K)                                                                              \
        vec3 v = eval_brdf_dir(g[K], t[K], re, p);                                                 \
        f[3u * (K)] = v.r;                                                                         \
        f[3u * (K) + 1u] = v.g;                                                                    \
        f[3u * (K) + 2u] = v.b;                                                                    \
    }
#if ANISO
    // Written out: spirv-opt's unroller drops the NoContraction decorations of the copies it
    // makes, and the turned half vector's error-free products need them (brdf.glsl, aniso_half).
    // The array below fails to compile unless EVAL_DIRS is the 8 written out.
    float eval_dirs_is_8[EVAL_DIRS == 8u ? 1 : -1];
#define ROW_PAIRS                                                                                  \
    ROW_PAIR(0u) ROW_PAIR(1u) ROW_PAIR(2u) ROW_PAIR(3u) ROW_PAIR(4u) ROW_PAIR(5u) ROW_PAIR(6u)     \
    ROW_PAIR(7u)
#else
#define ROW_PAIRS [[unroll]] for (uint k = 0u; k < EVAL_DIRS; ++k) ROW_PAIR(k)
#endif
    // Roughness rows [J0, J1) of the chunk, row j at row j - J0 of the output STORE writes.
#define ROUGH_ROWS(J0, J1, STORE)                                                                  \
    for (uint j = (J0); j < (J1); ++j) {                                                           \
        Rough re = rough[pc.rough_offset + j];                                                     \
        ROW_PARAMS(j)                                                                              \
        ANISO_ROW(re)                                                                              \
        float f[3u * EVAL_DIRS];                                                                   \
        ROW_PAIRS                                                                                  \
        STORE((j - (J0)) * plane + inv * PAIR_WORDS, f);                                           \
    }
#if defined(OUT_PARTS) && OUT_PARTS > 1
    // An in-place output over several bindings (eval::in_place_parts): part q holds rows
    // [q · per, (q + 1) · per), so one invocation still serves every roughness value.
    uint per = (pc.rough_count + OUT_PARTS - 1u) / OUT_PARTS;
    ROUGH_ROWS(0u, per, store_pairs)
    ROUGH_ROWS(per, min(2u * per, pc.rough_count), store_pairs_1)
#if OUT_PARTS > 2
    ROUGH_ROWS(2u * per, min(3u * per, pc.rough_count), store_pairs_2)
#endif
#if OUT_PARTS > 3
    ROUGH_ROWS(3u * per, pc.rough_count, store_pairs_3)
#endif
#else
    ROUGH_ROWS(0u, pc.rough_count, store_pairs)
#endif
}
