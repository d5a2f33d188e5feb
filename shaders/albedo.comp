#version 450
// Directional albedo E(μo) = ∫ f_r(l, v) cos θi dωi by importance sampling: one invocation per
// (θo, roughness, replica), each an independently Owen-scrambled Sobol' (0,2)-sequence, so the spread
// of the replica means gives an error estimate. Strategies, mixed by one-sample MIS with the balance
// heuristic (estimator f cos / Σ c_k p_k): cosine sampling (always, as the defensive strategy),
// visible normals for microfacet lobes (Beckmann's for Beckmann and the Gaussian, Heitz & d'Eon 2014;
// GGX's for GGX, Berry and GTR, Heitz 2018), the lobe's own density for the Phong family
// (sample_phong, sample_blinn_phong), Beckmann normals for Ward's lobe and for the anisotropic
// Ward and Ashikhmin-Shirley lobes (Walter 2005).
#extension GL_GOOGLE_include_directive : require
#include "brdf/brdf.glsl"
#include "brdf/sample.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { Params params; };
// cos θo, sin θo per μ value
layout(std430, set = 0, binding = 1) readonly buffer MuBuf { vec2 mus[]; };
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { Rough rough[]; };
// [rough][mu][replica][part] rgb sum of the part's samples
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { vec4 outv[]; };
// [rough][mu] the probability of the lobe's sampler (binding 4 is the albedo table's)
layout(std430, set = 0, binding = 5) readonly buffer ShareBuf { float shares[]; };

layout(push_constant) uniform Push {
    uint n_mu;
    uint n_rough;
    uint replicas;
    uint samples;     // per part
    uint row_invocations;
    uint seed;
    uint parts;       // parts per replica
    uint id_offset;   // first task of this dispatch: large sample counts are split into dispatches
    uint count;       // tasks in this dispatch (each writes outv[its id - id_offset])
} pc;

// Burley 2020, "Practical Hash-based Owen Scrambling" (JCGT 9(4)): Laine-Karras permutation.
uint laine_karras(uint x, uint seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}
uint nested_uniform_scramble(uint x, uint seed) {
    return bitfieldReverse(laine_karras(bitfieldReverse(x), seed));
}
uint hash_u32(uint x) {
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return x;
}
// Second Sobol' dimension (direction numbers of x + 1, i.e. Pascal's triangle mod 2); the first is
// the bit reversal. Unrolled: llvmpipe's loop limiter stops a shader's loops after ~65535 iterations
// in total per invocation (measured: a 32-step inner loop capped the sample loop near 1922 samples),
// so no loop here and at most SAMPLES_PER_INVOCATION samples per invocation.
uint sobol_dim1(uint i) {
    uint r = 0u;
    r ^= (0u - ((i >> 0u) & 1u)) & 0x80000000u;
    r ^= (0u - ((i >> 1u) & 1u)) & 0xc0000000u;
    r ^= (0u - ((i >> 2u) & 1u)) & 0xa0000000u;
    r ^= (0u - ((i >> 3u) & 1u)) & 0xf0000000u;
    r ^= (0u - ((i >> 4u) & 1u)) & 0x88000000u;
    r ^= (0u - ((i >> 5u) & 1u)) & 0xcc000000u;
    r ^= (0u - ((i >> 6u) & 1u)) & 0xaa000000u;
    r ^= (0u - ((i >> 7u) & 1u)) & 0xff000000u;
    r ^= (0u - ((i >> 8u) & 1u)) & 0x80800000u;
    r ^= (0u - ((i >> 9u) & 1u)) & 0xc0c00000u;
    r ^= (0u - ((i >> 10u) & 1u)) & 0xa0a00000u;
    r ^= (0u - ((i >> 11u) & 1u)) & 0xf0f00000u;
    r ^= (0u - ((i >> 12u) & 1u)) & 0x88880000u;
    r ^= (0u - ((i >> 13u) & 1u)) & 0xcccc0000u;
    r ^= (0u - ((i >> 14u) & 1u)) & 0xaaaa0000u;
    r ^= (0u - ((i >> 15u) & 1u)) & 0xffff0000u;
    r ^= (0u - ((i >> 16u) & 1u)) & 0x80008000u;
    r ^= (0u - ((i >> 17u) & 1u)) & 0xc000c000u;
    r ^= (0u - ((i >> 18u) & 1u)) & 0xa000a000u;
    r ^= (0u - ((i >> 19u) & 1u)) & 0xf000f000u;
    r ^= (0u - ((i >> 20u) & 1u)) & 0x88008800u;
    r ^= (0u - ((i >> 21u) & 1u)) & 0xcc00cc00u;
    r ^= (0u - ((i >> 22u) & 1u)) & 0xaa00aa00u;
    r ^= (0u - ((i >> 23u) & 1u)) & 0xff00ff00u;
    r ^= (0u - ((i >> 24u) & 1u)) & 0x80808080u;
    r ^= (0u - ((i >> 25u) & 1u)) & 0xc0c0c0c0u;
    r ^= (0u - ((i >> 26u) & 1u)) & 0xa0a0a0a0u;
    r ^= (0u - ((i >> 27u) & 1u)) & 0xf0f0f0f0u;
    r ^= (0u - ((i >> 28u) & 1u)) & 0x88888888u;
    r ^= (0u - ((i >> 29u) & 1u)) & 0xccccccccu;
    r ^= (0u - ((i >> 30u) & 1u)) & 0xaaaaaaaau;
    r ^= (0u - ((i >> 31u) & 1u)) & 0xffffffffu;
    return r;
}
vec2 sobol_owen(uint i, uint seed) {
    uint j = nested_uniform_scramble(i, hash_u32(seed));
    uint a = nested_uniform_scramble(bitfieldReverse(j), hash_u32(seed ^ 0xa511e9b3u));
    uint b = nested_uniform_scramble(sobol_dim1(j), hash_u32(seed ^ 0x63d83595u));
    // 24 bits, so the float is exactly representable and < 1.
    return vec2(float(a >> 8), float(b >> 8)) * (1.0 / 16777216.0);
}

void main() {
    uint local_id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (local_id >= pc.count) {
        return;
    }
    // The task's global index decides its sample sequence, so a split run draws the same samples.
    uint id = local_id + pc.id_offset;
    uint part = id % pc.parts;
    uint rep = (id / pc.parts) % pc.replicas;
    uint imu = (id / (pc.parts * pc.replicas)) % pc.n_mu;
    uint ir = id / (pc.parts * pc.replicas * pc.n_mu);
    Params p = params;
    Rough re = rough[ir];
    vec2 cs = mus[imu];
    vec3 v = vec3(cs.y, 0.0, cs.x);
    if (v.z <= 0.0) {
        outv[local_id] = vec4(0.0);
        return;
    }
    float n_exp = phong_exponent(re, p);
#if SPECULAR == SPECULAR_NONE
    float p_spec = 0.0;
#else
    // The lobe's share of the samples at this node: the host's (check's pilot pick, a fixed
    // dyadic share otherwise), below 1 wherever the cosine has to stay the defensive strategy.
    float p_spec = shares[ir * pc.n_mu + imu];
#endif
#if ANISO
    // The lobe's own sampler: v and h in the tangent frame (world azimuth − the tangent rotation).
    vec2 axy = aniso_alphas(re.alpha, p);
    float cr = p.aniso.z, sr = p.aniso.w;
    vec3 vt = vec3(v.x * cr + v.y * sr, -v.x * sr + v.y * cr, v.z);
#endif
    // v = (sin θo, 0, cos θo): |v_xy| = v.x.
    float k_bounded = bounded_vndf_k(v.z, v.x, re.alpha);
    vec3 sum = vec3(0.0);
    // One scramble per replica; its parts take consecutive index ranges of the same sequence.
    uint seed = pc.seed ^ (((ir * pc.n_mu + imu) * pc.replicas + rep) * 0x9e3779b9u);
    for (uint k = 0u; k < pc.samples; ++k) {
        uint s = part * pc.samples + k;
        vec2 u = sobol_owen(s, seed);
        bool spec = u.x < p_spec;
        // Reuse the selection dimension: remap it to [0, 1) within the chosen strategy.
        u.x = spec ? u.x / p_spec : (u.x - p_spec) / (1.0 - p_spec);
        u.x = min(u.x, 0.99999994);
        vec3 l;
        if (!spec) {
            l = sample_cosine(u);
        } else {
#if SPECULAR == SPECULAR_MICROFACET && (NDF == NDF_BECKMANN || NDF == NDF_GAUSSIAN)
            vec3 h = sample_beckmann_vndf(v, re.alpha, u);
            l = 2.0 * dot(v, h) * h - v;
#elif SPECULAR == SPECULAR_MICROFACET && ANISO
            vec3 ht = sample_ggx_vndf_aniso(vt, axy, u);
            vec3 h = vec3(ht.x * cr - ht.y * sr, ht.x * sr + ht.y * cr, ht.z);
            l = 2.0 * dot(v, h) * h - v;
#elif SPECULAR == SPECULAR_MICROFACET
            // The bounded VNDF: the least error per second of the GGX samplers in the cost
            // report's sampling axis (fewer reflections lost below the horizon).
            vec3 h = sample_ggx_bounded(v, re.alpha, k_bounded, u);
            l = 2.0 * dot(v, h) * h - v;
#elif ANISO
            // Ward's and Ashikhmin-Shirley's anisotropic lobes: Beckmann normals of (α_x, α_y)
            // (Walter 2005), in the tangent frame.
            vec3 ht = sample_beckmann_ndf_aniso(axy, u);
            vec3 h = vec3(ht.x * cr - ht.y * sr, ht.x * sr + ht.y * cr, ht.z);
            l = 2.0 * dot(v, h) * h - v;
#elif SPECULAR == SPECULAR_WARD || SPECULAR == SPECULAR_WARD_BOUNDED
            l = reflect_about(v, sample_beckmann_ndf(re.alpha, u));
#elif SPECULAR == SPECULAR_PHONG || SPECULAR == SPECULAR_PHONG_NORMALIZED
            l = sample_phong(v, n_exp, u);
#else
            l = reflect_about(v, sample_blinn_phong(n_exp, u));
#endif
        }
        if (l.z <= 0.0) {
            continue;
        }
        float sl = sqrt(l.x * l.x + l.y * l.y);
        float cphi = sl > 0.0 ? l.x / sl : 1.0;
        float sphi = sl > 0.0 ? l.y / sl : 0.0;
#if ANISO
        // ω_i = l at azimuth φ_l from the tangent (before its rotation), ω_o = v at azimuth 0: the
        // row's frame is l's, and v sits at −φ_l from it.
        aniso_row(cphi, sphi, re.alpha, p);
        Geom g = make_geom(l.z, sl, v.z, v.x, cphi, -sphi);
#else
        Geom g = make_geom(l.z, sl, v.z, v.x, cphi, sphi);
#endif
        float pdf = (1.0 - p_spec) * l.z * INV_PI;
#if SPECULAR == SPECULAR_MICROFACET && (NDF == NDF_BECKMANN || NDF == NDF_GAUSSIAN)
        pdf += p_spec * pdf_beckmann_vndf(v.z, g.n_dot_h, g.n_cross_h2, re.alpha);
#elif SPECULAR == SPECULAR_MICROFACET && ANISO
        vec3 hw = normalize(l + v);
        vec3 ht = vec3(hw.x * cr + hw.y * sr, -hw.x * sr + hw.y * cr, hw.z);
        pdf += p_spec * pdf_ggx_vndf_aniso(vt, ht, axy);
#elif SPECULAR == SPECULAR_MICROFACET
        pdf += p_spec * pdf_ggx_bounded(v.z, v.x, g.n_dot_h, g.n_cross_h2, re.alpha, k_bounded);
#elif ANISO
        vec3 hw = normalize(l + v);
        vec3 ht = vec3(hw.x * cr + hw.y * sr, -hw.x * sr + hw.y * cr, hw.z);
        pdf += p_spec * pdf_beckmann_ndf_aniso(l.z, ht, dot(v, hw), axy);
#elif SPECULAR == SPECULAR_WARD || SPECULAR == SPECULAR_WARD_BOUNDED
        pdf += p_spec * pdf_beckmann_ndf(l.z, g.n_dot_h, g.n_cross_h2, g.l_dot_h, re.alpha);
#elif SPECULAR == SPECULAR_PHONG || SPECULAR == SPECULAR_PHONG_NORMALIZED
        pdf += p_spec * pdf_phong(l.z, g.r_dot_v, g.one_minus_r_dot_v, n_exp);
#elif SPECULAR != SPECULAR_NONE
        pdf += p_spec * pdf_blinn_phong(l.z, g.n_dot_h, g.one_minus_n_dot_h, g.l_dot_h, n_exp);
#endif
        if (!(pdf > 0.0)) {
            continue;
        }
        sum += eval_brdf(g, re, p) * (l.z / pdf);
    }
    outv[local_id] = vec4(sum, 0.0);
}
