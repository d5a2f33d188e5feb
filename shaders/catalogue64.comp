#version 450
// The catalogue at f64 on the device: shaders/brdf/ promoted to double by the include resolver
// (VKB_F64_TERMS, shader::user::promote_f64) with math64.glsl for exp, log, pow, atan…, so every
// term runs in f64 and is checked against the CPU f64 twin (cost report, tests/twins.rs). One pair
// per invocation; the inputs are the f32 kernel's, widened: the parameter block as floats, the
// direction tables and (r, α, Gaussian normalisation) as doubles.
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_gpu_shader_fp64 : require
layout(local_size_x = 64) in;

// model::GpuParams, 28 floats (std430; tests/layout.rs).
layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { float pin[]; };
// The grid's direction tables (grid::Tables::dirs; POINT_LIST: grid::RECORD_WORDS doubles per pair).
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { double tables[]; };
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { dvec4 rough_in[]; };
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { double outv[]; };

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

#include "math64.glsl"
#include "brdf/brdf.glsl"

dvec4 v4(uint o) {
    return dvec4(double(pin[o]), double(pin[o + 1u]), double(pin[o + 2u]), double(pin[o + 3u]));
}

void main() {
    uint local = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (local >= pc.dir_count) {
        return;
    }
    Params p;
    p.albedo = v4(0u);
    p.f0 = v4(4u);
    p.specular = v4(8u);
    p.eta = v4(12u);
    p.k = v4(16u);
    p.f90 = double(pin[20]);
    p.metallic = double(pin[21]);
    p.ior = double(pin[22]);
    p.exponent = double(pin[23]);
    p.gamma = double(pin[24]);
    p.oren_nayar_l2 = double(pin[25]);
    p.blinn_norm = double(pin[26]);
    p.sampler_id = double(pin[27]);
    p.aniso = v4(28u);
    p.alpha_xy = v4(32u);
    uint d = pc.dir_offset + local;
#ifdef POINT_LIST
    uint b = 11u * local;
    Geom g = make_geom_wc(tables[b], tables[b + 1u], tables[b + 2u], tables[b + 3u],
                          tables[b + 4u], tables[b + 5u], tables[b + 6u], tables[b + 7u],
                          tables[b + 8u]);
#else
    uint iphi = d % pc.n_phi;
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    uint o_to = 2u * pc.n_ti;
    uint o_phi = o_to + 2u * pc.n_to;
    uint e0 = o_phi + 2u * pc.n_phi;
    uint e_to = e0 + 2u * pc.n_ti;
    double cti = tables[iti], sti = tables[pc.n_ti + iti];
    double cto = tables[o_to + ito], sto = tables[o_to + pc.n_to + ito];
    double ds = (sti - sto) + (tables[e0 + pc.n_ti + iti] - tables[e_to + pc.n_to + ito]);
    double dz = (cti - cto) + (tables[e0 + iti] - tables[e_to + ito]);
    Geom g = make_geom_wc(cti, sti, cto, sto, tables[o_phi + iphi], tables[o_phi + pc.n_phi + iphi],
                          tables[e_to + 2u * pc.n_to + iphi], ds, dz);
#endif
    for (uint j = 0u; j < pc.rough_count; ++j) {
        dvec4 r = rough_in[pc.rough_offset + j];
        Rough re;
        re.r = r.x;
        re.alpha = r.y;
        re.gauss_norm = r.z;
        re.pad0 = r.w;
#if ANISO
#ifdef POINT_LIST
        // The pair's own tangent frame: ω_i's azimuth from its record.
        aniso_row(tables[b + 9u], tables[b + 10u], re.alpha, p);
#else
        // φ_i's (cos, sin) pair follows the tables; .w is 1 + its index.
        uint at = 4u * (pc.n_ti + pc.n_to) + 3u * pc.n_phi + 4u * (uint(max(r.w, 1.0LF)) - 1u);
        bool has = r.w >= 0.5LF;
        aniso_row_lo(has ? tables[at] : 1.0LF, has ? tables[at + 1u] : 0.0LF,
                     has ? tables[at + 2u] : 0.0LF, has ? tables[at + 3u] : 0.0LF, re.alpha, p);
#endif
#endif
        dvec3 f = eval_brdf(g, re, p);
        uint o = (j * pc.dir_count + local) * 3u;
        outv[o] = f.r;
        outv[o + 1u] = f.g;
        outv[o + 2u] = f.b;
    }
}
