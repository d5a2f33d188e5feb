// RGL-EPFL measured BRDFs (Dupuy & Jakob 2018, "An Adaptive Parameterization for Efficient
// Material Acquisition and Rendering"), reconstructed as the authors' powitacq reader and Mitsuba
// 3's `measured` plugin do: the half vector's (θm, φm − φi) in the warped domain, the VNDF's
// marginal-conditional warp inverted there (bilinear, interpolated in θi), the RGB table read
// bilinearly at the warped point, times D/(4σ) with the jacobian flag. Returns f_r (the references'
// value over cos θo). Twin: src/measured/rgl.rs, step for step.
#include "common.glsl"

// MEASURED_F64 (a device with shaderFloat64): the reconstruction in f64 from the f32 inputs and
// table. In f32 one ulp of the warped position moves a value beside a peak 10⁶ times higher by
// 3e-4 (docs/measured.md); f64 keeps the kernel within 1e-5 of its twin everywhere.
#ifdef MEASURED_F64
#define RR double
#define RV2 dvec2
#define RV3 dvec3
#define RGL_ATAN2(y, x) vkb_atan(y, x)
const double RGL_PI = 3.14159265358979323846LF;
// floor_index in f64: floor(c) + 2^52 is exact, its low word the integer (a vector add, where
// llvmpipe converts a double to an integer lane by lane).
uint rgl_floor_index(double x, uint n) {
    double c = x > 0.0LF ? min(x, double(n - 1u)) : 0.0LF;
    return unpackDouble2x32(floor(c) + 4503599627370496.0LF).x;
}
#else
#define rgl_floor_index(x, n) floor_index(x, n)
#define RR float
#define RV2 vec2
#define RV3 vec3
#define RGL_ATAN2(y, x) measured_atan2(y, x)
const float RGL_PI = MEASURED_PI;
#endif

uint rgl_n, rgl_vw, rgl_vh, rgl_nw, rgl_nh, rgl_sw, rgl_sh, rgl_rw, rgl_rh;
bool rgl_jacobian;
uint rgl_o_theta, rgl_o_vdata, rgl_o_vcond, rgl_o_vmarg, rgl_o_ndf, rgl_o_sigma, rgl_o_rgb;
uint rgl_lw, rgl_lh, rgl_o_ldata, rgl_o_lcond, rgl_o_lmarg;

// The header (measured::rgl::Rgl::header).
void vkb_load_params() {
    rgl_n = uint(VKB_P(0));
    rgl_vw = uint(VKB_P(1));
    rgl_vh = uint(VKB_P(2));
    rgl_nw = uint(VKB_P(3));
    rgl_nh = uint(VKB_P(4));
    rgl_sw = uint(VKB_P(5));
    rgl_sh = uint(VKB_P(6));
    rgl_rw = uint(VKB_P(7));
    rgl_rh = uint(VKB_P(8));
    rgl_jacobian = VKB_P(9) > 0.5;
    rgl_o_theta = uint(VKB_P(10));
    rgl_o_vdata = uint(VKB_P(11));
    rgl_o_vcond = uint(VKB_P(12));
    rgl_o_vmarg = uint(VKB_P(13));
    rgl_o_ndf = uint(VKB_P(14));
    rgl_o_sigma = uint(VKB_P(15));
    rgl_o_rgb = uint(VKB_P(16));
    rgl_lw = uint(VKB_P(17));
    rgl_lh = uint(VKB_P(18));
    rgl_o_ldata = uint(VKB_P(19));
    rgl_o_lcond = uint(VKB_P(20));
    rgl_o_lmarg = uint(VKB_P(21));
}

RR rgl_md(uint i) {
    return RR(md[i]);
}

// θi's interval (the last node at or below it, within [0, n − 2]) and its upper node's weight.
void rgl_param(RR theta_i, out uint i0, out RR w1) {
    uint i = 0u;
    for (uint k = 1u; k + 1u < rgl_n; ++k) {
        if (rgl_md(rgl_o_theta + k) <= theta_i) {
            i = k;
        }
    }
    RR p0 = rgl_md(rgl_o_theta + i), p1 = rgl_md(rgl_o_theta + i + 1u);
    i0 = i;
    w1 = clamp((theta_i - p0) / (p1 - p0), RR(0.0), RR(1.0));
}

// Element j of a table of θi slices `stride` apart, interpolated in θi.
RR rgl_lerp(uint base, uint stride, uint i0, RR w1, uint j) {
    return rgl_md(base + i0 * stride + j) * (RR(1.0) - w1) + rgl_md(base + (i0 + 1u) * stride + j) * w1;
}

// The bilinear interpolant of a w × h table at pos in [0, 1]².
RR rgl_eval2(uint base, uint stride, uint i0, RR w1, uint w, uint h, RV2 pos) {
    RR x = pos.x * RR(w - 1u), y = pos.y * RR(h - 1u);
    uint ox = rgl_floor_index(x, w - 1u), oy = rgl_floor_index(y, h - 1u);
    RR bx = x - RR(ox), by = y - RR(oy);
    RR ax = RR(1.0) - bx, ay = RR(1.0) - by;
    uint i = ox + oy * w;
    return ay * (ax * rgl_lerp(base, stride, i0, w1, i) + bx * rgl_lerp(base, stride, i0, w1, i + 1u))
         + by * (ax * rgl_lerp(base, stride, i0, w1, i + w) + bx * rgl_lerp(base, stride, i0, w1, i + w + 1u));
}

// The inverse of the VNDF's marginal-conditional warp at u (Marginal2D::invert).
RV2 rgl_invert(RV2 u, uint i0, RR w1) {
    uint w = rgl_vw, h = rgl_vh, size = w * h;
    RV2 s = RV2(u.x * RR(w - 1u), u.y * RR(h - 1u));
    uint px = rgl_floor_index(s.x, w - 1u), py = rgl_floor_index(s.y, h - 1u);
    s -= RV2(px, py);
    uint off = px + py * w;
    RR v00 = rgl_lerp(rgl_o_vdata, size, i0, w1, off);
    RR v10 = rgl_lerp(rgl_o_vdata, size, i0, w1, off + 1u);
    RR v01 = rgl_lerp(rgl_o_vdata, size, i0, w1, off + w);
    RR v11 = rgl_lerp(rgl_o_vdata, size, i0, w1, off + w + 1u);
    RR c0 = (RR(1.0) - s.y) * v00 + s.y * v01;
    RR c1 = (RR(1.0) - s.y) * v10 + s.y * v11;
    s.x *= c0 + RR(0.5) * s.x * (c1 - c0);
    s.x += (RR(1.0) - s.y) * rgl_lerp(rgl_o_vcond, size, i0, w1, off)
         + s.y * rgl_lerp(rgl_o_vcond, size, i0, w1, off + w);
    uint row = py * w;
    RR r0 = rgl_lerp(rgl_o_vcond, size, i0, w1, row + w - 1u);
    RR r1 = rgl_lerp(rgl_o_vcond, size, i0, w1, row + 2u * w - 1u);
    RR total = (RR(1.0) - s.y) * r0 + s.y * r1;
    // A row the VNDF never reaches has no mass to divide by (0/0).
    s.x = total > RR(0.0) ? s.x / total : RR(0.0);
    s.y *= r0 + RR(0.5) * s.y * (r1 - r0);
    s.y += rgl_lerp(rgl_o_vmarg, h, i0, w1, py);
    return s;
}

// √(2θ/π).
RR rgl_theta2u(RR t) {
    return sqrt(t * (RR(2.0) / RGL_PI));
}

// (φ + π)/2π.
RR rgl_phi2u(RR p) {
    return (p + RGL_PI) * (RR(0.5) / RGL_PI);
}

VEC3 BRDF(VEC3 Lr, VEC3 Vr, VEC3 N, VEC3 X, VEC3 Y) {
    RV3 wi = RV3(Lr), wo = RV3(Vr);
    if (wi.z <= RR(0.0) || wo.z <= RR(0.0)) {
        return VEC3(0.0);
    }
    RR si = sqrt(wi.x * wi.x + wi.y * wi.y);
    RR theta_i = RGL_ATAN2(si, wi.z);
    RR phi_i = si > RR(0.0) ? RGL_ATAN2(wi.y, wi.x) : RR(0.0);
    RV3 m = wi + wo;
    m /= sqrt(dot(m, m));
    RR sm = sqrt(m.x * m.x + m.y * m.y);
    RR theta_m = RGL_ATAN2(sm, m.z);
    RR phi_m = sm > RR(0.0) ? RGL_ATAN2(m.y, m.x) : RR(0.0);
    RV2 u_wi = RV2(rgl_theta2u(theta_i), rgl_phi2u(phi_i));
    RV2 u_m = RV2(rgl_theta2u(theta_m), rgl_phi2u(phi_m - phi_i));
    u_m.y -= floor(u_m.y);
    uint i0;
    RR w1;
    rgl_param(theta_i, i0, w1);
    RV2 s = rgl_invert(u_m, i0, w1);
    uint plane = rgl_rw * rgl_rh;
    RV3 fr;
    for (uint c = 0u; c < 3u; ++c) {
        fr[c] = max(rgl_eval2(rgl_o_rgb + c * plane, 3u * plane, i0, w1, rgl_rw, rgl_rh, s), RR(0.0));
    }
    RR scale = RR(1.0);
    if (rgl_jacobian) {
        RR d = rgl_eval2(rgl_o_ndf, 0u, 0u, RR(0.0), rgl_nw, rgl_nh, u_m);
        RR sg = rgl_eval2(rgl_o_sigma, 0u, 0u, RR(0.0), rgl_sw, rgl_sh, u_wi);
        scale = d / (RR(4.0) * sg);
    }
    return VEC3(fr * (scale / wo.z));
}

#ifdef RGL_SAMPLE
// Importance sampling by the file's own warps (powitacq's BRDF::sample): the luminance's
// marginal-conditional warp, then the VNDF's, give the half vector. Twin: Rgl::sample.

// powitacq's find_interval over a marginal CDF: the last row whose CDF is below x, in [0, h − 2].
uint rgl_find_marginal(uint om, uint h, uint i0, RR w1, RR x) {
    int first = 1, size = int(h) - 2;
    while (size > 0) {
        int half_ = size >> 1, middle = first + half_;
        bool p = rgl_lerp(om, h, i0, w1, uint(middle)) < x;
        first = p ? middle + 1 : first;
        size = p ? size - (half_ + 1) : half_;
    }
    return uint(clamp(first - 1, 0, int(h) - 2));
}

// The same over a row's conditional CDF, blended between rows off and off + w by sy.
uint rgl_find_conditional(uint oc, uint n, uint off, uint w, RR sy, uint i0, RR w1, RR x) {
    int first = 1, size = int(w) - 2;
    while (size > 0) {
        int half_ = size >> 1, middle = first + half_;
        uint j = off + uint(middle);
        RR c = (RR(1.0) - sy) * rgl_lerp(oc, n, i0, w1, j) + sy * rgl_lerp(oc, n, i0, w1, j + w);
        bool p = c < x;
        first = p ? middle + 1 : first;
        size = p ? size - (half_ + 1) : half_;
    }
    return uint(clamp(first - 1, 0, int(w) - 2));
}

// The position in a linear patch from a to b whose integral is x; within 1e-4 of flat, flat. The
// discriminant is kept ≥ 0: rounding makes it −ε where the root is at the patch's end (a NaN).
RR rgl_linear_patch(RR a, RR b, RR x) {
    if (abs(a - b) < RR(1e-4) * (a + b)) {
        return RR(2.0) * x / (a + b);
    }
    return (a - sqrt(max(a * a - RR(2.0) * x * (a - b), RR(0.0)))) / (a - b);
}

// A point of the unit square warped to a warp's density (Marginal2D::sample), and the density.
RV2 rgl_warp_sample(uint od, uint oc, uint om, uint w, uint h, uint i0, RR w1, RV2 u, out RR pdf) {
    uint n = w * h;
    const RR ome = RR(0.999999940395355225);
    RV2 s = clamp(u, RV2(RR(1.0) - ome), RV2(ome));
    uint row = rgl_find_marginal(om, h, i0, w1, s.y);
    s.y -= rgl_lerp(om, h, i0, w1, row);
    uint off = row * w;
    RR r0 = rgl_lerp(oc, n, i0, w1, off + w - 1u), r1 = rgl_lerp(oc, n, i0, w1, off + 2u * w - 1u);
    s.y = rgl_linear_patch(r0, r1, s.y);
    s.x *= (RR(1.0) - s.y) * r0 + s.y * r1;
    uint col = rgl_find_conditional(oc, n, off, w, s.y, i0, w1, s.x);
    s.x -= (RR(1.0) - s.y) * rgl_lerp(oc, n, i0, w1, off + col)
         + s.y * rgl_lerp(oc, n, i0, w1, off + w + col);
    uint o = off + col;
    RR c0 = (RR(1.0) - s.y) * rgl_lerp(od, n, i0, w1, o) + s.y * rgl_lerp(od, n, i0, w1, o + w);
    RR c1 = (RR(1.0) - s.y) * rgl_lerp(od, n, i0, w1, o + 1u) + s.y * rgl_lerp(od, n, i0, w1, o + w + 1u);
    s.x = rgl_linear_patch(c0, c1, s.x);
    pdf = ((RR(1.0) - s.x) * c0 + s.x * c1) * RR((w - 1u) * (h - 1u));
    return RV2((RR(col) + s.x) / RR(w - 1u), (RR(row) + s.y) / RR(h - 1u));
}

// ω_o for ω_i from u (z ≤ 0: the sampler's lost mass below the horizon).
vec3 rgl_sample(vec3 wi_, vec2 u) {
    RV3 wi = RV3(wi_);
    RR si = sqrt(wi.x * wi.x + wi.y * wi.y);
    RR theta_i = RGL_ATAN2(si, wi.z);
    RR phi_i = si > RR(0.0) ? RGL_ATAN2(wi.y, wi.x) : RR(0.0);
    uint i0;
    RR w1;
    rgl_param(theta_i, i0, w1);
    RR lum_pdf, ndf_pdf;
    RV2 s = rgl_warp_sample(rgl_o_ldata, rgl_o_lcond, rgl_o_lmarg, rgl_lw, rgl_lh, i0, w1,
                            RV2(u.y, u.x), lum_pdf);
    RV2 um = rgl_warp_sample(rgl_o_vdata, rgl_o_vcond, rgl_o_vmarg, rgl_vw, rgl_vh, i0, w1, s,
                             ndf_pdf);
    float phi_m = float((RR(2.0) * um.y - RR(1.0)) * RGL_PI + phi_i);
    float theta_m = float(um.x * um.x * (RR(0.5) * RGL_PI));
    vec3 m = vec3(cos(phi_m) * sin(theta_m), sin(phi_m) * sin(theta_m), cos(theta_m));
    return 2.0 * dot(m, wi_) * m - wi_;
}
#endif
