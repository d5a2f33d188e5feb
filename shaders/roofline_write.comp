#version 450
// Roofline probe: buffer write bandwidth with the evaluation kernel's store pattern: each invocation
// writes 6 consecutive vec4s per iteration (eval.comp's 8 × RGB), PER iterations into separate
// planes, neighbouring invocations to neighbouring addresses, with the kernel's store form.
#extension GL_GOOGLE_include_directive : require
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
        uint o = (k * pc.count + id) * 6u;
        store_vec4(o, v);
        store_vec4(o + 1u, v + 1.0);
        store_vec4(o + 2u, v + 2.0);
        store_vec4(o + 3u, v + 3.0);
        store_vec4(o + 4u, v + 4.0);
        store_vec4(o + 5u, v + 5.0);
    }
}
