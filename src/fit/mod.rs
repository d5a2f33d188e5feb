//! Fitting a model's parameters to a material (Ngan, Durand & Matusik 2005; Löw et al. 2012; the
//! BRDF benchmark bsdfbenchmark/bbm): the material's values at a sample set of direction pairs,
//! the model evaluated on the device at the same pairs for each candidate, a metric between the
//! two, and Nelder-Mead (the `argmin` crate) from a low-discrepancy set of starts in the free
//! parameters' box, the best start restarted with fresh simplices while that still gains.
//!
//! The sample set is uniform in solid angle on both hemispheres (R2 points), so each metric is the
//! plain mean over samples and channels; `theta_max` cuts both polar angles (Ngan's 80°).

pub mod metric;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

pub use metric::Metric;

use crate::engine::Evaluator;
use crate::error::{Error, Result};
use crate::model::{Model, PARAMS, TermEnum};

/// Direction pairs (ω_i then ω_o, 6 floats a pair) uniform in solid angle on the upper hemisphere
/// within `theta_max_deg` of the normal, from the 4-D R2 sequence (Roberts 2018) shifted by
/// `seed`: deterministic, and evenly spread for any count.
///
/// ```
/// let p = vkbrdf::fit::sample_pairs(1000, 80.0, 1);
/// assert_eq!(p.len(), 6000);
/// let c80 = 80f32.to_radians().cos();
/// assert!(p.chunks(3).all(|v| v[2] >= c80 - 1e-6));
/// ```
pub fn sample_pairs(n: usize, theta_max_deg: f64, seed: u32) -> Vec<f32> {
    // φ_4: the root of x⁵ = x + 1, R2's generator in four dimensions.
    let g = 1.167_303_978_261_418_7_f64;
    let a = [
        1.0 / g,
        1.0 / (g * g),
        1.0 / (g * g * g),
        1.0 / (g * g * g * g),
    ];
    let shift = (f64::from(seed) * 0.618_033_988_749_894_9).fract();
    let zmin = theta_max_deg.to_radians().cos().clamp(0.0, 1.0);
    let dir = |u: f64, v: f64| {
        let z = 1.0 - u * (1.0 - zmin);
        let s = (1.0 - z * z).max(0.0).sqrt();
        let p = std::f64::consts::TAU * v;
        [s * p.cos(), s * p.sin(), z]
    };
    let mut out = Vec::with_capacity(n * 6);
    for k in 0..n {
        let u: Vec<f64> = a
            .iter()
            .map(|ai| (0.5 + shift + ai * (k as f64 + 1.0)).fract())
            .collect();
        let (wi, wo) = (dir(u[0], u[1]), dir(u[2], u[3]));
        out.extend([wi[0], wi[1], wi[2], wo[0], wo[1], wo[2]].map(|x| x as f32));
    }
    out
}

/// Which pairs a fit compares the model and the data at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleSet {
    /// [`sample_pairs`]: uniform in solid angle, so each metric is the plain mean.
    Uniform,
    /// [`merl_bin_pairs`]: MERL's own bins, each counted once (MERL's measure, as bbm's metrics
    /// on MERL files), not solid angle.
    MerlBins,
}

impl SampleSet {
    /// The set's pairs (`n` and `seed` apply to the uniform set only).
    pub fn pairs(self, n: usize, theta_max_deg: f64, seed: u32) -> Vec<f32> {
        match self {
            SampleSet::Uniform => sample_pairs(n, theta_max_deg, seed),
            SampleSet::MerlBins => merl_bin_pairs(theta_max_deg),
        }
    }
}

/// How far inside its bin ([`merl_bin_pairs`]) a bin's sample point is taken, in bins.
pub const BIN_INSIDE: f64 = 0.02;

/// MERL's bins as a sample set (`fit --samples bins`): each bin at its sampling point (its index
/// coordinates in θh, θd and φd, the lower edge, where an exporter evaluates a model and MERL's
/// reader places the value) moved [`BIN_INSIDE`] of a bin inwards, so a nearest-bin lookup in f32
/// returns that bin and not its neighbour; the bins with both
/// directions within `theta_max_deg` of the normal, in an order whose every prefix is spread over
/// the table (a stride of about the golden ratio through them), so the probes' share of it stays
/// representative.
///
/// ```
/// let p = vkbrdf::fit::merl_bin_pairs(80.0);
/// let n = p.len() / 6;
/// assert!(n > 500_000 && n < vkbrdf::measured::merl::N);
/// ```
pub fn merl_bin_pairs(theta_max_deg: f64) -> Vec<f32> {
    use crate::measured::merl::{N_PD, N_TD, N_TH, rusinkiewicz};
    use std::f64::consts::{FRAC_PI_2, PI};
    let zmin = theta_max_deg.to_radians().cos().max(1e-6);
    let mut bins = Vec::new();
    for i in 0..N_TH {
        let th = ((i as f64 + BIN_INSIDE) / N_TH as f64).powi(2) * FRAC_PI_2;
        for j in 0..N_TD {
            let td = (j as f64 + BIN_INSIDE) / N_TD as f64 * FRAC_PI_2;
            for k in 0..N_PD {
                let pd = (k as f64 + BIN_INSIDE) / N_PD as f64 * PI;
                let (wi, wo) = rusinkiewicz(th, td, pd);
                if wi.z >= zmin && wo.z >= zmin {
                    bins.push([wi.x, wi.y, wi.z, wo.x, wo.y, wo.z].map(|x| x as f32));
                }
            }
        }
    }
    let n = bins.len().max(1);
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut stride = ((n as f64 * 0.618_033_988_749_894_9) as usize).max(1);
    while gcd(stride, n) != 1 {
        stride += 1;
    }
    (0..bins.len())
        .flat_map(|t| bins[(t * stride) % n])
        .collect()
}

/// One free parameter: a model's `--set` name (or `roughness`, the grid's perceptual r), its
/// channels (one value for all three in an RGB parameter's grey fit is not done: each channel is
/// its own coordinate), its box and whether it is searched in log scale.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Free {
    /// The name `--set` takes, or `roughness`.
    pub name: String,
    /// 1 or 3 coordinates.
    pub channels: usize,
    /// Lower end of the box.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Searched in log scale (a range over decades).
    pub log: bool,
}

impl Free {
    /// The parameter's value at `t` of its unit interval (clamped to it): linear, or geometric
    /// where [`Free::log`], kept inside [lo, hi] (exp(ln hi) can round past hi).
    ///
    /// ```
    /// let f = vkbrdf::fit::Free { name: "specular".into(), channels: 1, lo: 1e-4, hi: 100.0, log: true };
    /// assert_eq!(f.value(1.0), 100.0);
    /// assert!((f.value(0.5) - 0.1).abs() < 1e-12);
    /// ```
    pub fn value(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, 1.0);
        let v = if self.log {
            (self.lo.ln() + t * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + t * (self.hi - self.lo)
        };
        v.clamp(self.lo, self.hi)
    }
}

/// The parameters `model` reads, term by term, in catalogue order.
pub fn model_params(model: &Model) -> Vec<&'static str> {
    let k = model.variant_key();
    let mut names: Vec<&'static str> = Vec::new();
    for list in [
        k.diffuse.params(),
        k.specular.params(),
        if k.specular == crate::model::Specular::Microfacet {
            k.ndf.params()
        } else {
            &[]
        },
        k.fresnel.params(),
        k.weighting.params(),
        k.ms.params(),
    ] {
        for n in list {
            if !names.contains(n) {
                names.push(n);
            }
        }
    }
    names
}

/// The free set: `names` as given (`all`, or none given: every continuous parameter the model's
/// terms read, and roughness), each checked against the model. Returns the set and notes on what
/// was fixed: `metallic` at its value where `f0` is free (f0 replaces the metallic mix, so the two
/// cannot be identified together) or the model has no f0 (metallic then only scales the diffuse,
/// as albedo does), `exponent` unless named (it overrides the roughness map), the
/// anisotropic parameters unless named (an isotropic fit).
pub fn free_set(model: &Model, names: Option<&[String]>) -> Result<(Vec<Free>, Vec<String>)> {
    if model.is_measured() {
        return Err(Error::invalid(format!(
            "{}: a measured file has no parameters to fit (it is the data: --data)",
            model.name
        )));
    }
    let mut notes = Vec::new();
    let reads: Vec<String> = match &model.user {
        Some(u) => u
            .brdf
            .params
            .iter()
            .filter(|p| {
                matches!(
                    p.kind,
                    crate::model::user::UserKind::Float { .. }
                        | crate::model::user::UserKind::Color
                )
            })
            .map(|p| p.name.clone())
            .collect(),
        None => {
            let mut v: Vec<String> = model_params(model)
                .into_iter()
                .filter(|n| {
                    PARAMS
                        .iter()
                        .find(|p| p.name == *n)
                        .is_some_and(|p| !p.choice)
                })
                .map(String::from)
                .collect();
            v.push("roughness".into());
            v
        }
    };
    let wanted: Vec<String> = match names {
        Some(n) if !(n.len() == 1 && n[0] == "all") => {
            for x in n {
                if !reads.contains(x) {
                    return Err(Error::invalid(format!(
                        "--free {x}: model {} does not read it (it reads {})",
                        model.name,
                        reads.join(", ")
                    )));
                }
            }
            n.to_vec()
        }
        given => {
            let mut v = reads.clone();
            let f0 = v.iter().any(|x| x == "f0");
            let albedo = v.iter().any(|x| x == "albedo");
            // metallic where f0 is free (f0 replaces the metallic mix) or where the model has no
            // f0 (metallic then only scales the diffuse, as albedo does), then, unless `all`, the
            // parameters a default fit leaves as they are.
            let mut fixed: Vec<&str> = if f0 || albedo {
                vec!["metallic"]
            } else {
                vec![]
            };
            if given.is_none() {
                fixed.extend([
                    "exponent",
                    "anisotropy",
                    "alpha_x",
                    "alpha_y",
                    "f90",
                    "oren_nayar_l2",
                    "blinn_norm",
                    "tangent_rotation",
                    "gamma",
                ]);
            }
            for d in fixed {
                if v.iter().any(|x| x == d) {
                    v.retain(|x| x != d);
                    notes.push(format!("{d} fixed at its value"));
                }
            }
            v
        }
    };
    if wanted.iter().any(|x| x == "f0") && wanted.iter().any(|x| x == "metallic") {
        return Err(Error::invalid(
            "--free f0 and metallic together: f0 replaces the metallic mix, so they cannot be told apart (free one)",
        ));
    }
    if !reads.iter().any(|x| x == "f0")
        && wanted.iter().any(|x| x == "albedo")
        && wanted.iter().any(|x| x == "metallic")
    {
        return Err(Error::invalid(format!(
            "--free albedo and metallic together: model {} has no f0, so metallic only scales the diffuse, as albedo does, and they cannot be told apart (free one)",
            model.name
        )));
    }
    if wanted.iter().any(|x| x == "exponent") && wanted.iter().any(|x| x == "roughness") {
        return Err(Error::invalid(
            "--free exponent and roughness together: the exponent overrides the roughness map (free one)",
        ));
    }
    let mut out = Vec::new();
    for name in wanted {
        if name == "roughness" {
            out.push(Free {
                name,
                channels: 1,
                lo: 0.01,
                hi: 1.0,
                log: true,
            });
            continue;
        }
        if let Some(u) = &model.user {
            let (_, p) = u.brdf.param(&name)?;
            let (lo, hi, ch) = match p.kind {
                crate::model::user::UserKind::Float { min, max } => (min, max, 1),
                _ => (0.0, 1.0, 3),
            };
            out.push(Free {
                log: lo > 0.0 && hi / lo > 100.0,
                name,
                channels: ch,
                lo,
                hi,
            });
            continue;
        }
        let p = PARAMS
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::invalid(format!("--free {name}: no such parameter")))?;
        let lo = if p.min_exclusive || (p.min <= 0.0 && p.max / 1e-3 > 1e4) {
            p.min.max(1e-4)
        } else {
            p.min
        };
        // Ashikhmin-Shirley's specular is its reflectance R_s, at most 1 (the material refuses more).
        let coupled = matches!(model.specular, crate::model::Specular::AshikhminShirley)
            || matches!(model.diffuse, crate::model::Diffuse::AshikhminShirley);
        let hi = if name == "specular" && coupled {
            1.0
        } else {
            p.max
        };
        out.push(Free {
            log: lo > 0.0 && hi / lo > 100.0,
            name,
            channels: p.channels,
            lo,
            hi,
        });
    }
    if out.is_empty() {
        return Err(Error::invalid("nothing to fit: the free set is empty"));
    }
    Ok((out, notes))
}

/// What a fit does.
#[derive(Clone, Debug, Serialize)]
pub struct FitOptions {
    /// The metric minimised.
    pub metric: Metric,
    /// Direction pairs in the sample set.
    pub samples: usize,
    /// Polar cut-off of both directions, degrees.
    pub theta_max: f64,
    /// Starts of the local optimiser: the best of `starts` × [`SCREEN_PER_START`] points of the
    /// box, screened in one batch.
    pub starts: usize,
    /// Iterations per start: Levenberg-Marquardt's evaluations are at most this (each one batch of
    /// the point and its finite-difference neighbours); Nelder-Mead's iterations (its polish of
    /// the best gets as many again).
    pub iterations: u64,
    /// The sample set's seed.
    pub seed: u32,
    /// The local optimiser.
    pub optimiser: Optimiser,
    /// The sample set (its pairs are [`Data::pairs`]; this names its measure in the result).
    pub sample_set: SampleSet,
}

/// Points screened per start: the start set is the best `starts` of `starts` × this many R_d
/// points of the box, all evaluated in one batch.
pub const SCREEN_PER_START: usize = 16;

/// The local optimiser of a fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Optimiser {
    /// Levenberg-Marquardt (the `levenberg-marquardt` crate) on the metric's residuals, the box
    /// mapped by x = (1 + sin y) / 2 (MINUIT's bounded transform), the Jacobian by forward
    /// differences: a point and its neighbours are one batch, one dispatch (the default).
    Lm,
    /// Nelder-Mead (the `argmin` crate), one dispatch per point, restarted from the best while
    /// that gains.
    NelderMead,
}

impl Optimiser {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Optimiser::Lm => "lm",
            Optimiser::NelderMead => "nelder-mead",
        }
    }
}

impl std::str::FromStr for Optimiser {
    type Err = Error;
    fn from_str(s: &str) -> Result<Optimiser> {
        match s {
            "lm" => Ok(Optimiser::Lm),
            "nelder-mead" => Ok(Optimiser::NelderMead),
            _ => Err(Error::invalid(format!(
                "unknown optimiser `{s}`; optimisers: lm, nelder-mead"
            ))),
        }
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            metric: Metric::LowLog,
            samples: 8192,
            theta_max: 90.0,
            starts: 32,
            iterations: 400,
            seed: 1,
            optimiser: Optimiser::Lm,
            sample_set: SampleSet::Uniform,
        }
    }
}

/// A fit's result.
#[derive(Clone, Debug, Serialize)]
pub struct FitResult {
    /// The data's name.
    pub data: String,
    /// The model fitted.
    pub model: String,
    /// The metric minimised.
    pub metric: Metric,
    /// Fitted values by name (`roughness` included), one or three each.
    pub params: BTreeMap<String, Vec<f64>>,
    /// The free parameters with their boxes, in the optimiser's order.
    pub free: Vec<Free>,
    /// The metric at the fit.
    pub error: f64,
    /// Every metric at the fit.
    pub errors: BTreeMap<String, f64>,
    /// Starts run.
    pub starts: usize,
    /// The local optimiser.
    pub optimiser: Optimiser,
    /// Model evaluations (each over the whole sample set).
    pub evaluations: usize,
    /// Device dispatches (a batch of points is one).
    pub dispatches: usize,
    /// BRDF values computed: each evaluation's pairs (the probes use a share of the samples).
    pub values: usize,
    /// Wall seconds.
    pub seconds: f64,
    /// Device.
    pub device: String,
    /// The `--set`s and `--roughness` that evaluate the fitted model.
    pub command: String,
    /// What was fixed and why.
    pub notes: Vec<String>,
    /// The sample set and its measure.
    pub samples: String,
}

/// A point of the free parameters' box as a model: the model with its `--set`s, the roughness,
/// and each free parameter's values by name.
struct Candidate {
    model: Model,
    roughness: f64,
    values: Vec<(String, Vec<f64>)>,
}

/// The model at point `x` of the unit box of `free`.
fn at(model: &Model, free: &[Free], x: &[f64]) -> Result<Candidate> {
    let mut m = model.clone();
    let mut r = 0.5;
    let mut k = 0;
    let mut vals = Vec::new();
    for f in free {
        let v: Vec<f64> = (0..f.channels).map(|c| f.value(x[k + c])).collect();
        k += f.channels;
        if f.name == "roughness" {
            r = v[0];
        } else {
            m.set(&f.name, &v)?;
        }
        vals.push((f.name.clone(), v));
    }
    Ok(Candidate {
        model: m,
        roughness: r,
        values: vals,
    })
}

/// The data's values at `pairs` (a measured file, or any model at roughness `data_r`).
pub fn data_values(ev: &Evaluator, data: &Model, data_r: f64, pairs: &[f32]) -> Result<Vec<f32>> {
    let mat = ev.prepare(data)?;
    let row = if data.is_user() || data.is_measured() {
        [[0.0f32; 4]]
    } else {
        [crate::grid::rough_table(&crate::grid::rough_values(&[data_r], false))[0]]
    };
    Ok(ev.eval_vectors(&mat, pairs, &row)?.values)
}

#[derive(Clone, Copy)]
struct Problem<'a> {
    ev: &'a Evaluator,
    model: &'a Model,
    free: &'a [Free],
    pairs: &'a [f32],
    /// The metric with the data's side computed.
    prep: &'a metric::Prepared,
    evals: &'a AtomicUsize,
    dispatches: &'a AtomicUsize,
    /// BRDF values computed (points × their pairs).
    values: &'a AtomicUsize,
    /// The first error other than a candidate the model refuses (the device's): the run stops
    /// with it (the optimisers themselves would panic on an `Err` or go on without it).
    failed: &'a std::sync::Mutex<Option<Error>>,
    /// The best point seen by any evaluation and its metric.
    best: &'a std::sync::Mutex<Option<(Vec<f64>, f64)>>,
    /// Where the points go when several optimisers run at once: one dispatch for all of them.
    batch: Option<&'a Batcher<'a>>,
}

/// Points from several optimisers, each on its own thread, gathered into one dispatch: a
/// submission waits until every optimiser still running has submitted (or finished), then the
/// last one in evaluates them all. An optimiser's values do not depend on what shares its
/// dispatch (each row is its own), so the runs are what they would be one by one.
struct Batcher<'a> {
    p: Problem<'a>,
    state: std::sync::Mutex<BatchState>,
    ready: std::sync::Condvar,
}

/// Each point's values (RGB per pair), `None` where the model refuses the point.
type PointValues = Vec<Option<Vec<f32>>>;

/// Each point's residuals and metric, `None` where the model refuses the point.
type PointResiduals = Vec<Option<(Vec<f64>, f64)>>;

#[derive(Default)]
struct BatchState {
    /// Optimisers still running.
    active: usize,
    /// Submissions waiting: (ticket, points).
    pending: Vec<(usize, Vec<Vec<f64>>)>,
    /// Answers by ticket.
    done: BTreeMap<usize, std::result::Result<PointValues, String>>,
    next: usize,
}

impl<'a> Batcher<'a> {
    fn new(p: Problem<'a>, active: usize) -> Batcher<'a> {
        Batcher {
            p,
            state: std::sync::Mutex::new(BatchState {
                active,
                ..BatchState::default()
            }),
            ready: std::sync::Condvar::new(),
        }
    }

    /// Evaluates every waiting submission in one dispatch (the lock is held: the others wait).
    fn flush(&self, st: &mut BatchState) {
        let pending = std::mem::take(&mut st.pending);
        if pending.is_empty() {
            return;
        }
        let all: Vec<Vec<f64>> = pending.iter().flat_map(|(_, xs)| xs.clone()).collect();
        let got = self.p.dispatch_values(&all);
        let mut at = 0;
        for (ticket, xs) in pending {
            let answer = match &got {
                Ok(v) => Ok(v[at..at + xs.len()].to_vec()),
                Err(e) => Err(e.to_string()),
            };
            at += xs.len();
            st.done.insert(ticket, answer);
        }
        self.ready.notify_all();
    }

    fn submit(&self, xs: &[Vec<f64>]) -> Result<PointValues> {
        let poisoned = || Error::invalid("a fit's batch was poisoned");
        let mut st = self.state.lock().map_err(|_| poisoned())?;
        let ticket = st.next;
        st.next += 1;
        st.pending.push((ticket, xs.to_vec()));
        if st.pending.len() >= st.active {
            self.flush(&mut st);
        }
        loop {
            if let Some(a) = st.done.remove(&ticket) {
                return a.map_err(Error::invalid);
            }
            st = self.ready.wait(st).map_err(|_| poisoned())?;
        }
    }

    /// An optimiser is done: the others no longer wait for it.
    fn leave(&self) {
        if let Ok(mut st) = self.state.lock() {
            st.active = st.active.saturating_sub(1);
            if st.active > 0 && st.pending.len() >= st.active {
                self.flush(&mut st);
            }
        }
    }
}

impl Problem<'_> {
    /// The model's values at each point of the unit box in one batch (one dispatch per variant
    /// among them); `None` for a point the model refuses.
    fn values(&self, xs: &[Vec<f64>]) -> Result<PointValues> {
        match self.batch {
            Some(b) => b.submit(xs),
            None => self.dispatch_values(xs),
        }
    }

    /// [`Problem::values`] in a dispatch of its own.
    fn dispatch_values(&self, xs: &[Vec<f64>]) -> Result<PointValues> {
        let mut mats = Vec::new();
        let mut rows = Vec::new();
        let mut at_row = Vec::with_capacity(xs.len());
        for x in xs {
            match at(self.model, self.free, x) {
                Ok(c) => {
                    at_row.push(Some(mats.len()));
                    rows.push(if c.model.is_user() {
                        [c.roughness as f32, 0.0, 0.0, 0.0]
                    } else {
                        crate::grid::rough_table(&crate::grid::rough_values(&[c.roughness], false))
                            [0]
                    });
                    mats.push(self.ev.prepare(&c.model)?);
                }
                Err(_) => at_row.push(None),
            }
        }
        let per = self.pairs.len() / 2;
        let run = if mats.is_empty() {
            None
        } else {
            self.evals.fetch_add(mats.len(), Ordering::Relaxed);
            self.values
                .fetch_add(mats.len() * self.pairs.len() / 6, Ordering::Relaxed);
            let run = self.ev.eval_batch(&mats, self.pairs, &rows)?;
            self.dispatches
                .fetch_add(run.chunks.max(1), Ordering::Relaxed);
            Some(run.values)
        };
        Ok(at_row
            .into_iter()
            .map(|r| {
                r.zip(run.as_ref())
                    .map(|(j, v)| v[j * per..(j + 1) * per].to_vec())
            })
            .collect())
    }

    /// The residuals ([`metric::Prepared::residuals`]) and the metric at each point, in
    /// parallel; `None` where the model refuses the point.
    fn residuals(&self, xs: &[Vec<f64>]) -> Result<PointResiduals> {
        use rayon::prelude::*;
        let vals = self.values(xs)?;
        Ok(vals
            .par_iter()
            .map(|v| {
                v.as_ref().map(|v| {
                    let mut r = vec![0.0; v.len()];
                    let c = self.prep.residuals(v, &mut r);
                    (r, if c.is_nan() { f64::INFINITY } else { c })
                })
            })
            .collect())
    }

    /// The metric at each point (+∞ where the model refuses it), each kept as the best if it is.
    fn costs(&self, xs: &[Vec<f64>]) -> Result<Vec<f64>> {
        let costs: Vec<f64> = self
            .residuals(xs)?
            .into_iter()
            .map(|r| r.map_or(f64::INFINITY, |r| r.1))
            .collect();
        for (x, &c) in xs.iter().zip(&costs) {
            self.keep(x, c);
        }
        Ok(costs)
    }

    fn keep(&self, x: &[f64], c: f64) {
        if let Ok(mut b) = self.best.lock()
            && c.is_finite()
            && b.as_ref().is_none_or(|b| c < b.1)
        {
            *b = Some((x.iter().map(|v| v.clamp(0.0, 1.0)).collect(), c));
        }
    }

    fn fail(&self, e: Error) {
        if let Ok(mut f) = self.failed.lock() {
            f.get_or_insert(e);
        }
    }

    fn take_failure(&self) -> Result<()> {
        match self.failed.lock().ok().and_then(|mut f| f.take()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl argmin::core::CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        match self.costs(std::slice::from_ref(x)) {
            Ok(c) => Ok(c[0]),
            Err(e) => {
                let msg = e.to_string();
                self.fail(e);
                Err(argmin::core::Error::msg(msg))
            }
        }
    }
}

/// Nelder-Mead from `x0` with an initial simplex of `step` along each axis.
fn nelder_mead(p: &Problem<'_>, x0: &[f64], step: f64, iters: u64) -> Result<(Vec<f64>, f64)> {
    use argmin::core::{Executor, State};
    use argmin::solver::neldermead::NelderMead;
    let mut simplex = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut v = x0.to_vec();
        v[i] = if v[i] + step <= 1.0 {
            v[i] + step
        } else {
            v[i] - step
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-12)
        .map_err(|e| Error::invalid(e.to_string()))?;
    let res = Executor::new(*p, solver)
        .configure(|s| s.max_iters(iters))
        .run();
    p.take_failure()?;
    let res = res.map_err(|e| Error::invalid(format!("the optimiser stopped: {e}")))?;
    let st = res.state();
    let best = st
        .get_best_param()
        .cloned()
        .ok_or_else(|| Error::invalid("the optimiser returned no point"))?;
    Ok((
        best.iter().map(|x| x.clamp(0.0, 1.0)).collect(),
        st.get_best_cost(),
    ))
}

/// Forward-difference step in the transformed coordinate y (x = (1 + sin y) / 2): the values are
/// f32, so a step much smaller loses the derivative to rounding, one much larger to curvature.
const LM_STEP: f64 = 1e-3;

/// Levenberg-Marquardt stops when a step changes the metric, or the point, by less than this
/// relative: the values are f32 (a relative rounding of 6e-8), so closer than that is noise.
pub const LM_FTOL: f64 = 1e-7;

/// The unit box's coordinate of y.
fn unit_of(y: f64) -> f64 {
    0.5 * (1.0 + y.sin())
}

/// Levenberg-Marquardt's view of a fit: at each point y it evaluates the residuals r at y and at
/// y + h e_k for each coordinate k in one batch, and hands the crate the problem compressed to
/// n + 1 rows: with J = (r_k − r)/h, G = JᵀJ = RᵀR (Cholesky) and c = R⁻ᵀ Jᵀ r, the residuals
/// (c, √(‖r‖² − ‖c‖²)) and the Jacobian (R; 0) give the same ‖r‖², the same Jᵀr and JᵀJ, so the
/// same steps, at the cost of an n × n factorisation instead of a QR of m = 3 × samples rows.
struct Lm<'a> {
    p: &'a Problem<'a>,
    y: nalgebra::DVector<f64>,
    /// Compressed residuals and Jacobian at y (None: the model refused y, or the device failed).
    at: Option<(nalgebra::DVector<f64>, nalgebra::DMatrix<f64>)>,
    /// The best point this run has seen, and its metric.
    best: Option<(Vec<f64>, f64)>,
}

impl Lm<'_> {
    fn evaluate(&mut self) {
        let n = self.y.len();
        let x0: Vec<f64> = self.y.iter().map(|&y| unit_of(y)).collect();
        let mut xs = vec![x0.clone()];
        for k in 0..n {
            let mut x = x0.clone();
            x[k] = unit_of(self.y[k] + LM_STEP);
            xs.push(x);
        }
        self.at = match self.p.residuals(&xs) {
            Err(e) => {
                self.p.fail(e);
                None
            }
            Ok(res) => res[0].as_ref().and_then(|(r0, c0)| {
                self.p.keep(&x0, *c0);
                if self.best.as_ref().is_none_or(|b| *c0 < b.1) && c0.is_finite() {
                    self.best = Some((x0.clone(), *c0));
                }
                // Differences (r_k − r)/h; a neighbour the model refuses leaves its column zero.
                let cols: Vec<Vec<f64>> = res[1..]
                    .iter()
                    .map(|rk| match rk {
                        Some((rk, _)) => {
                            rk.iter().zip(r0).map(|(a, b)| (a - b) / LM_STEP).collect()
                        }
                        None => vec![0.0; r0.len()],
                    })
                    .collect();
                compress(r0, &cols)
            }),
        };
    }
}

/// The n + 1 residuals and (n + 1) × n Jacobian equivalent to `r` with Jacobian columns `cols`
/// (see [`Lm`]). G gets a ridge of 1e-12 of its largest diagonal where it is singular (a column
/// of zeros at a face of the box): then ‖c‖² ≤ ‖r‖² still, and the rest stays real.
fn compress(
    r: &[f64],
    cols: &[Vec<f64>],
) -> Option<(nalgebra::DVector<f64>, nalgebra::DMatrix<f64>)> {
    let n = cols.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut g = nalgebra::DMatrix::zeros(n, n);
    for a in 0..n {
        for b in 0..=a {
            let v = dot(&cols[a], &cols[b]);
            g[(a, b)] = v;
            g[(b, a)] = v;
        }
    }
    let jr = nalgebra::DVector::from_iterator(n, cols.iter().map(|c| dot(c, r)));
    let rr = dot(r, r);
    let top = (0..n)
        .map(|k| g[(k, k)])
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let chol = nalgebra::Cholesky::new(g.clone()).or_else(|| {
        nalgebra::Cholesky::new(g + nalgebra::DMatrix::identity(n, n) * (1e-12 * top))
    })?;
    let rt = chol.l(); // G = L Lᵀ, R = Lᵀ
    let c = rt.solve_lower_triangular(&jr)?;
    let rest = (rr - c.norm_squared()).max(0.0).sqrt();
    let mut res = nalgebra::DVector::zeros(n + 1);
    res.rows_mut(0, n).copy_from(&c);
    res[n] = rest;
    let mut jac = nalgebra::DMatrix::zeros(n + 1, n);
    jac.view_mut((0, 0), (n, n)).copy_from(&rt.transpose());
    Some((res, jac))
}

impl levenberg_marquardt::LeastSquaresProblem<f64, nalgebra::Dyn, nalgebra::Dyn> for Lm<'_> {
    type ResidualStorage = nalgebra::storage::Owned<f64, nalgebra::Dyn>;
    type JacobianStorage = nalgebra::storage::Owned<f64, nalgebra::Dyn, nalgebra::Dyn>;
    type ParameterStorage = nalgebra::storage::Owned<f64, nalgebra::Dyn>;

    fn set_params(&mut self, y: &nalgebra::DVector<f64>) {
        self.y.copy_from(y);
        self.evaluate();
    }

    fn params(&self) -> nalgebra::DVector<f64> {
        self.y.clone()
    }

    fn residuals(&self) -> Option<nalgebra::DVector<f64>> {
        self.at.as_ref().map(|a| a.0.clone())
    }

    fn jacobian(&self) -> Option<nalgebra::DMatrix<f64>> {
        self.at.as_ref().map(|a| a.1.clone())
    }
}

/// Levenberg-Marquardt from `x0` (a point of the unit box) for at most `evals` evaluations (in
/// whole units of n + 1, the crate's patience). Returns the best point it saw (also offered to
/// the problem's best).
fn levenberg_marquardt(p: &Problem<'_>, x0: &[f64], evals: u64) -> Result<Option<(Vec<f64>, f64)>> {
    let y0: Vec<f64> = x0
        .iter()
        .map(|&x| (2.0 * x.clamp(0.0, 1.0) - 1.0).asin())
        .collect();
    let mut lm = Lm {
        p,
        y: nalgebra::DVector::from_vec(y0),
        at: None,
        best: None,
    };
    lm.evaluate();
    p.take_failure()?;
    let n = x0.len() as u64;
    let patience = (evals / (n + 1)).max(1) as usize;
    let (lm, _) = levenberg_marquardt::LevenbergMarquardt::new()
        .with_patience(patience)
        .with_ftol(LM_FTOL)
        .with_xtol(LM_FTOL)
        .minimize(lm);
    p.take_failure()?;
    Ok(lm.best)
}

/// Short Levenberg-Marquardt runs from every start at once, each on its own thread, their points
/// evaluated together ([`Batcher`]): one dispatch per step for all of them. Returns each run's
/// best point.
fn probe_all(p: &Problem<'_>, starts: &[&[f64]], evals: u64) -> Result<Vec<(Vec<f64>, f64)>> {
    let b = Batcher::new(*p, starts.len());
    let q = Problem {
        batch: Some(&b),
        ..*p
    };
    let found = std::thread::scope(|sc| {
        let runs: Vec<_> = starts
            .iter()
            .map(|x0| {
                let (q, b) = (&q, &b);
                sc.spawn(move || {
                    // Leaves the batch however the run ends (a panic included), so no other
                    // run waits for it.
                    struct Leave<'b, 'a>(&'b Batcher<'a>);
                    impl Drop for Leave<'_, '_> {
                        fn drop(&mut self) {
                            self.0.leave();
                        }
                    }
                    let _leave = Leave(b);
                    levenberg_marquardt(q, x0, evals)
                })
            })
            .collect();
        runs.into_iter()
            .map(|h| {
                h.join()
                    .map_err(|_| Error::invalid("a fit's optimiser thread panicked"))?
            })
            .collect::<Result<Vec<_>>>()
    })?;
    p.take_failure()?;
    Ok(found.into_iter().flatten().collect())
}

/// The starts among screened points: the best by cost, then the best of those at least
/// [`START_SPREAD`] (RMS over the unit box's coordinates) from every start taken, until `k` are
/// taken or none is that far, the rest by cost alone. The best points of a screen crowd into one
/// basin; starts spread over the box are what find the others (the critical distance of
/// Rinnooy Kan & Timmer's multi-level single linkage, fixed here).
fn diverse_starts(xs: &[Vec<f64>], costs: &[f64], k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    let dist = |a: &[f64], b: &[f64]| {
        (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len().max(1) as f64)
            .sqrt()
    };
    let mut taken: Vec<usize> = Vec::new();
    for &i in &order {
        if taken.len() == k {
            break;
        }
        if taken.iter().all(|&j| dist(&xs[i], &xs[j]) >= START_SPREAD) {
            taken.push(i);
        }
    }
    for &i in &order {
        if taken.len() == k {
            break;
        }
        if !taken.contains(&i) {
            taken.push(i);
        }
    }
    taken
}

/// How far apart ([`diverse_starts`]) two starts are kept, in RMS unit-box coordinates.
pub const START_SPREAD: f64 = 0.25;

/// Probed starts polished to convergence on the whole sample set, together: the probes' subset
/// can rank the right basin a little behind another.
pub const POLISHED: usize = 4;

/// The share of the sample set the screen and the probes of Levenberg-Marquardt's starts use
/// (its first pairs, at least [`PROBE_MIN`], at most [`PROBE_MAX`]): ranking starts needs far fewer samples than the
/// polish, and each probe step then costs an eighth.
pub const PROBE_SHARE: usize = 8;

/// The fewest pairs a probe uses (all of a smaller set).
pub const PROBE_MIN: usize = 512;

/// The most pairs a probe uses: ranking needs no more, and a screen of many points stays small.
pub const PROBE_MAX: usize = 16384;

/// Pairs of a probe for a sample set of `n`.
fn probe_samples(n: usize) -> usize {
    (n / PROBE_SHARE).clamp(PROBE_MIN, PROBE_MAX).min(n)
}

/// Evaluations of each start's short Levenberg-Marquardt run before the best of them is run to
/// convergence: a few steps put a start near the bottom of its basin, which is what ranks them.
pub const PROBE_EVALS: u64 = 8;

/// The material a fit matches: its name, and its RGB values at the sample set's pairs.
#[derive(Clone, Copy, Debug)]
pub struct Data<'a> {
    /// Its name (a file or a model spec).
    pub name: &'a str,
    /// RGB per pair.
    pub values: &'a [f32],
    /// The sample set ([`sample_pairs`]): ω_i then ω_o, 6 floats a pair.
    pub pairs: &'a [f32],
}

/// Fits `model`'s free parameters (`free`, with the notes of what was fixed: [`free_set`]) to
/// `data` by `opts.metric`.
pub fn fit(
    ev: &Evaluator,
    data: Data<'_>,
    model: &Model,
    (free, notes): (&[Free], Vec<String>),
    opts: &FitOptions,
) -> Result<FitResult> {
    let (data_name, data_vals, pairs) = (data.name, data.values, data.pairs);
    let t0 = std::time::Instant::now();
    if data_vals.len() != pairs.len() / 2 {
        return Err(Error::invalid("the data has one RGB value per pair"));
    }
    let dims: usize = free.iter().map(|f| f.channels).sum();
    let evals = AtomicUsize::new(0);
    let dispatches = AtomicUsize::new(0);
    let computed = AtomicUsize::new(0);
    let failed = std::sync::Mutex::new(None);
    let best = std::sync::Mutex::new(None);
    let prep = opts.metric.prepare(data_vals, pairs);
    let p = Problem {
        ev,
        model,
        free,
        pairs,
        prep: &prep,
        evals: &evals,
        dispatches: &dispatches,
        values: &computed,
        failed: &failed,
        best: &best,
        batch: None,
    };
    // The start set: the best `starts` of an R_d sequence over the box (Roberts 2018), away from
    // its faces, all screened in one batch.
    let phi = {
        let mut x = 2.0f64;
        for _ in 0..64 {
            x = (1.0 + x).powf(1.0 / (dims as f64 + 1.0));
        }
        x
    };
    let starts = opts.starts.max(1);
    // The most values held at once, each 12 bytes of RGB and 24 of residuals: the screen, every
    // probe's point and neighbours, or the polishes' on all samples (judged before any work).
    let m = probe_samples(pairs.len() / 6);
    let held = (starts * SCREEN_PER_START * m)
        .max(starts * (dims + 1) * m)
        .max(POLISHED.min(starts) * (dims + 1) * pairs.len() / 6);
    crate::grid::within_budget("this fit's batches", held as u128 * 36)?;
    let screen: Vec<Vec<f64>> = (0..starts * SCREEN_PER_START)
        .map(|s| {
            (0..dims)
                .map(|d| 0.1 + 0.8 * (0.5 + (s as f64 + 1.0) * phi.powi(-(d as i32 + 1))).fract())
                .collect()
        })
        .collect();
    // The screen and the probes run on the sample set's first PROBE_SHARE (R2 points: any prefix
    // is spread evenly), the polish on all of it.
    let prep_probe = opts.metric.prepare(&data_vals[..3 * m], &pairs[..6 * m]);
    let probe_best = std::sync::Mutex::new(None);
    let probe = Problem {
        pairs: &pairs[..6 * m],
        prep: &prep_probe,
        best: &probe_best,
        ..p
    };
    let screener = if opts.optimiser == Optimiser::Lm {
        &probe
    } else {
        &p
    };
    let costs = screener.costs(&screen)?;
    let order = diverse_starts(&screen, &costs, starts);
    let best_now = || best.lock().ok().and_then(|b| b.clone());
    let refused = || {
        Error::invalid(format!(
            "model {} refused every point of the free parameters' box",
            model.name
        ))
    };
    if opts.optimiser == Optimiser::Lm {
        // Each start a few steps on the probe's samples, then the best points they reached to
        // convergence on all of them.
        let from: Vec<&[f64]> = order.iter().map(|&s| &screen[s][..]).collect();
        let mut probed = probe_all(&probe, &from, PROBE_EVALS.min(opts.iterations))?;
        if probed.is_empty() {
            return Err(refused());
        }
        probed.sort_by(|a, b| a.1.total_cmp(&b.1));
        let polish: Vec<&[f64]> = probed.iter().take(POLISHED).map(|b| &b.0[..]).collect();
        probe_all(&p, &polish, opts.iterations)?;
    } else {
        for &s in &order {
            nelder_mead(&p, &screen[s], 0.15, opts.iterations)?;
        }
    }
    let (mut x, mut c) = best_now().ok_or_else(refused)?;
    if opts.optimiser == Optimiser::NelderMead {
        // Restarts from the best point with a fresh simplex, while they still gain (Nelder-Mead's
        // simplex collapses before the minimum in several dimensions: the standard remedy).
        for step in [0.1, 0.05, 0.1, 0.02, 0.05, 0.01] {
            nelder_mead(&p, &x, step, opts.iterations)?;
            let (x2, c2) = best_now().unwrap_or((x.clone(), c));
            let gain = c - c2;
            (x, c) = (x2, c2);
            if gain <= 1e-6 * c.abs() && step <= 0.02 {
                break;
            }
        }
    }
    let Candidate {
        roughness: r,
        values: vals,
        ..
    } = at(model, free, &x)?;
    let fitted = p
        .values(std::slice::from_ref(&x))?
        .pop()
        .flatten()
        .ok_or_else(|| Error::invalid("the model refused the fitted point"))?;
    let errors: BTreeMap<String, f64> = Metric::ALL
        .iter()
        .map(|m| (m.name().to_string(), m.of(&fitted, data_vals, pairs)))
        .collect();
    let mut command = String::new();
    let mut params = BTreeMap::new();
    for (name, v) in vals {
        let text = v
            .iter()
            .map(|x| format!("{x:.6}"))
            .collect::<Vec<_>>()
            .join(",");
        if name == "roughness" {
            command += &format!(" --roughness {r:.6}");
        } else {
            command += &format!(" --set {name}={text}");
        }
        params.insert(name, v);
    }
    Ok(FitResult {
        data: data_name.to_string(),
        model: model.name.clone(),
        metric: opts.metric,
        params,
        free: free.to_vec(),
        error: c,
        errors,
        starts,
        optimiser: opts.optimiser,
        evaluations: evals.load(Ordering::Relaxed),
        dispatches: dispatches.load(Ordering::Relaxed),
        values: computed.load(Ordering::Relaxed),
        seconds: t0.elapsed().as_secs_f64(),
        device: ev.device().name.clone(),
        command: format!("vkbrdf eval --model {}{command}", model.name),
        notes,
        samples: match opts.sample_set {
            SampleSet::Uniform => format!(
                "{} pairs uniform in solid angle on both hemispheres (R2 points) within {}° of the normal; each metric is the mean over samples and channels",
                pairs.len() / 6,
                opts.theta_max
            ),
            SampleSet::MerlBins => format!(
                "MERL's bins at their sampling points (0.02 of a bin inside), {} with both directions within {}° of the normal; each metric is the mean over bins and channels (each bin counted once)",
                pairs.len() / 6,
                opts.theta_max
            ),
        },
    })
}

/// The fitted model of `r` (a fit of `model`): `model` with the fitted values set, and its
/// perceptual roughness (0.5 where roughness was not free).
///
/// ```no_run
/// use vkbrdf::fit::{Data, FitOptions, data_values, fit, fitted, free_set, sample_pairs};
/// use vkbrdf::{EvalOptions, Evaluator, Model};
/// let ev = Evaluator::new(&EvalOptions::default())?;
/// let model = Model::parse("diffuse=lambert,d=ggx,g=smith-correlated,f=schlick")?;
/// let pairs = sample_pairs(4096, 80.0, 1);
/// let values = data_values(&ev, &Model::preset("ue4")?, 0.5, &pairs)?;
/// let data = Data { name: "ue4", values: &values, pairs: &pairs };
/// let (free, notes) = free_set(&model, None)?;
/// let r = fit(&ev, data, &model, (&free, notes), &FitOptions::default())?;
/// let (m, rough) = fitted(&model, &r)?;
/// assert_eq!(r.params["roughness"][0], rough);
/// # let _ = m;
/// # Ok::<(), vkbrdf::Error>(())
/// ```
pub fn fitted(model: &Model, r: &FitResult) -> Result<(Model, f64)> {
    let mut m = model.clone();
    let mut rough = 0.5;
    for (name, v) in &r.params {
        if name == "roughness" {
            rough = v[0];
        } else {
            m.set(name, v)?;
        }
    }
    Ok((m, rough))
}
