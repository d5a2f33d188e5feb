//! The JSON sidecar beside every `.npy` of values: what was evaluated (model, variant, terms with
//! citations, parameters), on which grid and axes, by whom, and under which conventions.

use serde_json::{Value, json};

use crate::engine::{Backend, Material};
use crate::grid::{CONVENTIONS, Grid};

/// The `.npy` shape of a grid's values: `[roughness, θi, θo, φ, 3]`, or with a φ_i axis
/// `[roughness, φ_i, θi, θo, φ, 3]`.
pub fn npy_shape(grid: &Grid) -> Vec<u64> {
    grid.shape()
}

/// The axes in output order, by name.
fn axes(grid: &Grid) -> Value {
    let mut names = vec!["roughness"];
    if grid.phi_i.is_some() {
        names.push("phi_i");
    }
    names.extend(["theta_i", "theta_o", "phi", "rgb"]);
    json!(names)
}

/// The sidecar of a grid's values; `extra` holds the run's own figures (kernel time, chunks…).
pub fn sidecar(
    m: &Material,
    grid: &Grid,
    backend: Backend,
    device: Option<&str>,
    extra: Value,
) -> Value {
    let model = m.model();
    let mut degrees = json!({"theta_i": grid.theta_i.values(), "theta_o": grid.theta_o.values(), "phi": grid.phi.values()});
    if grid.phi_i.is_some() {
        degrees["phi_i"] = json!(grid.phi_i_values());
    }
    let (params, variant) = match &model.user {
        Some(u) => (
            json!({"file": u.path, "values": u.settings().into_iter().map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
                   "declared": u.brdf.params, "sweep": u.sweep_name()}),
            "user file".to_string(),
        ),
        None => (json!(model.params), m.key().to_string()),
    };
    json!({
        "model": model.name,
        "variant": variant,
        "terms": terms(m),
        "params": params,
        "f0_used": model.f0(),
        "grid": grid,
        "shape": npy_shape(grid),
        "axes": axes(grid),
        "axes_degrees": degrees,
        "conventions": CONVENTIONS,
        "backend": backend,
        "device": device,
        "dtype": "float32",
        "extra": extra,
    })
}

/// The terms a material uses, each with its role and citation.
pub fn terms(m: &Material) -> Value {
    if let Some(u) = &m.model().user {
        return json!([{"role": "brdf", "term": u.path, "citation": "user file (BRDF Explorer format)"}]);
    }
    m.model()
        .terms_used()
        .iter()
        .map(|(r, n, c)| json!({"role": r, "term": n, "citation": c}))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sidecar_names_shape_variant_and_conventions() {
        let m = Material::new(&crate::Model::preset("ue4").unwrap()).unwrap();
        let g = Grid::parse("0:90:2", "0:90:3", "0:360:4", "0.5").unwrap();
        let v = sidecar(&m, &g, Backend::Cpu, None, json!({}));
        assert_eq!(v["shape"], json!([1, 2, 3, 4, 3]));
        assert_eq!(v["variant"], m.key().to_string());
        assert_eq!(v["conventions"], CONVENTIONS);
        assert_eq!(v["backend"], "cpu");
        assert!(v["terms"].as_array().is_some_and(|t| !t.is_empty()));
    }
}
