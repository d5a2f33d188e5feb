#version 450
// A minimal hand-written Lambert kernel with eval.comp's interface, for the specialisation
// benchmark: what a user would write by hand for ρ/π over the same grid and layout.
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
layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { Params params; };
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { float outv[]; };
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

void main() {
    uint local = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (local >= pc.dir_count) {
        return;
    }
    uint d = pc.dir_offset + local;
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    bool lit = tables[iti] > 0.0 && tables[2u * pc.n_ti + ito] > 0.0;
    vec3 f = lit ? params.albedo.rgb * (0.31830988618379067154 * (1.0 - params.metallic)) : vec3(0.0);
    for (uint j = 0u; j < pc.rough_count; ++j) {
        uint o = (j * pc.dir_count + local) * 3u;
        outv[o] = f.r;
        outv[o + 1u] = f.g;
        outv[o + 2u] = f.b;
    }
}
