//! Measured materials as models: the readers of MERL (Matusik et al. 2003) and RGL-EPFL (Dupuy &
//! Jakob 2018) files and their reconstructions' CPU twins; the kernels are
//! `shaders/measured/*.glsl`, built into `user.comp`. Each format implements
//! [`crate::model::measured::Tabulated`], which the engine evaluates like any model.

pub mod merl;
pub mod rgl;
pub mod tensor;

use std::path::Path;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::measured::Tabulated;

/// atan(y, x) in f32, step for step as `shaders/measured/common.glsl`'s `measured_atan2`
/// (Cephes' atanf polynomial after range reduction; atan(0, 0) = 0): the nearest-bin twin takes
/// its bin from the same arithmetic as the kernel.
///
/// ```
/// let a = vkbrdf::measured::atan2_f32(1.0, 2.0);
/// assert!((a - 1.0f32.atan2(2.0)).abs() < 2e-7);
/// assert_eq!(vkbrdf::measured::atan2_f32(0.0, 0.0), 0.0);
/// ```
#[allow(clippy::excessive_precision)] // The shader's literals, digit for digit.
pub fn atan2_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::PI;
    let (ax, ay) = (x.abs(), y.abs());
    let (hi, lo) = (ax.max(ay), ax.min(ay));
    let mut t = if hi > 0.0 { lo / hi } else { 0.0 };
    let mut base = 0.0f32;
    if t > 0.414213562373095 {
        base = 0.25 * PI;
        t = (t - 1.0) / (t + 1.0);
    }
    let z = t * t;
    let mut r = ((((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z
        - 3.33329491539e-1)
        * z)
        * t
        + t
        + base;
    if ay > ax {
        r = 0.5 * PI - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// Whether a `--model` value names a measured file (`.bsdf` RGL, `.binary` MERL).
///
/// ```
/// assert!(vkbrdf::measured::is_measured_spec("paper_white_rgb.bsdf"));
/// assert!(vkbrdf::measured::is_measured_spec("gold.binary"));
/// assert!(!vkbrdf::measured::is_measured_spec("ue4"));
/// ```
pub fn is_measured_spec(spec: &str) -> bool {
    !spec.contains('=') && (spec.ends_with(".bsdf") || spec.ends_with(".binary"))
}

/// How a MERL table is read between its bins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
pub enum Lookup {
    /// The bin the direction pair falls in (MERL's reference reader).
    #[default]
    Nearest,
    /// Trilinear in the (θh index, θd, φd) bin coordinates.
    Trilinear,
}

/// A measured file as a model; `settings` may hold `lookup=nearest|trilinear` (MERL).
pub fn load(spec: &str, settings: &[String]) -> Result<Model> {
    let mut lookup = Lookup::Nearest;
    for s in settings {
        match s.split_once('=').map(|(k, v)| (k.trim(), v.trim())) {
            Some(("lookup", "nearest")) => lookup = Lookup::Nearest,
            Some(("lookup", "trilinear")) => lookup = Lookup::Trilinear,
            _ => {
                return Err(Error::invalid(format!(
                    "{spec}: a measured file takes only lookup=nearest or lookup=trilinear (a MERL file), not `{s}`"
                )));
            }
        }
    }
    let path = Path::new(spec);
    let table: Arc<dyn Tabulated> = if spec.ends_with(".bsdf") {
        if lookup != Lookup::Nearest {
            return Err(Error::invalid(format!(
                "{spec}: lookup= chooses a MERL file's interpolation; an RGL file has its own reconstruction"
            )));
        }
        Arc::new(rgl::Rgl::read(path)?)
    } else {
        Arc::new(merl::MerlTable::read(path, lookup)?)
    };
    let bytes = (table.data().len() as u128 + table.header().len() as u128) * 4;
    crate::grid::within_budget(&format!("{spec}'s table"), bytes)?;
    Ok(Model::from_measured(spec, table))
}
