// What the measured reconstructions share: their table at binding 4 (user.comp's fifth buffer)
// and the warped domain's coordinate maps (Dupuy & Jakob 2018).
#include "../cell.glsl"

layout(std430, set = 0, binding = 4) readonly buffer MeasuredBuf { float md[]; };

const float MEASURED_PI = 3.14159265358979;

// √(2θ/π).
float measured_theta2u(float t) {
    return sqrt(t * (2.0 / MEASURED_PI));
}

// (φ + π)/2π.
float measured_phi2u(float p) {
    return (p + MEASURED_PI) * (0.5 / MEASURED_PI);
}

void vkb_set_sweep(REAL v) {
}

// atan(y, x) to a few ulp (Cephes' atanf polynomial on [0, tan π/8] after range reduction): the
// driver's atan may be 100 ulp off (llvmpipe: 2e-5 relative), which the square root of the warped
// domain and the VNDF's inversion amplify to 1e-3 in a peaked lobe. atan(0, 0) is 0, as C's.
// Twin: measured::atan2_f32.
float measured_atan2(float y, float x) {
    precise float ax = abs(x), ay = abs(y);
    precise float hi = max(ax, ay), lo = min(ax, ay);
    precise float t = hi > 0.0 ? lo / hi : 0.0;
    precise float base = 0.0;
    if (t > 0.414213562373095) {
        base = 0.25 * MEASURED_PI;
        t = (t - 1.0) / (t + 1.0);
    }
    precise float z = t * t;
    precise float r = ((((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z
                - 3.33329491539e-1) * z) * t + t + base;
    if (ay > ax) {
        r = 0.5 * MEASURED_PI - r;
    }
    if (x < 0.0) {
        r = MEASURED_PI - r;
    }
    return y < 0.0 ? -r : r;
}
