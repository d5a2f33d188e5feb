//! Scene files (TOML): materials, the grid, an accuracy budget and the outputs wanted. Errors name
//! the file, the line and the key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Error, Result};
use crate::grid::{Axis, Grid, parse_values};
use crate::model::Model;

fn d_ti() -> String {
    "0:90:46".into()
}
fn d_phi() -> String {
    "0:360:73".into()
}
fn yes() -> bool {
    true
}

/// The `[grid]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// θi axis, START:END:COUNT degrees.
    #[serde(default = "d_ti")]
    pub theta_i: String,
    /// θo axis.
    #[serde(default = "d_ti")]
    pub theta_o: String,
    /// φ axis.
    #[serde(default = "d_phi")]
    pub phi: String,
    /// Perceptual roughness list or range.
    #[serde(default)]
    pub roughness: Option<String>,
    /// α list or range (instead of roughness).
    #[serde(default)]
    pub alpha: Option<String>,
    /// Midpoint rule.
    #[serde(default)]
    pub midpoints: bool,
}

/// The `[budget]` table.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Budget {
    /// Accuracy budget: the largest relative error against the f64 reference an approximation may add.
    pub tolerance: Option<f64>,
}

/// The `[outputs]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Outputs {
    /// Write each material's values as .npy with a JSON sidecar.
    #[serde(default = "yes")]
    pub npy: bool,
    /// EXR slices per material: "rusinkiewicz" and/or "theta-o-phi".
    #[serde(default)]
    pub slices: Vec<Spanned<String>>,
    /// Write report.json.
    #[serde(default = "yes")]
    pub report: bool,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            npy: true,
            slices: Vec::new(),
            report: true,
        }
    }
}

/// A parameter value as numbers (one, or an RGB triple), with the key in the error.
fn param_numbers(key: &str, v: &toml::Value) -> std::result::Result<Vec<f64>, String> {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match v {
        toml::Value::Array(a) => a
            .iter()
            .map(|x| {
                num(x).ok_or_else(|| {
                    format!("params.{key}: expected numbers, got a {}", x.type_str())
                })
            })
            .collect(),
        other => num(other).map(|x| vec![x]).ok_or_else(|| {
            format!(
                "params.{key}: expected a number or a list of numbers, got a {}",
                other.type_str()
            )
        }),
    }
}

/// One `[[material]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialSpec {
    /// Name (used for output files).
    pub name: Spanned<String>,
    /// Preset or term spec.
    pub model: Spanned<String>,
    /// Parameters.
    #[serde(default)]
    pub params: Option<Spanned<BTreeMap<String, toml::Value>>>,
}

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SceneFile {
    /// Grid.
    pub grid: Spanned<GridSpec>,
    /// Accuracy budget.
    #[serde(default)]
    pub budget: Budget,
    /// Outputs.
    #[serde(default)]
    pub outputs: Outputs,
    /// Materials.
    #[serde(rename = "material")]
    pub materials: Vec<MaterialSpec>,
}

/// A material ready to evaluate.
#[derive(Clone, Debug)]
pub struct Material {
    /// Name.
    pub name: String,
    /// The model with its parameters.
    pub model: Model,
    /// The model spec as written.
    pub spec: String,
}

/// Which slices a scene asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SliceKind {
    /// (θh, θd) at φd = 90°.
    Rusinkiewicz,
    /// θo × φ at θi = 45°.
    ThetaOPhi,
}

/// A loaded, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The file.
    pub path: PathBuf,
    /// Grid.
    pub grid: Grid,
    /// Materials.
    pub materials: Vec<Material>,
    /// Budget.
    pub tolerance: Option<f64>,
    /// Outputs.
    pub npy: bool,
    /// Slices.
    pub slices: Vec<SliceKind>,
    /// Report.
    pub report: bool,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// Parses and validates scene text read from `path`.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let p = dir.path().join("s.toml");
/// std::fs::write(&p, "[grid]\nroughness = \"0.5\"\n[[material]]\nname = \"m\"\nmodel = \"ue4\"\ncolour = 1\n").unwrap();
/// let e = vkbrdf::io::scene::Scene::load(&p).unwrap_err().to_string();
/// assert!(vkbrdf::io::scene::load_str(std::path::Path::new("x.toml"), vkbrdf::io::scene::EXAMPLE).is_ok());
/// assert!(e.contains("s.toml:6") && e.contains("colour"));
/// ```
pub fn load_str(path: &Path, text: &str) -> Result<Scene> {
    let at = |offset: usize, msg: String| {
        Error::invalid(format!(
            "{}:{}: {msg}",
            path.display(),
            line_of(text, offset)
        ))
    };
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start)).unwrap_or(0);
        // Name the key written on that line when the parser's message does not.
        let key = text
            .lines()
            .nth(line.saturating_sub(1))
            .and_then(|l| l.split_once('='))
            .map(|(k, _)| k.trim().trim_start_matches('{').trim().to_string())
            .filter(|k| !k.is_empty() && !e.message().contains(k.as_str()))
            .map(|k| format!("key `{k}`: "))
            .unwrap_or_default();
        Error::invalid(format!(
            "{}:{line}: {key}{}",
            path.display(),
            e.message().trim().replace('\n', " ")
        ))
    })?;
    let gs = file.grid.get_ref();
    let gline = file.grid.span().start;
    let gerr = |e: Error| at(gline, format!("[grid]: {e}"));
    let ti = Axis::parse("theta_i", &gs.theta_i, gs.midpoints, (0.0, 90.0)).map_err(gerr)?;
    let to = Axis::parse("theta_o", &gs.theta_o, gs.midpoints, (0.0, 90.0)).map_err(gerr)?;
    let ph = Axis::parse("phi", &gs.phi, gs.midpoints, (0.0, 360.0)).map_err(gerr)?;
    let (vals, alpha) = match (&gs.roughness, &gs.alpha) {
        (Some(_), Some(_)) => {
            return Err(at(
                gline,
                "[grid]: give roughness or alpha, not both".into(),
            ));
        }
        (_, Some(a)) => (parse_values("alpha", a).map_err(gerr)?, true),
        (r, None) => (
            parse_values("roughness", r.as_deref().unwrap_or("0.05:1:8")).map_err(gerr)?,
            false,
        ),
    };
    let grid = Grid::new(ti, to, ph, &vals, alpha).map_err(gerr)?;
    if let Some(t) = file.budget.tolerance
        && !(t.is_finite() && t > 0.0 && t < 1.0)
    {
        return Err(Error::invalid(format!(
            "{}: [budget] tolerance = {t} must be in (0, 1)",
            path.display()
        )));
    }
    if file.materials.is_empty() {
        return Err(Error::invalid(format!(
            "{}: no [[material]]",
            path.display()
        )));
    }
    let mut materials = Vec::new();
    for m in &file.materials {
        let name = m.name.get_ref().clone();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(at(
                m.name.span().start,
                format!("material name `{name}` must be letters, digits, - or _"),
            ));
        }
        if materials.iter().any(|x: &Material| x.name == name) {
            return Err(at(
                m.name.span().start,
                format!("material `{name}` given twice"),
            ));
        }
        let spec = m.model.get_ref();
        // A user file's path is relative to the scene.
        let loaded = if super::brdf::is_file_spec(spec) {
            let dir = path.parent().unwrap_or(Path::new("."));
            super::brdf::read(&dir.join(spec))
        } else {
            Model::parse(spec)
        };
        let mut model = loaded.map_err(|e| {
            at(
                m.model.span().start,
                format!("material `{name}`: model: {e}"),
            )
        })?;
        if let Some(params) = &m.params {
            for (k, v) in params.get_ref() {
                let vals = param_numbers(k, v)
                    .map_err(|e| at(params.span().start, format!("material `{name}`: {e}")))?;
                model.set(k, &vals).map_err(|e| {
                    at(
                        params.span().start,
                        format!("material `{name}`: params.{k}: {e}"),
                    )
                })?;
            }
        }
        model.name = name.clone();
        materials.push(Material {
            name,
            model,
            spec: m.model.get_ref().clone(),
        });
    }
    let mut slices = Vec::new();
    for s in &file.outputs.slices {
        slices.push(match s.get_ref().as_str() {
            "rusinkiewicz" => SliceKind::Rusinkiewicz,
            "theta-o-phi" => SliceKind::ThetaOPhi,
            other => {
                return Err(at(s.span().start, format!("outputs.slices: unknown slice `{other}`; choose rusinkiewicz or theta-o-phi")));
            }
        });
    }
    Ok(Scene {
        path: path.to_path_buf(),
        grid,
        materials,
        tolerance: file.budget.tolerance,
        npy: file.outputs.npy,
        slices,
        report: file.outputs.report,
    })
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        load_str(path, &text)
    }
}

/// Why each role of a material holds the term it does, and what is not compiled at all.
pub fn explain_roles(spec: &str, model: &Model) -> Vec<(String, String, String)> {
    use crate::model::{Specular, TermEnum};
    let preset = crate::model::PRESETS.iter().find(|p| p.name == spec);
    let text = preset.map_or(spec, |p| p.spec);
    let given: Vec<&str> = text
        .split(',')
        .filter_map(|p| p.split_once('=').map(|x| x.0.trim()))
        .collect();
    let key = model.variant_key();
    let micro = key.specular == Specular::Microfacet;
    let why = |role: &str| -> String {
        let src = match preset {
            Some(p) => format!("preset `{}`", p.name),
            None => "the material's model".to_string(),
        };
        if given.contains(&role) {
            format!("requested by {src}")
        } else if role == "specular" && micro {
            "implied by d=/g=/f=".into()
        } else if ["d", "g", "f", "ms"].contains(&role) && micro {
            "default of the microfacet lobe".into()
        } else {
            "default".into()
        }
    };
    let mut v = vec![
        (
            "diffuse".to_string(),
            key.diffuse.name().to_string(),
            if key.diffuse == crate::model::Diffuse::None {
                "not compiled: no diffuse lobe".into()
            } else {
                why("diffuse")
            },
        ),
        (
            "specular".to_string(),
            key.specular.name().to_string(),
            if key.specular == Specular::None {
                "not compiled: no specular lobe".into()
            } else {
                why("specular")
            },
        ),
    ];
    for (role, name) in [
        ("d", key.ndf.name()),
        ("g", key.geometry.name()),
        ("f", key.fresnel.name()),
        ("ms", key.ms.name()),
    ] {
        let w = if micro {
            why(role)
        } else {
            "not compiled: no microfacet lobe".into()
        };
        v.push((
            role.to_string(),
            if micro { name.to_string() } else { "-".into() },
            w,
        ));
    }
    v.push((
        "weight".to_string(),
        key.weighting.name().to_string(),
        why("weight"),
    ));
    v
}

/// The embedded example scene (`examples/scene.toml`).
pub const EXAMPLE: &str = include_str!("../../examples/scene.toml");
