// Direction geometry from the per-axis tables. Local frame, z = normal:
// l = (sin θi, 0, cos θi), v = (sin θo cos φ, sin θo sin φ, cos θo).
// Half-vector quantities come from the unnormalised l+v, so 1-(n·h)² is |n×h|² (no cancellation near
// the specular peak) and no normalize() runs on a near-zero vector.
#ifndef BRDF_GEOMETRY_GLSL
#define BRDF_GEOMETRY_GLSL
#include "common.glsl"

struct Geom {
    float n_dot_l;
    float n_dot_v;
    float sin_l;
    float sin_v;
    float cos_phi;
    float n_dot_h;
    float n_cross_h2;     // 1 - (n·h)², computed as |n×h|²
    float l_dot_h;        // = v·h
    float one_minus_n_dot_h;
    float r_dot_v;        // reflect(l)·v = cos θi cos θo - sin θi sin θo cos φ
    float one_minus_r_dot_v; // 1 - reflect(l)·v, as |r - v|²/2
    float s_on;           // l·v - (n·l)(n·v) = sin θi sin θo cos φ (Oren-Nayar)
#if ANISO
    // The unit half vector's x, y in the pair's frame (l at azimuth 0), and sin φ: what the
    // anisotropic terms turn into the tangent frame.
    float h_x;
    float h_y;
    float sin_phi;
    float opc;            // 1 + cos φ
    float ds;             // sin θi − sin θo
    float ds_lo;          // what f32 dropped of ds, where the grid's tables carry it (else 0)
#endif
};

// The geometry from the cosines and sines and the well-conditioned differences the half vector
// needs: opc = 1 + cos φ, ds = sin θi − sin θo, dz = cos θi − cos θo (grid::RECORD_WORDS), each
// made where it keeps its digits (in f64 on the host, or from hi + lo tables).
Geom make_geom_wc(float cti, float sti, float cto, float sto, float cphi, float sphi, float opc,
                  float ds, float dz) {
    Geom g;
    g.n_dot_l = cti;
    g.n_dot_v = cto;
    g.sin_l = sti;
    g.sin_v = sto;
    g.cos_phi = cphi;
    // |(l+v)_xy|² = sin²θi + sin²θo + 2 sin θi sin θo cos φ, written as
    // (sin θi - sin θo)² + 2 sin θi sin θo (1 + cos φ): no cancellation at the mirror (cos φ → -1),
    // and bit-for-bit symmetric in (l, v), so reciprocity holds exactly in f32.
    float t2 = ds * ds + 2.0 * sti * sto * opc;
    float hz = cti + cto;
    float len2 = t2 + hz * hz;
    // l = -v (only possible with both on the horizon): no half vector; the BRDF is 0 there anyway.
    float len = sqrt(len2);
    float inv = len2 > 0.0 ? 1.0 / len : 0.0;
    g.n_dot_h = hz * inv;
    g.n_cross_h2 = len2 > 0.0 ? t2 / len2 : 1.0;
    g.l_dot_h = 0.5 * len;
    g.one_minus_n_dot_h = g.n_cross_h2 / (1.0 + g.n_dot_h);
    // |r - v|² with r = reflect(l) = |(l+v)_xy|² + (cos θi - cos θo)².
    g.one_minus_r_dot_v = 0.5 * (t2 + dz * dz);
    g.r_dot_v = cti * cto - sti * sto * cphi;
    g.s_on = sti * sto * cphi;
#if ANISO
    // sin θi + sin θo cos φ = (sin θi − sin θo) + sin θo (1 + cos φ): its digits survive the
    // mirror, where it cancels.
    g.h_x = (ds + sto * opc) * inv;
    g.h_y = sto * sphi * inv;
    g.sin_phi = sphi;
    g.opc = opc;
    g.ds = ds;
    g.ds_lo = 0.0;
#endif
    return g;
}

// The geometry from the cosines and sines alone, where no better-conditioned differences are at
// hand (a sampled direction, a quadrature node).
Geom make_geom(float cti, float sti, float cto, float sto, float cphi, float sphi) {
    return make_geom_wc(cti, sti, cto, sto, cphi, sphi, 1.0 + cphi, sti - sto, cti - cto);
}

#endif
