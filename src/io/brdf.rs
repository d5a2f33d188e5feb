//! Reading a user's BRDF file (`.brdf`, BRDF Explorer's analytic format, or `.glsl`) into a model:
//! the size is bounded and the text checked as UTF-8 before parsing, and the shader is translated
//! once for both precisions, so a file that cannot become a model fails here with its own line
//! numbers rather than on the device.

use std::path::Path;

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::model::Model;
use crate::model::terms::Output;
use crate::model::user::UserBrdf;
use crate::shader::user::{Precision, translate};

/// Largest user file read (BRDF Explorer's shipped files are under 8 KB).
pub const MAX_BRDF_BYTES: u64 = 1 << 20;

/// Whether a `--model` value names a file rather than a preset or a term list.
///
/// ```
/// assert!(vkbrdf::io::brdf::is_file_spec("my/ggx.brdf"));
/// assert!(vkbrdf::io::brdf::is_file_spec("lobe.glsl"));
/// assert!(!vkbrdf::io::brdf::is_file_spec("d=ggx,f=schlick"));
/// ```
pub fn is_file_spec(spec: &str) -> bool {
    !spec.contains('=') && (spec.ends_with(".brdf") || spec.ends_with(".glsl"))
}

/// Reads and checks a user BRDF file.
pub fn read(path: &Path) -> Result<Model> {
    let name = path.display().to_string();
    let meta =
        std::fs::metadata(path).map_err(|e| Error::invalid(format!("cannot read {name}: {e}")))?;
    if !meta.is_file() {
        return Err(Error::invalid(format!("{name} is not a file")));
    }
    if meta.len() > MAX_BRDF_BYTES {
        return Err(Error::invalid(format!(
            "{name} is {} bytes; a BRDF file is at most {MAX_BRDF_BYTES}",
            meta.len()
        )));
    }
    let bytes =
        std::fs::read(path).map_err(|e| Error::invalid(format!("cannot read {name}: {e}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| Error::invalid(format!("{name} is not UTF-8 text: {e}")))?;
    from_text(&name, &text)
}

/// A model from a file's text (`name` names it and says its format by extension).
pub fn from_text(name: &str, text: &str) -> Result<Model> {
    let brdf = UserBrdf::parse(name, text)?;
    translate(&brdf, None, Precision::F32)?;
    translate(&brdf, None, Precision::F64)?;
    Ok(Model::from_user(brdf))
}

/// A model as every front end names one: a preset, terms, or a `.brdf`/`.glsl` file, with each
/// `NAME=V[,V,V]` setting applied and, for a file, `sweep` naming the float parameter the
/// roughness axis carries.
///
/// ```
/// let m = vkbrdf::io::brdf::load_model("ue4", &["metallic=1".into()], None).unwrap();
/// assert_eq!(m.name, "ue4");
/// assert!(vkbrdf::io::brdf::load_model("ue4", &["metalic=1".into()], None).is_err());
/// ```
pub fn load_model(spec: &str, set: &[String], sweep: Option<&str>) -> Result<Model> {
    if crate::measured::is_measured_spec(spec) {
        if sweep.is_some() {
            return Err(Error::invalid(format!(
                "{spec}: a measured file has no parameter to sweep"
            )));
        }
        return crate::measured::load(spec, set);
    }
    let mut m = if is_file_spec(spec) {
        read(Path::new(spec))?
    } else {
        Model::parse(spec)?
    };
    for s in set {
        m.set_str(&sampler_by_name(s)?)?;
    }
    if let Some(name) = sweep {
        m.sweep(name)?;
    }
    Ok(m)
}

/// `sampler=NAME` with a sampler's name as `chi2 --sampler` spells it (`ggx-vndf`) turned into its
/// number; any other setting as given.
///
/// ```
/// assert_eq!(vkbrdf::io::brdf::sampler_by_name("sampler=ggx-vndf").unwrap(), "sampler=2");
/// assert_eq!(vkbrdf::io::brdf::sampler_by_name("sampler=2").unwrap(), "sampler=2");
/// assert!(vkbrdf::io::brdf::sampler_by_name("sampler=ggx-vnfd").is_err());
/// ```
pub fn sampler_by_name(s: &str) -> Result<String> {
    match s.split_once('=') {
        Some((k, v)) if k.trim() == "sampler" && v.trim().parse::<f64>().is_err() => {
            let id = v
                .trim()
                .parse::<crate::analysis::chi2::Sampler>()
                .map_err(|e| Error::invalid(format!("--set sampler: {e}")))?
                .id();
            Ok(format!("sampler={id}"))
        }
        _ => Ok(s.to_string()),
    }
}

/// `grid`'s roughness axis fitted to what `output` of `model` reads: with `alpha_x`/`alpha_y`
/// fixing the lobe ([`Model::reads_roughness`] false) the axis has one value (the lobe's α as
/// √(α_x α_y)) and the array keeps its rank; a list given there (`given`) is refused, since it
/// would repeat one slice.
///
/// ```
/// use vkbrdf::model::terms::Output;
/// let m = vkbrdf::io::brdf::load_model("d=ggx,g=smith-correlated,f=schlick",
///     &["alpha_x=0.1".into(), "alpha_y=0.4".into()], None).unwrap();
/// let g = vkbrdf::io::brdf::fit_roughness(&m, Output::Brdf, vkbrdf::Grid::default_grid(), false).unwrap();
/// assert_eq!(g.roughness.len(), 1);
/// assert!(vkbrdf::io::brdf::fit_roughness(&m, Output::Brdf, vkbrdf::Grid::default_grid(), true).is_err());
/// ```
pub fn fit_roughness(model: &Model, output: Output, grid: Grid, given: bool) -> Result<Grid> {
    if model.reads_roughness(output) {
        return Ok(grid);
    }
    if given && grid.roughness.len() > 1 {
        return Err(Error::invalid(format!(
            "{}: alpha_x and alpha_y fix the lobe's roughness and `{output}` reads no other: {} roughness values would give {} identical slices (give one value, or none)",
            model.name,
            grid.roughness.len(),
            grid.roughness.len()
        )));
    }
    if given {
        return Ok(grid);
    }
    let p = &model.params;
    let alpha = (p.alpha_x.unwrap_or(1.0) * p.alpha_y.unwrap_or(1.0)).sqrt();
    grid.with_roughness(&[alpha], true)
}

/// `grid` fitted to `model`: a user file's roughness axis becomes its swept parameter's values
/// (`sweep`, range-checked against the file's MIN and MAX; one row without it); a catalogue model
/// keeps the grid and refuses a sweep.
pub fn fit_grid(model: &Model, grid: Grid, sweep: Option<(&str, &[f64])>) -> Result<Grid> {
    if model.measured.is_some() {
        // One row: a measured file has no roughness axis.
        return grid.with_sweep(&[0.0]);
    }
    let Some(u) = &model.user else {
        if sweep.is_some() {
            return Err(Error::invalid(
                "--sweep binds a user file's parameter; a catalogue model sweeps roughness with --roughness or --alpha",
            ));
        }
        return Ok(grid);
    };
    let values = match sweep {
        Some((name, v)) => {
            let (_, p) = u.brdf.param(name)?;
            for &x in v {
                p.check(&[x], "--sweep")?;
            }
            v.to_vec()
        }
        None => vec![0.0],
    };
    grid.with_sweep(&values)
}
