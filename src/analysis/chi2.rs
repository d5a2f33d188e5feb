//! Pearson's χ² goodness-of-fit of a sampler's samples against its density, the test Mitsuba 3
//! (`python/chi2.py`) and pbrt-v4 (`bsdfs_test.cpp`) run on their own samplers: samples drawn on the
//! device and histogrammed over the sphere in (cos θ, φ) cells, the expected counts integrated from
//! the f64 twin of the density, cells of fewer than 5 expected samples pooled, and the p-value
//! compared with a significance Šidák-corrected over every test of a run. Hard failures, each
//! named: NaN samples, samples where the density is 0, and a density that integrates above 1.1.

use rayon::prelude::*;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::cpu::sample as twin;
use crate::engine::{Evaluator, Material, groups_for};
use crate::error::{Error, Result};
use crate::grid::RoughValue;
use crate::kernels::{CHI2, Chi2Push};
use crate::shader::Preamble;
use crate::vk::BufferUse;

/// A sampler the χ² harness tests (its GLSL in `shaders/brdf/sample.glsl`, its twin in
/// `cpu::sample`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sampler {
    // The values are chi2.comp's sampler ids.
    /// Cosine-weighted hemisphere (Malley's method).
    Cosine = 0,
    /// GGX normals by D(h) cos θh, reflected (Walter et al. 2007).
    GgxNdf = 1,
    /// GGX visible normals, reflected (Heitz 2018).
    GgxVndf = 2,
    /// Beckmann normals by D(h) cos θh, reflected (Walter et al. 2007).
    BeckmannNdf = 3,
    /// GGX visible normals by spherical caps, reflected (Dupuy & Benyoub 2023).
    GgxCaps = 4,
    /// GGX visible normals in the bounded cap, reflected (Eto & Tokuyoshi 2023).
    GgxBounded = 5,
    /// Beckmann visible normals, reflected (Heitz & d'Eon 2014).
    BeckmannVndf = 6,
    /// GGX visible normals with α_x ≠ α_y, reflected (Heitz 2018).
    GgxVndfAniso = 7,
    /// Beckmann normals by D(h) cos θh with α_x ≠ α_y, reflected (Walter 2005: Ward's sampler).
    BeckmannNdfAniso = 8,
    /// About the mirror direction by (r·l)^n, n = ¼(2/α² − 2) (Lafortune & Willems 1994).
    Phong = 9,
    /// Blinn-Phong normals by cos^(n+1) θh, n = 2/α² − 2, reflected.
    BlinnPhong = 10,
    /// Berry (GTR1) normals by inversion, reflected (Burley 2012 appendix B).
    Berry = 11,
    /// GTR-γ normals by inversion, reflected (Burley 2012 appendix B); γ is the second parameter.
    Gtr = 12,
    /// A one-sample mixture: the bounded GGX VNDF with probability w (the second parameter), the
    /// cosine otherwise; density w p_bounded + (1 − w) p_cosine (the white furnace's form).
    Mix = 13,
    /// Normals of the Gaussian of the angle with the small-angle measure (θh by inversion),
    /// reflected: the Gaussian D's sampler (Cook & Torrance 1982).
    Gaussian = 14,
    /// A measured file's own sampler (an RGL file's luminance-warped VNDF, Dupuy & Jakob 2018):
    /// tested by [`run_measured`] with the file's table; not a `--sampler` name.
    Measured = 15,
}

/// Every sampler, with its name and citation.
pub const SAMPLERS: [(Sampler, &str, &str); 15] = [
    (
        Sampler::Cosine,
        "cosine",
        "cosine-weighted hemisphere, Malley's method (Pharr et al. 2016, 13.6.3)",
    ),
    (
        Sampler::GgxNdf,
        "ggx-ndf",
        "GGX normals by D cos, Walter et al. 2007 eqs. 35-36",
    ),
    (
        Sampler::GgxVndf,
        "ggx-vndf",
        "GGX visible normals, Heitz 2018 (JCGT 7(4)) listing 1",
    ),
    (
        Sampler::BeckmannNdf,
        "beckmann-ndf",
        "Beckmann normals by D cos, Walter et al. 2007 eqs. 28-29",
    ),
    (
        Sampler::GgxCaps,
        "ggx-caps",
        "GGX visible normals by spherical caps, Dupuy & Benyoub 2023 listing 3",
    ),
    (
        Sampler::GgxBounded,
        "ggx-bounded",
        "GGX visible normals in the bounded cap, Eto & Tokuyoshi 2023 listings 1-2",
    ),
    (
        Sampler::BeckmannVndf,
        "beckmann-vndf",
        "Beckmann visible normals, Heitz & d'Eon 2014 (pbrt-v3's inversion)",
    ),
    (
        Sampler::GgxVndfAniso,
        "ggx-vndf-aniso",
        "anisotropic GGX visible normals (alpha_x, alpha_y), Heitz 2018 (JCGT 7(4)) listing 1",
    ),
    (
        Sampler::BeckmannNdfAniso,
        "beckmann-ndf-aniso",
        "anisotropic Beckmann normals by D cos (alpha_x, alpha_y), Walter 2005 (Notes on the Ward BRDF): Ward's sampler",
    ),
    (
        Sampler::Phong,
        "phong",
        "(r.l)^n about the mirror direction, n = (2/alpha^2 - 2)/4, Lafortune & Willems 1994",
    ),
    (
        Sampler::BlinnPhong,
        "blinn-phong",
        "Blinn-Phong normals by cos^(n+1), n = 2/alpha^2 - 2 (Walter et al. 2007 5.2), reflected",
    ),
    (
        Sampler::Berry,
        "berry",
        "Berry (GTR1) normals by inversion, Burley 2012 appendix B.2",
    ),
    (
        Sampler::Gtr,
        "gtr",
        "GTR-gamma normals by inversion (--gamma), Burley 2012 appendix B.2",
    ),
    (
        Sampler::Mix,
        "mix",
        "one-sample mixture of a diffuse and a specular lobe's samplers: ggx-bounded with probability --weight, cosine otherwise (Veach 1997 9.2.4; the furnace's MIS)",
    ),
    (
        Sampler::Gaussian,
        "gaussian",
        "Gaussian-of-the-angle normals, theta_h = alpha sqrt(-ln(1 - u Z)) (the small-angle measure inverts), reflected: Cook & Torrance 1982's D",
    ),
];

/// The samplers of a catalogue lobe, by its role (`diffuse`, `specular`, `d`) and term name: those
/// that draw its own distribution (a diffuse lobe's is the cosine; a microfacet D's, its NDF and
/// visible-normal samplers; the empirical lobes', their exponent's; the Gaussian D's, the Gaussian
/// of the angle under the small-angle measure, since its own θh integral has no closed-form
/// inverse).
///
/// ```
/// use vkbrdf::analysis::chi2::{Sampler, samplers_of};
/// assert!(samplers_of("d", "ggx").contains(&Sampler::GgxBounded));
/// assert_eq!(samplers_of("diffuse", "burley"), vec![Sampler::Cosine]);
/// assert_eq!(samplers_of("d", "gaussian"), vec![Sampler::Gaussian]);
/// ```
pub fn samplers_of(role: &str, term: &str) -> Vec<Sampler> {
    use Sampler::*;
    match (role, term) {
        (_, "none") => vec![],
        ("diffuse", _) => vec![Cosine],
        ("specular", "phong" | "phong-normalized") => vec![Phong],
        ("specular", "blinn-phong" | "blinn-phong-normalized") => vec![BlinnPhong],
        ("specular", "ward" | "ward-bounded") => vec![BeckmannNdf, BeckmannNdfAniso],
        ("specular", "ashikhmin-shirley") => vec![BlinnPhong, BeckmannNdfAniso],
        ("d", "ggx") => vec![GgxNdf, GgxVndf, GgxCaps, GgxBounded, GgxVndfAniso],
        ("d", "beckmann") => vec![BeckmannNdf, BeckmannVndf, BeckmannNdfAniso],
        ("d", "berry") => vec![Berry],
        ("d", "gtr") => vec![Gtr],
        ("d", "gaussian") => vec![Gaussian],
        _ => vec![],
    }
}

impl std::str::FromStr for Sampler {
    type Err = Error;
    fn from_str(s: &str) -> Result<Sampler> {
        SAMPLERS
            .iter()
            .find(|(_, n, _)| *n == s)
            .map(|(k, _, _)| *k)
            .ok_or_else(|| {
                let names: Vec<&str> = SAMPLERS.iter().map(|(_, n, _)| *n).collect();
                Error::invalid(format!(
                    "unknown sampler `{s}`; samplers: {}",
                    names.join(", ")
                ))
            })
    }
}

impl Sampler {
    /// The name `--sampler` takes.
    pub fn name(self) -> &'static str {
        if self == Sampler::Measured {
            return "measured";
        }
        SAMPLERS
            .iter()
            .find(|(k, _, _)| *k == self)
            .map_or("?", |s| s.1)
    }

    /// The shader's sampler id.
    pub fn id(self) -> u32 {
        self as u32
    }

    /// The sampler's second parameter beside α, if it has one: `alpha_y` of the anisotropic
    /// samplers, `gamma` of GTR.
    pub fn second(self) -> Option<&'static str> {
        match self {
            Sampler::GgxVndfAniso | Sampler::BeckmannNdfAniso => Some("alpha_y"),
            Sampler::Gtr => Some("gamma"),
            Sampler::Mix => Some("weight"),
            _ => None,
        }
    }

    /// The parameter pair of an isotropic test at α: (α, α), (α, γ = 2) for GTR, (α, w = 0.5) for
    /// the mixture.
    pub fn params(self, alpha: f64) -> [f64; 2] {
        match self {
            Sampler::Gtr => [alpha, 2.0],
            Sampler::Mix => [alpha, 0.5],
            _ => [alpha, alpha],
        }
    }

    /// The Phong-family exponent n of a test at α (the catalogue's maps from α).
    pub fn exponent(self, alpha: f64) -> f64 {
        match self {
            Sampler::Phong => crate::cpu::phong::phong_exponent_from_alpha(alpha),
            _ => crate::cpu::phong::blinn_exponent_from_alpha(alpha),
        }
    }

    /// The f64 density of l given v (both unit, local frame), in solid angle: the twin's, 0 below
    /// the horizon (where the sampler rejects).
    pub fn pdf(self, v: [f64; 3], l: [f64; 3], alpha: f64) -> f64 {
        self.pdf_aniso(v, l, self.params(alpha))
    }

    /// [`Sampler::pdf`] with the parameter pair `a`: (α_x, α_y) in the tangent frame (v and l in
    /// it) for the anisotropic samplers, (α, γ) for GTR, (α, w) for the mixture; the others take
    /// α = `a[0]`.
    pub fn pdf_aniso(self, v: [f64; 3], l: [f64; 3], a: [f64; 2]) -> f64 {
        self.pdf_view(v, l, a, self.view_terms(v, a))
    }

    /// What the density needs of ω_i alone, made once per test: the VNDFs' G1(v) (Beckmann's an
    /// erf and an exp, most of a node's work). NaN where the sampler needs none.
    pub(crate) fn view_terms(self, v: [f64; 3], a: [f64; 2]) -> ViewTerms {
        use crate::cpu::visibility::{alpha_projected, mu_lambda_beckmann, mu_lambda_ggx};
        let g1 = match self {
            Sampler::GgxVndf | Sampler::GgxCaps => v[2] / (v[2] + mu_lambda_ggx(v[2], a[0])),
            Sampler::BeckmannVndf => v[2] / (v[2] + mu_lambda_beckmann(v[2], a[0])),
            Sampler::GgxVndfAniso => {
                let sv = (v[0] * v[0] + v[1] * v[1]).sqrt();
                let (c, s) = if sv > 0.0 {
                    (v[0] / sv, v[1] / sv)
                } else {
                    (1.0, 0.0)
                };
                v[2] / (v[2] + mu_lambda_ggx(v[2], alpha_projected(c, s, a[0], a[1])))
            }
            _ => f64::NAN,
        };
        ViewTerms { g1 }
    }

    /// [`Sampler::pdf_aniso`] given its [`Sampler::view_terms`] at the same v and `a`: the same
    /// values (the twins' operations, G1(v) taken from `vt`).
    pub(crate) fn pdf_view(self, v: [f64; 3], l: [f64; 3], a: [f64; 2], vt: ViewTerms) -> f64 {
        let alpha = a[0];
        if l[2] <= 0.0 {
            return 0.0;
        }
        if self == Sampler::Mix {
            let lobe = Lobe {
                sampler: Sampler::GgxBounded,
                second: alpha,
            };
            return mixture_pdf(lobe, v, l, alpha, a[1]);
        }
        if self == Sampler::Phong {
            let r = [-v[0], -v[1], v[2]];
            let d = [r[0] - l[0], r[1] - l[1], r[2] - l[2]];
            let rl = r[0] * l[0] + r[1] * l[1] + r[2] * l[2];
            let one_minus = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            return twin::pdf_phong(l[2], rl, one_minus, self.exponent(alpha));
        }
        let hs = [v[0] + l[0], v[1] + l[1], v[2] + l[2]];
        let n = (hs[0] * hs[0] + hs[1] * hs[1] + hs[2] * hs[2]).sqrt();
        if n == 0.0 {
            return 0.0;
        }
        let h = [hs[0] / n, hs[1] / n, hs[2] / n];
        let (n_dot_h, n_cross_h2) = (h[2], h[0] * h[0] + h[1] * h[1]);
        let v_dot_h = v[0] * h[0] + v[1] * h[1] + v[2] * h[2];
        // The VNDFs' G1(v) D(h) / (4 n·v), as twin::pdf_ggx_vndf and its kin form it.
        let vndf = |d: f64| vt.g1 * d / (4.0 * v[2]);
        match self {
            Sampler::Cosine => twin::pdf_cosine(l[2]),
            Sampler::GgxNdf => twin::pdf_ggx_ndf(l[2], n_dot_h, n_cross_h2, v_dot_h, alpha),
            Sampler::BeckmannNdf => {
                twin::pdf_beckmann_ndf(l[2], n_dot_h, n_cross_h2, v_dot_h, alpha)
            }
            Sampler::GgxBounded if n_dot_h > 0.0 => {
                let sv = (v[0] * v[0] + v[1] * v[1]).sqrt();
                let k = twin::bounded_vndf_k(v[2], sv, alpha);
                twin::pdf_ggx_bounded(v[2], sv, n_dot_h, n_cross_h2, alpha, k)
            }
            Sampler::GgxVndf | Sampler::GgxCaps if n_dot_h > 0.0 => {
                vndf(crate::cpu::ndf::d_ggx(n_dot_h, n_cross_h2, alpha))
            }
            Sampler::BeckmannVndf if n_dot_h > 0.0 => {
                vndf(crate::cpu::ndf::d_beckmann(n_dot_h, n_cross_h2, alpha))
            }
            Sampler::GgxVndfAniso if n_dot_h > 0.0 => {
                vndf(crate::cpu::ndf::d_ggx_aniso(h[0], h[1], h[2], a[0], a[1]))
            }
            Sampler::BeckmannNdfAniso => twin::pdf_beckmann_ndf_aniso(l[2], h, v_dot_h, a),
            Sampler::BlinnPhong => {
                let one_minus = n_cross_h2 / (1.0 + n_dot_h);
                twin::pdf_blinn_phong(l[2], n_dot_h, one_minus, v_dot_h, self.exponent(alpha))
            }
            Sampler::Berry => twin::pdf_berry_ndf(l[2], n_dot_h, n_cross_h2, v_dot_h, alpha),
            Sampler::Gtr => twin::pdf_gtr_ndf(l[2], n_dot_h, n_cross_h2, v_dot_h, alpha, a[1]),
            Sampler::Gaussian => twin::pdf_gaussian_ndf(l[2], n_dot_h, n_cross_h2, v_dot_h, alpha),
            // Its density needs the file's table: run_measured passes it.
            Sampler::Phong | Sampler::Mix | Sampler::Measured => 0.0,
            Sampler::GgxVndf
            | Sampler::GgxCaps
            | Sampler::GgxBounded
            | Sampler::BeckmannVndf
            | Sampler::GgxVndfAniso => 0.0,
        }
    }
}

/// What a sampler's density needs of ω_i alone ([`Sampler::view_terms`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ViewTerms {
    /// Smith's G1 at ω_i for the VNDF samplers (NaN for the others).
    g1: f64,
}

/// How a test is run.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Chi2Options {
    /// Samples drawn.
    pub samples: u64,
    /// Cells per axis (odd): `res` in cos θ over [-1, 1] and `res` in φ over [0, 2π).
    pub res: usize,
    /// The run's seed: each test draws the stream of this seed mixed with its own parameters.
    pub seed: u32,
    /// The significance of the whole run (0.01), before the Šidák correction.
    pub significance: f64,
    /// Tests in the run: each is judged at 1 - (1 - significance)^(1/tests).
    pub tests: usize,
    /// Keep each test's observed and expected counts per cell in its row (for `--png`).
    pub keep_cells: bool,
    /// Each cell's integral to 1e-7 ([`Integrals::Exact`]) instead of to what the verdict needs
    /// at `samples` ([`Integrals::Noise`]).
    pub exact_integrals: bool,
}

impl Chi2Options {
    /// How closely the cell integrals are computed.
    pub fn integrals(&self) -> Integrals {
        if self.exact_integrals {
            Integrals::Exact
        } else {
            Integrals::Noise {
                samples: self.samples,
            }
        }
    }
}

impl Default for Chi2Options {
    fn default() -> Self {
        Chi2Options {
            samples: 1_000_000,
            res: 101,
            seed: 7,
            significance: 0.01,
            tests: 1,
            keep_cells: false,
            exact_integrals: false,
        }
    }
}

/// One test's result.
#[derive(Clone, Debug, Serialize)]
pub struct Chi2Row {
    /// The model whose whole-model sampler this tests (`chi2 --model`), or none.
    pub model: Option<String>,
    /// The model's roughness r of the test (`chi2 --model`).
    pub roughness: Option<f64>,
    /// The mixture's lobe sampler (`mix`: the bounded GGX VNDF unless a model names another).
    pub lobe: Option<Sampler>,
    /// The model's sampler: its lobe, weight and the lobes' albedos (`chi2 --model`).
    pub model_sampler: Option<ModelSampler>,
    /// The sampler.
    pub sampler: Sampler,
    /// θi in degrees.
    pub theta_i: f64,
    /// α (α_x for the anisotropic sampler).
    pub alpha: f64,
    /// α_y (= α for the isotropic samplers).
    pub alpha_y: f64,
    /// GTR's γ (`gtr` only).
    pub gamma: Option<f64>,
    /// The mixture's weight of its specular sampler (`mix` only).
    pub weight: Option<f64>,
    /// ω_i (unit, tangent frame) as the device sees it.
    pub wi: [f64; 3],
    /// Samples drawn.
    pub samples: u64,
    /// Cells per axis.
    pub res: usize,
    /// Pearson's statistic over the pooled cells.
    pub chi2: f64,
    /// Degrees of freedom: pooled cells - 1.
    pub dof: usize,
    /// P(χ² ≥ the statistic) under the density.
    pub p_value: f64,
    /// The Šidák-corrected significance this test is judged at.
    pub significance: f64,
    /// ∫ pdf over the sphere: the sampler's acceptance (1 but for lost reflections).
    pub pdf_integral: f64,
    /// An upper estimate of the error of `pdf_integral` (each cell's error estimate, summed).
    pub pdf_integral_err: f64,
    /// How closely the cells were integrated: "noise" or "exact" ([`Integrals::name`]).
    pub integrals: &'static str,
    /// Cells integrated a second time, more closely, so that their summed error fits the
    /// rejected samples' cell (0 when the first pass fits; see `docs/sampling.md`).
    pub refined_cells: usize,
    /// Host seconds spent on this test's cell integrals.
    pub integrals_s: f64,
    /// Samples kept (in a cell) over samples drawn.
    pub acceptance: f64,
    /// Samples the sampler rejected (below the horizon).
    pub rejected: u64,
    /// NaN or infinite samples.
    pub nan: u64,
    /// p ≥ significance and no hard failure.
    pub pass: bool,
    /// The hard failure, or the rejection, in words.
    pub failure: Option<String>,
    /// Kernel time of sampling and histogramming, seconds.
    pub gpu_s: f64,
    /// Samples drawn and histogrammed per second on the device.
    pub samples_per_s: f64,
    /// The counts per cell, where [`Chi2Options::keep_cells`] asks for them.
    #[serde(skip)]
    pub cells: Option<Cells>,
}

/// A test's histogram: `res` × `res` cells (`[cos][phi]`, cos θ over [-1, 1], φ over [0, 2π)).
#[derive(Clone, Debug)]
pub struct Cells {
    /// Cells per axis.
    pub res: usize,
    /// Samples counted per cell.
    pub observed: Vec<u64>,
    /// Samples the density expects per cell (N ∫ pdf over the cell).
    pub expected: Vec<f64>,
}

/// Samples per invocation and invocations per dispatch: within llvmpipe's loop limit, and each
/// dispatch's counts within a u32 per cell.
const PER: u32 = 256;
const INVOCATIONS: usize = 1 << 16;

/// The device seed of one test: the run's seed mixed with what the test draws (sampler, ω_i, its
/// parameters, the mixture's lobe), so the tests of a run draw independent streams, as the Šidák
/// correction assumes, and a test draws the same stream in any run with that seed.
fn stream_seed(seed: u32, sampler: Sampler, v: [f64; 3], a: [f64; 2], lobe: Option<Lobe>) -> u32 {
    let mut g = crate::analysis::stats::SplitMix64(u64::from(seed));
    let mut h = g.next();
    let lobe = lobe.map_or([0, 0], |l| {
        [u64::from(l.sampler.id()) + 1, l.second.to_bits()]
    });
    let words = [
        u64::from(sampler.id()),
        (v[0] as f32).to_bits().into(),
        (v[1] as f32).to_bits().into(),
        (v[2] as f32).to_bits().into(),
        (a[0] as f32).to_bits().into(),
        (a[1] as f32).to_bits().into(),
        lobe[0],
        lobe[1],
    ];
    for w in words {
        g.0 ^= h ^ w;
        h = g.next();
    }
    (h >> 32) as u32
}

/// The defines of `chi2.comp` specialised to one sampler (its loop then holds that sampler alone).
pub fn sampler_preamble(sampler: Sampler) -> Preamble {
    Preamble::new().define("CHI2_SAMPLER", format!("{}u", sampler.id()))
}

/// The device histogram of `samples` samples: counts per cell (`[cos][phi]`), NaN, rejected, and
/// the kernel time (sampling and histogramming) in seconds.
pub fn histogram(
    ev: &Evaluator,
    sampler: Sampler,
    v: [f64; 3],
    a: [f64; 2],
    o: &Chi2Options,
) -> Result<(Vec<u64>, u64, u64, f64)> {
    histogram_of(ev, sampler, v, a, None, o)
}

/// [`histogram`] with the mixture's lobe named (`Sampler::Mix` only; the bounded GGX VNDF without).
fn histogram_of(
    ev: &Evaluator,
    sampler: Sampler,
    v: [f64; 3],
    a: [f64; 2],
    lobe: Option<Lobe>,
    o: &Chi2Options,
) -> Result<(Vec<u64>, u64, u64, f64)> {
    let (preamble, name) = match lobe {
        Some(l) if sampler == Sampler::Mix => (
            sampler_preamble(sampler).define("MIX_LOBE", format!("{}u", l.sampler.id())),
            format!("mix-{}", l.sampler.name()),
        ),
        _ => (sampler_preamble(sampler), sampler.name().to_string()),
    };
    let pipe = ev.kernel(&CHI2, &preamble, &name)?;
    let seed = stream_seed(o.seed, sampler, v, a, lobe);
    let third = lobe.map_or(0.0, |l| l.second as f32);
    histogram_run(ev, &pipe, &[], seed, sampler.id(), v, a, third, o)
}

/// The χ² kernel `pipe` run for `o.samples` samples at ω_i = `v`, with `extra` bound after the
/// histogram: the counts per cell, the NaN and rejected counts, and the kernel seconds.
#[allow(clippy::too_many_arguments)]
fn histogram_run(
    ev: &Evaluator,
    pipe: &crate::vk::Pipeline,
    extra: &[&crate::vk::Buffer],
    seed: u32,
    which: u32,
    v: [f64; 3],
    a: [f64; 2],
    third: f32,
    o: &Chi2Options,
) -> Result<(Vec<u64>, u64, u64, f64)> {
    if o.res < 3 || o.res.is_multiple_of(2) || o.res > 1001 {
        return Err(Error::invalid("--res must be odd and in 3..=1001"));
    }
    if o.samples == 0 || o.samples > u64::from(u32::MAX) {
        return Err(Error::invalid("--samples must be in 1..=4294967295"));
    }
    let cells = o.res * o.res;
    let g = ev.gpu();
    let mut buf = g.buffer(
        ((cells + 2) * 4) as u64,
        BufferUse::Readback,
        "chi2 histogram",
    )?;
    let mut total = vec![0u64; cells + 2];
    let per_dispatch = (PER as u64) * INVOCATIONS as u64;
    let mut first = 0u64;
    let mut kernel_s = 0.0;
    while first < o.samples {
        let n = per_dispatch.min(o.samples - first);
        // Whole invocations of PER samples; a tail shorter than one is one smaller invocation
        // (the rest of a longer tail goes to the next dispatch).
        let (per, count) = if n < u64::from(PER) {
            (n as u32, 1)
        } else {
            (PER, (n / u64::from(PER)) as usize)
        };
        let done = u64::from(per) * count as u64;
        buf.fill(0)?;
        let (groups, row) = groups_for(count, g.info().max_workgroup_count_x);
        let push = Chi2Push {
            v_alpha: [v[0] as f32, v[1] as f32, v[2] as f32, a[0] as f32],
            count: count as u32,
            row_invocations: row,
            per,
            first: first as u32,
            seed,
            which,
            res_cos: o.res as u32,
            res_phi: o.res as u32,
            second: a[1] as f32,
            third,
        };
        let bufs: Vec<&crate::vk::Buffer> =
            std::iter::once(&buf).chain(extra.iter().copied()).collect();
        kernel_s += g.dispatch(pipe, &bufs, bytemuck::bytes_of(&push), groups)?;
        let counts: &[u32] = bytemuck::cast_slice(&buf.read()?[..(cells + 2) * 4]);
        for (t, &c) in total.iter_mut().zip(counts) {
            *t += u64::from(c);
        }
        first += done;
    }
    let nan = total[cells];
    let rejected = total[cells + 1];
    total.truncate(cells);
    Ok((total, nan, rejected, kernel_s))
}

/// Gauss-Legendre nodes and weights on [0, 1], 5 points.
const GL5: [(f64, f64); 5] = [
    (0.046_910_077_030_668, 0.118_463_442_528_095),
    (0.230_765_344_947_158, 0.239_314_335_249_683),
    (0.5, 0.284_444_444_444_444),
    (0.769_234_655_052_842, 0.239_314_335_249_683),
    (0.953_089_922_969_332, 0.118_463_442_528_095),
];

/// The variable a rectangle's cos θ range [c0, c1] is integrated in: z itself, or, where the
/// rectangle reaches a pole, u with z = ±(1 − u²). sin θ = √(1 − z²) has an infinite derivative
/// in z at a pole, which slows a Gauss rule to an error of h^1.5 (and fools an error estimate
/// made of two rules), while in u it is u √(2 − u²), smooth.
struct ZMap {
    pole: Option<f64>,
    u0: f64,
    du: f64,
}

impl ZMap {
    fn new(c: (f64, f64)) -> Self {
        let pole = if c.1 >= 1.0 {
            Some(1.0)
        } else if c.0 <= -1.0 {
            Some(-1.0)
        } else {
            None
        };
        match pole {
            Some(sgn) => {
                let far = if sgn > 0.0 { c.0 } else { c.1 };
                let u1 = (1.0 - sgn * far).max(0.0).sqrt();
                ZMap {
                    pole,
                    u0: 0.0,
                    du: u1,
                }
            }
            None => ZMap {
                pole,
                u0: c.0,
                du: c.1 - c.0,
            },
        }
    }

    /// (z, sin θ, dz/dt) at the fraction t ∈ [0, 1] of the range.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let u = self.u0 + self.du * t;
        match self.pole {
            Some(sgn) => (
                sgn * (1.0 - u * u),
                u * (2.0 - u * u).max(0.0).sqrt(),
                2.0 * u * self.du,
            ),
            None => (u, (1.0 - u * u).max(0.0).sqrt(), self.du),
        }
    }
}

/// ∫ pdf over [c0, c1] × [p0, p1] (cos θ, φ) by 5 × 5 Gauss-Legendre on `sc` × `sp` sub-cells
/// (in the [`ZMap`] variable; each φ node's cosine and sine made once, not once per cos θ node).
fn gauss(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    c: (f64, f64),
    p: (f64, f64),
    sc: usize,
    sp: usize,
) -> f64 {
    let zmap = ZMap::new(c);
    let dp = (p.1 - p.0) / sp as f64;
    let mut s = 0.0;
    for b in 0..sp {
        let phis = GL5.map(|(y, wy)| {
            let (s, c) = (p.0 + dp * (b as f64 + y)).sin_cos();
            (c, s, wy)
        });
        for a in 0..sc {
            for &(x, wx) in &GL5 {
                let (z, sn, jac) = zmap.at((a as f64 + x) / sc as f64);
                let mut row = 0.0;
                for &(cp, spn, wy) in &phis {
                    row += wy * pdf([sn * cp, sn * spn, z]);
                }
                s += wx * jac * row;
            }
        }
    }
    s * dp / sc as f64
}

/// The 7-point Gauss-Kronrod rule on [0, 1] (node, Kronrod weight, weight of the 3-point Gauss
/// rule it extends, 0 at the nodes that rule lacks).
const GK7: [(f64, f64, f64); 7] = [
    (0.019_754_365_645_989_86, 0.052_328_113_013_233_63, 0.0),
    (
        0.112_701_665_379_258_3,
        0.134_244_044_934_166_7,
        0.277_777_777_777_777_8,
    ),
    (0.282_878_125_326_598_7, 0.200_698_707_387_981_1, 0.0),
    (0.5, 0.225_458_269_329_237_1, 0.444_444_444_444_444_4),
    (0.717_121_874_673_401_3, 0.200_698_707_387_981_1, 0.0),
    (
        0.887_298_334_620_741_7,
        0.134_244_044_934_166_7,
        0.277_777_777_777_777_8,
    ),
    (0.980_245_634_354_010_1, 0.052_328_113_013_233_63, 0.0),
];

/// ∫ pdf over a rectangle by the 7 × 7 Gauss-Kronrod product rule (49 densities, in the [`ZMap`]
/// variable), with the error along each axis: the difference from the rule with the 3-point
/// Gauss rule along that axis, on the same densities. Returns (integral, error along cos θ, error
/// along φ).
fn kronrod(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    c: (f64, f64),
    p: (f64, f64),
) -> (f64, f64, f64) {
    let zmap = ZMap::new(c);
    let dp = p.1 - p.0;
    let phis = GK7.map(|(y, _, _)| {
        let (s, c) = (p.0 + dp * y).sin_cos();
        (c, s)
    });
    let (mut k, mut gc, mut gp) = (0.0, 0.0, 0.0);
    for &(x, kx, gx) in &GK7 {
        let (z, sn, jac) = zmap.at(x);
        let (mut rk, mut rg) = (0.0, 0.0);
        for (&(cp, spn), &(_, ky, gy)) in phis.iter().zip(&GK7) {
            let f = pdf([sn * cp, sn * spn, z]);
            rk += ky * f;
            rg += gy * f;
        }
        k += kx * jac * rk;
        gc += gx * jac * rk;
        gp += kx * jac * rg;
    }
    (k * dp, ((k - gc) * dp).abs(), ((k - gp) * dp).abs())
}

/// How closely each cell's integral is computed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Integrals {
    /// Two successive estimates agree to 1e-7 relative (the certified path, `--exact-integrals`).
    Exact,
    /// To what the verdict needs at `samples` samples: the error estimate of a cell's
    /// probability P within κ √(max(P, 1/N) / N) with κ = [`NOISE_FRACTION`], a hundredth of
    /// the Poisson σ of the cell's expected count N P (see [`cell_tolerance`]), by adaptive
    /// Gauss-Kronrod bisection.
    Noise {
        /// Samples the test draws.
        samples: u64,
    },
}

impl Integrals {
    /// "exact" or "noise", as rows and the JSON name it.
    pub fn name(self) -> &'static str {
        match self {
            Integrals::Exact => "exact",
            Integrals::Noise { .. } => "noise",
        }
    }
}

/// κ of [`Integrals::Noise`]: the integration error allowed in a cell, as a fraction of the
/// sampling noise of its expected count.
pub const NOISE_FRACTION: f64 = 0.01;

/// The absolute tolerance of a cell whose probability is estimated at `p`: 1e-7 relative for
/// [`Integrals::Exact`]; κ √(max(p, 1/N) / N) for [`Integrals::Noise`]. With every cell within
/// it, an expected count N P is off by at most κ √(N P) (κ/√… of a sample for a cell expecting
/// fewer than one), so the systematic part of Pearson's statistic, Σ (N ΔP)² / (N P), is at most
/// κ² per cell: 1.0 over 101² cells, against the statistic's own spread √(2 dof) ≈ 140 there.
///
/// ```
/// use vkbrdf::analysis::chi2::{Integrals, cell_tolerance};
/// let t = cell_tolerance(Integrals::Noise { samples: 1_000_000 }, 1e-4);
/// assert!((t - 0.01 * (1e-4f64 / 1e6).sqrt()).abs() < 1e-18); // 1e-3 of P: σ/100 of 100 counts
/// assert!(cell_tolerance(Integrals::Exact, 1e-4) < 1e-10);
/// ```
pub fn cell_tolerance(mode: Integrals, p: f64) -> f64 {
    match mode {
        Integrals::Exact => 1e-7 * p.abs() + 1e-12,
        Integrals::Noise { samples } => {
            let n = samples.max(1) as f64;
            NOISE_FRACTION * (p.abs().max(1.0 / n) / n).sqrt()
        }
    }
}

/// One cell's integral, refined until it stops moving: first along φ (a reflection lobe near
/// grazing is squeezed in azimuth by 2 cos θd, to a needle far narrower than a cell), then along
/// cos θ, each by doubling the sub-cells until two estimates agree within [`cell_tolerance`] (or
/// a limit), from 4 × 4 sub-cells: the certified path ([`Integrals::Exact`]).
fn cell_integral_doubling(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    c: (f64, f64),
    p: (f64, f64),
) -> (f64, f64) {
    let close = |a: f64, b: f64| (a - b).abs() <= cell_tolerance(Integrals::Exact, b);
    let (mut sc, mut sp) = (4, 4);
    let mut i = gauss(pdf, c, p, sc, sp);
    let mut diff = f64::INFINITY;
    while sp < 1024 {
        let j = gauss(pdf, c, p, sc, 2 * sp);
        sp *= 2;
        let done = close(i, j);
        (diff, i) = ((j - i).abs(), j);
        if done {
            break;
        }
    }
    while sc < 128 {
        let j = gauss(pdf, c, p, 2 * sc, sp);
        sc *= 2;
        let done = close(i, j);
        (diff, i) = ((j - i).abs(), j);
        if done {
            break;
        }
    }
    (i, diff)
}

/// The share of its tolerance an adaptive cell integral's error estimate is held to: the
/// estimate (a 3-point rule's difference from the 7-point one) can fall short of the error of a
/// lobe narrower than the rule's nodes (held to the whole tolerance, GGX's NDF at α 0.002 came
/// to 0.98 of it; at a quarter, to 0.24).
const SAFETY: f64 = 0.25;

/// The most rectangles an adaptive cell integral splits into (a bound on its work: about
/// 100 density evaluations each).
const MAX_REGIONS: usize = 4096;

/// A rectangle of an adaptive cell integral: its [`kronrod`] estimate, the error estimate (the
/// two axes' errors summed) and the halves it splits into (along the axis with the larger error).
struct Region {
    value: f64,
    err: f64,
    halves: [((f64, f64), (f64, f64)); 2],
}

impl Region {
    fn new(pdf: &(dyn Fn([f64; 3]) -> f64 + Sync), c: (f64, f64), p: (f64, f64)) -> Self {
        let (value, ec, ep) = kronrod(pdf, c, p);
        let (cm, pm) = (0.5 * (c.0 + c.1), 0.5 * (p.0 + p.1));
        Region {
            value,
            err: ec + ep,
            halves: if ep >= ec {
                [(c, (p.0, pm)), (c, (pm, p.1))]
            } else {
                [((c.0, cm), p), ((cm, c.1), p)]
            },
        }
    }
}

/// ∫ pdf over the rectangle `c` × `p` to the absolute tolerance `tol(integral)` by globally
/// adaptive bisection (as QUADPACK's QAG, in two dimensions): the rectangle with the largest error
/// estimate is split in two until the estimates sum to at most the tolerance of the running
/// integral (or [`MAX_REGIONS`]), so
/// the work goes where the density varies (a lobe's peak, a needle in φ at grazing, the
/// horizon's step) and a step, whose error only halves with each split, still converges.
/// Returns the integral and the summed error estimate.
fn adaptive(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    c: (f64, f64),
    p: (f64, f64),
    tol: &dyn Fn(f64) -> f64,
) -> (f64, f64) {
    struct ByErr(Region);
    impl PartialEq for ByErr {
        fn eq(&self, o: &Self) -> bool {
            self.0.err.total_cmp(&o.0.err).is_eq()
        }
    }
    impl Eq for ByErr {}
    impl PartialOrd for ByErr {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for ByErr {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.err.total_cmp(&o.0.err)
        }
    }
    let first = Region::new(pdf, c, p);
    let (mut value, mut err) = (first.value, first.err);
    let mut heap = std::collections::BinaryHeap::from([ByErr(first)]);
    while err > SAFETY * tol(value) && heap.len() < MAX_REGIONS {
        let Some(ByErr(worst)) = heap.pop() else {
            break;
        };
        value -= worst.value;
        err -= worst.err;
        for (c, p) in worst.halves {
            let r = Region::new(pdf, c, p);
            value += r.value;
            err += r.err;
            heap.push(ByErr(r));
        }
    }
    // The running sums drift by rounding: the leaves' own sums are returned.
    heap.iter()
        .fold((0.0, 0.0), |(v, e), r| (v + r.0.value, e + r.0.err))
}

/// One cell's integral to `mode`'s tolerance: the certified doubling for [`Integrals::Exact`];
/// for [`Integrals::Noise`], [`adaptive`] bisection to the tolerance of the cell's probability,
/// or to `abs` where that is smaller (the rejected-samples cell's share, see [`integrals_for`]).
fn cell_integral(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    c: (f64, f64),
    p: (f64, f64),
    mode: Integrals,
    abs: f64,
) -> (f64, f64) {
    if mode == Integrals::Exact {
        return cell_integral_doubling(pdf, c, p);
    }
    adaptive(pdf, c, p, &|v| cell_tolerance(mode, v).min(abs))
}

/// ∫ pdf over each (cos θ, φ) cell of a `res` × `res` sphere grid, in f64 (`[cos][phi]`), each
/// to 1e-7 ([`Integrals::Exact`]).
pub fn cell_integrals(pdf: &(dyn Fn([f64; 3]) -> f64 + Sync), res: usize) -> Vec<f64> {
    cell_integrals_to(pdf, res, Integrals::Exact)
}

/// [`cell_integrals`] to the tolerance `mode` asks.
pub fn cell_integrals_to(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    res: usize,
    mode: Integrals,
) -> Vec<f64> {
    cell_integrals_err(pdf, res, mode).0
}

/// [`cell_integrals_to`] and the sum over the cells of each one's error estimate (the last
/// doubling's step for [`Integrals::Exact`], the Kronrod rules' differences for
/// [`Integrals::Noise`]), an upper estimate of the error of the cells' total ∫ pdf.
pub fn cell_integrals_err(
    pdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    res: usize,
    mode: Integrals,
) -> (Vec<f64>, f64) {
    let density = TestDensity {
        pdf,
        zero_below: false,
    };
    let (v, d) = cells_to(density, res, mode, None);
    (v, d.iter().filter(|x| x.is_finite()).sum())
}

/// The cells' integrals and each one's error estimate, every cell to `mode` (`only`: just those
/// cells, in that order, to the absolute tolerance given with each); a cell below the horizon of
/// a density that is 0 there is 0.
fn cells_to(
    density: TestDensity<'_>,
    res: usize,
    mode: Integrals,
    only: Option<&[(usize, f64)]>,
) -> (Vec<f64>, Vec<f64>) {
    let dc = 2.0 / res as f64;
    let dp = 2.0 * std::f64::consts::PI / res as f64;
    let one = |cell: usize, abs: f64| {
        let (ic, ip) = (cell / res, cell % res);
        let c = (-1.0 + dc * ic as f64, -1.0 + dc * (ic + 1) as f64);
        let p = (dp * ip as f64, dp * (ip + 1) as f64);
        if density.zero_below && c.1 <= 0.0 {
            return (0.0, 0.0);
        }
        cell_integral(density.pdf, c, p, mode, abs)
    };
    match only {
        None => (0..res * res)
            .into_par_iter()
            .map(|cell| one(cell, f64::INFINITY))
            .unzip(),
        Some(cells) => cells.par_iter().map(|&(cell, abs)| one(cell, abs)).unzip(),
    }
}

/// Pearson's χ² of observed counts against expected ones, cells of fewer than 5 expected samples
/// pooled (smallest first; a last pool under 5 joins the last bin): (statistic, degrees of freedom).
pub fn pearson(observed: &[u64], expected: &[f64]) -> (f64, usize) {
    let mut order: Vec<usize> = (0..expected.len()).filter(|&i| expected[i] > 0.0).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let mut bins: Vec<(f64, f64)> = Vec::new();
    let (mut po, mut pe) = (0.0, 0.0);
    for i in order {
        if expected[i] >= 5.0 && pe == 0.0 {
            bins.push((observed[i] as f64, expected[i]));
            continue;
        }
        po += observed[i] as f64;
        pe += expected[i];
        if pe >= 5.0 {
            bins.push((po, pe));
            (po, pe) = (0.0, 0.0);
        }
    }
    if pe > 0.0 {
        match bins.last_mut() {
            Some(last) => {
                last.0 += po;
                last.1 += pe;
            }
            None => bins.push((po, pe)),
        }
    }
    let chi2 = bins.iter().map(|(o, e)| (o - e) * (o - e) / e).sum();
    (chi2, bins.len().saturating_sub(1))
}

/// A density of l given v and α, to test a sampler against (a planted bug, say).
pub type Density = dyn Fn([f64; 3], [f64; 3], f64) -> f64 + Sync;

/// Runs one test: the sampler at θi, α against `pdf` (the sampler's own twin density unless a test
/// plants another).
pub fn run(
    ev: &Evaluator,
    sampler: Sampler,
    theta_i_deg: f64,
    alpha: f64,
    o: &Chi2Options,
    pdf: Option<&Density>,
) -> Result<Chi2Row> {
    let wi = incident(theta_i_deg)?;
    let iso = pdf.map(|p| move |v: [f64; 3], l: [f64; 3], a: [f64; 2]| p(v, l, a[0]));
    let mut row = run_at(
        ev,
        sampler,
        wi,
        sampler.params(alpha),
        o,
        iso.as_ref().map(|f| f as &AnisoDensity<'_>),
    )?;
    row.theta_i = theta_i_deg;
    Ok(row)
}

/// ω_i at `theta_i_deg` in the x-z plane, the direction of a θi test (θi in [0, 90)).
///
/// ```
/// let w = vkbrdf::analysis::chi2::incident(90.0 - 30.0).unwrap();
/// assert!((w[0] - 0.75f64.sqrt()).abs() < 1e-15 && w[1] == 0.0);
/// assert!(vkbrdf::analysis::chi2::incident(90.0).is_err());
/// ```
pub fn incident(theta_i_deg: f64) -> Result<[f64; 3]> {
    if !(0.0..90.0).contains(&theta_i_deg) {
        return Err(Error::invalid(format!(
            "chi2 needs theta_i in [0, 90) degrees, not {theta_i_deg}"
        )));
    }
    let (c, s) = crate::grid::cos_sin_deg(theta_i_deg);
    Ok([s, 0.0, c])
}

/// Refuses a sampler parameter given to a run none of whose samplers takes it (`flags`: how the
/// caller spells it, the parameter [`Sampler::second`] names, and whether it was given); one that
/// applies to some of the run's samplers (γ with gtr and phong together) is taken by those.
pub fn check_second_params(samplers: &[Sampler], flags: &[(&str, &str, bool)]) -> Result<()> {
    for &(flag, param, given) in flags {
        if given && !samplers.iter().any(|s| s.second() == Some(param)) {
            let takers: Vec<&str> = SAMPLERS
                .iter()
                .filter(|(s, _, _)| s.second() == Some(param))
                .map(|(_, n, _)| *n)
                .collect();
            return Err(Error::invalid(format!(
                "{flag} applies to none of this run's samplers; it is taken by {}",
                takers.join(", ")
            )));
        }
    }
    Ok(())
}

/// The parameter pairs of a sampler's tests: (α, α_y) for each α (α_y = α unless `alpha_y` gives
/// one per α, paired in order), (α, γ) for GTR (γ = 2 unless given), (α, w) for the mixture
/// (w = 0.5 unless given).
///
/// ```
/// use vkbrdf::analysis::chi2::{Sampler, test_params};
/// assert_eq!(test_params(Sampler::Gtr, &[0.5], None, Some(1.5), None).unwrap(), vec![[0.5, 1.5]]);
/// assert_eq!(test_params(Sampler::GgxVndf, &[0.5], None, None, None).unwrap(), vec![[0.5, 0.5]]);
/// assert_eq!(test_params(Sampler::Mix, &[0.5], None, None, Some(0.2)).unwrap(), vec![[0.5, 0.2]]);
/// assert!(test_params(Sampler::GgxVndfAniso, &[0.5], Some(&[0.1, 0.2]), None, None).is_err());
/// ```
pub fn test_params(
    sampler: Sampler,
    alphas: &[f64],
    alpha_y: Option<&[f64]>,
    gamma: Option<f64>,
    weight: Option<f64>,
) -> Result<Vec<[f64; 2]>> {
    if let Some(ys) = alpha_y
        && ys.len() != alphas.len()
    {
        return Err(Error::invalid(format!(
            "alpha_y takes one value per alpha value ({} and {})",
            ys.len(),
            alphas.len()
        )));
    }
    Ok(alphas
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let [_, default] = sampler.params(x);
            match (sampler, alpha_y) {
                (Sampler::Gtr, _) => [x, gamma.unwrap_or(default)],
                (Sampler::Mix, _) => [x, weight.unwrap_or(default)],
                (_, Some(ys)) => [x, ys[i]],
                (_, None) => [x, default],
            }
        })
        .collect())
}

/// A density with (α_x, α_y), for the anisotropic sampler's planted bugs.
pub type AnisoDensity<'a> = dyn Fn([f64; 3], [f64; 3], [f64; 2]) -> f64 + Sync + 'a;

/// Runs one test at any ω_i `wi` (normalised; tangent frame, z the normal) with (α_x, α_y), against
/// `pdf` or the sampler's twin density.
pub fn run_at(
    ev: &Evaluator,
    sampler: Sampler,
    wi: [f64; 3],
    a: [f64; 2],
    o: &Chi2Options,
    pdf: Option<&AnisoDensity<'_>>,
) -> Result<Chi2Row> {
    run_against(ev, sampler, wi, a, o, &[pdf])?
        .pop()
        .ok_or_else(|| Error::invalid("a test without its row"))
}

/// One test of a batch ([`run_batch`]): a sampler at ω_i (normalised; tangent frame) with its
/// parameters (as [`test_params`] gives them), judged against its twin density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chi2Test {
    /// The sampler.
    pub sampler: Sampler,
    /// ω_i.
    pub wi: [f64; 3],
    /// (α, α_y), (α, γ) or (α, weight).
    pub params: [f64; 2],
}

/// Runs many tests in one call, each as [`run_at`] with the twin density would, with the same
/// rows: the device draws each test's samples while a second thread integrates the densities
/// of the tests (which do not depend on the samples), so the host's integrals and the device's
/// sampling overlap instead of taking turns. Each row's `integrals_s` is its own integrals' time.
///
/// ```no_run
/// use vkbrdf::analysis::chi2::{Chi2Options, Chi2Test, Sampler, incident, run_batch};
/// let ev = vkbrdf::Evaluator::new(&Default::default()).unwrap();
/// let tests: Vec<Chi2Test> = [10.0, 40.0, 70.0]
///     .iter()
///     .map(|&t| Chi2Test { sampler: Sampler::GgxVndf, wi: incident(t).unwrap(), params: [0.2, 0.2] })
///     .collect();
/// let o = Chi2Options { tests: tests.len(), ..Default::default() };
/// let rows = run_batch(&ev, &tests, &o).unwrap();
/// assert!(rows.iter().all(|r| r.pass));
/// ```
pub fn run_batch(ev: &Evaluator, tests: &[Chi2Test], o: &Chi2Options) -> Result<Vec<Chi2Row>> {
    run_batch_with(ev, tests, o, &|_| {})
}

/// [`run_batch`], calling `progress(k)` once the device has drawn the samples of k tests (for a
/// caller's progress bar; the library prints nothing).
pub fn run_batch_with(
    ev: &Evaluator,
    tests: &[Chi2Test],
    o: &Chi2Options,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Chi2Row>> {
    let vs: Vec<[f64; 3]> = tests
        .iter()
        .map(|t| test_direction(t.sampler, t.wi, t.params))
        .collect::<Result<_>>()?;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (hists, ints) = std::thread::scope(|s| {
        let ints = s.spawn(|| {
            let mut out = Vec::with_capacity(tests.len());
            for (t, v) in tests.iter().zip(&vs) {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    break;
                }
                out.push(with_density(t.sampler, *v, t.params, None, |d| {
                    timed_integrals(d, o)
                }));
            }
            out
        });
        let hists: Result<Vec<_>> = tests
            .iter()
            .zip(&vs)
            .enumerate()
            .map(|(k, (t, v))| {
                let h = histogram_of(ev, t.sampler, *v, t.params, None, o);
                if h.is_err() {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                } else {
                    progress(k + 1);
                }
                h
            })
            .collect();
        (hists, ints.join())
    });
    let hists = hists?;
    let ints = ints.map_err(|_| Error::invalid("the integrals' thread panicked"))?;
    hists
        .into_iter()
        .zip(ints)
        .zip(tests.iter().zip(&vs))
        .map(|((h, i), (t, v))| judge_counts(h, t.sampler, *v, t.params, None, o, i))
        .collect()
}

/// One histogram of `sampler` at ω_i `wi` with `a`, judged against each of `densities` (its twin
/// where one is `None`): what a planted-bug ladder needs, since the samples do not depend on
/// the density they are judged by. The rows share the histogram's `gpu_s`.
pub fn run_against(
    ev: &Evaluator,
    sampler: Sampler,
    wi: [f64; 3],
    a: [f64; 2],
    o: &Chi2Options,
    densities: &[Option<&AnisoDensity<'_>>],
) -> Result<Vec<Chi2Row>> {
    let v = test_direction(sampler, wi, a)?;
    let hist = histogram_of(ev, sampler, v, a, None, o)?;
    densities
        .iter()
        .map(|&pdf| {
            let ints = with_density(sampler, v, a, pdf, |d| timed_integrals(d, o));
            judge_counts(hist.clone(), sampler, v, a, None, o, ints)
        })
        .collect()
}

/// ω_i of a test as the device sees it (normalised, rounded to f32, so both sides test the same
/// direction), after the test's parameters are checked.
fn test_direction(sampler: Sampler, wi: [f64; 3], a: [f64; 2]) -> Result<[f64; 3]> {
    let len = (wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]).sqrt();
    if !(len.is_finite() && len > 0.0 && wi[2] / len > 0.0) {
        return Err(Error::invalid(
            "chi2 needs ω_i above the horizon (z > 0) and finite",
        ));
    }
    match sampler.second() {
        Some("gamma") => {
            if !(a[0] > 0.0 && a[0] <= 1.0 && a[1] > 0.0 && a[1] <= 50.0) {
                return Err(Error::invalid(
                    "chi2 gtr needs alpha in (0, 1] and gamma in (0, 50]",
                ));
            }
        }
        Some("weight") => {
            if !(a[0] > 0.0 && a[0] <= 1.0 && (0.0..=1.0).contains(&a[1])) {
                return Err(Error::invalid(
                    "chi2 mix needs alpha in (0, 1] and its weight in [0, 1]",
                ));
            }
        }
        second => {
            if !a.iter().all(|x| *x > 0.0 && *x <= 1.0) {
                return Err(Error::invalid("chi2 needs alpha_x and alpha_y in (0, 1]"));
            }
            if second.is_none() && a[0] != a[1] {
                return Err(Error::invalid(format!(
                    "{} is isotropic: alpha_y is ggx-vndf-aniso's and beckmann-ndf-aniso's",
                    sampler.name()
                )));
            }
        }
    }
    Ok(wi.map(|x| f64::from((x / len) as f32)))
}

/// A test's density of ω_o, and whether it is 0 below the horizon by construction (the twins'
/// densities are: their cells below the horizon are then 0 without being integrated; a planted
/// density is integrated everywhere, so mass it puts below the horizon is seen).
#[derive(Clone, Copy)]
struct TestDensity<'a> {
    pdf: &'a (dyn Fn([f64; 3]) -> f64 + Sync),
    zero_below: bool,
}

/// Calls `f` with the density a test of `sampler` at ω_i `v` with `a` is judged against: `pdf`
/// where a test plants one, else the sampler's twin (0 below the horizon by construction).
fn with_density<R>(
    sampler: Sampler,
    v: [f64; 3],
    a: [f64; 2],
    pdf: Option<&AnisoDensity<'_>>,
    f: impl FnOnce(TestDensity<'_>) -> R,
) -> R {
    let vt = sampler.view_terms(v, a);
    let d = |l: [f64; 3]| match pdf {
        Some(p) => p(v, l, a),
        None => sampler.pdf_view(v, l, a, vt),
    };
    f(TestDensity {
        pdf: &d,
        zero_below: pdf.is_none(),
    })
}

/// Draws the samples of `sampler` (with the mixture's `lobe`) for ω_i = `v` and judges them against
/// `density`: Pearson's statistic, its p-value and the hard failures.
fn judged(
    ev: &Evaluator,
    sampler: Sampler,
    v: [f64; 3],
    a: [f64; 2],
    lobe: Option<Lobe>,
    o: &Chi2Options,
    density: TestDensity<'_>,
) -> Result<Chi2Row> {
    let hist = histogram_of(ev, sampler, v, a, lobe, o)?;
    judge_counts(hist, sampler, v, a, lobe, o, timed_integrals(density, o))
}

/// The cell integrals a test is judged with, the error bound of their total and how they were
/// made. [`Integrals::Noise`] holds each cell's expected count to κ of its σ (a shift of Pearson's
/// statistic of at most κ² a cell); the rejected samples' cell, expected N (1 − Σ P), carries the
/// cells' summed error δ = N Σ |ΔP| instead, a shift of at most δ² / max(E, 5). The two together
/// are held to a tenth of the statistic's spread √(2 cells): where the first pass leaves δ too
/// large, the cells whose error exceeds an equal share of what δ may be are integrated again to
/// that share (the peak's cells, mostly); only if that is not enough is the test judged with
/// [`Integrals::Exact`] after all.
fn integrals_for(density: TestDensity<'_>, o: &Chi2Options) -> CellIntegrals {
    let mode = o.integrals();
    let sum = |e: &[f64]| e.iter().filter(|x| x.is_finite()).sum::<f64>();
    let (mut v, mut e) = cells_to(density, o.res, mode, None);
    let done = |values: Vec<f64>, e: &[f64], mode, refined| CellIntegrals {
        values,
        err: sum(e),
        mode,
        refined,
        seconds: 0.0,
    };
    if mode == Integrals::Exact {
        return done(v, &e, mode, 0);
    }
    let n = o.samples as f64;
    let cells = v.iter().filter(|&&p| p > 0.0).count().max(1) as f64;
    let budget = 0.1 * (2.0 * cells).sqrt() - NOISE_FRACTION.powi(2) * cells;
    let e_rej = |v: &[f64]| ((1.0 - v.iter().sum::<f64>()) * n).max(5.0);
    let fits = |v: &[f64], e: &[f64]| (n * sum(e)).powi(2) / e_rej(v) <= budget;
    if fits(&v, &e) {
        return done(v, &e, mode, 0);
    }
    // What δ may be, over N; the cells with the largest errors are integrated again, each to an
    // equal share of what the others leave, the fewest cells for which the others all fit.
    let allowed = (budget.max(0.0) * e_rej(&v)).sqrt() / n;
    let mut order: Vec<usize> = (0..e.len()).filter(|&i| e[i].is_finite()).collect();
    order.sort_by(|&a, &b| e[b].total_cmp(&e[a]));
    let mut rest: f64 = order.iter().map(|&i| e[i]).sum();
    let (mut redo, mut share) = (Vec::new(), allowed);
    for (k, &i) in order.iter().enumerate() {
        rest -= e[i];
        redo.push(i);
        share = (allowed - rest.max(0.0)) / (k + 1) as f64;
        if share > 0.0 && order.get(k + 1).is_none_or(|&j| e[j] <= share) {
            break;
        }
    }
    let redo: Vec<(usize, f64)> = e
        .iter()
        .enumerate()
        .filter(|(_, x)| !x.is_finite())
        .map(|(i, _)| i)
        .chain(redo)
        .map(|i| (i, share.max(0.0)))
        .collect();
    let (rv, re) = cells_to(density, o.res, mode, Some(&redo));
    for (k, &(i, _)) in redo.iter().enumerate() {
        (v[i], e[i]) = (rv[k], re[k]);
    }
    if fits(&v, &e) {
        return done(v, &e, mode, redo.len());
    }
    let (v, e) = cells_to(density, o.res, Integrals::Exact, None);
    done(v, &e, Integrals::Exact, 0)
}

/// A test's cell integrals ([`integrals_for`]) and how they were made.
struct CellIntegrals {
    values: Vec<f64>,
    /// An upper estimate of the error of their sum.
    err: f64,
    mode: Integrals,
    /// Cells integrated again for the rejected cell's share.
    refined: usize,
    /// Host seconds they took.
    seconds: f64,
}

/// [`integrals_for`], timed.
fn timed_integrals(density: TestDensity<'_>, o: &Chi2Options) -> CellIntegrals {
    let t0 = std::time::Instant::now();
    let mut r = integrals_for(density, o);
    r.seconds = t0.elapsed().as_secs_f64();
    r
}

/// Judges a histogram `(observed, NaN, rejected, kernel seconds)` of `sampler` for ω_i = `v`
/// against `density`.
fn judge_counts(
    (observed, nan, rejected, kernel_s): (Vec<u64>, u64, u64, f64),
    sampler: Sampler,
    v: [f64; 3],
    a: [f64; 2],
    lobe: Option<Lobe>,
    o: &Chi2Options,
    ints: CellIntegrals,
) -> Result<Chi2Row> {
    let alpha = a[0];
    let n = o.samples as f64;
    let CellIntegrals {
        values: integrals,
        err: pdf_integral_err,
        mode: integrals_used,
        refined: refined_cells,
        seconds: integrals_s,
    } = ints;
    let pdf_integral: f64 = integrals.iter().sum();
    let expected: Vec<f64> = integrals.iter().map(|x| x * n).collect();
    let kept: u64 = observed.iter().sum();
    let stray: u64 = observed
        .iter()
        .zip(&integrals)
        .filter(|(_, i)| **i <= 0.0)
        .map(|(o, _)| *o)
        .sum();
    // The rejected samples are a cell of their own, expected where the density does not reach:
    // a density too large or too small overall shows there even if its shape is right.
    let cells = o.keep_cells.then(|| Cells {
        res: o.res,
        observed: observed.clone(),
        expected: expected.clone(),
    });
    let mut observed = observed;
    let mut expected = expected;
    observed.push(rejected);
    expected.push(((1.0 - pdf_integral) * n).max(0.0));
    let (chi2, dof) = pearson(&observed, &expected);
    let p_value = if dof == 0 {
        1.0
    } else {
        ChiSquared::new(dof as f64)
            .map(|d| d.sf(chi2))
            .unwrap_or(0.0)
    };
    let significance = 1.0 - (1.0 - o.significance).powf(1.0 / o.tests.max(1) as f64);
    let acceptance = kept as f64 / n;
    let failure = if nan > 0 {
        Some(format!("{nan} samples are NaN or infinite"))
    } else if stray as f64 > 1e-5 * n {
        Some(format!(
            "{stray} samples fell in cells where the density integrates to 0"
        ))
    } else if pdf_integral > 1.1 {
        Some(format!("the density integrates to {pdf_integral:.4} > 1.1"))
    } else if acceptance > 1.1 {
        Some(format!(
            "the histogram holds {acceptance:.4} of the samples"
        ))
    } else if dof == 0 {
        // No cell kept enough expected samples after pooling: there is nothing to judge
        // (Mitsuba's test fails here too).
        Some(
            "no degrees of freedom: no cell expects enough samples after pooling (more --samples or fewer cells)"
                .to_string(),
        )
    } else if p_value < significance {
        Some(format!(
            "rejected: p = {p_value:.3e} < {significance:.3e} (chi2 {chi2:.1}, {dof} dof)"
        ))
    } else {
        None
    };
    Ok(Chi2Row {
        model: None,
        roughness: None,
        model_sampler: None,
        lobe: lobe
            .map(|l| l.sampler)
            .or((sampler == Sampler::Mix).then_some(Sampler::GgxBounded)),
        sampler,
        theta_i: v[2].clamp(-1.0, 1.0).acos().to_degrees(),
        alpha,
        alpha_y: if sampler.second() == Some("alpha_y") {
            a[1]
        } else {
            alpha
        },
        gamma: (sampler == Sampler::Gtr).then_some(a[1]),
        weight: (sampler == Sampler::Mix).then_some(a[1]),
        wi: v,
        samples: o.samples,
        res: o.res,
        chi2,
        dof,
        p_value,
        significance,
        pdf_integral,
        pdf_integral_err,
        integrals: integrals_used.name(),
        refined_cells,
        integrals_s,
        acceptance,
        rejected,
        nan,
        pass: failure.is_none(),
        failure,
        gpu_s: kernel_s,
        samples_per_s: n / kernel_s.max(1e-12),
        cells,
    })
}

/// The lobe of a one-sample mixture: its sampler and that sampler's second parameter (α_y, γ; α
/// for the isotropic ones), α being the test's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Lobe {
    /// The lobe's sampler.
    pub sampler: Sampler,
    /// Its second parameter.
    pub second: f64,
}

/// The density of the one-sample mixture of `lobe` (probability `w`) and the cosine.
pub fn mixture_pdf(lobe: Lobe, v: [f64; 3], l: [f64; 3], alpha: f64, w: f64) -> f64 {
    let vt = lobe.sampler.view_terms(v, [alpha, lobe.second]);
    mixture_pdf_view(lobe, v, l, alpha, w, vt)
}

/// [`mixture_pdf`] given the lobe's [`Sampler::view_terms`] at the same v.
pub(crate) fn mixture_pdf_view(
    lobe: Lobe,
    v: [f64; 3],
    l: [f64; 3],
    alpha: f64,
    w: f64,
    vt: ViewTerms,
) -> f64 {
    if l[2] <= 0.0 {
        return 0.0;
    }
    w * lobe.sampler.pdf_view(v, l, [alpha, lobe.second], vt) + (1.0 - w) * twin::pdf_cosine(l[2])
}

/// The smallest share of either strategy when a model has both lobes: f/pdf of a lobe drawn with
/// probability w grows as 1/w, so a floor bounds it where the albedo estimate (taken at ω_i only)
/// underrates a lobe in some direction (Hesterberg 1995's defensive mixture).
pub const MIN_LOBE_SHARE: f64 = 0.05;

/// A catalogue model's whole-model sampler at one roughness and ω_i: its specular lobe's own
/// sampler, chosen with probability `weight` = E_s / (E_s + E_d) (each lobe's directional albedo
/// at ω_i, luminance, by [`crate::analysis::physics::albedo_quadrature`] in f64; E_d is the rest
/// of the model's albedo, multiple scattering included), the cosine otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ModelSampler {
    /// The specular lobe's sampler (the cosine where the model has no specular lobe).
    pub lobe: Lobe,
    /// The α the lobe's sampler takes: the model's evaluated α, or, for the Phong family, the α
    /// whose exponent map gives the model's exponent.
    pub alpha: f64,
    /// The probability of the lobe's sampler.
    pub weight: f64,
    /// The specular lobe's directional albedo at ω_i (luminance).
    pub albedo_specular: f64,
    /// The rest of the model's directional albedo at ω_i (luminance).
    pub albedo_rest: f64,
}

/// Rec. 709 luminance: the scalar of a sampling weight and of the furnace's relative error.
///
/// ```
/// assert!((vkbrdf::analysis::chi2::luminance([1.0; 3]) - 1.0).abs() < 1e-12);
/// ```
pub fn luminance(c: [f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The whole-model sampler of catalogue material `m` at roughness `rough` for ω_i at
/// `theta_i_deg` (in the x-z plane): an error for a user file (it has no sampler of its own) and
/// for an anisotropic model (test its lobe with `ggx-vndf-aniso` or `beckmann-ndf-aniso`).
pub fn model_sampler(m: &Material, rough: RoughValue, theta_i_deg: f64) -> Result<ModelSampler> {
    use crate::cpu::brdf::{Params, Rough, phong_exponent};
    use crate::model::{Ndf, Specular};
    incident(theta_i_deg)?;
    if m.is_user() {
        return Err(Error::invalid(format!(
            "{}: a user file gives no sampler of its own; chi2 --model tests the catalogue's",
            m.model().name
        )));
    }
    let key = m.key();
    if key.aniso {
        return Err(Error::invalid(
            "chi2 --model takes isotropic models; test an anisotropic lobe's sampler with \
             --sampler ggx-vndf-aniso or beckmann-ndf-aniso",
        ));
    }
    let alpha = f64::from(rough.alpha_eval as f32);
    let params: Params<f64> = Params::from_gpu(&m.params());
    // The α whose exponent map (n = (2/α² − 2)/scale) gives the model's exponent.
    let exponent_alpha = |scale: f64| {
        let re = Rough::iso(f64::from(rough.r as f32), alpha, 0.0);
        (2.0 / (scale * phong_exponent(&key, &re, &params) + 2.0)).sqrt()
    };
    let (lobe, alpha) = match key.specular {
        Specular::None => (Sampler::Cosine, alpha),
        Specular::Microfacet => match key.ndf {
            Ndf::Ggx => (Sampler::GgxBounded, alpha),
            Ndf::Beckmann => (Sampler::BeckmannVndf, alpha),
            Ndf::Gaussian => (Sampler::Gaussian, alpha),
            Ndf::Berry => (Sampler::Berry, alpha),
            Ndf::Gtr => (Sampler::Gtr, alpha),
        },
        Specular::Ward | Specular::WardBounded => (Sampler::BeckmannNdf, alpha),
        Specular::Phong | Specular::PhongNormalized => (Sampler::Phong, exponent_alpha(4.0)),
        Specular::BlinnPhong | Specular::BlinnPhongNormalized | Specular::AshikhminShirley => {
            (Sampler::BlinnPhong, exponent_alpha(1.0))
        }
    };
    let second = if lobe == Sampler::Gtr {
        params.gamma
    } else {
        alpha
    };
    let (spec, rest, weight) = lobe_albedos(m, rough, theta_i_deg, (96, 384))?;
    Ok(ModelSampler {
        lobe: Lobe {
            sampler: lobe,
            second,
        },
        alpha,
        weight,
        albedo_specular: spec,
        albedo_rest: rest,
    })
}

/// The specular lobe's directional albedo at ω_i (θi in the x-z plane), the rest of the model's,
/// and the weight of the lobe's sampler they give ([`ModelSampler::weight`]), by
/// [`crate::analysis::physics::albedo_quadrature_with`] at `rule` = (panels, φ points).
pub fn lobe_albedos(
    m: &Material,
    rough: RoughValue,
    theta_i_deg: f64,
    rule: (usize, usize),
) -> Result<(f64, f64, f64)> {
    use crate::model::{Diffuse, Output, Specular};
    let key = m.key();
    let quad = |m: &Material| {
        luminance(crate::analysis::physics::albedo_quadrature_with(
            m,
            theta_i_deg,
            rough,
            rule.0,
            rule.1,
        ))
    };
    let total = quad(m);
    let spec = if key.specular == Specular::None {
        0.0
    } else {
        quad(&m.with_output(Output::Specular)?)
    };
    let rest = (total - spec).max(0.0);
    let has_rest = key.diffuse != Diffuse::None || key.ms != crate::model::MultiScatter::None;
    let weight = match (key.specular == Specular::None, has_rest) {
        (true, _) => 0.0,
        (false, false) => 1.0,
        // A lobe that reflects nothing here (metallic 1's diffuse) is not drawn at all.
        (false, true) if rest == 0.0 && spec > 0.0 => 1.0,
        (false, true) if spec == 0.0 && rest > 0.0 => 0.0,
        (false, true) if spec + rest > 0.0 => {
            (spec / (spec + rest)).clamp(MIN_LOBE_SHARE, 1.0 - MIN_LOBE_SHARE)
        }
        (false, true) => 0.5,
    };
    Ok((spec, rest, weight))
}

/// Runs one whole-model test: the model's sampler ([`model_sampler`]) at roughness `rough` and
/// θi, drawn on the device, against its f64 mixture density (or `pdf`, given (α, weight), where a
/// test plants a wrong one).
pub fn run_model(
    ev: &Evaluator,
    m: &Material,
    rough: RoughValue,
    theta_i_deg: f64,
    o: &Chi2Options,
    pdf: Option<&AnisoDensity<'_>>,
) -> Result<Chi2Row> {
    let ms = model_sampler(m, rough, theta_i_deg)?;
    let v = incident(theta_i_deg)?.map(|x| f64::from(x as f32));
    let vt = ms.lobe.sampler.view_terms(v, [ms.alpha, ms.lobe.second]);
    let density = |l: [f64; 3]| match pdf {
        Some(p) => p(v, l, [ms.alpha, ms.weight]),
        None => mixture_pdf_view(ms.lobe, v, l, ms.alpha, ms.weight, vt),
    };
    let mut row = judged(
        ev,
        Sampler::Mix,
        v,
        [ms.alpha, ms.weight],
        Some(ms.lobe),
        o,
        TestDensity {
            pdf: &density,
            zero_below: pdf.is_none(),
        },
    )?;
    row.model = Some(m.model().name.clone());
    row.roughness = Some(rough.r);
    row.theta_i = theta_i_deg;
    row.model_sampler = Some(ms);
    Ok(row)
}

/// The χ² test of a measured file's own sampler (an RGL file's luminance-warped VNDF, drawn on the
/// device by `chi2.comp` with the file's table) at ω_i in the x-z plane at `theta_i_deg`, against
/// the twin's density ([`crate::model::measured::Tabulated::sample_pdf`]).
pub fn run_measured(
    ev: &Evaluator,
    m: &Material,
    theta_i_deg: f64,
    o: &Chi2Options,
) -> Result<Chi2Row> {
    let t = m
        .measured()
        .ok_or_else(|| Error::invalid(format!("{}: not a measured file", m.model().name)))?;
    let v = incident(theta_i_deg)?.map(|x| f64::from(x as f32));
    if t.sample_pdf(v, v).is_none() {
        return Err(Error::invalid(format!(
            "{}: a MERL table has no sampler of its own (an RGL file does)",
            m.model().name
        )));
    }
    let g = ev.gpu();
    let header = g.upload(bytemuck::cast_slice(&t.header()), "measured header")?;
    let table = g.upload(bytemuck::cast_slice(t.data()), "measured table")?;
    let unused = g.buffer(16, crate::vk::BufferUse::Upload, "unused")?;
    let preamble = Preamble::new().flag("MEASURED_RGL", true);
    let pipe = ev.kernel(&crate::kernels::CHI2_MEASURED, &preamble, &m.label())?;
    let seed = stream_seed(o.seed, Sampler::Measured, v, [0.0; 2], None);
    let hist = histogram_run(
        ev,
        &pipe,
        &[&header, &unused, &unused, &table],
        seed,
        Sampler::Measured.id(),
        v,
        [0.0; 2],
        0.0,
        o,
    )?;
    let d = |l: [f64; 3]| t.sample_pdf(v, l).unwrap_or(0.0);
    let d = TestDensity {
        pdf: &d,
        zero_below: false,
    };
    let ints = timed_integrals(d, o);
    let mut row = judge_counts(hist, Sampler::Measured, v, [0.0; 2], None, o, ints)?;
    row.model = Some(m.model().name.clone());
    row.theta_i = theta_i_deg;
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_density_integrates_to_its_acceptance() {
        let v = [0.5f64, 0.0, 0.75f64.sqrt()];
        for (s, _, _) in SAMPLERS {
            for alpha in [0.05, 0.5, 1.0] {
                let i: f64 = cell_integrals(&|l| s.pdf(v, l, alpha), 51).iter().sum();
                // A reflection sampler loses what lands below the horizon (half of the Gaussian's
                // at α = 1 rad, its RMS angle); nothing exceeds 1.
                let least = if s == Sampler::Gaussian && alpha == 1.0 {
                    0.45
                } else {
                    0.5
                };
                assert!(
                    i <= 1.0 + 1e-4 && i > least,
                    "{} alpha {alpha}: {i}",
                    s.name()
                );
                if s == Sampler::Cosine {
                    assert!((i - 1.0).abs() < 1e-6, "{} alpha {alpha}: {i}", s.name());
                }
            }
        }
        // Anisotropic: ω_i off both axes, strong ratios either way.
        let w = [1.0 / 3f64.sqrt(); 3];
        for a in [[0.2, 0.05], [0.05, 0.2], [0.3, 0.15], [1.0, 0.01]] {
            let i: f64 = cell_integrals(&|l| Sampler::GgxVndfAniso.pdf_aniso(w, l, a), 51)
                .iter()
                .sum();
            assert!(i <= 1.0 + 1e-4 && i > 0.5, "{a:?}: {i}");
        }
    }

    /// The VNDF densities with G1(v) made once per test are the twins' values, bit for bit.
    #[test]
    fn the_prepared_vndf_densities_are_the_twins() {
        for theta in [0.0f64, 10.0, 45.0, 80.0, 89.5] {
            let (s, c) = theta.to_radians().sin_cos();
            let v = [s * 0.8, s * 0.6, c];
            for alpha in [1e-3, 0.05, 0.5, 1.0] {
                for k in 0..200 {
                    let (ct, ph) = (f64::from(k) / 200.0, f64::from(k) * 0.37);
                    let st = (1.0 - ct * ct).sqrt();
                    let l = [st * ph.cos(), st * ph.sin(), ct];
                    let hs = [v[0] + l[0], v[1] + l[1], v[2] + l[2]];
                    let n = (hs[0] * hs[0] + hs[1] * hs[1] + hs[2] * hs[2]).sqrt();
                    let h = [hs[0] / n, hs[1] / n, hs[2] / n];
                    let (nh, nx) = (h[2], h[0] * h[0] + h[1] * h[1]);
                    let want = |x: f64| if l[2] > 0.0 && nh > 0.0 { x } else { 0.0 };
                    let ggx = want(twin::pdf_ggx_vndf(v[2], nh, nx, alpha));
                    let beck = want(twin::pdf_beckmann_vndf(v[2], nh, nx, alpha));
                    let aniso = want(twin::pdf_ggx_vndf_aniso(v, h, [alpha, 0.3]));
                    assert_eq!(Sampler::GgxVndf.pdf(v, l, alpha).to_bits(), ggx.to_bits());
                    assert_eq!(Sampler::GgxCaps.pdf(v, l, alpha).to_bits(), ggx.to_bits());
                    assert_eq!(
                        Sampler::BeckmannVndf.pdf(v, l, alpha).to_bits(),
                        beck.to_bits()
                    );
                    let got = Sampler::GgxVndfAniso.pdf_aniso(v, l, [alpha, 0.3]);
                    assert_eq!(got.to_bits(), aniso.to_bits());
                }
            }
        }
    }

    #[test]
    fn pooling_keeps_every_sample_and_counts_the_bins() {
        let expected = [0.5, 1.0, 2.0, 3.0, 10.0, 20.0, 0.0];
        let observed = [1, 1, 2, 3, 10, 20, 0];
        let (chi2, dof) = pearson(&observed, &expected);
        // Pools: 0.5 + 1 + 2 + 3 = 6.5 (7 observed), then 10 and 20: 3 bins, 2 dof.
        assert_eq!(dof, 2);
        assert!((chi2 - 0.25 / 6.5).abs() < 1e-12);
    }
}
