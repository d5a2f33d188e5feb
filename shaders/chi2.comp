#version 450
// Samples of one sampler for the χ² test, histogrammed on the device: each invocation draws `per`
// independent samples (a PCG hash of the sample's global index and the seed, so a run split into
// dispatches draws the same samples) and adds each to its (cos θ, φ) cell over the whole sphere.
// Two counters follow the cells: samples that are NaN, and samples the sampler rejects (below the
// horizon: a reflection sampler's lost mass, which its density does not cover).
#extension GL_GOOGLE_include_directive : require
#include "brdf/sample.glsl"
#include "cell.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) buffer Hist { uint counts[]; };

#ifdef MEASURED_RGL
// A measured file's own sampler: its header at binding 1, its table at binding 4 (user.comp's).
layout(std430, set = 0, binding = 1) readonly buffer ParamsBuf { float uparams[]; };
#define VKB_P(i) uparams[i]
#define REAL float
#define VEC3 vec3
#define RGL_SAMPLE
#include "measured/rgl.glsl"
#endif

layout(push_constant) uniform Push {
    vec4 v_alpha;     // ω_i (unit), α
    uint count;       // invocations in this dispatch
    uint row_invocations;
    uint per;         // samples per invocation
    uint first;       // first sample index of this dispatch
    uint seed;
    uint which;       // the sampler (analysis::chi2::Sampler ids)
    uint res_cos;     // cells in cos θ over [-1, 1]
    uint res_phi;     // cells in φ over [0, 2π)
    float second;     // α_y of the anisotropic samplers (7, 8; α_x is v_alpha.w), γ of GTR (12), the mixture's weight (13)
    float third;      // the mixture's lobe's second parameter (13)
} pc;

// Jarzynski & Olano 2020, "Hash Functions for GPU Rendering", JCGT 9(3): PCG hash.
uint pcg_hash(uint x) {
    uint state = x * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The sampler: the host compiles one kernel per sampler (CHI2_SAMPLER), so the loop holds only its
// code (and `bench --samplers` counts only its flops).
#ifdef CHI2_SAMPLER
#define WHICH CHI2_SAMPLER
#else
#define WHICH pc.which
#endif
// The mixture's lobe (13): the bounded GGX VNDF unless the host names another.
#ifndef MIX_LOBE
#define MIX_LOBE 5u
#endif

// One sample of sampler `which` (a constant where the host specialised the kernel) for ω_i = v
// with α and its second parameter; `bv` and `gv` are the Beckmann and GGX VNDFs' views made once
// per invocation.
vec3 draw(uint which, vec3 v, float alpha, float second, vec2 u, BeckmannVndf bv, GgxVndf gv) {
    if (which == 0u) {
        return sample_cosine(u);
    } else if (which == 1u) {
        return reflect_about(v, sample_ggx_ndf(alpha, u));
    } else if (which == 2u || which == 7u) {
        return reflect_about(v, sample_ggx_vndf_setup(gv, u));
    } else if (which == 3u) {
        return reflect_about(v, sample_beckmann_ndf(alpha, u));
    } else if (which == 4u) {
        return reflect_about(v, sample_ggx_caps(v, alpha, u));
    } else if (which == 6u) {
        return reflect_about(v, sample_beckmann_vndf_setup(bv, u));
    } else if (which == 8u) {
        return reflect_about(v, sample_beckmann_ndf_aniso(vec2(alpha, second), u));
    } else if (which == 9u) {
        return sample_phong(v, phong_exponent_from_alpha(alpha), u);
    } else if (which == 10u) {
        return reflect_about(v, sample_blinn_phong(blinn_exponent_from_alpha(alpha), u));
    } else if (which == 11u) {
        return reflect_about(v, sample_gtr_ndf(alpha, 1.0, u));
    } else if (which == 12u) {
        return reflect_about(v, sample_gtr_ndf(alpha, second, u));
    } else if (which == 14u) {
        return reflect_about(v, sample_gaussian_ndf(alpha, u));
    }
    float k = bounded_vndf_k(v.z, length(v.xy), alpha);
    return reflect_about(v, sample_ggx_bounded(v, alpha, k, u));
}

void main() {
    uint id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (id >= pc.count) {
        return;
    }
    vec3 v = pc.v_alpha.xyz;
    float alpha = pc.v_alpha.w;
    uint cells = pc.res_cos * pc.res_phi;
#ifdef MEASURED_RGL
    vkb_load_params();
#endif
    // The seed's own hash once per invocation (llvmpipe hoists nothing out of a loop).
    uint seed = pcg_hash(pc.seed);
    // NaN and rejected samples are rare: counted in registers and added once per invocation, so
    // the loop holds one atomic site (llvmpipe runs a lane loop at every site, taken or not).
    uint nan_count = 0u, rejected = 0u;
    uint s0 = pc.first + id * pc.per;
    float rc = float(pc.res_cos), rp = float(pc.res_phi);
    // The VNDFs' view-only parts (the Beckmann's erf, atan and exp; the GGX's stretched view and
    // its frame) once per invocation, for the sampler or the mixture's lobe.
    uint lobe = WHICH == 13u ? MIX_LOBE : WHICH;
    float lobe_second = WHICH == 13u ? pc.third : pc.second;
    BeckmannVndf bv;
    if (lobe == 6u) {
        bv = beckmann_vndf_setup(v, alpha);
    }
    GgxVndf gv;
    if (lobe == 2u || lobe == 7u) {
        gv = ggx_vndf_setup(v, vec2(alpha, lobe == 7u ? lobe_second : alpha));
    }
    for (uint k = 0u; k < pc.per; ++k) {
        uint s = s0 + k;
        // The host's per-test seed, hashed once more: s ^ seed alone, with seeds close in value,
        // only permutes the indices (seeds 0-15 once drew one and the same sample set).
        uint h1 = pcg_hash(s ^ seed);
        uint h2 = pcg_hash(h1 ^ 0x9e3779b9u);
        // 24 bits: exactly representable and < 1.
        vec2 u = vec2(float(h1 >> 8), float(h2 >> 8)) * (1.0 / 16777216.0);
        vec3 l;
#ifdef MEASURED_RGL
        l = rgl_sample(v, u);
#else
        if (WHICH == 13u) {
            // One-sample mixture: u.x picks the strategy and is remapped to [0, 1) within it
            // (min: the remap's rounding could reach 1, where the samplers' inversions end).
            float w = pc.second;
            if (u.x < w) {
                l = draw(MIX_LOBE, v, alpha, pc.third, vec2(min(u.x / w, 0.99999994), u.y), bv, gv);
            } else {
                l = sample_cosine(vec2(min((u.x - w) / (1.0 - w), 0.99999994), u.y));
            }
        } else {
            l = draw(WHICH, v, alpha, pc.second, u, bv, gv);
        }
#endif
        bool bad = any(isnan(l)) || any(isinf(l));
        bool below = !bad && l.z <= 0.0;
        nan_count += bad ? 1u : 0u;
        rejected += below ? 1u : 0u;
        if (!bad && !below) {
            float z = clamp(l.z / length(l), -1.0, 1.0);
            float phi = atan2_(l.y, l.x);
            phi = phi < 0.0 ? phi + 2.0 * PI : phi;
            uint ic = floor_index((z + 1.0) * 0.5 * rc, pc.res_cos);
            uint ip = floor_index(phi * (0.5 * INV_PI) * rp, pc.res_phi);
            atomicAdd(counts[ic * pc.res_phi + ip], 1u);
        }
    }
    if (nan_count > 0u) {
        atomicAdd(counts[cells], nan_count);
    }
    if (rejected > 0u) {
        atomicAdd(counts[cells + 1u], rejected);
    }
}
