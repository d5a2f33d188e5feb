//! The explorer's views as requests and answers, without HTTP: which models may be asked for, what
//! their sliders are, and each view's numbers with the `vkbrdf` command line that writes the same
//! ones.

use std::collections::{HashMap, HashSet};

use base64::Engine as _;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::engine::albedo::Sampling;
use crate::error::{Error, Result};
use crate::model::{Model, PARAMS, user::UserKind};
use crate::views::{SlicePlan, SphereView};
use crate::{Evaluator, Grid, Material};

/// Most models one view overlays.
pub const MAX_MODELS: usize = 4;

/// A model as the page names it: a catalogue spec (preset or terms) or a file given on the
/// command line, with `--set` settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelReq {
    /// `--model` spec.
    pub spec: String,
    /// `NAME=V[,V,V]` settings, as `--set` takes them.
    #[serde(default)]
    pub set: Vec<String>,
}

/// Which view.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum ViewKind {
    /// f_r in the plane of incidence against signed θo.
    Polar,
    /// The Rusinkiewicz (θh across, θd up) image at φd.
    Rusinkiewicz,
    /// The (θo across, φ up) image at θi.
    Slice,
    /// A sphere lit from (θi, φ_i).
    Sphere,
    /// E(μ) from the furnace.
    Albedo,
    /// The distance of each model from the first (needs two or more).
    Metrics,
}

impl ViewKind {
    /// Every view.
    pub const ALL: [ViewKind; 6] = [
        ViewKind::Polar,
        ViewKind::Rusinkiewicz,
        ViewKind::Slice,
        ViewKind::Sphere,
        ViewKind::Albedo,
        ViewKind::Metrics,
    ];

    /// Its name in requests and `explore --dump`.
    pub fn name(self) -> &'static str {
        match self {
            ViewKind::Polar => "polar",
            ViewKind::Rusinkiewicz => "rusinkiewicz",
            ViewKind::Slice => "slice",
            ViewKind::Sphere => "sphere",
            ViewKind::Albedo => "albedo",
            ViewKind::Metrics => "metrics",
        }
    }
}

impl std::str::FromStr for ViewKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<ViewKind> {
        ViewKind::ALL
            .into_iter()
            .find(|v| v.name() == s.trim())
            .ok_or_else(|| {
                Error::invalid(format!(
                    "unknown view `{s}`; views: polar, rusinkiewicz, slice, sphere, albedo, metrics"
                ))
            })
    }
}

fn default_theta_i() -> f64 {
    45.0
}
fn default_roughness() -> f64 {
    0.5
}
fn default_phi_d() -> f64 {
    90.0
}

/// One view of one or more models.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ViewReq {
    /// Which view.
    pub view: ViewKind,
    /// The models, 1..=[`MAX_MODELS`] (the metrics view needs two or more).
    pub models: Vec<ModelReq>,
    /// θi in degrees (the sphere's light polar angle).
    #[serde(default = "default_theta_i")]
    pub theta_i: f64,
    /// φ_i in degrees (the light's azimuth; turns an anisotropic model's frame).
    #[serde(default)]
    pub phi_i: f64,
    /// Perceptual roughness (α = r²).
    #[serde(default = "default_roughness")]
    pub roughness: f64,
    /// Image side or curve samples; None: the view's default (sphere 256, Rusinkiewicz 128,
    /// polar 181, albedo 46).
    #[serde(default)]
    pub size: Option<usize>,
    /// φd of the Rusinkiewicz image, degrees.
    #[serde(default = "default_phi_d")]
    pub phi_d: f64,
    /// Which page sent it (with `view`, the key a newer request supersedes an older one by).
    #[serde(default)]
    pub client: String,
    /// The page's sequence number: the larger is the newer.
    #[serde(default)]
    pub seq: u64,
    /// Answer in the binary form ([`binary_answer`]) rather than JSON with base64 values.
    #[serde(default)]
    pub binary: bool,
}

impl ViewReq {
    /// A request with the defaults.
    pub fn new(view: ViewKind, models: Vec<ModelReq>) -> ViewReq {
        ViewReq {
            view,
            models,
            theta_i: default_theta_i(),
            phi_i: 0.0,
            roughness: default_roughness(),
            size: None,
            phi_d: default_phi_d(),
            client: String::new(),
            seq: 0,
            binary: false,
        }
    }

    fn check(&self) -> Result<()> {
        if self.models.is_empty() || self.models.len() > MAX_MODELS {
            return Err(Error::invalid(format!(
                "a view takes 1..={MAX_MODELS} models, not {}",
                self.models.len()
            )));
        }
        if self.view == ViewKind::Metrics && self.models.len() < 2 {
            return Err(Error::invalid(
                "the metrics view compares two or more models",
            ));
        }
        if !(0.0..=90.0).contains(&self.theta_i) {
            return Err(Error::invalid(format!(
                "theta_i {} is outside [0, 90] degrees",
                self.theta_i
            )));
        }
        if !self.phi_i.is_finite() || !self.phi_d.is_finite() {
            return Err(Error::invalid("phi_i and phi_d must be finite degrees"));
        }
        if !(0.0..=1.0).contains(&self.roughness) {
            return Err(Error::invalid(format!(
                "roughness {} is outside [0, 1]",
                self.roughness
            )));
        }
        // The other views' sizes are checked where their pairs are made; the metrics' pairs are
        // made here, so their count is checked before they are allocated (`fit --samples`'s bound).
        if self.view == ViewKind::Metrics && !(1..=MAX_METRIC_PAIRS).contains(&self.size()) {
            return Err(Error::invalid(format!(
                "the metrics view takes 1..={MAX_METRIC_PAIRS} pairs, not {}",
                self.size()
            )));
        }
        Ok(())
    }

    /// The view's size: the request's or the default.
    pub fn size(&self) -> usize {
        self.size.unwrap_or(match self.view {
            ViewKind::Sphere => 256,
            ViewKind::Rusinkiewicz => 128,
            ViewKind::Polar => 181,
            ViewKind::Albedo => 46,
            ViewKind::Slice => 91,
            ViewKind::Metrics => METRIC_PAIRS,
        })
    }
}

/// Sample pairs of the metrics view: [`crate::fit::sample_pairs`] below 90°, seed 1.
pub const METRIC_PAIRS: usize = 8192;

/// Most pairs a metrics view takes (as `fit --samples`).
pub const MAX_METRIC_PAIRS: usize = 1 << 22;

/// The furnace's sampling in the albedo view: fewer samples than `check` (the view redraws as a
/// slider moves), the same R2 points every time.
pub const ALBEDO_SAMPLING: Sampling = Sampling {
    samples: 1 << 13,
    replicas: 8,
    seed: 0x5eed,
};

/// One model's numbers in a view.
#[derive(Clone, Debug, Serialize)]
pub struct Series {
    /// What the model is (its spec and settings).
    pub label: String,
    /// The compiled variant.
    pub variant: String,
    /// The values (in JSON: f32 little-endian in base64): `[height][width][3]` for an image,
    /// `[size][3]` for a curve, `[metric]` for the metrics.
    #[serde(serialize_with = "as_base64")]
    pub values: Vec<f32>,
    /// The albedo's standard errors, the same layout; empty elsewhere.
    #[serde(serialize_with = "as_base64")]
    pub err: Vec<f32>,
    /// The `vkbrdf` command line whose output holds these numbers.
    pub command: String,
}

/// A view's answer.
#[derive(Clone, Debug, Serialize)]
pub struct ViewResp {
    /// Which view.
    pub view: ViewKind,
    /// The request's sequence number.
    pub seq: u64,
    /// Image width, or the curve's sample count.
    pub width: usize,
    /// Image height; 1 for a curve.
    pub height: usize,
    /// A curve's abscissa: signed θo (polar) or θ (albedo) in degrees; metric names' indices.
    pub axis: Vec<f64>,
    /// Names of the metrics (metrics view).
    pub metrics: Vec<&'static str>,
    /// One per model (the metrics view: one per model after the first).
    pub series: Vec<Series>,
    /// Milliseconds the evaluation took on the server.
    pub eval_ms: f64,
    /// Variants this answer compiled (first use in this server).
    pub compiled: Vec<String>,
}

impl ViewResp {
    /// Series `k`'s values.
    pub fn values(&self, k: usize) -> Vec<f32> {
        self.series[k].values.clone()
    }
}

fn as_base64<S: serde::Serializer>(v: &[f32], s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(&encode(v))
}

/// f32 values as little-endian bytes in base64.
pub fn encode(v: &[f32]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytemuck::cast_slice::<f32, u8>(v))
}

/// The explorer's state: the device, the files the command line gave, and the variants compiled.
pub struct Explorer<'a> {
    ev: &'a Evaluator,
    files: Vec<(String, std::result::Result<Model, String>)>,
    /// A measured file read again with settings (`lookup=trilinear`), once per settings.
    measured: HashMap<(String, Vec<String>), Model>,
    seen: HashSet<String>,
    described: HashMap<String, Value>,
}

/// Whether a spec names a file (a user file or a measured one) rather than the catalogue.
fn is_file(spec: &str) -> bool {
    crate::io::brdf::is_file_spec(spec) || crate::measured::is_measured_spec(spec)
}

/// Quotes a command-line word for a POSIX shell where it needs it.
fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_=.,:/+@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

impl<'a> Explorer<'a> {
    /// The explorer over `ev`, offering the catalogue and the files among `specs` (user and
    /// measured files, read now: one that fails stays listed with its error, and the server goes
    /// on; catalogue specs need no reading).
    pub fn new(ev: &'a Evaluator, specs: &[String]) -> Explorer<'a> {
        let files = specs
            .iter()
            .filter(|f| is_file(f))
            .map(|f| {
                (
                    f.clone(),
                    crate::io::brdf::load_model(f, &[], None).map_err(|e| e.to_string()),
                )
            })
            .collect();
        Explorer {
            ev,
            files,
            measured: HashMap::new(),
            seen: HashSet::new(),
            described: HashMap::new(),
        }
    }

    /// The device's name.
    pub fn device(&self) -> &str {
        &self.ev.device().name
    }

    /// What the page offers: the catalogue (`vkbrdf models --json`), the files with their errors,
    /// the views and the device.
    pub fn index(&self) -> Value {
        let files: Vec<Value> = self
            .files
            .iter()
            .map(|(f, m)| match m {
                Ok(_) => json!({"spec": f, "error": null}),
                Err(e) => json!({"spec": f, "error": e}),
            })
            .collect();
        json!({
            "catalogue": crate::analysis::catalogue(),
            "files": files,
            "views": ViewKind::ALL.iter().map(|v| v.name()).collect::<Vec<_>>(),
            "device": self.device(),
            "max_models": MAX_MODELS,
        })
    }

    /// The model a request names, with its settings, by the rules of `--model` and `--set`
    /// ([`crate::io::brdf::load_model`]): a catalogue spec, or a file the command line gave (no
    /// other file is read; each is read once, a measured file once more per settings).
    pub fn model(&mut self, r: &ModelReq) -> Result<Model> {
        let spec = r.spec.trim();
        if !is_file(spec) {
            return crate::io::brdf::load_model(spec, &r.set, None);
        }
        let base = match self.files.iter().find(|(f, _)| f == spec) {
            Some((_, Ok(m))) => m,
            Some((_, Err(e))) => return Err(Error::invalid(e.clone())),
            None => {
                return Err(Error::invalid(format!(
                    "{spec}: not a file this explorer was started with (`vkbrdf explore --model FILE`)"
                )));
            }
        };
        if r.set.is_empty() {
            return Ok(base.clone());
        }
        if base.is_measured() {
            // A measured file's settings choose how its table is read.
            let key = (spec.to_string(), r.set.clone());
            if let Some(m) = self.measured.get(&key) {
                return Ok(m.clone());
            }
            let m = crate::measured::load(spec, &r.set)?;
            self.measured.insert(key, m.clone());
            return Ok(m);
        }
        let mut m = base.clone();
        for s in &r.set {
            m.set_str(&crate::io::brdf::sampler_by_name(s)?)?;
        }
        Ok(m)
    }

    /// The sliders of a model: each parameter its terms read (a user file: the ones it declares)
    /// with its range, channels, kind and current value; whether it reads roughness and φ_i.
    pub fn describe(&mut self, r: &ModelReq) -> Result<Value> {
        let key = serde_json::to_string(r).unwrap_or_default();
        if let Some(v) = self.described.get(&key) {
            return Ok(v.clone());
        }
        let m = self.model(r)?;
        // One pair evaluated compiles the variant now: a file whose shader fails says so here,
        // on the model's card, before any view asks for it.
        let mat = self.ev.prepare(&m)?;
        let rt = crate::grid::rough_table(&crate::grid::rough_values(&[0.5], false));
        self.ev
            .eval_vectors(&mat, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0], &rt)?;
        self.seen.insert(mat.label());
        let mut params = Vec::new();
        if let Some(u) = &m.user {
            for (p, (_, v)) in u.brdf.params.iter().zip(u.settings()) {
                let (kind, min, max) = match p.kind {
                    UserKind::Float { min, max } => ("float", min, max),
                    UserKind::Color => ("color", 0.0, 1.0),
                    UserKind::Bool => ("bool", 0.0, 1.0),
                };
                params.push(
                    json!({"name": p.name, "kind": kind, "channels": p.channels(),
                                   "min": min, "max": max, "value": v}),
                );
            }
        } else if !m.is_measured() {
            let values = serde_json::to_value(&m.params).unwrap_or(Value::Null);
            for n in crate::fit::model_params(&m) {
                let Some(spec) = PARAMS.iter().find(|p| p.name == n) else {
                    continue;
                };
                let v = &values[n];
                let value: Vec<f64> = match v {
                    Value::Array(a) => a.iter().filter_map(Value::as_f64).collect(),
                    Value::Number(x) => x.as_f64().into_iter().collect(),
                    _ => Vec::new(),
                };
                let kind = if spec.choice {
                    "choice"
                } else if spec.channels == 3 && spec.max <= 1.0 {
                    "color"
                } else {
                    "float"
                };
                params.push(json!({"name": n, "kind": kind, "channels": spec.channels,
                                   "min": spec.min, "max": spec.max, "value": value,
                                   "help": spec.help}));
            }
        }
        let v = json!({
            "spec": r.spec,
            "kind": if m.is_measured() { "measured" } else if m.is_user() { "user" } else { "catalogue" },
            "params": params,
            "roughness": !m.is_measured() && (m.is_user() || m.reads_roughness(crate::model::Output::Brdf)),
            "anisotropic": m.is_user() || m.variant_key().aniso,
            "terms": m.terms_used().iter().map(|(r, n, _)| format!("{r}={n}")).collect::<Vec<_>>(),
        });
        self.described.insert(key, v.clone());
        Ok(v)
    }

    fn prepare(&mut self, r: &ModelReq, compiled: &mut Vec<String>) -> Result<(Material, String)> {
        let m = self.model(r)?;
        let mat = self.ev.prepare(&m)?;
        let label = mat.label();
        if self.seen.insert(label.clone()) {
            compiled.push(label.clone());
        }
        let mut text = r.spec.clone();
        for s in &r.set {
            text.push_str(&format!(" {s}"));
        }
        Ok((mat, text))
    }

    /// The `--model … --set …` words of one model.
    fn model_words(r: &ModelReq) -> String {
        let mut w = format!("--model {}", shell_word(&r.spec));
        for s in &r.set {
            w.push_str(&format!(" --set {}", shell_word(s)));
        }
        w
    }

    /// The command line that writes a view's numbers for `models`.
    pub fn command(req: &ViewReq, models: &[&ModelReq], aniso: bool) -> String {
        let m: Vec<String> = models.iter().map(|r| Self::model_words(r)).collect();
        let m = m.join(" ");
        let (t, p, r, n) = (req.theta_i, req.phi_i, req.roughness, req.size());
        // A slice turns the frame only of a model that sees it (an isotropic one refuses --phi-i).
        let phi = if aniso {
            format!(" --phi-i {p}")
        } else {
            String::new()
        };
        match req.view {
            ViewKind::Sphere => format!(
                "vkbrdf sphere {m} --light-theta {t} --light-phi {p} --roughness {r} --size {n} --out sphere.exr"
            ),
            ViewKind::Rusinkiewicz => {
                format!(
                    "vkbrdf slice {m} --rusinkiewicz --size {n} --phi-d {} --fix roughness={r}{phi} --out rusinkiewicz.exr",
                    req.phi_d
                )
            }
            ViewKind::Slice => {
                format!(
                    "vkbrdf slice {m} --x theta-o --y phi --theta-o 0:90:{n} --phi 0:360:{} --fix theta-i={t} --fix roughness={r}{phi} --out slice.exr",
                    2 * n - 1
                )
            }
            ViewKind::Polar | ViewKind::Albedo | ViewKind::Metrics => format!(
                "vkbrdf explore --dump {} {m} --theta-i {t} --phi-i {p} --roughness {r} --size {n} --out {}.npy",
                req.view.name(),
                req.view.name()
            ),
        }
    }

    /// Evaluates a view.
    pub fn view(&mut self, req: &ViewReq) -> Result<ViewResp> {
        req.check()?;
        let t0 = std::time::Instant::now();
        let mut compiled = Vec::new();
        let n = req.size();
        let mut resp = ViewResp {
            view: req.view,
            seq: req.seq,
            width: n,
            height: 1,
            axis: Vec::new(),
            metrics: Vec::new(),
            series: Vec::new(),
            eval_ms: 0.0,
            compiled: Vec::new(),
        };
        if req.view == ViewKind::Metrics {
            self.metrics(req, &mut resp, &mut compiled)?;
        } else {
            for r in &req.models {
                let (m, label) = self.prepare(r, &mut compiled)?;
                // What sees φ_i: a user file or an anisotropic lobe (a measured file here is
                // isotropic, and `slice` refuses --phi-i for it).
                let aniso = m.model().is_user() || m.key().aniso;
                let (values, err) = self.one(req, &m, aniso, &mut resp)?;
                resp.series.push(Series {
                    label,
                    variant: m.label(),
                    values,
                    err,
                    command: Self::command(req, &[r], aniso),
                });
            }
        }
        resp.eval_ms = t0.elapsed().as_secs_f64() * 1e3;
        resp.compiled = compiled;
        Ok(resp)
    }

    /// One model's numbers in a non-metrics view, and the albedo's errors.
    fn one(
        &self,
        req: &ViewReq,
        m: &Material,
        aniso: bool,
        resp: &mut ViewResp,
    ) -> Result<(Vec<f32>, Vec<f32>)> {
        let ev = self.ev;
        let n = req.size();
        let phi_i = if aniso { req.phi_i } else { 0.0 };
        Ok(match req.view {
            ViewKind::Polar => {
                let p = crate::views::polar(ev, m, req.theta_i, req.phi_i, req.roughness, n)?;
                resp.axis = p.theta_o;
                (p.values, Vec::new())
            }
            ViewKind::Albedo => {
                let rows = crate::views::albedo_curve(ev, m, req.roughness, n, ALBEDO_SAMPLING)?;
                resp.axis = rows.iter().map(|r| r.theta_o).collect();
                let v = rows
                    .iter()
                    .flat_map(|r| r.albedo.map(|x| x as f32))
                    .collect();
                let e = rows
                    .iter()
                    .flat_map(|r| r.albedo_err.map(|x| x as f32))
                    .collect();
                (v, e)
            }
            ViewKind::Sphere => {
                let v = SphereView {
                    light_theta: req.theta_i,
                    light_phi: req.phi_i,
                    roughness: req.roughness,
                    size: n,
                };
                resp.height = n;
                (crate::views::sphere_image(ev, m, &v)?, Vec::new())
            }
            ViewKind::Rusinkiewicz | ViewKind::Slice => {
                let plan = slice_plan(req)?;
                let (run, _) = crate::views::slice_run(ev, m, &plan, phi_i)?;
                resp.width = plan.width;
                resp.height = plan.height;
                (plan.image(|k| run.values[k]), Vec::new())
            }
            ViewKind::Metrics => unreachable!("the metrics view is evaluated by `metrics`"),
        })
    }

    /// Ngan's and Löw's metrics (and the plain log) of each model after the first against the
    /// first, at [`METRIC_PAIRS`] pairs uniform in solid angle ([`crate::fit::sample_pairs`], as
    /// `fit` measures them).
    fn metrics(
        &mut self,
        req: &ViewReq,
        resp: &mut ViewResp,
        compiled: &mut Vec<String>,
    ) -> Result<()> {
        let pairs = crate::fit::sample_pairs(req.size(), 90.0, 1);
        let rt = crate::grid::rough_table(&crate::grid::rough_values(&[req.roughness], false));
        let mut vals = Vec::new();
        for r in &req.models {
            let (m, label) = self.prepare(r, compiled)?;
            vals.push((
                self.ev.eval_vectors(&m, &pairs, &rt)?.values,
                label,
                m.label(),
            ));
        }
        let metrics = crate::fit::Metric::ALL;
        resp.metrics = metrics.iter().map(|m| m.name()).collect();
        resp.width = metrics.len();
        resp.axis = (0..metrics.len()).map(|k| k as f64).collect();
        let b = &vals[0].0;
        for (k, (a, label, variant)) in vals.iter().enumerate().skip(1) {
            let v: Vec<f32> = metrics.iter().map(|m| m.of(a, b, &pairs) as f32).collect();
            resp.series.push(Series {
                label: label.clone(),
                variant: variant.clone(),
                values: v,
                err: Vec::new(),
                command: Self::command(req, &[&req.models[0], &req.models[k]], false),
            });
        }
        Ok(())
    }
}

/// The slice plan of a Rusinkiewicz or (θo, φ) view.
fn slice_plan(req: &ViewReq) -> Result<SlicePlan> {
    let n = req.size();
    if req.view == ViewKind::Rusinkiewicz {
        return SlicePlan::rusinkiewicz(n, req.phi_d, 0.0, req.roughness);
    }
    if !(2..=crate::views::MAX_SLICE_SIDE / 2).contains(&n) {
        return Err(Error::invalid(format!(
            "a (θo, φ) slice takes 2..={} θo samples, not {n}",
            crate::views::MAX_SLICE_SIDE / 2
        )));
    }
    let grid = Grid::parse(
        "0:90:91",
        &format!("0:90:{n}"),
        &format!("0:360:{}", 2 * n - 1),
        &format!("{}", req.roughness),
    )?;
    let mut fixed = crate::views::Fixed::default();
    fixed.0[0] = req.theta_i;
    fixed.0[3] = req.roughness;
    SlicePlan::axes(
        &grid,
        crate::views::SliceAxis::ThetaO,
        crate::views::SliceAxis::Phi,
        fixed,
    )
}

/// A view's answer in binary: a little-endian u32 N, N bytes of the JSON answer (padded with
/// spaces to a multiple of 4; each series' `values` and `err` empty and `floats` giving their
/// lengths), then each series' values and errors as little-endian f32, in order. The page reads
/// the floats in place, with no text decoding.
///
/// ```
/// use vkbrdf::serve::api::{binary_answer, Series, ViewKind, ViewResp};
/// let resp = ViewResp { view: ViewKind::Polar, seq: 1, width: 2, height: 1, axis: vec![0.0, 1.0],
///     metrics: vec![], series: vec![Series { label: "x".into(), variant: "v".into(),
///     values: vec![1.0, 2.0], err: vec![], command: "c".into() }], eval_ms: 0.0,
///     compiled: vec![] };
/// let b = binary_answer(resp);
/// let n = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
/// assert_eq!(n % 4, 0);
/// assert_eq!(&b[4 + n..], bytemuck::cast_slice::<f32, u8>(&[1.0, 2.0]));
/// ```
pub fn binary_answer(mut resp: ViewResp) -> Vec<u8> {
    // The floats leave the answer before it is written as JSON: none of them goes through base64.
    let mut data: Vec<f32> = Vec::new();
    let mut floats = Vec::new();
    for s in &mut resp.series {
        floats.push([s.values.len(), s.err.len()]);
        data.append(&mut s.values);
        data.append(&mut s.err);
    }
    let mut header = serde_json::to_value(&resp).unwrap_or(Value::Null);
    if let Some(series) = header.get_mut("series").and_then(Value::as_array_mut) {
        for (s, f) in series.iter_mut().zip(&floats) {
            s["floats"] = json!(f);
        }
    }
    let mut text = serde_json::to_vec(&header).unwrap_or_default();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut out = Vec::with_capacity(4 + text.len() + data.len() * 4);
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(text);
    out.extend(bytemuck::cast_slice::<f32, u8>(&data));
    out
}

/// A `.npy` file's bytes (float32, C order) for a view's numbers: `[models][…]` with the
/// view's own shape after it.
pub fn view_shape(resp: &ViewResp) -> Vec<u64> {
    let s = resp.series.len() as u64;
    match resp.view {
        ViewKind::Metrics => vec![s, resp.width as u64],
        ViewKind::Polar | ViewKind::Albedo => vec![s, resp.width as u64, 3],
        _ => vec![s, resp.height as u64, resp.width as u64, 3],
    }
}

/// All the series' values of a view, one after another (the layout of [`view_shape`]).
pub fn view_values(resp: &ViewResp) -> Vec<f32> {
    (0..resp.series.len())
        .flat_map(|k| resp.values(k))
        .collect()
}

/// One view's latency in [`latency`].
#[derive(Clone, Debug, Serialize)]
pub struct ViewLatency {
    /// Which view.
    pub view: ViewKind,
    /// Its size (image side or samples).
    pub size: usize,
    /// Evaluations per redraw (pairs × RGB counted once).
    pub evaluations: usize,
    /// Median milliseconds of the redraw on the server: evaluation and the answer's JSON.
    pub median_ms: f64,
    /// 90th percentile of the same.
    pub p90_ms: f64,
    /// Median milliseconds of the JSON alone.
    pub json_ms: f64,
    /// Bytes of the answer.
    pub json_bytes: usize,
    /// Evaluations per second over the median redraw.
    pub evals_per_s: f64,
    /// Bytes the kernel reads and writes per evaluation: 24 B of vectors (the polar plot) or a
    /// 44 B record (the images of an isotropic model), and 12 B of RGB.
    pub bytes_per_eval: usize,
    /// `evals_per_s` over the write roofline's rate at those bytes: how far from
    /// bandwidth-bound a redraw this small is.
    pub fraction_of_roofline: f64,
}

/// What a slider move and a change of terms cost on the server (`vkbrdf bench --explore`).
#[derive(Clone, Debug, Serialize)]
pub struct Latency {
    /// Device.
    pub device: String,
    /// Slider positions timed.
    pub moves: usize,
    /// The default views, each redrawn at every position.
    pub views: Vec<ViewLatency>,
    /// Median milliseconds of one slider move: the three default views one after another, as
    /// the one worker answers them.
    pub move_median_ms: f64,
    /// Its 90th percentile.
    pub move_p90_ms: f64,
    /// A change of terms: (terms, milliseconds of the first polar plot, which builds the variant).
    pub new_variant_ms: Vec<(String, f64)>,
}

/// The views a page draws first, at their default sizes: the polar plot, a 256² sphere and a
/// 128² (θh, θd) image.
pub const DEFAULT_VIEWS: [ViewKind; 3] =
    [ViewKind::Polar, ViewKind::Sphere, ViewKind::Rusinkiewicz];

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Times `moves` slider positions of ue4's albedo (one compiled variant) through the default
/// views, answers included, after one warm-up position; then the first polar plot of each of
/// `new_terms` (a variant this process has not built: compiled, or read from the SPIR-V cache
/// where the evaluator keeps one).
pub fn latency(
    ev: &Evaluator,
    moves: usize,
    new_terms: &[&str],
    roof: crate::analysis::bench::Roofline,
) -> Result<Latency> {
    if !(1..=10_000).contains(&moves) {
        return Err(Error::invalid(
            "--explore takes 1 to 10000 slider positions",
        ));
    }
    let mut ex = Explorer::new(ev, &[]);
    let mut per: Vec<Vec<f64>> = vec![Vec::new(); DEFAULT_VIEWS.len()];
    let mut json_ms: Vec<Vec<f64>> = vec![Vec::new(); DEFAULT_VIEWS.len()];
    let mut bytes = vec![0usize; DEFAULT_VIEWS.len()];
    let mut whole = Vec::new();
    for k in 0..=moves {
        let a = 0.1 + 0.8 * k as f64 / moves as f64;
        let m = ModelReq {
            spec: "ue4".into(),
            set: vec![format!("albedo={a},{a},{a}")],
        };
        let mut sum = 0.0;
        for (j, &view) in DEFAULT_VIEWS.iter().enumerate() {
            let t = std::time::Instant::now();
            let resp = ex.view(&ViewReq::new(view, vec![m.clone()]))?;
            let tj = std::time::Instant::now();
            let body = serde_json::to_vec(&resp)
                .map_err(|e| Error::invalid(format!("an answer's JSON: {e}")))?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            // Position 0 warms the variant and the buffers.
            if k > 0 {
                per[j].push(ms);
                json_ms[j].push(tj.elapsed().as_secs_f64() * 1e3);
                bytes[j] = body.len();
                sum += ms;
            }
        }
        if k > 0 {
            whole.push(sum);
        }
    }
    let views = DEFAULT_VIEWS
        .iter()
        .enumerate()
        .map(|(j, &view)| {
            let size = ViewReq::new(view, Vec::new()).size();
            let evaluations = match view {
                ViewKind::Polar => size,
                _ => size * size,
            };
            let median_ms = percentile(&mut per[j], 0.5);
            let evals_per_s = evaluations as f64 / (median_ms * 1e-3);
            let bytes_per_eval = if view == ViewKind::Polar { 36 } else { 56 };
            ViewLatency {
                view,
                size,
                evaluations,
                median_ms,
                p90_ms: percentile(&mut per[j], 0.9),
                json_ms: percentile(&mut json_ms[j], 0.5),
                json_bytes: bytes[j],
                evals_per_s,
                bytes_per_eval,
                fraction_of_roofline: evals_per_s * bytes_per_eval as f64 / roof.write_bytes_per_s,
            }
        })
        .collect();
    let mut new_variant_ms = Vec::new();
    for &t in new_terms {
        let t0 = std::time::Instant::now();
        ex.view(&ViewReq::new(
            ViewKind::Polar,
            vec![ModelReq {
                spec: t.into(),
                set: Vec::new(),
            }],
        ))?;
        new_variant_ms.push((t.to_string(), t0.elapsed().as_secs_f64() * 1e3));
    }
    Ok(Latency {
        device: ev.device().name.clone(),
        moves,
        views,
        move_median_ms: percentile(&mut whole.clone(), 0.5),
        move_p90_ms: percentile(&mut whole, 0.9),
        new_variant_ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_survive_base64() {
        let v = [0.0f32, 1.5, -2.25, f32::MIN_POSITIVE, 3.0e38];
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(encode(&v))
            .unwrap();
        assert_eq!(bytes, bytemuck::cast_slice::<f32, u8>(&v));
    }

    #[test]
    fn requests_are_read_strictly() {
        let r: ViewReq =
            serde_json::from_str(r#"{"view":"polar","models":[{"spec":"ue4"}]}"#).unwrap();
        assert_eq!((r.theta_i, r.roughness, r.size()), (45.0, 0.5, 181));
        assert!(
            serde_json::from_str::<ViewReq>(r#"{"view":"polar","models":[],"thetai":3}"#).is_err()
        );
        assert!(serde_json::from_str::<ViewReq>(r#"{"view":"nope","models":[]}"#).is_err());
        let mut bad = r.clone();
        bad.theta_i = 91.0;
        assert!(bad.check().is_err());
        bad = r.clone();
        bad.view = ViewKind::Metrics;
        assert!(bad.check().is_err(), "metrics need two models");
        bad.models.push(bad.models[0].clone());
        assert!(bad.check().is_ok());
        bad.size = Some(usize::MAX);
        assert!(
            bad.check().is_err(),
            "the pairs' count is checked before they are made"
        );
    }

    #[test]
    fn command_lines_quote_what_a_shell_would_split() {
        let r = ModelReq {
            spec: "d=ggx,f=schlick".into(),
            set: vec!["albedo=0.5,0.5,0.5".into(), "x=a b".into()],
        };
        let req = ViewReq::new(ViewKind::Sphere, vec![r.clone()]);
        let c = Explorer::command(&req, &[&r], false);
        assert!(
            c.starts_with(
                "vkbrdf sphere --model d=ggx,f=schlick --set albedo=0.5,0.5,0.5 --set 'x=a b'"
            ),
            "{c}"
        );
    }
}
