//! `vkbrdf report`: one self-contained page (`index.html` and its images) of the checks the
//! commands wrote as JSON: parity with its worst points, the physical checks with E(μ) plots, the
//! stability suite, χ² with its panels, the cost report as small multiples, the bench rows and
//! fits. Each JSON file is recognised by its fields; a PNG beside it whose name starts with the
//! JSON's stem (`chi2 --json c.json --png c.png`) goes into its section.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};

/// Largest JSON file read (a cost or stress report is a few hundred KB).
pub const MAX_JSON_BYTES: u64 = 64 << 20;

/// What a JSON file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// `vkbrdf parity --json`.
    Parity,
    /// `vkbrdf check --json`.
    Check,
    /// `vkbrdf stress --json`.
    Stress,
    /// `vkbrdf chi2 --json`.
    Chi2,
    /// `vkbrdf cost --json`.
    Cost,
    /// `vkbrdf bench --json`.
    Bench,
    /// `vkbrdf fit --json`.
    Fit,
}

impl Kind {
    /// Every kind, in the page's order.
    pub const ALL: [Kind; 7] = [
        Kind::Parity,
        Kind::Check,
        Kind::Stress,
        Kind::Chi2,
        Kind::Cost,
        Kind::Bench,
        Kind::Fit,
    ];

    /// The section's title.
    pub fn title(self) -> &'static str {
        match self {
            Kind::Parity => "Parity (GPU f32 against the f64 reference)",
            Kind::Check => "Physical checks (positivity, reciprocity, white furnace)",
            Kind::Stress => "Stability suite (hard cases, end to end)",
            Kind::Chi2 => "Chi-square tests of the samplers",
            Kind::Cost => "Cost: what accuracy costs in time",
            Kind::Bench => "Throughput (bench rows and the roofline)",
            Kind::Fit => "Fits",
        }
    }

    /// The command that writes it.
    pub fn command(self) -> &'static str {
        match self {
            Kind::Parity => "vkbrdf parity --json F",
            Kind::Check => "vkbrdf check --json F",
            Kind::Stress => "vkbrdf stress --json F",
            Kind::Chi2 => "vkbrdf chi2 --json F [--png F.png]",
            Kind::Cost => "vkbrdf cost --json F",
            Kind::Bench => "vkbrdf bench --json F",
            Kind::Fit => "vkbrdf fit --json F",
        }
    }
}

fn has(v: &Value, keys: &[&str]) -> bool {
    keys.iter().all(|k| v.get(k).is_some())
}

/// Which command wrote `v`, by its fields.
///
/// ```
/// use vkbrdf::serve::report::{Kind, classify};
/// let cost = serde_json::json!([{"axis": "precision", "config": "f32", "max_rel_err": 1e-7}]);
/// assert_eq!(classify(&cost), Some(Kind::Cost));
/// assert_eq!(classify(&serde_json::json!({"fits": []})), Some(Kind::Fit));
/// assert_eq!(classify(&serde_json::json!({"hello": 1})), None);
/// ```
pub fn classify(v: &Value) -> Option<Kind> {
    if let Some(a) = v.as_array() {
        let first = a.first()?;
        if has(first, &["axis", "config", "max_rel_err"]) {
            return Some(Kind::Cost);
        }
        if has(first, &["gpu_evals_per_s", "fraction_of_roofline"]) {
            return Some(Kind::Bench);
        }
        return None;
    }
    if has(v, &["max_rel_err", "rounded_input_rel_err", "worst"]) {
        Some(Kind::Parity)
    } else if has(v, &["reciprocity_max_rel", "albedo"]) {
        Some(Kind::Check)
    } else if has(v, &["rows", "limits", "failures"]) {
        Some(Kind::Stress)
    } else if v
        .get("rows")
        .and_then(|r| r.get(0))
        .is_some_and(|r| has(r, &["chi2", "dof", "p_value"]))
    {
        Some(Kind::Chi2)
    } else if has(v, &["gpu_evals_per_s", "fraction_of_roofline"]) {
        Some(Kind::Bench)
    } else if has(v, &["fits"]) {
        Some(Kind::Fit)
    } else {
        None
    }
}

/// One JSON file read.
#[derive(Clone, Debug)]
pub struct Item {
    /// What it holds.
    pub kind: Kind,
    /// Its file name.
    pub name: String,
    /// Its content.
    pub value: Value,
    /// PNGs beside it that belong to it.
    pub images: Vec<PathBuf>,
}

/// What a folder holds: the items, and the JSON files it could not place (with the reason).
#[derive(Clone, Debug, Default)]
pub struct Inputs {
    /// Recognised files, by kind then name.
    pub items: Vec<Item>,
    /// Files left out, with why.
    pub skipped: Vec<String>,
}

/// Reads every `.json` file of `dir` (not its subfolders), each checked before it is parsed.
pub fn read_dir(dir: &Path) -> Result<Inputs> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e.to_string()))?;
    let mut files: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
    files.sort();
    let pngs: Vec<&PathBuf> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")))
        .collect();
    let mut inputs = Inputs::default();
    for p in files
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
    {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let meta = std::fs::metadata(p).map_err(|e| Error::io(p, e.to_string()))?;
        if !meta.is_file() || meta.len() > MAX_JSON_BYTES {
            inputs.skipped.push(format!(
                "{name}: not a regular file of at most {MAX_JSON_BYTES} bytes"
            ));
            continue;
        }
        let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e.to_string()))?;
        let value: Value = match serde_json::from_str(&text) {
            Ok(v) => v,
            Err(e) => {
                inputs.skipped.push(format!("{name}: not JSON ({e})"));
                continue;
            }
        };
        let Some(kind) = classify(&value) else {
            inputs
                .skipped
                .push(format!("{name}: not a report vkbrdf writes"));
            continue;
        };
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let images = pngs
            .iter()
            .filter(|q| {
                q.file_stem()
                    .is_some_and(|s| s.to_string_lossy().starts_with(&stem))
            })
            .map(|q| q.to_path_buf())
            .collect();
        inputs.items.push(Item {
            kind,
            name,
            value,
            images,
        });
    }
    inputs
        .items
        .sort_by(|a, b| (a.kind, &a.name).cmp(&(b.kind, &b.name)));
    Ok(inputs)
}

/// Escapes text for HTML.
///
/// ```
/// assert_eq!(vkbrdf::serve::report::esc("<a & 'b'>"), "&lt;a &amp; &#39;b&#39;&gt;");
/// ```
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '&' => o.push_str("&amp;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

fn num(v: &Value) -> String {
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if n.is_u64() || n.is_i64() {
                format!("{n}")
            } else if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
                format!("{x:.4}")
            } else {
                format!("{x:.3e}")
            }
        }
        Value::Bool(b) => verdict(*b).to_string(),
        Value::Null => "–".into(),
        Value::String(s) => esc(s),
        other => esc(&other.to_string()),
    }
}

fn verdict(pass: bool) -> &'static str {
    if pass {
        "<span class=\"pass\">pass</span>"
    } else {
        "<span class=\"fail\">FAIL</span>"
    }
}

/// A table of `rows` with the given (heading, field) columns.
fn table(rows: &[&Value], cols: &[(&str, &str)]) -> String {
    let mut h = String::from("<table><thead><tr>");
    for (t, _) in cols {
        let _ = write!(h, "<th>{}</th>", esc(t));
    }
    h.push_str("</tr></thead><tbody>");
    for r in rows {
        h.push_str("<tr>");
        for (_, f) in cols {
            let _ = write!(h, "<td>{}</td>", num(r.get(*f).unwrap_or(&Value::Null)));
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table>");
    h
}

/// Writes `index.html` and its images into `out` (made if missing) from `inputs`; `source` says
/// where the numbers come from. Returns the page's path.
pub fn write(out: &Path, inputs: &Inputs, source: &str) -> Result<PathBuf> {
    let img_dir = out.join("img");
    std::fs::create_dir_all(&img_dir).map_err(|e| Error::io(&img_dir, e.to_string()))?;
    let mut body = String::new();
    let mut n_img = 0usize;
    // The page's next image: `make` writes it where the page looks for it.
    let mut image =
        |body: &mut String, caption: &str, make: &dyn Fn(&Path) -> Result<()>| -> Result<()> {
            n_img += 1;
            let name = format!("{n_img:03}.png");
            make(&img_dir.join(&name))?;
            let _ = write!(
                body,
                "<figure><img src=\"img/{name}\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>",
                c = esc(caption)
            );
            Ok(())
        };
    body.push_str(&summary(inputs));
    let _ = write!(
        body,
        "<nav>{}</nav>",
        Kind::ALL
            .iter()
            .filter(|k| inputs.items.iter().any(|i| i.kind == **k))
            .map(|k| format!("<a href=\"#{k:?}\">{}</a>", esc(k.title())))
            .collect::<Vec<_>>()
            .join(" · ")
    );
    for kind in Kind::ALL {
        let items: Vec<&Item> = inputs.items.iter().filter(|i| i.kind == kind).collect();
        if items.is_empty() {
            continue;
        }
        let _ = write!(
            body,
            "<section id=\"{kind:?}\"><h2>{}</h2><p class=\"muted\">from <code>{}</code></p>",
            esc(kind.title()),
            esc(kind.command())
        );
        for it in items {
            let _ = write!(body, "<h3>{}</h3>", esc(&it.name));
            let v = &it.value;
            match kind {
                Kind::Parity => parity(&mut body, v),
                Kind::Check => {
                    check(&mut body, v);
                    if let Some(rows) = v.get("albedo").cloned().and_then(|a| {
                        serde_json::from_value::<Vec<crate::engine::albedo::AlbedoRow>>(a).ok()
                    }) && !rows.is_empty()
                    {
                        let model = v.get("model").and_then(Value::as_str).unwrap_or("");
                        image(&mut body, &format!("E(μ) of {model}"), &|d| {
                            crate::plot::albedo_rows_plot(d, model, &rows)
                        })?;
                    }
                }
                Kind::Stress => stress(&mut body, v),
                Kind::Chi2 => chi2(&mut body, v),
                Kind::Cost => {
                    if let Ok(rows) =
                        serde_json::from_value::<Vec<crate::analysis::cost::CostRow>>(v.clone())
                        && !rows.is_empty()
                    {
                        image(
                            &mut body,
                            "one panel per axis: max error against time; filled points and the staircase are the axis' Pareto front",
                            &|d| crate::plot::cost_plot(d, &rows),
                        )?;
                    }
                    let rows: Vec<&Value> = v.as_array().into_iter().flatten().collect();
                    body.push_str(&table(
                        &rows,
                        &[
                            ("axis", "axis"),
                            ("configuration", "config"),
                            ("max rel err", "max_rel_err"),
                            ("rms rel err", "rms_rel_err"),
                            ("time (s)", "time_s"),
                            ("per s", "per_s"),
                            ("flops", "flops"),
                            ("note", "note"),
                        ],
                    ));
                }
                Kind::Bench => {
                    let rows: Vec<&Value> = match v.as_array() {
                        Some(a) => a.iter().collect(),
                        None => vec![v],
                    };
                    body.push_str(&table(
                        &rows,
                        &[
                            ("model", "model"),
                            ("device", "device"),
                            ("driver", "driver"),
                            ("points", "points"),
                            ("GPU kernel evals/s", "gpu_evals_per_s"),
                            ("GPU end to end /s", "gpu_end_to_end_evals_per_s"),
                            ("CPU f32 /s", "cpu_f32_evals_per_s"),
                            ("CPU f64 /s", "cpu_f64_evals_per_s"),
                            ("roofline /s", "roofline_evals_per_s"),
                            ("fraction of roofline", "fraction_of_roofline"),
                        ],
                    ));
                }
                Kind::Fit => fit(&mut body, v),
            }
            for p in &it.images {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default();
                image(&mut body, &name, &|d| {
                    std::fs::copy(p, d)
                        .map(|_| ())
                        .map_err(|e| Error::io(p, e.to_string()))
                })?;
            }
        }
        body.push_str("</section>");
    }
    if inputs.items.is_empty() {
        body.push_str("<p>No report JSON was found.</p>");
    }
    if !inputs.skipped.is_empty() {
        body.push_str("<section><h2>Files left out</h2><ul>");
        for s in &inputs.skipped {
            let _ = write!(body, "<li>{}</li>", esc(s));
        }
        body.push_str("</ul></section>");
    }
    let html = format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>vkbrdf report</title>\
         <link rel=\"icon\" href=\"data:,\"><style>{}</style></head><body class=\"report\">\
         <header><h1>vkbrdf report</h1><span class=\"muted\">{}</span></header>{body}</body></html>\n",
        super::assets::STYLE_CSS,
        esc(source)
    );
    let page = out.join("index.html");
    crate::io::write_bytes(&page, html.as_bytes())?;
    Ok(page)
}

/// Whether an item passed, where it carries a verdict.
fn item_verdict(it: &Item) -> Option<bool> {
    let v = &it.value;
    match it.kind {
        Kind::Parity | Kind::Check => v.get("pass").and_then(Value::as_bool),
        Kind::Stress => v.get("failures").and_then(Value::as_u64).map(|f| f == 0),
        Kind::Chi2 => v.get("rows").and_then(Value::as_array).map(|rows| {
            rows.iter()
                .all(|r| r.get("pass").and_then(Value::as_bool) == Some(true))
        }),
        Kind::Cost | Kind::Bench | Kind::Fit => None,
    }
}

/// The verdicts at a glance: one row per file.
fn summary(inputs: &Inputs) -> String {
    let mut h = String::from(
        "<section><h2>Summary</h2><table><thead><tr><th>report</th><th>file</th><th>verdict</th></tr></thead><tbody>",
    );
    for it in &inputs.items {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(it.kind.title()),
            esc(&it.name),
            item_verdict(it).map_or("–", verdict)
        );
    }
    h.push_str("</tbody></table></section>");
    h
}

/// The elements of the array at `key`, none where there is none.
fn list<'a>(v: &'a Value, key: &str) -> Vec<&'a Value> {
    v.get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().collect())
        .unwrap_or_default()
}

fn parity(body: &mut String, v: &Value) {
    body.push_str(&table(
        &[v],
        &[
            ("model", "model"),
            ("device", "device"),
            ("points", "points"),
            ("max rel err (end to end)", "max_rel_err"),
            ("at the rounded inputs", "rounded_input_rel_err"),
            ("tolerance", "tolerance"),
            ("judged", "judged"),
            ("ULP p99", "ulp_p99"),
            ("GPU NaN/Inf/−", "gpu_nan"),
            ("verdict", "pass"),
        ],
    ));
    let worst: Vec<&Value> = list(v, "worst").into_iter().take(5).collect();
    if !worst.is_empty() {
        body.push_str("<p>Worst points:</p>");
        body.push_str(&table(
            &worst,
            &[
                ("r", "roughness"),
                ("θi", "theta_i"),
                ("θo", "theta_o"),
                ("φ", "phi"),
                ("channel", "channel"),
                ("GPU", "gpu"),
                ("reference", "reference"),
                ("rel err", "rel_err"),
                ("ULP", "ulp"),
            ],
        ));
    }
}

fn check(body: &mut String, v: &Value) {
    body.push_str(&table(
        &[v],
        &[
            ("model", "model"),
            ("points", "points"),
            ("negative", "negative"),
            ("NaN", "nan"),
            ("Inf", "inf"),
            ("reciprocity max rel", "reciprocity_max_rel"),
            ("reciprocal by design", "reciprocal_by_design"),
            ("max E", "max_albedo"),
            ("its σ", "max_albedo_err"),
            ("energy conserving", "energy_conserving"),
            ("verdict", "pass"),
        ],
    ));
}

fn stress(body: &mut String, v: &Value) {
    let rows = list(v, "rows");
    let failed: Vec<&Value> = rows
        .iter()
        .copied()
        .filter(|r| r.get("pass") == Some(&Value::Bool(false)))
        .collect();
    let mut models: Vec<&str> = rows
        .iter()
        .filter_map(|r| r.get("model").and_then(Value::as_str))
        .collect();
    models.dedup();
    let _ = write!(
        body,
        "<p>{} cases over {} model(s), {} failed; {} failure(s) in all (rows and limits).</p>",
        rows.len(),
        models.len(),
        failed.len(),
        num(v.get("failures").unwrap_or(&Value::Null))
    );
    let shown: Vec<&Value> = if failed.is_empty() { rows } else { failed };
    body.push_str(&table(
        &shown,
        &[
            ("model", "model"),
            ("case", "case"),
            ("points", "points"),
            ("max rel err", "max_rel_err"),
            ("tolerance", "tolerance"),
            ("GPU bad", "gpu_bad"),
            ("reciprocity", "reciprocity_max_rel"),
            ("verdict", "pass"),
        ],
    ));
}

fn chi2(body: &mut String, v: &Value) {
    let rows = list(v, "rows");
    body.push_str(&table(
        &rows,
        &[
            ("sampler", "sampler"),
            ("model", "model"),
            ("θi", "theta_i"),
            ("α", "alpha"),
            ("samples", "samples"),
            ("cells", "res"),
            ("χ²", "chi2"),
            ("dof", "dof"),
            ("p", "p_value"),
            ("significance", "significance"),
            ("samples/s", "samples_per_s"),
            ("failure", "failure"),
            ("verdict", "pass"),
        ],
    ));
}

fn fit(body: &mut String, v: &Value) {
    let fits = list(v, "fits");
    body.push_str(&table(
        &fits,
        &[
            ("data", "data"),
            ("model", "model"),
            ("metric", "metric"),
            ("error", "error"),
            ("parameters", "params"),
            ("evaluations", "evaluations"),
            ("seconds", "seconds"),
        ],
    ));
}
