//! The JSON sidecar beside every `.npy` of values: what was evaluated (model, variant, terms with
//! citations, parameters), on which grid and axes, by whom, and under which conventions.

use serde_json::{Value, json};

use crate::engine::{Backend, Material};
use crate::grid::{CONVENTIONS, Grid};

/// The `.npy` shape of a grid's values: `[roughness, θi, θo, φ, 3]`.
pub fn npy_shape(grid: &Grid) -> [u64; 5] {
    [
        grid.roughness.len() as u64,
        grid.theta_i.count as u64,
        grid.theta_o.count as u64,
        grid.phi.count as u64,
        3,
    ]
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
    json!({
        "model": model.name,
        "variant": m.key().to_string(),
        "terms": terms(m),
        "params": model.params,
        "f0_used": model.f0(),
        "grid": grid,
        "shape": npy_shape(grid),
        "axes_degrees": {"theta_i": grid.theta_i.values(), "theta_o": grid.theta_o.values(), "phi": grid.phi.values()},
        "conventions": CONVENTIONS,
        "backend": backend,
        "device": device,
        "dtype": "float32",
        "extra": extra,
    })
}

/// The terms a material uses, each with its role and citation.
pub fn terms(m: &Material) -> Value {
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
