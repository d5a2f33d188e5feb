#version 450
// Evaluates one math64.glsl function over a list of arguments: how its accuracy is measured
// against Rust's f64 (analysis::math64, tests/math64.rs).
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_gpu_shader_fp64 : require
layout(local_size_x = 64) in;

// (x, y) per argument; y is read by the two-argument functions only.
layout(std430, set = 0, binding = 0) readonly buffer ArgsBuf { double args[]; };
layout(std430, set = 0, binding = 1) writeonly buffer OutBuf { double outv[]; };

// Rust twin: kernels::ProbePush (`term` picks the function: analysis::math64::FUNCTIONS).
layout(push_constant) uniform Push {
    uint count;
    uint row_invocations;
    uint term;
} pc;

#include "math64.glsl"

void main() {
    uint i = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    double x = args[2u * i], y = args[2u * i + 1u];
    double r;
    switch (pc.term) {
    case 0u: r = vkb_exp(x); break;
    case 1u: r = vkb_log(x); break;
    case 2u: r = vkb_exp2(x); break;
    case 3u: r = vkb_log2(x); break;
    case 4u: r = vkb_pow(x, y); break;
    case 5u: r = vkb_sin(x); break;
    case 6u: r = vkb_cos(x); break;
    case 7u: r = vkb_tan(x); break;
    case 8u: r = vkb_asin(x); break;
    case 9u: r = vkb_acos(x); break;
    case 10u: r = vkb_atan(x); break;
    case 11u: r = vkb_atan(y, x); break;
    case 12u: r = vkb_sinh(x); break;
    case 13u: r = vkb_cosh(x); break;
    case 14u: r = vkb_tanh(x); break;
    case 15u: r = sqrt(x); break;
    case 16u: r = vkb_inversesqrt(x); break;
    case 17u: r = vkb_log1p(x); break;
    case 18u: r = vkb_expm1(x); break;
    case 19u: r = vkb_erfc(x); break;
    default: r = 0.0LF; break;
    }
    outv[i] = r;
}
