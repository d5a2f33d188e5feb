// MERL measured BRDFs (Matusik et al. 2003, "A Data-Driven Reflectance Model"): the table over
// (θh, θd, φd) bins, θh on the square-root axis, φd over [0, π) by reciprocity, looked up at the
// nearest bin as MERL's reference reader (BRDFRead.cpp) does, or trilinear in the bin coordinates
// with MERL_TRILINEAR. Unmeasured bins (negative) read as 0. Twin: src/measured/merl.rs.
#include "common.glsl"

const uint MERL_TH = 90u, MERL_TD = 90u, MERL_PD = 180u;

void vkb_load_params() {
}

float merl_at(uint c, uint i, uint j, uint k) {
    // RGB of a bin side by side (measured::merl::MerlTable::data).
    return max(md[(k + j * MERL_PD + i * MERL_PD * MERL_TD) * 3u + c], 0.0);
}

VEC3 BRDF(VEC3 Lr, VEC3 Vr, VEC3 N, VEC3 X, VEC3 Y) {
    precise vec3 wi = vec3(Lr), wo = vec3(Vr);
    if (wi.z <= 0.0 || wo.z <= 0.0) {
        return VEC3(0.0);
    }
    // Rusinkiewicz coordinates: ω_i turned by −φh about z, then by −θh about y; `precise`, so
    // no contraction into fma moves a pair on a bin edge away from its twin's bin.
    precise vec3 h = wi + wo;
    h /= sqrt(h.x * h.x + h.y * h.y + h.z * h.z);
    precise float sh = sqrt(h.x * h.x + h.y * h.y);
    precise float th = measured_atan2(sh, h.z);
    precise float cp = sh > 0.0 ? h.x / sh : 1.0, sp = sh > 0.0 ? h.y / sh : 0.0;
    precise float x1 = wi.x * cp + wi.y * sp;
    precise float y1 = -wi.x * sp + wi.y * cp;
    precise float dx = x1 * h.z - wi.z * sh;
    precise float dz = x1 * sh + wi.z * h.z;
    precise float sd = sqrt(dx * dx + y1 * y1);
    precise float td = measured_atan2(sd, dz);
    precise float pd = sd > 0.0 ? measured_atan2(y1, dx) : 0.0;
    const float half_pi = 1.57079632679490;
    precise float p = pd < 0.0 ? pd + MEASURED_PI : pd;
    precise vec3 b = vec3(sqrt(max(th, 0.0) / half_pi * float(MERL_TH * MERL_TH)),
                  max(td, 0.0) / half_pi * float(MERL_TD), max(p, 0.0) / MEASURED_PI * float(MERL_PD));
    vec3 f;
#ifdef MERL_TRILINEAR
    // A bin's value sits at its lower edge; θh, θd clamp to the last bin, φd wraps at π.
    vec2 c = clamp(b.xy, vec2(0.0), vec2(float(MERL_TH - 1u), float(MERL_TD - 1u)));
    uint i0 = floor_index(c.x, MERL_TH - 1u), j0 = floor_index(c.y, MERL_TD - 1u);
    float fi = c.x - float(i0), fj = c.y - float(j0);
    float kf = clamp(b.z, 0.0, float(MERL_PD));
    uint k0 = floor_index(kf, MERL_PD), k1 = (k0 + 1u) % MERL_PD;
    float fk = kf - float(k0);
    for (uint ch = 0u; ch < 3u; ++ch) {
        float e00 = mix(merl_at(ch, i0, j0, k0), merl_at(ch, i0, j0, k1), fk);
        float e01 = mix(merl_at(ch, i0, j0 + 1u, k0), merl_at(ch, i0, j0 + 1u, k1), fk);
        float e10 = mix(merl_at(ch, i0 + 1u, j0, k0), merl_at(ch, i0 + 1u, j0, k1), fk);
        float e11 = mix(merl_at(ch, i0 + 1u, j0 + 1u, k0), merl_at(ch, i0 + 1u, j0 + 1u, k1), fk);
        f[ch] = mix(mix(e00, e01, fj), mix(e10, e11, fj), fi);
    }
#else
    uint i = floor_index(b.x, MERL_TH), j = floor_index(b.y, MERL_TD), k = floor_index(b.z, MERL_PD);
    for (uint ch = 0u; ch < 3u; ++ch) {
        f[ch] = merl_at(ch, i, j, k);
    }
#endif
    return VEC3(f);
}
