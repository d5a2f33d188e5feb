// Double-precision math for what GLSL lacks at f64 (exp, log, exp2, log2, pow, sin, cos, tan,
// asin, acos, atan, atan(y, x), sinh, cosh, tanh, radians, degrees) and a correctly rounded
// inversesqrt: the f64 build of a user's BRDF calls vkb_NAME (shader::user). Each is within 4 ulp
// of the correctly rounded result over its whole domain (max ulp per function: docs/math64.md,
// measured against Rust's f64 by tests/math64.rs). Reductions follow fdlibm (Sun, 1993): Cody &
// Waite (1980) for exp and the medium trigonometric range, Payne & Hanek (1983) for huge
// arguments; pow carries log(x) as a double-double (Dekker 1971) so y log x keeps its digits.
// Products that must stay exact are `precise`: a contraction into fma would change them.
#ifndef MATH64_GLSL
#define MATH64_GLSL

const double VKB_LN2_HI = 6.93147180369123816490e-01LF; // 21 bits: k * LN2_HI is exact
const double VKB_LN2_LO = 1.90821492927058770002e-10LF;
const double VKB_INVLN2 = 1.44269504088896338700e+00LF;
const double VKB_LN2 = 0.69314718055994529LF;
const double VKB_LN2_TAIL = 2.3190468138462996e-17LF;
const double VKB_PIO2_HI = 1.5707963267948966LF;
const double VKB_PIO2_LO = 6.123233995736766e-17LF;
const double VKB_PIO4_HI = 0.78539816339744828LF;

// +Inf and a quiet NaN from their bits (a constant 1/0 is a compile error in some front ends).
#define VKB_INF packDouble2x32(uvec2(0u, 0x7ff00000u))
double vkb_nan() {
    return packDouble2x32(uvec2(0u, 0x7ff80000u));
}

uint vkb_hi(double x) { return unpackDouble2x32(x).y; }
uint vkb_lo(double x) { return unpackDouble2x32(x).x; }

// 2^k for k in [-1022, 1023], exactly.
double vkb_pow2i(int k) {
    return packDouble2x32(uvec2(0u, uint(k + 1023) << 20));
}

// y 2^k for y in [0.5, 2) and any k the results of exp reach (two steps below 2^-1022).
double vkb_scale(double y, int k) {
    if (k > 1023) {
        return y * 2.0LF * vkb_pow2i(k - 1);
    }
    if (k < -1021) {
        return y * vkb_pow2i(k + 1000) * vkb_pow2i(-1000);
    }
    return y * vkb_pow2i(k);
}

// a * b = p + e exactly (Dekker's product by Veltkamp's split; |a|, |b| < 2^995).
void vkb_two_prod(double a, double b, out double p, out double e) {
    precise double pp = a * b;
    precise double ca = 134217729.0LF * a;
    precise double ah = ca - (ca - a);
    precise double al = a - ah;
    precise double cb = 134217729.0LF * b;
    precise double bh = cb - (cb - b);
    precise double bl = b - bh;
    precise double ee = ((ah * bh - pp) + ah * bl + al * bh) + al * bl;
    p = pp;
    e = ee;
}

// a + b = s + e exactly (Knuth's two-sum).
void vkb_two_sum(double a, double b, out double s, out double e) {
    precise double ss = a + b;
    precise double bb = ss - a;
    precise double ee = (a - (ss - bb)) + (b - bb);
    s = ss;
    e = ee;
}

// fdlibm's exp kernel: e^r, r = hi - lo in [-ln2/2, ln2/2], then scaled by 2^k.
double vkb_exp_kernel(double hi, double lo, int k) {
    const double P1 = 1.66666666666666019037e-01LF;
    const double P2 = -2.77777777770155933842e-03LF;
    const double P3 = 6.61375632143793436117e-05LF;
    const double P4 = -1.65339022054652515390e-06LF;
    const double P5 = 4.13813679705723846039e-08LF;
    double r = hi - lo;
    double t = r * r;
    double c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))));
    double y = 1.0LF - ((lo - (r * c) / (2.0LF - c)) - hi);
    return vkb_scale(y, k);
}

double vkb_exp(double x) {
    if (isnan(x)) {
        return x;
    }
    if (x > 7.09782712893383973096e+02LF) {
        return VKB_INF;
    }
    if (x < -7.45133219101941108420e+02LF) {
        return 0.0LF;
    }
    if (abs(x) < 3.725290298461914e-09LF) {
        return 1.0LF + x;
    }
    double k = roundEven(x * VKB_INVLN2);
    return vkb_exp_kernel(x - k * VKB_LN2_HI, k * VKB_LN2_LO, int(k));
}

// e^(hi + lo) for a double-double exponent (pow).
double vkb_exp_dd(double hi, double lo) {
    if (hi > 7.09782712893383973096e+02LF) {
        return VKB_INF;
    }
    if (hi < -7.45133219101941108420e+02LF) {
        return 0.0LF;
    }
    double k = roundEven(hi * VKB_INVLN2);
    return vkb_exp_kernel(hi - k * VKB_LN2_HI, k * VKB_LN2_LO - lo, int(k));
}

double vkb_exp2(double x) {
    if (isnan(x)) {
        return x;
    }
    if (x >= 1024.0LF) {
        return VKB_INF;
    }
    if (x < -1075.0LF) {
        return 0.0LF;
    }
    double k = roundEven(x);
    double r = x - k; // exact
    double p, e;
    vkb_two_prod(r, VKB_LN2, p, e);
    e += r * VKB_LN2_TAIL;
    return vkb_exp_kernel(p, -e, int(k));
}

// x = 2^k m with m in [sqrt(2)/2, sqrt(2)) for finite x > 0.
double vkb_split_exponent(double x, out int k) {
    k = 0;
    if (x < 2.2250738585072014e-308LF) {
        x *= 18014398509481984.0LF; // 2^54: subnormal to normal
        k = -54;
    }
    uint hx = vkb_hi(x);
    k += int(hx >> 20) - 1023;
    uint m = hx & 0x000fffffu;
    // Mantissas above sqrt(2) (0x6a09e) take the next exponent.
    uint up = (m + 0x95f64u) & 0x100000u;
    k += int(up >> 20);
    return packDouble2x32(uvec2(vkb_lo(x), m | (up ^ 0x3ff00000u)));
}

// fdlibm's log of m in [sqrt(2)/2, sqrt(2)) as f = m - 1 and its series remainder.
double vkb_log_m(double m, out double f, out double hfsq) {
    const double Lg1 = 6.666666666666735130e-01LF;
    const double Lg2 = 3.999999999940941908e-01LF;
    const double Lg3 = 2.857142874366239149e-01LF;
    const double Lg4 = 2.222219843214978396e-01LF;
    const double Lg5 = 1.818357216161805012e-01LF;
    const double Lg6 = 1.531383769920937332e-01LF;
    const double Lg7 = 1.479819860511658591e-01LF;
    f = m - 1.0LF;
    double s = f / (2.0LF + f);
    double z = s * s;
    double w = z * z;
    double t1 = w * (Lg2 + w * (Lg4 + w * Lg6));
    double t2 = z * (Lg1 + w * (Lg3 + w * (Lg5 + w * Lg7)));
    hfsq = 0.5LF * f * f;
    return s * (hfsq + (t2 + t1)); // log(m) = f - hfsq + this
}

// log and log2 at NaN, +Inf, x < 0 and ±0 (true, with the value in r), else false.
bool vkb_log_special(double x, out double r) {
    r = x;
    if (isnan(x) || x == VKB_INF) {
        return true;
    }
    if (x < 0.0LF) {
        r = vkb_nan();
        return true;
    }
    if (x == 0.0LF) {
        r = -VKB_INF;
        return true;
    }
    return false;
}

// log's reduction, shared by log and log2: x = 2^k m, and log(m) = f − hfsq + r (fdlibm), or true
// with the special value in `special` (x ≤ 0, ∞, NaN).
bool vkb_log_reduce(double x, out double special, out int k, out double f, out double hfsq,
                    out double r) {
    if (vkb_log_special(x, special)) {
        return true;
    }
    double m = vkb_split_exponent(x, k);
    r = vkb_log_m(m, f, hfsq);
    return false;
}

double vkb_log(double x) {
    double special, f, hfsq, r;
    int k;
    if (vkb_log_reduce(x, special, k, f, hfsq, r)) {
        return special;
    }
    double dk = double(k);
    return r + dk * VKB_LN2_LO - hfsq + f + dk * VKB_LN2_HI;
}

double vkb_log2(double x) {
    double special, f, hfsq, r;
    int k;
    if (vkb_log_reduce(x, special, k, f, hfsq, r)) {
        return special;
    }
    // log(m) as hi + lo with hi = f - hfsq rounded, then times 1/ln 2 in two parts.
    precise double hi = f - hfsq;
    precise double lo = (f - hi) - hfsq + r;
    const double IL_HI = 1.44269504072144627571e+00LF; // 1/ln 2, 32 bits
    const double IL_LO = 1.67517131648865118353e-10LF;
    precise double hh = hi * IL_HI; // 32 x 53 bits: rounded once
    double y = double(k);
    precise double s = y + hh;
    precise double tail = (y - s) + hh;
    return s + (tail + (lo * IL_HI + (hi + lo) * IL_LO));
}

// log(x) = hi + lo to about 2^-64 relative, for finite x > 0 (pow): x = 2^k m, m = c (1 + u)
// with c = j/16 nearest m from a table, log m = log c + 2 atanh(s), s = (m - c)/(m + c).
const double VKB_LOGC_HI[13] = double[](-0.3746934494414107LF, -0.2876820724517809LF, -0.20763936477824449LF, -0.13353139262452263LF, -0.064538521137571178LF, 0.0LF, 0.06062462181643484LF, 0.11778303565638346LF, 0.17185025692665923LF, 0.22314355131420976LF, 0.27193371548364176LF, 0.31845373111853459LF, 0.36290549368936847LF);
const double VKB_LOGC_LO[13] = double[](3.9243112288632396e-18LF, -2.607160616442564e-17LF, -1.2053243216686129e-17LF, 3.6644576636600847e-18LF, 6.470486661692933e-18LF, 0.0LF, 2.6424025938726934e-18LF, -1.1971685747593677e-18LF, -6.0224538210113705e-18LF, -9.091270597324799e-18LF, 7.8331963769744201e-19LF, 2.7114779367326236e-17LF, -2.1492361455310972e-17LF);

void vkb_log_dd(double x, out double hi, out double lo) {
    int k;
    double m = vkb_split_exponent(x, k);
    int j = int(roundEven(m * 16.0LF));
    double c = double(j) / 16.0LF;
    precise double f = m - c; // exact (Sterbenz)
    double d, dl;
    vkb_two_sum(m, c, d, dl);
    precise double s = f / d;
    double p, pe;
    vkb_two_prod(s, d, p, pe);
    precise double sl = (((f - p) - pe) - s * dl) / d;
    double z = s * s;
    // 2 atanh(s) = 2s + (2/3) s^3 + 2 s^5 (1/5 + z/7 + ...): |s| < 0.023, so the s^5 tail in one
    // double is exact to 2^-64 of 2s; the cube is carried in two parts (one rounding of it
    // would reach 2^-62 of log m, and y log x multiplies that by up to 709).
    double t5 = 2.0LF * s * z * z *
                (0.2LF + z * (0.14285714285714285LF + z * (0.11111111111111111LF +
                z * (0.090909090909090909LF + z * (0.076923076923076923LF +
                z * 0.066666666666666667LF)))));
    double z_hi, z_lo, c_hi;
    precise double c_lo;
    vkb_two_prod(s, s, z_hi, z_lo);
    vkb_two_prod(s, z_hi, c_hi, c_lo);
    c_lo = c_lo + s * z_lo;
    // (2/3) s^3; 3.7e-17 is 2/3 minus its double.
    double cube = 0.66666666666666663LF * c_hi;
    double cube_lo = 0.66666666666666663LF * c_lo + c_hi * 3.700743415417188e-17LF;
    double dk = double(k);
    double a = dk * VKB_LN2_HI;
    double s1, e1, s2, e2;
    vkb_two_sum(VKB_LOGC_HI[j - 11], 2.0LF * s, s1, e1);
    vkb_two_sum(a, s1, s2, e2);
    precise double tail = e2 + e1 + VKB_LOGC_LO[j - 11] + 2.0LF * sl + cube + (cube_lo + t5) +
                  dk * VKB_LN2_LO;
    precise double h = s2 + tail;
    precise double l = tail - (h - s2);
    hi = h;
    lo = l;
}

bool vkb_is_int(double y) {
    return floor(y) == y;
}

bool vkb_is_odd(double y) {
    return vkb_is_int(y) && abs(y) < 9007199254740992.0LF && mod(y, 2.0LF) == 1.0LF;
}

// C99 pow (as Rust's powf): a negative base with an integer exponent is defined.
double vkb_pow(double x, double y) {
    if (y == 0.0LF || x == 1.0LF) {
        return 1.0LF;
    }
    if (isnan(x) || isnan(y)) {
        return x + y;
    }
    double ax = abs(x);
    if (isinf(y)) {
        if (ax == 1.0LF) {
            return 1.0LF;
        }
        return (ax > 1.0LF) == (y > 0.0LF) ? VKB_INF : 0.0LF;
    }
    bool odd = vkb_is_odd(y);
    if (x == 0.0LF) {
        if (y > 0.0LF) {
            return odd ? x : 0.0LF;
        }
        return odd ? 1.0LF / x : VKB_INF;
    }
    if (isinf(x)) {
        double r = (y > 0.0LF) ? VKB_INF : 0.0LF;
        return (x < 0.0LF && odd) ? -r : r;
    }
    if (x < 0.0LF && !vkb_is_int(y)) {
        return vkb_nan();
    }
    double sgn = (x < 0.0LF && odd) ? -1.0LF : 1.0LF;
    if (ax == 1.0LF) {
        return sgn; // (-1)^y; y may be too large to split below
    }
    double l_hi, l_lo;
    vkb_log_dd(ax, l_hi, l_lo);
    double z = y * l_hi;
    if (z > 710.0LF) {
        return sgn * VKB_INF;
    }
    if (z < -746.0LF) {
        return sgn * 0.0LF;
    }
    double p, pe;
    vkb_two_prod(y, l_hi, p, pe);
    precise double pl = pe + y * l_lo;
    precise double zh = p + pl;
    precise double zl = pl - (zh - p);
    return sgn * vkb_exp_dd(zh, zl);
}

// fdlibm's kernels on [-pi/4, pi/4], x + y the reduced argument.
double vkb_ksin(double x, double y) {
    const double S1 = -1.66666666666666324348e-01LF;
    const double S2 = 8.33333333332248946124e-03LF;
    const double S3 = -1.98412698298579493134e-04LF;
    const double S4 = 2.75573137070700676789e-06LF;
    const double S5 = -2.50507602534068634195e-08LF;
    const double S6 = 1.58969099521155010221e-10LF;
    double z = x * x;
    double v = z * x;
    double r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    return x - ((z * (0.5LF * y - v * r) - y) - v * S1);
}

double vkb_kcos(double x, double y) {
    const double C1 = 4.16666666666666019037e-02LF;
    const double C2 = -1.38888888888741095749e-03LF;
    const double C3 = 2.48015872894767294178e-05LF;
    const double C4 = -2.75573143513906633035e-07LF;
    const double C5 = 2.08757232129817482790e-09LF;
    const double C6 = -1.13596475577881948265e-11LF;
    double z = x * x;
    double r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    double hz = 0.5LF * z;
    double w = 1.0LF - hz;
    return w + (((1.0LF - w) - hz) + (z * r - x * y));
}

// The bits of 2/pi, 32 per word, most significant first (Payne & Hanek's reduction).
const uint VKB_TWO_OVER_PI[42] = uint[](
    0xa2f9836eu, 0x4e441529u, 0xfc2757d1u, 0xf534ddc0u, 0xdb629599u, 0x3c439041u,
    0xfe5163abu, 0xdebbc561u, 0xb7246e3au, 0x424dd2e0u, 0x06492eeau, 0x09d1921cu,
    0xfe1deb1cu, 0xb129a73eu, 0xe88235f5u, 0x2ebb4484u, 0xe99c7026u, 0xb45f7e41u,
    0x3991d639u, 0x835339f4u, 0x9c845f8bu, 0xbdf9283bu, 0x1ff897ffu, 0xde05980fu,
    0xef2f118bu, 0x5a0a6d1fu, 0x6d367ecfu, 0x27cb09b7u, 0x4f463f66u, 0x9e5fea2du,
    0x7527bac7u, 0xebe5f17bu, 0x3d0739f7u, 0x8a5292eau, 0x6bfb5fb1u, 0x1f8d5d08u,
    0x56033046u, 0xfc7b6babu, 0xf0cfbc20u, 0x9af4361du, 0xa9e39161u, 0x5ee61b08u);

// The 32 bits of the 320-bit integer p starting at bit `off`.
uint vkb_bits(uint p[10], int off) {
    int q = off >> 5;
    int sh = off & 31;
    uint lo = q < 10 ? p[q] : 0u;
    uint hi = q + 1 < 10 ? p[q + 1] : 0u;
    return sh == 0 ? lo : (lo >> uint(sh)) | (hi << uint(32 - sh));
}

// x (finite, >= 2^19) = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4; returns n mod 4.
int vkb_rem_pio2_large(double x, out double y0, out double y1) {
    uvec2 w = unpackDouble2x32(x);
    int e = int((w.y >> 20) & 0x7ffu) - 1075; // x = M 2^e, M < 2^53
    uint m_lo = w.x;
    uint m_hi = (w.y & 0x000fffffu) | 0x00100000u;
    // Words below j0 contribute multiples of 4 (whole turns); 8 words from j0 leave an error
    // below 2^-170 on x 2/pi.
    int j0 = e >= 2 ? (e - 2) >> 5 : 0;
    int ep = e - 32 * j0; // the product's binary point sits at bit 256 - ep
    uint p[10];
    for (int i = 0; i < 10; ++i) {
        p[i] = 0u;
    }
    for (int i = 0; i < 8; ++i) {
        uint b = VKB_TWO_OVER_PI[j0 + 7 - i];
        for (int h = 0; h < 2; ++h) {
            uint mw = h == 0 ? m_lo : m_hi;
            uint ph, pl;
            umulExtended(mw, b, ph, pl);
            int at = i + h;
            uint c1, c2, c3;
            p[at] = uaddCarry(p[at], pl, c1);
            p[at + 1] = uaddCarry(p[at + 1], ph, c2);
            p[at + 1] = uaddCarry(p[at + 1], c1, c3);
            uint carry = c2 + c3;
            for (int t = at + 2; t < 10 && carry != 0u; ++t) {
                p[t] = uaddCarry(p[t], carry, carry);
            }
        }
    }
    int point = 256 - ep;
    int n = int(vkb_bits(p, point) & 3u);
    uint f0 = vkb_bits(p, point - 32);
    uint f1 = vkb_bits(p, point - 64);
    uint f2 = vkb_bits(p, point - 96);
    uint f3 = vkb_bits(p, point - 128);
    double sgn = 1.0LF;
    if ((f0 & 0x80000000u) != 0u) {
        // Fraction >= 1/2: the nearest quadrant is the next, and the remainder negative.
        n = (n + 1) & 3;
        sgn = -1.0LF;
        // 2^128 - F: the two's complement of the 128-bit fraction.
        uint c;
        f3 = uaddCarry(~f3, 1u, c);
        f2 = uaddCarry(~f2, c, c);
        f1 = uaddCarry(~f1, c, c);
        f0 = ~f0 + c;
    }
    double s1 = double(f0) * 2.3283064365386963e-10LF; // 2^-32
    double e1;
    vkb_two_sum(s1, double(f1) * 5.4210108624275222e-20LF, s1, e1);
    precise double lo = e1 + double(f2) * 1.2621774483536189e-29LF + double(f3) * 2.9387358770557188e-39LF;
    precise double fh = s1 + lo;
    precise double fl = lo - (fh - s1);
    // (fh + fl) pi/2 in two parts.
    double rh, re;
    vkb_two_prod(fh, VKB_PIO2_HI, rh, re);
    precise double rl = re + (fh * VKB_PIO2_LO + fl * VKB_PIO2_HI);
    precise double h = rh + rl;
    precise double l = rl - (h - rh);
    y0 = sgn * h;
    y1 = sgn * l;
    return n;
}

// x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4 (about), for finite x >= 0; returns n mod 4.
int vkb_rem_pio2(double x, out double y0, out double y1) {
    if (x <= VKB_PIO4_HI) {
        y0 = x;
        y1 = 0.0LF;
        return 0;
    }
    if (x >= 524288.0LF) {
        return vkb_rem_pio2_large(x, y0, y1);
    }
    // Cody & Waite with pi/2 in three 33-bit parts (fdlibm's medium case): n < 2^19, so each
    // n * part is exact.
    const double INVPIO2 = 6.36619772367581382433e-01LF;
    const double PIO2_1 = 1.57079632673412561417e+00LF;
    const double PIO2_1T = 6.07710050650619224932e-11LF;
    const double PIO2_2 = 6.07710050630396597660e-11LF;
    const double PIO2_2T = 2.02226624879595063154e-21LF;
    const double PIO2_3 = 2.02226624871116645580e-21LF;
    const double PIO2_3T = 8.47842766036889956997e-32LF;
    double fn = roundEven(x * INVPIO2);
    precise double r = x - fn * PIO2_1;
    precise double w = fn * PIO2_1T;
    precise double y = r - w;
    int ex = int((vkb_hi(x) >> 20) & 0x7ffu);
    if (ex - int((vkb_hi(y) >> 20) & 0x7ffu) > 16) {
        // Cancellation: the second part.
        precise double t = r;
        w = fn * PIO2_2;
        r = t - w;
        w = fn * PIO2_2T - ((t - r) - w);
        y = r - w;
        if (ex - int((vkb_hi(y) >> 20) & 0x7ffu) > 49) {
            t = r;
            w = fn * PIO2_3;
            r = t - w;
            w = fn * PIO2_3T - ((t - r) - w);
            y = r - w;
        }
    }
    precise double tail = (r - y) - w;
    y0 = y;
    y1 = tail;
    return int(fn) & 3;
}

double vkb_sin(double x) {
    if (isnan(x) || isinf(x)) {
        return vkb_nan();
    }
    if (abs(x) < 7.450580596923828e-09LF) {
        return x;
    }
    double y0, y1;
    int n = vkb_rem_pio2(abs(x), y0, y1);
    double s = (n & 1) == 0 ? vkb_ksin(y0, y1) : vkb_kcos(y0, y1);
    s = (n & 2) == 0 ? s : -s;
    return x < 0.0LF ? -s : s;
}

double vkb_cos(double x) {
    if (isnan(x) || isinf(x)) {
        return vkb_nan();
    }
    if (abs(x) < 7.450580596923828e-09LF) {
        return 1.0LF;
    }
    double y0, y1;
    int n = vkb_rem_pio2(abs(x), y0, y1);
    double c = (n & 1) == 0 ? vkb_kcos(y0, y1) : vkb_ksin(y0, y1);
    return (n == 1 || n == 2) ? -c : c;
}

double vkb_tan(double x) {
    if (isnan(x) || isinf(x)) {
        return vkb_nan();
    }
    if (abs(x) < 7.450580596923828e-09LF) {
        return x;
    }
    double y0, y1;
    int n = vkb_rem_pio2(abs(x), y0, y1);
    double s = vkb_ksin(y0, y1), c = vkb_kcos(y0, y1);
    double t = (n & 1) == 0 ? s / c : -c / s;
    return x < 0.0LF ? -t : t;
}

// fdlibm's asin/acos rational approximation R(t) = p/q.
double vkb_asin_r(double t) {
    const double pS0 = 1.66666666666666657415e-01LF;
    const double pS1 = -3.25565818622400915405e-01LF;
    const double pS2 = 2.01212532134862925881e-01LF;
    const double pS3 = -4.00555345006794114027e-02LF;
    const double pS4 = 7.91534994289814532176e-04LF;
    const double pS5 = 3.47933107596021167570e-05LF;
    const double qS1 = -2.40339491173441421878e+00LF;
    const double qS2 = 2.02094576023350569471e+00LF;
    const double qS3 = -6.88283971605453293030e-01LF;
    const double qS4 = 7.70381505559019352791e-02LF;
    double p = t * (pS0 + t * (pS1 + t * (pS2 + t * (pS3 + t * (pS4 + t * pS5)))));
    double q = 1.0LF + t * (qS1 + t * (qS2 + t * (qS3 + t * qS4)));
    return p / q;
}

// s with its low 32 bits cleared: s_hi^2 is exact.
double vkb_trunc32(double s) {
    return packDouble2x32(uvec2(0u, vkb_hi(s)));
}

double vkb_asin(double x) {
    double ax = abs(x);
    if (isnan(x) || ax > 1.0LF) {
        return vkb_nan();
    }
    if (ax == 1.0LF) {
        return x * VKB_PIO2_HI + x * VKB_PIO2_LO;
    }
    if (ax < 0.5LF) {
        if (ax < 1.4901161193847656e-08LF) {
            return x;
        }
        return x + x * vkb_asin_r(x * x);
    }
    double t = (1.0LF - ax) * 0.5LF;
    double r = vkb_asin_r(t);
    double s = sqrt(t);
    double v;
    if (ax >= 0.975LF) {
        v = VKB_PIO2_HI - (2.0LF * (s + s * r) - VKB_PIO2_LO);
    } else {
        double w = vkb_trunc32(s);
        double c = (t - w * w) / (s + w);
        double p = 2.0LF * s * r - (VKB_PIO2_LO - 2.0LF * c);
        double q = VKB_PIO4_HI - 2.0LF * w;
        v = VKB_PIO4_HI - (p - q);
    }
    return x < 0.0LF ? -v : v;
}

double vkb_acos(double x) {
    double ax = abs(x);
    if (isnan(x) || ax > 1.0LF) {
        return vkb_nan();
    }
    if (ax == 1.0LF) {
        return x > 0.0LF ? 0.0LF : 2.0LF * VKB_PIO2_HI + 2.0LF * VKB_PIO2_LO;
    }
    if (ax < 0.5LF) {
        if (ax <= 6.9388939039072284e-18LF) {
            return VKB_PIO2_HI + VKB_PIO2_LO;
        }
        return VKB_PIO2_HI - (x - (VKB_PIO2_LO - x * vkb_asin_r(x * x)));
    }
    if (x < 0.0LF) {
        double z = (1.0LF + x) * 0.5LF;
        double s = sqrt(z);
        double w = vkb_asin_r(z) * s - VKB_PIO2_LO;
        return 2.0LF * VKB_PIO2_HI - 2.0LF * (s + w);
    }
    double z = (1.0LF - x) * 0.5LF;
    double s = sqrt(z);
    double df = vkb_trunc32(s);
    double c = (z - df * df) / (s + df);
    double w = vkb_asin_r(z) * s + c;
    return 2.0LF * (df + w);
}

double vkb_atan(double x) {
    const double ATANHI[4] = double[](4.63647609000806093515e-01LF, 7.85398163397448278999e-01LF,
                                      9.82793723247329054082e-01LF, 1.57079632679489655800e+00LF);
    const double ATANLO[4] = double[](2.26987774529616870924e-17LF, 3.06161699786838301793e-17LF,
                                      1.39033110312309984516e-17LF, 6.12323399573676603587e-17LF);
    const double AT[11] = double[](3.33333333333329318027e-01LF, -1.99999999998764832476e-01LF,
                                   1.42857142725034663711e-01LF, -1.11111104054623557880e-01LF,
                                   9.09088713343650656196e-02LF, -7.69187620504482999495e-02LF,
                                   6.66107313738753120669e-02LF, -5.83357013379057348645e-02LF,
                                   4.97687799461593236017e-02LF, -3.65315727442169155270e-02LF,
                                   1.62858201153657823623e-02LF);
    if (isnan(x)) {
        return x;
    }
    double ax = abs(x);
    if (ax >= 7.378697629483821e+19LF) {
        double v = ATANHI[3] + ATANLO[3];
        return x < 0.0LF ? -v : v;
    }
    int id = -1;
    double t = x;
    if (ax < 0.4375LF) {
        if (ax < 7.450580596923828e-09LF) {
            return x;
        }
    } else if (ax < 1.1875LF) {
        if (ax < 0.6875LF) {
            id = 0;
            t = (2.0LF * ax - 1.0LF) / (2.0LF + ax);
        } else {
            id = 1;
            t = (ax - 1.0LF) / (ax + 1.0LF);
        }
    } else if (ax < 2.4375LF) {
        id = 2;
        t = (ax - 1.5LF) / (1.0LF + 1.5LF * ax);
    } else {
        id = 3;
        t = -1.0LF / ax;
    }
    double z = t * t;
    double w = z * z;
    double s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    double s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    if (id < 0) {
        return t - t * (s1 + s2);
    }
    double v = ATANHI[id] - ((t * (s1 + s2) - ATANLO[id]) - t);
    return x < 0.0LF ? -v : v;
}

// atan(y, x) as C's atan2 (fdlibm e_atan2).
double vkb_atan(double y, double x) {
    const double PI_LO = 1.2246467991473531772e-16LF;
    const double PI = 3.1415926535897931160e+00LF;
    if (isnan(x) || isnan(y)) {
        return x + y;
    }
    bool ysign = y < 0.0LF || (y == 0.0LF && (vkb_hi(y) & 0x80000000u) != 0u);
    bool xneg = x < 0.0LF || (x == 0.0LF && (vkb_hi(x) & 0x80000000u) != 0u);
    double r;
    if (y == 0.0LF) {
        r = xneg ? PI : 0.0LF;
    } else if (x == 0.0LF) {
        r = VKB_PIO2_HI;
    } else if (isinf(x)) {
        if (isinf(y)) {
            r = xneg ? 3.0LF * VKB_PIO4_HI : VKB_PIO4_HI;
        } else {
            r = xneg ? PI : 0.0LF;
        }
    } else if (isinf(y)) {
        r = VKB_PIO2_HI;
    } else {
        int k = int((vkb_hi(y) >> 20) & 0x7ffu) - int((vkb_hi(x) >> 20) & 0x7ffu);
        if (k > 60) {
            // |y| >> |x|: pi/2 whichever side x is on.
            r = VKB_PIO2_HI + 0.5LF * PI_LO;
        } else {
            double z = (xneg && k < -60) ? 0.0LF : vkb_atan(abs(y / x));
            r = xneg ? PI - (z - PI_LO) : z;
        }
    }
    return ysign ? -r : r;
}

double vkb_sinh(double x) {
    double ax = abs(x);
    if (isnan(x) || isinf(x)) {
        return x;
    }
    double r;
    if (ax < 1.0LF) {
        // The series to x^21/21!: below 2^-60 of the result on |x| < 1.
        double z = x * x;
        r = ax * (1.0LF + z * (1.0LF / 6.0LF + z * (1.0LF / 120.0LF + z * (1.0LF / 5040.0LF +
            z * (1.0LF / 362880.0LF + z * (1.0LF / 39916800.0LF + z * (1.0LF / 6227020800.0LF +
            z * (1.0LF / 1307674368000.0LF + z * (1.0LF / 355687428096000.0LF +
            z * (1.0LF / 121645100408832000.0LF + z / 51090942171709440000.0LF))))))))));
    } else if (ax < 709.0LF) {
        double e = vkb_exp(ax);
        r = 0.5LF * (e - 1.0LF / e);
    } else {
        double e = vkb_exp(0.5LF * ax);
        r = (0.5LF * e) * e;
    }
    return x < 0.0LF ? -r : r;
}

double vkb_cosh(double x) {
    double ax = abs(x);
    if (isnan(x)) {
        return x;
    }
    if (ax < 709.0LF) {
        double e = vkb_exp(ax);
        return 0.5LF * (e + 1.0LF / e);
    }
    double e = vkb_exp(0.5LF * ax);
    return (0.5LF * e) * e;
}

double vkb_tanh(double x) {
    if (isnan(x)) {
        return x;
    }
    double ax = abs(x);
    double r;
    if (ax > 22.0LF) {
        r = 1.0LF;
    } else if (ax < 1.0LF) {
        r = vkb_sinh(ax) / vkb_cosh(ax);
    } else {
        double e = vkb_exp(2.0LF * ax);
        r = 1.0LF - 2.0LF / (e + 1.0LF);
    }
    return x < 0.0LF ? -r : r;
}

// log(1 + x) by Kahan's correction of the rounded 1 + x (Goldberg 1991, thm. 4): a few ulp for every
// x > -1, given log within 1 ulp.
double vkb_log1p(double x) {
    if (isinf(x) && x > 0.0LF) {
        return x;
    }
    precise double u = 1.0LF + x;
    if (u == 1.0LF) {
        return x;
    }
    precise double d = u - 1.0LF;
    return vkb_log(u) * (x / d);
}

// exp(x) - 1 by Kahan's correction: (u - 1) x / log u, u = exp(x) rounded.
double vkb_expm1(double x) {
    precise double u = vkb_exp(x);
    if (u == 1.0LF) {
        return x;
    }
    precise double d = u - 1.0LF;
    if (d == -1.0LF) {
        return -1.0LF;
    }
    if (isinf(u)) {
        return u;
    }
    return d * (x / vkb_log(u));
}

// erfc(x): 1 - erf(x) by erf's Maclaurin series below |x| = 0.5 (1 - erf loses about 1 bit
// there), the Laplace continued fraction above (evaluated backwards, 1200 terms below x = 1 and
// 300 above: converged below 2^-60 from x = 0.5 on), with exp(-x²) from x² in two parts; 0 past
// 27.3 (underflow).
double vkb_erfc(double x) {
    const double TWO_OVER_SQRT_PI = 1.1283791670955126LF;
    if (isnan(x)) {
        return x;
    }
    double ax = abs(x);
    if (ax > 27.3LF) {
        return x > 0.0LF ? 0.0LF : 2.0LF;
    }
    if (ax < 0.5LF) {
        double z = x * x;
        double term = 1.0LF; // (-z)^n / n!
        double sum = 1.0LF;
        for (int n = 1; n < 40; ++n) {
            term *= -z / double(n);
            sum += term / double(2 * n + 1);
        }
        return 1.0LF - TWO_OVER_SQRT_PI * x * sum;
    }
    double t = ax;
    for (int k = ax < 1.0LF ? 1200 : 300; k >= 1; --k) {
        t = ax + 0.5LF * double(k) / t;
    }
    double h, l;
    vkb_two_prod(ax, ax, h, l);
    double r = vkb_exp_dd(-h, -l) / (1.7724538509055160LF * t);
    return x > 0.0LF ? r : 2.0LF - r;
}

double vkb_radians(double x) { return x * 1.7453292519943295e-02LF; }
double vkb_degrees(double x) { return x * 5.7295779513082323e+01LF; }
double vkb_inversesqrt(double x) { return 1.0LF / sqrt(x); }

// Component-wise overloads.
#define VKB_MAP1(F)                                                                          \
    dvec2 F(dvec2 v) { return dvec2(F(v.x), F(v.y)); }                                     \
    dvec3 F(dvec3 v) { return dvec3(F(v.x), F(v.y), F(v.z)); }                             \
    dvec4 F(dvec4 v) { return dvec4(F(v.x), F(v.y), F(v.z), F(v.w)); }
#define VKB_MAP2(F)                                                                          \
    dvec2 F(dvec2 a, dvec2 b) { return dvec2(F(a.x, b.x), F(a.y, b.y)); }                  \
    dvec3 F(dvec3 a, dvec3 b) { return dvec3(F(a.x, b.x), F(a.y, b.y), F(a.z, b.z)); }     \
    dvec4 F(dvec4 a, dvec4 b) {                                                            \
        return dvec4(F(a.x, b.x), F(a.y, b.y), F(a.z, b.z), F(a.w, b.w));                  \
    }
VKB_MAP1(vkb_exp)
VKB_MAP1(vkb_log)
VKB_MAP1(vkb_exp2)
VKB_MAP1(vkb_log2)
VKB_MAP1(vkb_sin)
VKB_MAP1(vkb_cos)
VKB_MAP1(vkb_tan)
VKB_MAP1(vkb_asin)
VKB_MAP1(vkb_acos)
VKB_MAP1(vkb_atan)
VKB_MAP1(vkb_sinh)
VKB_MAP1(vkb_cosh)
VKB_MAP1(vkb_tanh)
VKB_MAP1(vkb_radians)
VKB_MAP1(vkb_degrees)
VKB_MAP1(vkb_inversesqrt)
VKB_MAP2(vkb_pow)
VKB_MAP2(vkb_atan)

#endif
