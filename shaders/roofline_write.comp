#version 450
// Roofline probe: buffer write bandwidth with the evaluation kernel's store pattern: each invocation
// writes 3 consecutive vec4s per iteration (eval.comp's 4 × RGB), PER iterations into separate
// planes, neighbouring invocations to neighbouring addresses.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) writeonly buffer OutBuf { vec4 outv[]; };
layout(push_constant) uniform Push { uint count; uint row_invocations; uint per; } pc;

void main() {
    uint id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (id >= pc.count) {
        return;
    }
    vec4 v = vec4(float(id));
    for (uint k = 0u; k < pc.per; ++k) {
        uint o = (k * pc.count + id) * 3u;
        outv[o] = v;
        outv[o + 1u] = v + 1.0;
        outv[o + 2u] = v + 2.0;
    }
}
