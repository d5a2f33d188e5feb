#version 450
// Roofline probe: buffer write bandwidth with the evaluation kernel's store pattern: each invocation
// writes the 3 · EVAL_DIRS / 4 consecutive 16-byte words of eval.comp's EVAL_DIRS RGB values per
// iteration, PER iterations into separate planes, neighbouring invocations to neighbouring
// addresses, with the kernel's store form. The host defines EVAL_DIRS (eval::kernel_defines).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x = 64) in;
#define OUT_BINDING 0
#include "store.glsl"
layout(push_constant) uniform Push { uint count; uint row_invocations; uint per; } pc;

void main() {
    uint id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (id >= pc.count) {
        return;
    }
    vec4 v = vec4(float(id));
    for (uint k = 0u; k < pc.per; ++k) {
        uint o = (k * pc.count + id) * PAIR_WORDS;
        [[unroll]] for (uint s = 0u; s < PAIR_WORDS; s += 2u) {
            store_vec4x2(o + s, v + float(s), v + float(s + 1u));
        }
    }
}
