#version 450
// Roofline probe: FMA throughput. Eight independent vec4 FMA chains of ITER steps per invocation
// (2 × 4 × 8 × ITER flops), written out so nothing is optimised away.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) writeonly buffer OutBuf { vec4 outv[]; };
layout(push_constant) uniform Push { uint count; uint row_invocations; uint iters; } pc;

void main() {
    uint id = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (id >= pc.count) {
        return;
    }
    vec4 x = vec4(float(id) * 1e-9);
    vec4 a0 = x + 0.1, a1 = x + 0.2, a2 = x + 0.3, a3 = x + 0.4;
    vec4 a4 = x + 0.5, a5 = x + 0.6, a6 = x + 0.7, a7 = x + 0.8;
    vec4 m = vec4(0.999999), c = vec4(1e-7);
    for (uint i = 0u; i < pc.iters; ++i) {
        a0 = fma(a0, m, c); a1 = fma(a1, m, c); a2 = fma(a2, m, c); a3 = fma(a3, m, c);
        a4 = fma(a4, m, c); a5 = fma(a5, m, c); a6 = fma(a6, m, c); a7 = fma(a7, m, c);
    }
    outv[id] = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
}
