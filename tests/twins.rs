//! Lockstep twins: every GLSL function in shaders/brdf/<family>.glsl has a Rust function of the same
//! name in src/cpu/<family>.rs, and every term agrees with its twin on the device (per-term probe).

mod common;

use std::path::Path;

/// Names of the functions defined at top level of a GLSL file.
fn glsl_functions(src: &str) -> Vec<String> {
    src.lines()
        .filter(|l| {
            !l.starts_with(' ') && !l.starts_with('/') && !l.starts_with('#') && l.contains('(')
        })
        .filter_map(|l| {
            let head = l.split('(').next()?;
            let mut words = head.split_whitespace();
            let ty = words.next()?;
            let name = words.next()?;
            matches!(
                ty,
                "float" | "vec3" | "vec4" | "Geom" | "bool" | "uint" | "int"
            )
            .then(|| name.to_string())
        })
        .collect()
}

#[test]
fn every_glsl_term_has_a_rust_twin() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for entry in std::fs::read_dir(root.join("shaders/brdf")).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let glsl = std::fs::read_to_string(&path).unwrap();
        let rust_path = root.join(format!("src/cpu/{stem}.rs"));
        let rust = std::fs::read_to_string(&rust_path).unwrap_or_else(|_| {
            panic!(
                "{} has no twin file {}",
                path.display(),
                rust_path.display()
            )
        });
        let fns = glsl_functions(&glsl);
        assert!(
            !fns.is_empty() || stem == "types",
            "no functions found in {}",
            path.display()
        );
        for f in fns {
            let found =
                rust.contains(&format!("pub fn {f}<")) || rust.contains(&format!("pub fn {f}("));
            assert!(
                found,
                "GLSL {stem}.glsl::{f} has no Rust twin `pub fn {f}` in src/cpu/{stem}.rs"
            );
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} functions found");
}

#[test]
fn the_manifest_parser_sees_definitions_only() {
    let src = "float d_x(float a) {\n    return a;\n}\n// float not_me(float a)\nvec3 f_y(vec3 a,\n    float b) {\n";
    assert_eq!(
        glsl_functions(src),
        vec!["d_x".to_string(), "f_y".to_string()]
    );
}

#[test]
fn every_term_matches_its_twin_on_the_device() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let reps = vkbrdf::analysis::probe::run(ev).unwrap();
    assert_eq!(reps.len(), vkbrdf::analysis::probe::TERMS.len());
    for r in &reps {
        assert_eq!(
            r.bad_values, 0,
            "{}: NaN/Inf/negative on the device over its valid domain",
            r.term
        );
        assert!(
            r.pass,
            "{}: max rel {:.3e} > tolerance {:.1e}",
            r.term, r.max_rel_err, r.tolerance
        );
    }
    common::assert_no_validation_messages(ev);
}

#[test]
fn cpu_twin_is_finite_and_non_negative_over_every_domain() {
    for t in vkbrdf::analysis::probe::TERMS {
        for grp in vkbrdf::analysis::probe::inputs(t) {
            for a in grp {
                let v = vkbrdf::analysis::probe::cpu_term(t.id, &a);
                assert!(
                    v.iter().all(|x| x.is_finite() && *x >= 0.0),
                    "{} at {a:?}: {v:?}",
                    t.name
                );
            }
        }
    }
}
