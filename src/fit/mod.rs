//! Fitting a model's parameters to a material (Ngan, Durand & Matusik 2005; Löw et al. 2012; the
//! BRDF benchmark bsdfbenchmark/bbm): the material's values at a sample set of direction pairs
//! ([`SampleSet`]), the model evaluated on the device at the same pairs for batches of candidate
//! points of its free parameters' box ([`free_set`]), a metric between the two ([`metric`]), and
//! Levenberg-Marquardt (the `levenberg-marquardt` crate) from spread starts of a low-discrepancy
//! screen, the starts' steps gathered into shared dispatches ([`fit`]); Nelder-Mead (the `argmin`
//! crate) on request ([`Optimiser`]). docs/fitting.md states every rule and measures it.

mod free;
pub mod metric;
mod optimise;
mod samples;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

pub use free::{Free, free_set, model_params};
pub use metric::Metric;
pub use optimise::{
    LM_FTOL, POLISHED, PROBE_EVALS, PROBE_MAX, PROBE_MIN, PROBE_SHARE, START_SPREAD,
};
pub use samples::{BIN_INSIDE, SampleSet, merl_bin_pairs, sample_pairs};

use optimise::{Problem, diverse_starts, nelder_mead, probe_all, probe_samples};

use crate::engine::Evaluator;
use crate::error::{Error, Result};
use crate::model::Model;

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

/// The model at point `x` of the unit box of `free` (each coordinate in [0, 1], one per channel,
/// in `free`'s order) and its perceptual roughness (0.5 where roughness is not free): what a fit
/// evaluates at a point of its box.
///
/// ```
/// use vkbrdf::{Model, fit::{free_set, model_at}};
/// let m = Model::parse("diffuse=lambert,d=ggx,g=smith-correlated,f=schlick")?;
/// let (free, _) = free_set(&m, None)?;
/// let (lo, r) = model_at(&m, &free, &[0.0; 7])?;
/// assert_eq!((lo.params.albedo, r), ([0.0; 3], 0.01));
/// # Ok::<(), vkbrdf::Error>(())
/// ```
pub fn model_at(model: &Model, free: &[Free], x: &[f64]) -> Result<(Model, f64)> {
    let c = at(model, free, x)?;
    Ok((c.model, c.roughness))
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
        computed: &computed,
        failed: &failed,
        best: Some(&best),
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
    let probe = Problem {
        pairs: &pairs[..6 * m],
        prep: &prep_probe,
        best: None,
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
