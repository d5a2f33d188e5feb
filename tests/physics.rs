//! Physical checks: the GPU white furnace agrees with the CPU quadrature within its own error bound,
//! closed forms hold, and reciprocity holds where the model promises it.
#![allow(clippy::needless_range_loop)]

mod common;

use vkbrdf::Model;
use vkbrdf::analysis::physics::{Sampling, albedo_quadrature, check};
use vkbrdf::engine::albedo::albedo_gpu;
use vkbrdf::grid::rough_values;

fn agree(spec: &str, sets: &[(&str, f64)], alphas: &[f64], thetas: &[f64]) {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut m = Model::parse(spec).unwrap();
    for (k, v) in sets {
        m.set(k, &[*v]).unwrap();
    }
    let m = ev.prepare(&m).unwrap();
    let rough = rough_values(alphas, true);
    let rows = albedo_gpu(
        ev,
        &m,
        thetas,
        &rough,
        Sampling {
            samples: 1 << 16,
            replicas: 16,
            seed: 7,
        },
    )
    .unwrap();
    for r in &rows {
        let rv = rough.iter().find(|x| x.alpha == r.alpha).unwrap();
        let q = albedo_quadrature(&m, r.theta_o, *rv);
        for c in 0..3 {
            let bound = 4.0 * r.albedo_err[c] + 2e-4 * q[c].abs().max(1e-3);
            assert!(
                (r.albedo[c] - q[c]).abs() <= bound,
                "{spec} alpha {} theta_o {}: gpu {} ± {} vs quadrature {}",
                r.alpha,
                r.theta_o,
                r.albedo[c],
                r.albedo_err[c],
                q[c]
            );
        }
    }
    common::assert_no_validation_messages(ev);
}

#[test]
fn lambert_furnace_is_the_albedo_exactly() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut m = Model::parse("diffuse=lambert").unwrap();
    m.set("albedo", &[1.0, 0.5, 0.25]).unwrap();
    let m = ev.prepare(&m).unwrap();
    let rows = albedo_gpu(
        ev,
        &m,
        &[0.0, 30.0, 60.0, 89.0],
        &rough_values(&[0.5], false),
        Sampling::default(),
    )
    .unwrap();
    for r in &rows {
        // Cosine sampling is exact for Lambert: every sample weighs ρ.
        for (c, want) in [1.0, 0.5, 0.25].iter().enumerate() {
            assert!((r.albedo[c] - want).abs() < 1e-6, "{r:?}");
        }
        let q = albedo_quadrature(&m, r.theta_o, rough_values(&[0.5], false)[0]);
        assert!((q[0] - 1.0).abs() < 1e-4, "quadrature of Lambert: {q:?}");
    }
}

#[test]
fn ggx_at_alpha_1_matches_its_closed_form() {
    // α = 1: D = 1/π; at μo = 1, Λ(v) = 0 and Λ(l) = (1/μ - 1)/2, so f = 1/(2π(1+μ)) and
    // E(1) = ∫₀¹ μ/(1+μ) dμ = 1 - ln 2.
    let Some(ev) = common::evaluator() else {
        return;
    };
    let m = ev
        .prepare(&Model::parse("d=ggx,g=smith-correlated,f=none").unwrap())
        .unwrap();
    let rows = albedo_gpu(
        ev,
        &m,
        &[0.0],
        &rough_values(&[1.0], true),
        Sampling {
            samples: 1 << 16,
            replicas: 16,
            seed: 11,
        },
    )
    .unwrap();
    let want = 1.0 - 2f64.ln();
    assert!(
        (rows[0].albedo[0] - want).abs() < 4.0 * rows[0].albedo_err[0] + 1e-5,
        "{} vs {want}",
        rows[0].albedo[0]
    );
    let q = albedo_quadrature(&m, 0.0, rough_values(&[1.0], true)[0]);
    assert!((q[0] - want).abs() < 1e-5, "quadrature {} vs {want}", q[0]);
}

#[test]
fn ggx_and_beckmann_albedo_agree_with_quadrature() {
    agree(
        "d=ggx,g=smith-correlated,f=none",
        &[],
        &[0.05, 0.25, 0.6, 1.0],
        &[0.0, 45.0, 75.0, 87.0],
    );
    agree(
        "d=beckmann,g=smith-separable,f=none",
        &[],
        &[0.1, 0.5, 1.0],
        &[0.0, 60.0, 85.0],
    );
}

#[test]
fn other_lobes_agree_with_quadrature() {
    agree("ue4", &[], &[0.1, 0.5], &[0.0, 70.0]);
    agree(
        "diffuse=oren-nayar",
        &[("oren_nayar_l2", 1.0)],
        &[0.3, 1.0],
        &[10.0, 80.0],
    );
    agree(
        "diffuse=lambert,specular=blinn-phong-normalized",
        &[("exponent", 64.0)],
        &[0.5],
        &[0.0, 50.0],
    );
    agree(
        "specular=phong-normalized",
        &[("exponent", 20.0)],
        &[0.5],
        &[0.0, 40.0],
    );
    agree(
        "d=gtr,g=smith-correlated,f=dielectric",
        &[("gamma", 1.5)],
        &[0.3],
        &[0.0, 60.0],
    );
    agree(
        "d=gaussian,g=smith-correlated,f=schlick",
        &[],
        &[0.1, 0.4],
        &[0.0, 70.0],
    );
    agree(
        "d=berry,g=cook-torrance,f=none",
        &[],
        &[0.2, 0.7],
        &[0.0, 50.0],
    );
}

#[test]
fn normalised_phong_has_unit_albedo_at_normal_incidence() {
    // (n+2)/(2π) (r·v)^n at v = n integrates to exactly 1 (README, Catalogue); the check derives it.
    let Some(ev) = common::evaluator() else {
        return;
    };
    for n in [1.0, 16.0, 200.0] {
        let mut m = Model::parse("specular=phong-normalized").unwrap();
        m.set("exponent", &[n]).unwrap();
        m.set("specular", &[1.0]).unwrap();
        let m = ev.prepare(&m).unwrap();
        let rows = albedo_gpu(
            ev,
            &m,
            &[0.0],
            &rough_values(&[0.5], false),
            Sampling {
                samples: 1 << 16,
                replicas: 16,
                seed: 3,
            },
        )
        .unwrap();
        let e = rows[0].albedo[0];
        assert!(
            (e - 1.0).abs() < 4.0 * rows[0].albedo_err[0] + 1e-4,
            "n {n}: E = {e} ± {}",
            rows[0].albedo_err[0]
        );
    }
}

#[test]
fn check_reports_reciprocity_and_energy() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("0:90:10", "0:90:10", "0:360:12", &[0.01, 0.25, 1.0]);
    let s = Sampling {
        samples: 1 << 12,
        replicas: 16,
        seed: 1,
    };
    let r = check(
        ev,
        &ev.prepare(&Model::preset("frostbite").unwrap()).unwrap(),
        &grid,
        s,
    )
    .unwrap();
    assert!(
        r.pass && r.reciprocal_by_design && r.reciprocity_max_rel <= 1e-5,
        "{r:?}"
    );
    assert!(r.energy_conserving, "frostbite max E {}", r.max_albedo);
    assert_eq!(r.albedo.len(), 30);
    // Sample b's (1 - Fd) weighting is not reciprocal, and check says so with a measured asymmetry.
    let b = check(
        ev,
        &ev.prepare(&Model::preset("oren-nayar-blinn").unwrap())
            .unwrap(),
        &grid,
        s,
    )
    .unwrap();
    assert!(
        !b.reciprocal_by_design && b.reciprocity_max_rel > 1e-3,
        "{}",
        b.reciprocity_max_rel
    );
    // Burley diffuse gains energy at grazing for rough surfaces, and is listed as known to.
    let mut burley = Model::parse("diffuse=burley").unwrap();
    burley.set("albedo", &[1.0]).unwrap();
    let c = check(ev, &ev.prepare(&burley).unwrap(), &grid, s).unwrap();
    assert!(
        c.max_albedo > 1.0 && c.known_energy_gain.is_some() && c.pass,
        "{}",
        c.max_albedo
    );
}

#[test]
fn the_cost_report_covers_every_axis() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("0:90:7", "0:90:7", "0:360:9", &[0.01, 0.5]);
    let rows = vkbrdf::analysis::cost::report(ev, &grid, true).unwrap();
    for axis in [
        "precision",
        "fresnel (dielectric)",
        "fresnel (conductor)",
        "masking-shadowing",
        "oren-nayar",
        "integer powers",
        "albedo table",
        "albedo samples",
        "dfg table (quadrature)",
        "direction pairs (grazing forward scattering)",
    ] {
        assert!(rows.iter().any(|r| r.axis == axis), "missing axis {axis}");
    }
    // Records made in the kernel keep the digits of those made on the host.
    let pairs: Vec<_> = rows
        .iter()
        .filter(|r| r.axis.starts_with("direction pairs"))
        .collect();
    assert_eq!(pairs.len(), if ev.device().float64 { 2 } else { 1 });
    assert!(pairs.iter().all(|r| r.max_rel_err <= 1e-5), "{pairs:?}");
    // The sampling axis: every (α, θo) cell names one best sampler, and the VNDF family beats the
    // cosine sampler per sample on the narrow lobe.
    let cells: std::collections::BTreeSet<&str> = rows
        .iter()
        .filter(|r| r.axis.starts_with("sampling"))
        .map(|r| r.axis.as_str())
        .collect();
    // GGX at 3 α, Berry, the Gaussian D, the bounded Ward, Phong and Blinn-Phong at 2, each at
    // 2 θo.
    assert_eq!(cells.len(), 26, "{cells:?}");
    for c in &cells {
        let best = rows
            .iter()
            .filter(|r| r.axis == *c && r.note.ends_with("best error per second"))
            .count();
        assert_eq!(best, 1, "{c}");
    }
    let sigma = |axis: &str, s: &str| {
        rows.iter()
            .find(|r| r.axis == axis && r.config == s)
            .unwrap()
            .max_rel_err
    };
    let narrow = "sampling (GGX alpha 0.1, theta_o 30)";
    assert!(sigma(narrow, "ggx-vndf") < 0.2 * sigma(narrow, "cosine"));
    assert!(sigma(narrow, "ggx-bounded") <= sigma(narrow, "ggx-vndf"));
    // Each lobe's own sampler beats the cosine on its narrow lobe.
    for (lobe, own) in [
        ("Berry D", "berry"),
        ("ward-bounded", "beckmann-ndf"),
        ("phong-normalized", "phong"),
        ("blinn-phong-normalized", "blinn-phong"),
        ("Gaussian D", "gaussian"),
    ] {
        let axis = format!("sampling ({lobe} alpha 0.1, theta_o 30)");
        assert!(sigma(&axis, own) < 0.5 * sigma(&axis, "cosine"), "{axis}");
    }
    // The model-sampling axis (quick: ue4 at 3 r × 2 θo): one best furnace error per cell; with
    // independent samples the albedo weight beats ½ on the faint smooth lobe, and the furnace's
    // pilot beats the former 0.6 there.
    let models: std::collections::BTreeSet<&str> = rows
        .iter()
        .filter(|r| r.axis.starts_with("model sampling"))
        .map(|r| r.axis.as_str())
        .collect();
    assert_eq!(models.len(), 6, "{models:?}");
    for c in &models {
        let best = rows
            .iter()
            .filter(|r| r.axis == *c && r.note.ends_with("best furnace error"))
            .count();
        assert_eq!(best, 1, "{c}");
    }
    let cell = |c: &str| -> Vec<&vkbrdf::analysis::cost::CostRow> {
        rows.iter()
            .filter(|r| {
                r.axis == "model sampling (ue4, r 0.1, theta_o 30)" && r.config.starts_with(c)
            })
            .collect()
    };
    let (old, half, lobe, pilot) = (
        cell("fixed 0.6")[0],
        cell("fixed 0.5")[0],
        cell("lobe albedos")[0],
        cell("the pilot's pick")[0],
    );
    assert!(
        lobe.max_rel_err < 0.1 * half.max_rel_err,
        "{lobe:?} vs {half:?}"
    );
    assert!(
        pilot.rms_rel_err < 0.5 * old.rms_rel_err,
        "{pilot:?} vs {old:?}"
    );
    // The bounded cap rejects no more than Heitz 2018's VNDF, whose rejection the caps share.
    for a in ["0.1", "0.5", "1"] {
        let axis = format!("rejection (GGX alpha {a}, theta_o 30)");
        let (b, v) = (sigma(&axis, "ggx-bounded"), sigma(&axis, "ggx-vndf"));
        assert!(b <= v + 1e-3, "{axis}: {b} vs {v}");
        assert!((sigma(&axis, "ggx-caps") - v).abs() < 0.01, "{axis}");
    }
    // The DFG quadrature: more panels, a smaller change of the rule.
    let dfg: Vec<f64> = rows
        .iter()
        .filter(|r| r.axis == "dfg table (quadrature)")
        .map(|r| r.max_rel_err)
        .collect();
    assert!(dfg.windows(2).all(|w| w[1] < w[0]), "{dfg:?}");
    for r in rows.iter().filter(|r| r.config.ends_with("gpu f32")) {
        assert!(r.max_rel_err <= 3e-5, "{r:?}");
    }
    // The f64 GPU kernel agrees with the CPU f64 twin to rounding (where the device has f64).
    if ev.device().float64 {
        for name in ["ue4 gpu f64", "frostbite gpu f64"] {
            let r = rows
                .iter()
                .find(|r| r.config == name)
                .unwrap_or_else(|| panic!("{name} missing"));
            assert!(r.max_rel_err < 1e-12, "{r:?}");
        }
    }
    common::assert_no_validation_messages(ev);
    // The exact configuration of an axis is on its Pareto front (nothing is both faster and more accurate).
    let i = rows
        .iter()
        .position(|r| r.axis == "masking-shadowing" && r.config == "smith-correlated")
        .unwrap();
    assert!(vkbrdf::analysis::cost::pareto(&rows, i));
    assert!(vkbrdf::analysis::cost::markdown(&rows).lines().count() == rows.len() + 2);
    // Every row timed as the f32 kernel carries its counted cost, and only those rows do.
    for r in &rows {
        let kernel = r.note.starts_with("GPU kernel");
        assert_eq!(r.flops.is_some(), kernel, "{r:?}");
        assert_eq!(r.special.is_some(), kernel, "{r:?}");
    }
    let cost = |config: &str| {
        let r = rows.iter().find(|r| r.config == config).unwrap();
        (r.flops.unwrap(), r.special.unwrap())
    };
    // The counts follow the terms: full Oren-Nayar costs more than the fast form, the
    // height-correlated Smith's square roots are specials, and frostbite's roughness-dependent
    // integer powers become pow() calls under USE_POW. ue4's one power, Schlick's (1 − cos θd)⁵,
    // is roughness-free and computed once per direction pair, outside the loop the specials count.
    assert!(cost("full").0 > 4.0 * cost("fast (sample b)").0);
    assert!(cost("smith-correlated").1 > cost("schlick").1);
    assert!(cost("frostbite pow()").1 > cost("frostbite multiplication").1);
    assert_eq!(cost("ue4 pow()").1, cost("ue4 multiplication").1);
    // The front by counted flops (deterministic, unlike time): Hammon's fast Smith is on it, the
    // Cook-Torrance G is not (more flops and more error than Hammon's), nor is a row without flops.
    let flops = |r: &vkbrdf::analysis::cost::CostRow| r.flops;
    let at = |c: &str| rows.iter().position(|r| r.config == c).unwrap();
    assert!(vkbrdf::analysis::cost::pareto_by(
        &rows,
        at("smith-correlated"),
        &flops
    ));
    assert!(vkbrdf::analysis::cost::pareto_by(
        &rows,
        at("smith-correlated-fast"),
        &flops
    ));
    assert!(!vkbrdf::analysis::cost::pareto_by(
        &rows,
        at("cook-torrance"),
        &flops
    ));
    assert!(!vkbrdf::analysis::cost::pareto_by(
        &rows,
        at("ue4 cpu f64"),
        &flops
    ));
}

#[test]
fn albedo_split_into_dispatches_draws_the_same_samples() {
    // A tiny per-dispatch budget forces many dispatches; each task's samples follow from its
    // global index, so the estimate is bit-identical to one dispatch's.
    let Some(ev) = common::evaluator() else {
        return;
    };
    let m = ev.prepare(&Model::preset("frostbite").unwrap()).unwrap();
    let rough = rough_values(&[0.05, 0.4], true);
    let thetas = [0.0, 30.0, 60.0, 85.0];
    let s = Sampling {
        samples: 1 << 14,
        replicas: 8,
        seed: 3,
    };
    let whole = albedo_gpu(ev, &m, &thetas, &rough, s).unwrap();
    // 64 tasks per dispatch: 2 × 4 × 8 × 2 = 128 tasks, 2 dispatches.
    let small = common::evaluator_with_chunk(64 * 16);
    let split = albedo_gpu(&small, &m, &thetas, &rough, s).unwrap();
    assert_eq!(whole.len(), split.len());
    for (a, b) in whole.iter().zip(&split) {
        assert_eq!(a.albedo, b.albedo, "θo {} α {}", a.theta_o, a.alpha);
        assert_eq!(a.albedo_err, b.albedo_err);
    }
    assert!(small.gpu().take_validation_messages().is_empty());
}
