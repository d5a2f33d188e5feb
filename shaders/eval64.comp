#version 450
// Double-precision grid evaluation for the cost report's precision axis. GLSL has no f64 exp, log,
// pow or atan, so this kernel carries only the terms built from +, −, ×, ÷ and sqrt: Lambert,
// Burley and Frostbite diffuse, GGX, Smith (separable/correlated) and Schlick visibility, Schlick
// Fresnel — the ue4 and frostbite presets. Same bindings as eval.comp; output is 3 doubles a point.
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;

struct Params {
    vec4 albedo; vec4 f0; vec4 specular; vec4 eta; vec4 k;
    float f90; float metallic; float ior; float exponent;
    float gamma; float oren_nayar_l2; float blinn_norm; float pad0;
};
struct Rough { float r; float alpha; float gauss_norm; float pad0; };

layout(std430, set = 0, binding = 0) readonly buffer ParamsBuf { Params params; };
layout(std430, set = 0, binding = 1) readonly buffer TablesBuf { float tables[]; };
layout(std430, set = 0, binding = 2) readonly buffer RoughBuf { Rough rough[]; };
layout(std430, set = 0, binding = 3) writeonly buffer OutBuf { double outv[]; };
layout(push_constant) uniform Push {
    uint dir_offset; uint dir_count; uint rough_offset; uint rough_count;
    uint n_ti; uint n_to; uint n_phi; uint row_invocations;
} pc;

const double INV_PI = 0.318309886183790671537767526745LF;

double pow5(double x) { double x2 = x * x; return x2 * x2 * x; }
double pow5c(double x) { return x * (5.0LF + x * (-10.0LF + x * (10.0LF + x * (-5.0LF + x)))); }
double schlick1(double f90, double u) { return pow5c(u) + f90 * pow5(1.0LF - u); }
double mu_lambda(double mu, double a) {
    double s2 = 1.0LF - mu * mu;
    return a * s2 / (2.0LF * (mu + sqrt(mu * mu + a * s2)));
}

void main() {
    uint local = gl_GlobalInvocationID.y * pc.row_invocations + gl_GlobalInvocationID.x;
    if (local >= pc.dir_count) {
        return;
    }
    uint d = pc.dir_offset + local;
    uint iphi = d % pc.n_phi;
    uint ito = (d / pc.n_phi) % pc.n_to;
    uint iti = d / (pc.n_phi * pc.n_to);
    uint o_to = 2u * pc.n_ti;
    uint o_phi = o_to + 2u * pc.n_to;
    double cti = double(tables[iti]), sti = double(tables[pc.n_ti + iti]);
    double cto = double(tables[o_to + ito]), sto = double(tables[o_to + pc.n_to + ito]);
    double cphi = double(tables[o_phi + iphi]);
    double ds = sti - sto;
    double t2 = ds * ds + 2.0LF * sti * sto * (1.0LF + cphi);
    double hz = cti + cto;
    double len2 = t2 + hz * hz;
    double len = sqrt(len2);
    double nh = len2 > 0.0LF ? hz / len : 0.0LF;
    double nxh2 = len2 > 0.0LF ? t2 / len2 : 1.0LF;
    double lh = 0.5LF * len;
    dvec3 albedo = dvec3(params.albedo.rgb);
    dvec3 f0 = dvec3(params.f0.rgb);
    double f90 = double(params.f90);
    double metallic = double(params.metallic);
    for (uint j = 0u; j < pc.rough_count; ++j) {
        Rough re = rough[pc.rough_offset + j];
        double r = double(re.r);
        double alpha = double(re.alpha);
        dvec3 f = dvec3(0.0LF);
        if (cti > 0.0LF && cto > 0.0LF) {
            double c = clamp(lh, 0.0LF, 1.0LF);
#if FRESNEL == F_SCHLICK
            dvec3 F = f0 * pow5c(c) + dvec3(f90 * pow5(1.0LF - c));
#else
            dvec3 F = dvec3(1.0LF);
#endif
            dvec3 fs = dvec3(0.0LF);
#if SPECULAR == SPECULAR_MICROFACET
            double a = alpha * alpha;
            double q = a / (a * nh * nh + nxh2);
            double D = INV_PI * q * q / a;
#if GEOM == G_SMITH_CORRELATED
            double V = 0.25LF / (cti * cto + cto * mu_lambda(cti, a) + cti * mu_lambda(cto, a));
#elif GEOM == G_SMITH_SEPARABLE
            double V = 0.25LF / ((cti + mu_lambda(cti, a)) * (cto + mu_lambda(cto, a)));
#elif GEOM == G_SCHLICK || GEOM == G_SCHLICK_UE4
#if GEOM == G_SCHLICK
            double k = 0.5LF * alpha;
#else
            double k = (r + 1.0LF) * (r + 1.0LF) / 8.0LF;
#endif
            double V = 0.25LF / ((cti * (1.0LF - k) + k) * (cto * (1.0LF - k) + k));
#else
            double V = 0.0LF;
#endif
            fs = D * V * F;
#endif
            double lobe = 0.0LF;
#if DIFFUSE == DIFFUSE_LAMBERT
            lobe = INV_PI;
#elif DIFFUSE == DIFFUSE_BURLEY
            double fd90 = 0.5LF + 2.0LF * r * lh * lh;
            lobe = INV_PI * schlick1(fd90, cti) * schlick1(fd90, cto);
#elif DIFFUSE == DIFFUSE_FROSTBITE
            double fd90 = 0.5LF * r + 2.0LF * r * lh * lh;
            lobe = INV_PI * schlick1(fd90, cti) * schlick1(fd90, cto) * (1.0LF + (1.0LF / 1.51LF - 1.0LF) * r);
#endif
            dvec3 fd = albedo * lobe;
#if WEIGHT == WEIGHT_UE4
            fd *= max(dvec3(1.0LF) - F, dvec3(0.0LF)) * (1.0LF - metallic);
#else
            fd *= 1.0LF - metallic;
#endif
            f = fd + fs;
        }
        uint o = (j * pc.dir_count + local) * 3u;
        outv[o] = f.r;
        outv[o + 1u] = f.g;
        outv[o + 2u] = f.b;
    }
}
