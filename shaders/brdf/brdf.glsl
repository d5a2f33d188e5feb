// The thin dispatch layer (Filament's distribution()/visibility()/fresnel()/diffuse()) and the
// composition of the seed's samples. Which term each role uses is a compile-time #define generated
// from the Rust enums (src/model), so a material's SPIR-V holds only the terms it uses.
#ifndef BRDF_BRDF_GLSL
#define BRDF_BRDF_GLSL
#include "common.glsl"
#include "geometry.glsl"
#include "ndf.glsl"
#include "visibility.glsl"
#include "fresnel.glsl"
#include "diffuse.glsl"
#include "phong.glsl"
#include "ward.glsl"
#include "multiscatter.glsl"
#if MS != MS_NONE
#include "lut.glsl"
#endif
#if OUTPUT == OUT_PDF
#include "sample.glsl"
#endif

// std430 block; Rust twin: model::GpuParams (layout checked by tests/layout.rs).
struct Params {
    vec4 albedo;
    vec4 f0;
    vec4 specular;
    vec4 eta;
    vec4 k;
    float f90;
    float metallic;
    float ior;
    float exponent; // < 0: mapped from alpha
    float gamma;
    float oren_nayar_l2;
    float blinn_norm;
    float sampler_id; // the sampler of OUTPUT == OUT_PDF (analysis::chi2::Sampler ids)
    vec4 aniso;       // A, the map (0 kulla, 1 burley, 2 openpbr), cos and sin of the tangent rotation
    vec4 alpha_xy;    // α_x, α_y, 1 when given directly
};

// One roughness value: perceptual r, alpha, and per-alpha constants precomputed on the host.
struct Rough {
    float r;
    float alpha;
    float gauss_norm;
    float pad0;
};

#if ANISO
// (α_x, α_y) of a roughness row: given directly, or from the row's α and the anisotropy A by the
// chosen map. A negative A swaps the two axes in every map (so −A is a 90° turn of the tangent).
// kulla: α(1 ± A) (Kulla & Conty 2017, Filament); burley: α / aspect, α · aspect with
// aspect = sqrt(1 − 0.9|A|), each at least 1e-3 (Burley 2012, Disney's BRDF); openpbr:
// α_t = α sqrt(2 / (1 + (1 − |A|)²)), α_b = (1 − |A|) α_t (OpenPBR Surface 1.0, specular
// anisotropy). Each is kept at least ALPHA_MIN (1e-12: D's normalisation 1/(α_x α_y) stays finite).
vec2 aniso_alphas(float alpha, Params p) {
    if (p.alpha_xy.z > 0.5) {
        return p.alpha_xy.xy;
    }
    float a = abs(p.aniso.x);
    vec2 xy;
    if (p.aniso.y < 0.5) {
        xy = vec2(alpha * (1.0 + a), alpha * (1.0 - a));
    } else if (p.aniso.y < 1.5) {
        float aspect = sqrt(1.0 - 0.9 * a);
        xy = max(vec2(alpha / aspect, alpha * aspect), vec2(1e-3));
    } else {
        float t = alpha * sqrt(2.0 / (1.0 + (1.0 - a) * (1.0 - a)));
        xy = vec2(t, (1.0 - a) * t);
    }
    xy = max(xy, vec2(1e-12));
    return p.aniso.x < 0.0 ? xy.yx : xy;
}

// The tangent frame of the current row: (cos, sin) of ψ = φ_i − tangent rotation (the azimuth
// of ω_i from the tangent), and the row's (α_x, α_y); set per row by aniso_row.
vec2 aniso_frame = vec2(1.0, 0.0);
vec2 aniso_a = vec2(1.0);

#ifndef VKB_F64_TERMS
// Error-free transformations in f32 for the turned half vector. `precise` keeps the compiler from
// reassociating or contracting them, and no fma is used: llvmpipe computes fma as a rounded
// multiply and a rounded add, which would not be exact.
// a·b = hi + lo exactly (Dekker 1971, Veltkamp's split by 2^12 + 1).
vec2 two_prod(float a, float b) {
    precise float p = a * b;
    precise float ta = 4097.0 * a;
    precise float ah = ta - (ta - a);
    precise float al = a - ah;
    precise float tb = 4097.0 * b;
    precise float bh = tb - (tb - b);
    precise float bl = b - bh;
    precise float e = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    return vec2(p, e);
}

// a + b = hi + lo exactly (Knuth's TwoSum).
vec2 two_sum(float a, float b) {
    precise float s = a + b;
    precise float bb = s - a;
    precise float e = (a - (s - bb)) + (b - bb);
    return vec2(s, e);
}

// x·y + z·w as hi + lo with an error of order 2^-48 |x·y| + |z·w|.
vec2 two_dot(float x, float y, float z, float w) {
    vec2 p = two_prod(x, y), q = two_prod(z, w);
    vec2 t = two_sum(p.x, q.x);
    precise float lo = t.y + (p.y + q.y);
    return vec2(t.x, lo);
}

// What the f32 frame dropped (aniso_frame + aniso_frame_lo is the frame to ~2^-48).
vec2 aniso_frame_lo = vec2(0.0);
#endif

// Sets the row's tangent frame from φ_i's (cos, sin) + what their f32 dropped (c_lo, s_lo; a grid's
// φ_i table carries it) and its α.
void aniso_row_lo(float cos_phi_i, float sin_phi_i, float c_lo, float s_lo, float alpha, Params p) {
    float cr = p.aniso.z, sr = p.aniso.w;
#ifdef VKB_F64_TERMS
    float c = cos_phi_i + c_lo, s = sin_phi_i + s_lo;
    aniso_frame = vec2(c * cr + s * sr, s * cr - c * sr);
#else
    vec2 c = two_dot(cos_phi_i, cr, sin_phi_i, sr), s = two_dot(sin_phi_i, cr, -cos_phi_i, sr);
    aniso_frame = vec2(c.x, s.x);
    precise float cl = c.y + (c_lo * cr + s_lo * sr);
    precise float sl = s.y + (s_lo * cr - c_lo * sr);
    aniso_frame_lo = vec2(cl, sl);
#endif
    aniso_a = aniso_alphas(alpha, p);
}

// Sets the row's tangent frame from φ_i's (cos, sin) and its α.
void aniso_row(float cos_phi_i, float sin_phi_i, float alpha, Params p) {
    aniso_row_lo(cos_phi_i, sin_phi_i, 0.0, 0.0, alpha, p);
}

// The half vector in the tangent frame: the pair-frame (h_x, h_y) turned by the row's frame.
// The turn cancels where the half vector lies near the tangent plane of one axis; with that
// axis narrow (α_x = 1e-4, α_y = 1) D's sensitivity 4u/(α S) multiplies f32's rounding there up
// to 1e-4. Where the estimated relative error of D passes 3.8e-6 (2^-18), the tangent components
// are recomputed from the f32 inputs in double-f32 (error-free products and sums), so the result
// is the f32 rounding of the exact value; elsewhere the plain turn stays within that bound.
vec2 aniso_half(Geom g) {
    float c = aniso_frame.x, s = aniso_frame.y;
    vec2 ht = vec2(c * g.h_x - s * g.h_y, s * g.h_x + c * g.h_y);
#ifndef VKB_F64_TERMS
    float ax = aniso_a.x, ay = aniso_a.y;
    float u = ht.x / ax, w = ht.y / ay;
    float sum = u * u + w * w + g.n_dot_h * g.n_dot_h;
    // The f32 error of each component: a few ulp of the magnitudes its sums cancel, |A| before
    // A = (sin θi − sin θo) + sin θo (1 + cos φ) cancels and |B|; D's relative error is
    // 4 (|u|/α_x + |w|/α_y) e / S.
    float inv_len = g.l_dot_h > 0.0 ? 0.5 / g.l_dot_h : 0.0;
    float a_mag = (abs(g.ds) + g.sin_v * g.opc) * inv_len;
    float e = 1.2e-7 * ((abs(c) + abs(s)) * (a_mag + abs(g.h_y)));
    // The 1e-30 floors keep the estimate finite for a half vector on the horizon (n·h = 0,
    // where D is 0 and the estimate only decides a branch).
#if NDF == NDF_BECKMANN || SPECULAR != SPECULAR_MICROFACET
    // Beckmann: ln D = −(u² + w²)/cos²θh + …, so ∂ ln D/∂h_x = −2u/(α_x cos²θh); Ward's lobe has
    // the same exponent, and Ashikhmin-Shirley's −½ (n_u h_x² + n_v h_y²) log1p_over_x(−|n×h|²)
    // with n = 2/α² − 2 the same to first order.
    float est = 2.0 * (abs(u) / ax + abs(w) / ay) * e / max(g.n_dot_h * g.n_dot_h, 1e-30);
#else
    float est = 4.0 * (abs(u) / ax + abs(w) / ay) * e / max(sum, 1e-30);
#endif
#ifdef VKB_COUNT_COMMON_PATH
    ht.x += 0.0 * est; // the cost counter's build: the estimate, without the rare branch
#else
    if (est > 3.8e-6 && inv_len > 0.0) {
        float sto = g.sin_v;
        vec2 pa = two_prod(sto, g.opc);
        vec2 a = two_sum(g.ds, pa.x);
        precise float a_lo = a.y + (pa.y + g.ds_lo);
        vec2 b = two_prod(sto, g.sin_phi);
        vec2 cl = aniso_frame_lo;
        // x = c·A − s·B, y = s·A + c·B, with A = (sin θi − sin θo) + sin θo (1 + cos φ),
        // B = sin θo sin φ.
        vec2 tx = two_dot(c, a.x, -s, b.x);
        vec2 ty = two_dot(s, a.x, c, b.x);
        precise float x_lo = tx.y + ((c * a_lo - s * b.y) + (cl.x * a.x - cl.y * b.x));
        precise float y_lo = ty.y + ((s * a_lo + c * b.y) + (cl.y * a.x + cl.x * b.x));
        ht = vec2(tx.x + x_lo, ty.x + y_lo) * inv_len;
    }
#endif
#endif
    return ht;
}
#endif

float distribution(Geom g, Rough re, Params p) {
#if ANISO
    vec2 ht = aniso_half(g);
#if NDF == NDF_BECKMANN
    return d_beckmann_aniso(ht.x, ht.y, g.n_dot_h, aniso_a.x, aniso_a.y);
#else
    return d_ggx_aniso(ht.x, ht.y, g.n_dot_h, aniso_a.x, aniso_a.y);
#endif
#elif NDF == NDF_GAUSSIAN
    return d_gaussian(g.n_dot_h, g.n_cross_h2, re.alpha, re.gauss_norm);
#elif NDF == NDF_BECKMANN
    return d_beckmann(g.n_dot_h, g.n_cross_h2, re.alpha);
#elif NDF == NDF_BERRY
    return d_berry(g.n_dot_h, g.n_cross_h2, re.alpha);
#elif NDF == NDF_GGX
    return d_ggx(g.n_dot_h, g.n_cross_h2, re.alpha);
#elif NDF == NDF_GTR
    return d_gtr(g.n_dot_h, g.n_cross_h2, re.alpha, p.gamma);
#else
    return 0.0;
#endif
}

// μΛ(μ) of the distribution in use: Beckmann's for Beckmann (exact) and Gaussian (approximation),
// GGX's for GGX (exact) and Berry/GTR (approximation: GTR's own Λ has no closed form here).
float mu_lambda(float mu, float alpha) {
#if NDF == NDF_BECKMANN || NDF == NDF_GAUSSIAN
    return mu_lambda_beckmann(mu, alpha);
#else
    return mu_lambda_ggx(mu, alpha);
#endif
}

float visibility(Geom g, Rough re) {
#if ANISO
    // Each direction's Λ at its projected roughness: ω_i at azimuth ψ, ω_o at ψ + φ.
    float c = aniso_frame.x, s = aniso_frame.y;
    float cv = c * g.cos_phi - s * g.sin_phi, sv = s * g.cos_phi + c * g.sin_phi;
#if NDF == NDF_BECKMANN
    float ml = mu_lambda_beckmann(g.n_dot_l, alpha_projected(c, s, aniso_a.x, aniso_a.y));
    float mv = mu_lambda_beckmann(g.n_dot_v, alpha_projected(cv, sv, aniso_a.x, aniso_a.y));
#else
    float ml = mu_lambda_ggx(g.n_dot_l, alpha_projected(c, s, aniso_a.x, aniso_a.y));
    float mv = mu_lambda_ggx(g.n_dot_v, alpha_projected(cv, sv, aniso_a.x, aniso_a.y));
#endif
#if GEOM == G_SMITH_SEPARABLE
    return v_smith_separable(g.n_dot_l, g.n_dot_v, ml, mv);
#else
    return v_smith_correlated(g.n_dot_l, g.n_dot_v, ml, mv);
#endif
#elif GEOM == G_COOK_TORRANCE
    return v_cook_torrance(g.n_dot_l, g.n_dot_v, g.n_dot_h, g.l_dot_h);
#elif GEOM == G_SMITH_SEPARABLE
    return v_smith_separable(g.n_dot_l, g.n_dot_v, mu_lambda(g.n_dot_l, re.alpha), mu_lambda(g.n_dot_v, re.alpha));
#elif GEOM == G_SCHLICK
    return v_schlick(g.n_dot_l, g.n_dot_v, 0.5 * re.alpha);
#elif GEOM == G_SCHLICK_UE4
    return v_schlick(g.n_dot_l, g.n_dot_v, sq(re.r + 1.0) / 8.0);
#elif GEOM == G_SMITH_CORRELATED
    return v_smith_correlated(g.n_dot_l, g.n_dot_v, mu_lambda(g.n_dot_l, re.alpha), mu_lambda(g.n_dot_v, re.alpha));
#elif GEOM == G_SMITH_CORRELATED_FAST
    return v_smith_ggx_correlated_fast(g.n_dot_l, g.n_dot_v, re.alpha);
#else
    return 0.0;
#endif
}

vec3 fresnel(Geom g, Params p) {
#if FRESNEL == F_SCHLICK
    return f_schlick(p.f0.rgb, p.f90, g.l_dot_h);
#elif FRESNEL == F_DIELECTRIC
    return vec3(f_dielectric(g.l_dot_h, p.ior));
#elif FRESNEL == F_CONDUCTOR
    return f_conductor(g.l_dot_h, p.eta.rgb, p.k.rgb);
#else
    return vec3(1.0);
#endif
}

// 1 - F for the kD weight, given F = fresnel(g, p); max: rounding can put an exact F a hair above 1.
vec3 one_minus_fresnel(Geom g, Params p, vec3 f) {
#if FRESNEL == F_SCHLICK
    return one_minus_f_schlick(p.f0.rgb, p.f90, g.l_dot_h);
#else
    return max(vec3(1.0) - f, vec3(0.0));
#endif
}

// The diffuse lobe without albedo (the L1 part for Oren-Nayar).
float diffuse_lobe(Geom g, Rough re) {
#if DIFFUSE == DIFFUSE_LAMBERT
    return fd_lambert();
#elif DIFFUSE == DIFFUSE_OREN_NAYAR
    return fd_oren_nayar(g.n_dot_l, g.sin_l, g.n_dot_v, g.sin_v, g.cos_phi, re.r);
#elif DIFFUSE == DIFFUSE_OREN_NAYAR_FAST
    return fd_oren_nayar_fast(g.s_on, g.n_dot_l, g.n_dot_v, re.r);
#elif DIFFUSE == DIFFUSE_BURLEY
    return fd_burley(g.n_dot_l, g.n_dot_v, g.l_dot_h, re.r);
#elif DIFFUSE == DIFFUSE_FROSTBITE
    return fd_frostbite(g.n_dot_l, g.n_dot_v, g.l_dot_h, re.r);
#elif DIFFUSE == DIFFUSE_ASHIKHMIN_SHIRLEY
    return fd_ashikhmin_shirley(g.n_dot_l, g.n_dot_v);
#else
    return 0.0;
#endif
}

// The diffuse lobe of a roughness-free variant (Lambert, or none).
float diffuse_lobe_free() {
#if DIFFUSE == DIFFUSE_LAMBERT
    return fd_lambert();
#else
    return 0.0;
#endif
}

// The diffuse radiance factor with albedo: ρ f1 (+ ρ² f2 for Oren-Nayar with L2 on).
vec3 diffuse(Geom g, Rough re, Params p, float lobe) {
    vec3 rho = p.albedo.rgb;
    vec3 d = rho * lobe;
#if DIFFUSE == DIFFUSE_ASHIKHMIN_SHIRLEY
    d *= vec3(1.0) - p.specular.rgb; // the energy the coupled specular R_s takes
#endif
#if DIFFUSE == DIFFUSE_OREN_NAYAR
    if (p.oren_nayar_l2 > 0.5) {
        d += rho * rho * fd_oren_nayar_l2(g.n_dot_l, g.sin_l, g.n_dot_v, g.sin_v, g.cos_phi, re.r);
    }
#endif
    return d;
}

float phong_exponent(Rough re, Params p) {
#if SPECULAR == SPECULAR_PHONG || SPECULAR == SPECULAR_PHONG_NORMALIZED
    return p.exponent >= 0.0 ? p.exponent : phong_exponent_from_alpha(re.alpha);
#else
    return p.exponent >= 0.0 ? p.exponent : blinn_exponent_from_alpha(re.alpha);
#endif
}

// Ward's lobe: t2 = (h_x/α_x)² + (h_y/α_y)² from the row's turned half vector and (α_x, α_y) when
// anisotropic, |n×h|²/α² otherwise.
float ward_lobe(Geom g, Rough re) {
#if ANISO
    vec2 ht = aniso_half(g);
    vec2 a = aniso_a;
    float t2 = sq(ht.x / a.x) + sq(ht.y / a.y);
#else
    vec2 a = vec2(re.alpha);
    float t2 = g.n_cross_h2 / sq(re.alpha);
#endif
#if SPECULAR == SPECULAR_WARD_BOUNDED
    return fs_ward_bounded(g.n_dot_h, g.l_dot_h, t2, a.x, a.y);
#else
    return fs_ward(g.n_dot_l, g.n_dot_v, g.n_dot_h, t2, a.x, a.y);
#endif
}

// Ashikhmin-Shirley's lobe without F: exponents n = 2/α² − 2 of the row's (α_x, α_y) when
// anisotropic (Walter et al. 2007 §5.2's match to Beckmann), phong_exponent otherwise.
float ashikhmin_shirley_lobe(Geom g, Rough re, Params p) {
#if ANISO
    vec2 ht = aniso_half(g);
    float nu = blinn_exponent_from_alpha(aniso_a.x), nv = blinn_exponent_from_alpha(aniso_a.y);
    float e_num = nu * ht.x * ht.x + nv * ht.y * ht.y;
#else
    float nu = phong_exponent(re, p), nv = nu;
    float e_num = nu * g.n_cross_h2;
#endif
    return fs_ashikhmin_shirley(g.n_dot_l, g.n_dot_v, g.n_dot_h, g.l_dot_h, g.n_cross_h2, e_num, nu, nv);
}

vec3 specular(Geom g, Rough re, Params p, vec3 f) {
#if SPECULAR == SPECULAR_MICROFACET
    vec3 fss = distribution(g, re, p) * visibility(g, re) * f;
#if MS == MS_KULLA_CONTY
    fss += f_ms_kulla_conty(lut_c(g.n_dot_v, re.alpha), lut_c(g.n_dot_l, re.alpha), lut_c_avg(re.alpha),
                            lut_f_avg.rgb);
#elif MS == MS_TURQUIN
    fss *= ms_turquin_factor(lut_c(g.n_dot_v, re.alpha), lut_f0.rgb);
#endif
    return fss;
#elif SPECULAR == SPECULAR_PHONG
    return p.specular.rgb * fs_phong(g.r_dot_v, g.one_minus_r_dot_v, phong_exponent(re, p));
#elif SPECULAR == SPECULAR_PHONG_NORMALIZED
    return p.specular.rgb * fs_phong_normalized(g.r_dot_v, g.one_minus_r_dot_v, phong_exponent(re, p));
#elif SPECULAR == SPECULAR_BLINN_PHONG
    return p.specular.rgb * fs_blinn_phong(g.n_dot_h, g.one_minus_n_dot_h, phong_exponent(re, p));
#elif SPECULAR == SPECULAR_BLINN_PHONG_NORMALIZED
    return p.specular.rgb * fs_blinn_phong_normalized(g.n_dot_h, g.one_minus_n_dot_h, phong_exponent(re, p), p.blinn_norm);
#elif SPECULAR == SPECULAR_WARD || SPECULAR == SPECULAR_WARD_BOUNDED
    return p.specular.rgb * ward_lobe(g, re);
#elif SPECULAR == SPECULAR_ASHIKHMIN_SHIRLEY
    return f_schlick(p.specular.rgb, 1.0, g.l_dot_h) * ashikhmin_shirley_lobe(g, re, p);
#else
    return vec3(0.0);
#endif
}

// The diffuse lobe does not depend on roughness: the whole diffuse term is per direction pair.
#define DIFFUSE_ROUGHNESS_FREE (DIFFUSE == DIFFUSE_LAMBERT || DIFFUSE == DIFFUSE_NONE)

// The roughness-free part of f_r for one direction pair, computed once before a loop over roughness
// values (llvmpipe does not hoist loop-invariant code): the Fresnel factor and the diffuse weight,
// which for a roughness-free lobe already includes the lobe and the albedo.
struct DirTerms {
    vec3 f;
    vec3 kd;
};

DirTerms dir_terms(Geom g, Params p) {
    DirTerms t;
    t.f = fresnel(g, p);
#if WEIGHT == WEIGHT_UE4
    // Seed sample d (Karis 2013 as in LearnOpenGL): kD = (1 - F)(1 - metallic).
    t.kd = one_minus_fresnel(g, p, t.f) * (1.0 - p.metallic);
#elif WEIGHT == WEIGHT_ONE_MINUS_FD
    t.kd = vec3(1.0); // sample b weights the specular instead (eval_brdf_dir)
#else
    // Metallic workflow: diffuse colour = albedo (1 - metallic).
    t.kd = vec3(1.0 - p.metallic);
#endif
#if DIFFUSE_ROUGHNESS_FREE
    t.kd = p.albedo.rgb * diffuse_lobe_free() * t.kd;
#endif
    return t;
}

// f_r(l, v) for one roughness above both horizons, given the direction pair's roughness-free terms
// t = dir_terms(g, p).
#if OUTPUT == OUT_PDF
// The density of ω_o = v given ω_i = l under the sampler p.sampler (the χ² harness's samplers,
// sample.glsl): the given direction is the grid's θi.
float pdf_sampler(Geom g, Rough re, Params p) {
    uint which = uint(p.sampler_id + 0.5);
    if (which == 0u) {
        return pdf_cosine(g.n_dot_v);
    } else if (which == 1u) {
        return pdf_ggx_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, re.alpha);
    } else if (which == 2u) {
        return pdf_ggx_vndf(g.n_dot_l, g.n_dot_h, g.n_cross_h2, re.alpha);
    } else if (which == 3u) {
        return pdf_beckmann_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, re.alpha);
    } else if (which == 4u) {
        return pdf_ggx_bounded(g.n_dot_l, g.sin_l, g.n_dot_h, g.n_cross_h2, re.alpha, 1.0);
    } else if (which == 5u) {
        float k = bounded_vndf_k(g.n_dot_l, g.sin_l, re.alpha);
        return pdf_ggx_bounded(g.n_dot_l, g.sin_l, g.n_dot_h, g.n_cross_h2, re.alpha, k);
    } else if (which == 9u) {
        return pdf_phong(g.n_dot_v, g.r_dot_v, g.one_minus_r_dot_v, phong_exponent_from_alpha(re.alpha));
    } else if (which == 10u) {
        return pdf_blinn_phong(g.n_dot_v, g.n_dot_h, g.one_minus_n_dot_h, g.l_dot_h, blinn_exponent_from_alpha(re.alpha));
    } else if (which == 11u) {
        return pdf_berry_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, re.alpha);
    } else if (which == 12u) {
        return pdf_gtr_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, re.alpha, p.gamma);
    } else if (which == 14u) {
        return pdf_gaussian_ndf(g.n_dot_v, g.n_dot_h, g.n_cross_h2, g.l_dot_h, re.alpha);
    } else if (which == 7u || which == 8u) {
        // The anisotropic samplers in the lobe's tangent frame: h turned into it, and ω_i = l at
        // azimuth ψ from the tangent. Without anisotropy compiled in they are the isotropic ones
        // at α_x = α_y = α (any azimuth).
#if ANISO
        vec3 h = vec3(aniso_half(g), g.n_dot_h);
        vec3 v = vec3(aniso_frame * g.sin_l, g.n_dot_l);
        vec2 a = aniso_a;
#else
        vec3 h = vec3(sqrt(g.n_cross_h2), 0.0, g.n_dot_h);
        vec3 v = vec3(g.sin_l, 0.0, g.n_dot_l);
        vec2 a = vec2(re.alpha);
#endif
        return which == 7u ? pdf_ggx_vndf_aniso(v, h, a)
                           : pdf_beckmann_ndf_aniso(g.n_dot_v, h, g.l_dot_h, a);
    }
    return pdf_beckmann_vndf(g.n_dot_l, g.n_dot_h, g.n_cross_h2, re.alpha);
}
#endif

vec3 eval_brdf_lit(Geom g, DirTerms t, Rough re, Params p) {
#if OUTPUT == OUT_PDF
    return vec3(pdf_sampler(g, re, p));
#elif OUTPUT == OUT_D
    return vec3(distribution(g, re, p));
#elif OUTPUT == OUT_G
    return vec3(visibility(g, re) * 4.0 * g.n_dot_l * g.n_dot_v);
#elif OUTPUT == OUT_F
    return t.f;
#elif OUTPUT == OUT_DIFFUSE
    return diffuse(g, re, p, diffuse_lobe(g, re));
#elif OUTPUT == OUT_SPECULAR
    return specular(g, re, p, t.f);
#endif
    vec3 fs = specular(g, re, p, t.f);
#if DIFFUSE_ROUGHNESS_FREE
    vec3 fd = t.kd;
#else
    vec3 fd = diffuse(g, re, p, diffuse_lobe(g, re)) * t.kd;
#endif
#if WEIGHT == WEIGHT_ONE_MINUS_FD
    // Seed sample b: the specular is weighted by 1 - Fd, Fd = the sample's orenNayarDiffuse value
    // (cosine included, no 1/π; only with diffuse=oren-nayar-fast). max: Fd exceeds 1 for rough
    // surfaces, which would make f_r < 0.
    fs *= max(oren_nayar_fast_one_minus_fd(g.s_on, g.n_dot_l, g.n_dot_v, re.r), 0.0);
#endif
    return fd + fs;
}

// eval_brdf_lit, 0 when either direction is at or below the horizon (pbrt's guard order: the
// cosine-weighted integrand is 0 there, and every term is finite above it).
vec3 eval_brdf_dir(Geom g, DirTerms t, Rough re, Params p) {
    // A select, not a branch: on SIMD devices (llvmpipe) a branch per evaluation costs mask
    // bookkeeping, and every term is finite (or discarded) below the horizon too.
    // (min(): `&&` short-circuits into a branch too.)
    vec3 f = eval_brdf_lit(g, t, re, p);
    return min(g.n_dot_l, g.n_dot_v) > 0.0 ? f : vec3(0.0);
}

// f_r(l, v) for one roughness.
vec3 eval_brdf(Geom g, Rough re, Params p) {
    return eval_brdf_dir(g, dir_terms(g, p), re, p);
}

#endif
