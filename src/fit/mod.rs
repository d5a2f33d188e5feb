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

use crate::engine::{Evaluator, Material};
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
/// cannot be identified together), `exponent` unless named (it overrides the roughness map), the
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
            // metallic where f0 is free (f0 replaces the metallic mix), then, unless `all`, the
            // parameters a default fit leaves as they are.
            let mut fixed: Vec<&str> = if f0 { vec!["metallic"] } else { vec![] };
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
    /// Starts of the multistart.
    pub starts: usize,
    /// Nelder-Mead iterations per start (the polish of the best gets as many again).
    pub iterations: u64,
    /// The sample set's seed.
    pub seed: u32,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            metric: Metric::LowLog,
            samples: 8192,
            theta_max: 90.0,
            starts: 8,
            iterations: 400,
            seed: 1,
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
    /// The metric at the fit.
    pub error: f64,
    /// Every metric at the fit.
    pub errors: BTreeMap<String, f64>,
    /// Starts run.
    pub starts: usize,
    /// Model evaluations (each over the whole sample set).
    pub evaluations: usize,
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
        let v: Vec<f64> = (0..f.channels)
            .map(|c| {
                let t = x[k + c].clamp(0.0, 1.0);
                if f.log {
                    (f.lo.ln() + t * (f.hi.ln() - f.lo.ln())).exp()
                } else {
                    f.lo + t * (f.hi - f.lo)
                }
            })
            .collect();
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
    records: &'a [f32],
    data: &'a [f32],
    metric: Metric,
    evals: &'a AtomicUsize,
    /// The first error other than a candidate the model refuses (the device's): the run stops
    /// with it (the optimiser itself would panic on an `Err`).
    failed: &'a std::sync::Mutex<Option<Error>>,
}

impl Problem<'_> {
    fn values(&self, x: &[f64]) -> Result<Vec<f32>> {
        let Candidate {
            model: m,
            roughness: r,
            ..
        } = at(self.model, self.free, x)?;
        let mat: Material = self.ev.prepare(&m)?;
        self.evals.fetch_add(1, Ordering::Relaxed);
        if m.is_user() {
            let row = [[r as f32, 0.0, 0.0, 0.0]];
            Ok(self.ev.eval_vectors(&mat, self.pairs, &row)?.values)
        } else {
            let rt = crate::grid::rough_table(&crate::grid::rough_values(&[r], false));
            Ok(self.ev.eval_points(&mat, self.records, &rt)?.values)
        }
    }
}

impl argmin::core::CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let v = self
            .values(x)
            .map_err(|e| argmin::core::Error::msg(e.to_string()))?;
        Ok(self.metric.of(&v, self.data, self.pairs))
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
        .run()
        .map_err(|e| Error::invalid(format!("the optimiser stopped: {e}")))?;
    if let Some(e) = p.failed.lock().ok().and_then(|mut f| f.take()) {
        return Err(e);
    }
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
    let records = crate::engine::vectors_to_records(pairs);
    let evals = AtomicUsize::new(0);
    let failed = std::sync::Mutex::new(None);
    let p = Problem {
        ev,
        model,
        free,
        pairs,
        records: &records,
        data: data_vals,
        metric: opts.metric,
        evals: &evals,
        failed: &failed,
    };
    // Starts: an R_d sequence over the box (Roberts 2018), away from its faces.
    let phi = {
        let mut x = 2.0f64;
        for _ in 0..64 {
            x = (1.0 + x).powf(1.0 / (dims as f64 + 1.0));
        }
        x
    };
    let mut best: Option<(Vec<f64>, f64)> = None;
    for s in 0..opts.starts.max(1) {
        let x0: Vec<f64> = (0..dims)
            .map(|d| 0.1 + 0.8 * (0.5 + (s as f64 + 1.0) * phi.powi(-(d as i32 + 1))).fract())
            .collect();
        let (x, c) = nelder_mead(&p, &x0, 0.15, opts.iterations)?;
        if best.as_ref().is_none_or(|b| c < b.1) {
            best = Some((x, c));
        }
    }
    let (mut x, mut c) = best.ok_or_else(|| Error::invalid("no start ran"))?;
    // Restarts from the best point with a fresh simplex, while they still gain (Nelder-Mead's
    // simplex collapses before the minimum in several dimensions: the standard remedy).
    for step in [0.1, 0.05, 0.1, 0.02, 0.05, 0.01] {
        let (x2, c2) = nelder_mead(&p, &x, step, opts.iterations)?;
        let gain = c - c2;
        if c2 < c {
            (x, c) = (x2, c2);
        }
        if gain <= 1e-6 * c.abs() && step <= 0.02 {
            break;
        }
    }
    let Candidate {
        roughness: r,
        values: vals,
        ..
    } = at(model, free, &x)?;
    let fitted = p.values(&x)?;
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
        error: c,
        errors,
        starts: opts.starts.max(1),
        evaluations: evals.load(Ordering::Relaxed),
        seconds: t0.elapsed().as_secs_f64(),
        device: ev.device().name.clone(),
        command: format!("vkbrdf eval --model {}{command}", model.name),
        notes,
        samples: format!(
            "{} pairs uniform in solid angle on both hemispheres (R2 points) within {}° of the normal; each metric is the mean over samples and channels",
            pairs.len() / 6,
            opts.theta_max
        ),
    })
}
