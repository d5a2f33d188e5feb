#version 450
// Per-term probe: evaluates one term alone over inputs the host chose (its natural domain),
// so each GLSL term can be compared with its Rust twin in isolation. Term ids: src/probe.rs.
#extension GL_GOOGLE_include_directive : require
#include "brdf/common.glsl"
#include "brdf/ndf.glsl"
#include "brdf/visibility.glsl"
#include "brdf/fresnel.glsl"
#include "brdf/diffuse.glsl"
#include "brdf/phong.glsl"
#include "brdf/ward.glsl"
#include "brdf/sample.glsl"
#include "cell.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer ArgBuf { vec4 args[]; };
layout(std430, set = 0, binding = 1) writeonly buffer ResBuf { vec4 res[]; };
layout(push_constant) uniform Push {
    uint count;
    uint row_invocations;
    uint term;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    vec4 a = args[2u * i];
    vec4 b = args[2u * i + 1u];
    vec3 r = vec3(0.0);
    switch (pc.term) {
    case 0u: r.x = d_gaussian(a.x, a.y, a.z, a.w); break;
    case 1u: r.x = d_beckmann(a.x, a.y, a.z); break;
    case 2u: r.x = d_berry(a.x, a.y, a.z); break;
    case 3u: r.x = d_ggx(a.x, a.y, a.z); break;
    case 4u: r.x = d_gtr(a.x, a.y, a.z, a.w); break;
    case 5u: r.x = v_cook_torrance(a.x, a.y, a.z, a.w); break;
    case 6u: r.x = v_smith_separable(a.x, a.y, mu_lambda_ggx(a.x, a.z), mu_lambda_ggx(a.y, a.z)); break;
    case 7u: r.x = v_smith_separable(a.x, a.y, mu_lambda_beckmann(a.x, a.z), mu_lambda_beckmann(a.y, a.z)); break;
    case 8u: r.x = v_schlick(a.x, a.y, a.z); break;
    case 9u: r.x = v_smith_correlated(a.x, a.y, mu_lambda_ggx(a.x, a.z), mu_lambda_ggx(a.y, a.z)); break;
    case 10u: r.x = v_smith_correlated(a.x, a.y, mu_lambda_beckmann(a.x, a.z), mu_lambda_beckmann(a.y, a.z)); break;
    case 11u: r.x = v_smith_ggx_correlated_fast(a.x, a.y, a.z); break;
    case 12u: r = f_schlick(b.xyz, a.y, a.x); break;
    case 13u: r.x = f_dielectric(a.x, a.y); break;
    case 14u: r = f_conductor(a.x, a.yzw, b.xyz); break;
    case 15u: r.x = fd_lambert(); break;
    case 16u: r.x = fd_burley(a.x, a.y, a.z, a.w); break;
    case 17u: r.x = fd_frostbite(a.x, a.y, a.z, a.w); break;
    case 18u: r.x = fd_oren_nayar(a.x, a.y, a.z, a.w, b.x, b.y); break;
    case 19u: r.x = fd_oren_nayar_l2(a.x, a.y, a.z, a.w, b.x, b.y); break;
    case 20u: r.x = fd_oren_nayar_fast(a.x, a.y, a.z, a.w); break;
    case 21u: r.x = fs_phong(a.x, a.y, a.z); break;
    case 22u: r.x = fs_phong_normalized(a.x, a.y, a.z); break;
    case 23u: r.x = fs_blinn_phong(a.x, a.y, a.z); break;
    case 24u: r.x = fs_blinn_phong_normalized(a.x, a.y, a.z, a.w); break;
    case 25u: r.x = pdf_cosine(a.x); break;
    case 26u: r.x = pdf_ggx_ndf(a.x, a.y, a.z, a.w, b.x); break;
    case 27u: r.x = pdf_beckmann_ndf(a.x, a.y, a.z, a.w, b.x); break;
    case 28u: r.x = pdf_ggx_vndf(b.y, a.y, a.z, b.x); break;
    case 29u: r.x = pdf_beckmann_vndf(b.y, a.y, a.z, b.x); break;
    case 30u: r.x = pdf_ggx_bounded(b.y, b.z, a.y, a.z, b.x, b.w); break;
    case 31u: r.x = d_ggx_aniso(a.x, a.y, a.z, a.w, b.x); break;
    case 32u: r.x = alpha_projected(a.x, a.y, a.z, a.w); break;
    case 33u: r.x = d_beckmann_aniso(a.x, a.y, a.z, a.w, b.x); break;
    case 34u: r.x = fs_ward(a.x, a.y, a.z, a.w, b.x, b.y); break;
    case 35u: r.x = fs_ward_bounded(a.z, b.z, a.w, b.x, b.y); break;
    case 36u: r.x = fs_ashikhmin_shirley(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w); break;
    case 37u: r.x = fd_ashikhmin_shirley(a.x, a.y); break;
    case 38u: r.x = pdf_phong(1.0, a.x, a.y, a.z); break;
    case 39u: r.x = pdf_blinn_phong(1.0, a.x, a.y, 0.7, a.z); break;
    case 40u: r.x = pdf_berry_ndf(a.x, a.y, a.z, a.w, b.x); break;
    case 41u: r.x = pdf_gtr_ndf(a.x, a.y, a.z, a.w, b.x, b.w); break;
    case 42u: r.x = pdf_beckmann_ndf_aniso(1.0, a.xyz, 0.8, vec2(a.w, b.x)); break;
    case 43u: r.x = pdf_gaussian_ndf(a.x, a.y, a.z, a.w, b.x); break;
    case 44u: r.x = float(floor_index(a.x, uint(a.y))); break;
    default: r = vec3(-1.0); break;
    }
    res[i] = vec4(r, 0.0);
}
