#version 450
// Roofline probe: buffer write bandwidth. Each invocation writes PER vec4s, neighbouring invocations
// to neighbouring addresses (the evaluation kernel's pattern).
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
        outv[k * pc.count + id] = v;
    }
}
