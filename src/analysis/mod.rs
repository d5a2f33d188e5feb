//! What vkbrdf measures on top of the engine: parity against the f64 twin, the physical checks, the
//! albedo tables' files and errors, the stability suite, the cost report, culling, throughput and
//! the per-term probe. Each takes an [`crate::Evaluator`] and returns a plain report.

pub mod bench;
pub mod chi2;
pub mod cost;
pub mod cull;
pub mod dfg;
pub mod distance;
pub mod lut;
pub mod math64;
pub mod parity;
pub mod physics;
pub mod probe;
pub(crate) mod stats;
pub mod stress;

/// The catalogue as data: every term family with its citation and parameters, the parameters
/// with their ranges, the presets, the one-term outputs and the samplers (`vkbrdf models --json`).
///
/// ```
/// let c = vkbrdf::analysis::catalogue();
/// assert!(c["d"].as_array().unwrap().iter().any(|t| t["name"] == "ggx"));
/// assert!(c["presets"].as_array().unwrap().iter().any(|p| p["name"] == "ue4"));
/// ```
pub fn catalogue() -> serde_json::Value {
    use crate::model::{
        Diffuse, Fresnel, Geometry, MultiScatter, Ndf, Output, PARAMS, PRESETS, Specular, TermEnum,
        Weighting,
    };
    use serde_json::json;
    fn family<E: TermEnum>() -> serde_json::Value {
        E::ALL
            .iter()
            .map(|v| {
                let samplers: Vec<&str> = chi2::samplers_of(E::KEY, v.name())
                    .iter()
                    .map(|s| s.name())
                    .collect();
                json!({"name": v.name(), "citation": v.citation(), "params": v.params(),
                       "samplers": samplers})
            })
            .collect()
    }
    let presets: Vec<_> = PRESETS
        .iter()
        .map(|p| json!({"name": p.name, "what": p.what, "terms": p.spec, "sets": p.sets}))
        .collect();
    json!({
        "diffuse": family::<Diffuse>(), "specular": family::<Specular>(), "d": family::<Ndf>(),
        "g": family::<Geometry>(), "f": family::<Fresnel>(), "weight": family::<Weighting>(),
        "ms": family::<MultiScatter>(),
        "term": family::<Output>(), "params": PARAMS, "presets": presets,
        "samplers": chi2::SAMPLERS.iter().map(|(_, n, c)| json!({"name": n, "citation": c})).collect::<Vec<_>>(),
    })
}
