// Shared constants and helpers for every term. GLSL has no log1p/expm1/erfc: they are written
// here in forms that stay accurate in f32 where the terms need them.
#ifndef BRDF_COMMON_GLSL
#define BRDF_COMMON_GLSL

const float PI = 3.14159265358979323846;
const float INV_PI = 0.31830988618379067154;
const float SQRT_PI = 1.77245385090551602730;

float sq(float x) { return x * x; }

// Integer power by multiplication: pow() would inherit exp2/log2's error (Vulkan precision table).
float pow5(float x) {
#ifdef USE_POW
    return pow(x, 5.0); // the cost report's pow() variant
#else
    float x2 = x * x;
    return x2 * x2 * x;
#endif
}

// 1 - (1-x)^5 without cancellation for small x (Schlick's weights near grazing angles):
// x (5 - 10x + 10x² - 5x³ + x⁴).
float pow5_complement(float x) {
    return x * (5.0 + x * (-10.0 + x * (10.0 + x * (-5.0 + x))));
}

// The f64 build of these terms (catalogue64.comp, VKB_F64_TERMS) takes the CPU twin's f64 branches:
// the series and polynomials below are sized for f32, the twin's f64 path calls the library.
#ifdef VKB_F64_TERMS
// Largest x for which exp(-x) is a normal number (the twin's Real::EXP_UNDERFLOW).
const float EXP_UNDERFLOW = 708.0;
float one_minus_cos(float x) {
    float h = sin(0.5 * x);
    return 2.0 * h * h;
}
float log1p_over_x(float x) { return x == 0.0 ? 1.0 : vkb_log1p(x) / x; }
float expm1_over_x(float x) { return x == 0.0 ? 1.0 : vkb_expm1(x) / x; }
float atan_unit(float t) { return atan(t); }
float atan2_(float y, float x) { return y == 0.0 && x == 0.0 ? 0.0 : atan(y, x); }
#else
const float EXP_UNDERFLOW = 87.0;

// 1 - cos(x) for |x| <= π/2 by its Taylor series (truncation < 1e-8): no cancellation for small x,
// and no dependence on the built-in sin/cos, whose Vulkan bound is an absolute 2^-11.
float one_minus_cos(float x) {
    float z = x * x;
    float s = 1.0 / 479001600.0;
    s = 1.0 / 3628800.0 - z * s;
    s = 1.0 / 40320.0 - z * s;
    s = 1.0 / 720.0 - z * s;
    s = 1.0 / 24.0 - z * s;
    s = 0.5 - z * s;
    return z * s;
}

// log(1+x)/x, continuous at x = 0. Series below |x| < 0.25 (truncation < 5e-9), else direct.
float log1p_over_x(float x) {
    if (abs(x) < 0.25) {
        float s = 1.0 / 13.0;
        s = 1.0 / 12.0 - x * s;
        s = 1.0 / 11.0 - x * s;
        s = 1.0 / 10.0 - x * s;
        s = 1.0 / 9.0 - x * s;
        s = 1.0 / 8.0 - x * s;
        s = 1.0 / 7.0 - x * s;
        s = 1.0 / 6.0 - x * s;
        s = 1.0 / 5.0 - x * s;
        s = 1.0 / 4.0 - x * s;
        s = 1.0 / 3.0 - x * s;
        s = 1.0 / 2.0 - x * s;
        return 1.0 - x * s;
    }
    return log(1.0 + x) / x;
}

#endif

// log(1+x) without the cancellation of log(1.0 + x) for small x.
float log1p_(float x) { return x * log1p_over_x(x); }

#ifndef VKB_F64_TERMS

// (exp(x)-1)/x, continuous at x = 0. Series below |x| < 0.5 (truncation < 1e-9), else direct.
float expm1_over_x(float x) {
    if (abs(x) < 0.5) {
        float s = 1.0 + x / 11.0;
        s = 1.0 + x * s / 10.0;
        s = 1.0 + x * s / 9.0;
        s = 1.0 + x * s / 8.0;
        s = 1.0 + x * s / 7.0;
        s = 1.0 + x * s / 6.0;
        s = 1.0 + x * s / 5.0;
        s = 1.0 + x * s / 4.0;
        s = 1.0 + x * s / 3.0;
        s = 1.0 + x * s / 2.0;
        return s;
    }
    return (exp(x) - 1.0) / x;
}

#endif

// (a-1)/ln(a), continuous at a = 1 (the GTR/Berry normalisation is 0/0 there as usually written).
// Far from 1, log(a) directly: 1 + (a-1) would lose a (for a = 1e-8, a-1 rounds to -1 in f32).
float a_minus_1_over_log_a(float a) {
    float u = a - 1.0;
    return abs(u) < 0.25 ? 1.0 / log1p_over_x(u) : u / log(a);
}

#ifndef VKB_F64_TERMS
// atan(t) for 0 <= t <= 1: Cephes' atanf (S. L. Moshier), argument reduction at tan(π/8) and a
// degree-9 odd polynomial, ~2 ulp; the built-in atan is only bounded by 4096 ulp (Vulkan precision
// table) and measured 5800 ulp here.
float atan_unit(float t) {
    float base = 0.0;
    if (t > 0.41421356237309503) {
        base = 0.25 * PI;
        t = (t - 1.0) / (t + 1.0);
    }
    float z = t * t;
    float p = (((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z - 3.33329491539e-1) * z * t + t;
    return base + p;
}

// atan2(y, x) built on atan_unit: one ratio in [0, 1] (lo/hi) and one atan_unit, the octant by
// selects (llvmpipe runs both sides of a divergent branch); 0 for (0, 0), where lo/hi is 0/0. The
// selects, not min/max, keep a NaN operand NaN (GLSL's min/max may return the other one).
float atan2_(float y, float x) {
    float ay = abs(y), ax = abs(x);
    bool steep = ay > ax;
    float hi = steep ? ay : ax, lo = steep ? ax : ay;
    float r = atan_unit(ay == 0.0 && ax == 0.0 ? 0.0 : lo / hi);
    r = steep ? 0.5 * PI - r : r;
    r = x < 0.0 ? PI - r : r;
    return y < 0.0 ? -r : r;
}
#endif

#ifdef VKB_F64_TERMS
float erfc_(float x) { return vkb_erfc(x); }
#else
// erfc for x >= 0: Numerical Recipes' Chebyshev fit (W. H. Press et al. 1992, erfcc),
// fractional error < 1.2e-7 everywhere.
float erfc_(float x) {
    float z = abs(x);
    float t = 1.0 / (1.0 + 0.5 * z);
    float p = -0.82215223 + t * 0.17087277;
    p = 1.48851587 + t * p;
    p = -1.13520398 + t * p;
    p = 0.27886807 + t * p;
    p = -0.18628806 + t * p;
    p = 0.09678418 + t * p;
    p = 0.37409196 + t * p;
    p = 1.00002368 + t * p;
    float r = t * exp(-z * z - 1.26551223 + t * p);
    return x >= 0.0 ? r : 2.0 - r;
}
#endif

#endif
