//! The stability suite (`vkbrdf stress --all`) passes, and property tests sweep random inputs near
//! each corner on the device and on the CPU twin.

mod common;

use proptest::prelude::*;
use vkbrdf::Model;
use vkbrdf::engine::{Layout, eval_cpu_at};
use vkbrdf::grid::{rough_table, rough_values};

#[test]
fn stress_all_passes() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let models = vkbrdf::analysis::stress::all_models();
    assert!(models.len() >= 30, "{} models", models.len());
    let rep = vkbrdf::analysis::stress::run(ev, &models, true).unwrap();
    let failed: Vec<String> = rep
        .rows
        .iter()
        .filter(|r| !r.pass)
        .map(|r| {
            format!(
                "{} / {}: {:?} worst {:?}",
                r.model, r.case, r.properties, r.worst
            )
        })
        .chain(
            rep.limits
                .iter()
                .filter(|l| !l.1)
                .map(|l| format!("limit {}: {}", l.0, l.2)),
        )
        .collect();
    assert!(failed.is_empty(), "{}", failed.join("\n"));
    assert_eq!(rep.limits.len(), 11);
    common::assert_no_validation_messages(ev);
}

/// A cos θ near one of the corners: 0, 1, or anywhere.
fn corner_cos() -> impl Strategy<Value = f64> {
    prop_oneof![
        (0.0f64..1e-3),
        (1.0 - 1e-3..=1.0f64),
        (0.0f64..=1.0),
        Just(0.0),
        Just(1.0),
        (1e-9f64..1e-6),
    ]
}

/// An azimuth near 0, π, or anywhere.
fn corner_phi() -> impl Strategy<Value = f64> {
    let pi = std::f64::consts::PI;
    prop_oneof![(0.0f64..1e-3), (pi - 1e-3..=pi), (0.0..2.0 * pi), Just(pi)]
}

fn record(ci: f64, co: f64, phi: f64) -> vkbrdf::grid::Record {
    let s = |c: f64| (1.0 - c * c).max(0.0).sqrt();
    let h = (0.5 * phi).cos();
    vkbrdf::grid::record_cs(ci, s(ci), co, s(co), phi.cos(), phi.sin(), 2.0 * h * h)
}

const MODELS: &[&str] = &[
    "ue4",
    "frostbite",
    "classic",
    "oren-nayar-blinn",
    "diffuse=oren-nayar,d=beckmann,g=smith-separable,f=dielectric",
    "diffuse=burley,d=gtr,g=smith-correlated,f=conductor",
    "d=gaussian,g=cook-torrance,f=schlick",
    "d=berry,g=smith-correlated-fast,f=none",
    "diffuse=lambert,specular=phong-normalized",
];

proptest! {
    #![proptest_config(common::proptest_config(24))]

    #[test]
    fn gpu_stays_within_tolerance_near_the_corners(
        pts in proptest::collection::vec((corner_cos(), corner_cos(), corner_phi()), 64),
        alpha in prop_oneof![(0.0f64..1e-6), (1e-6f64..1e-2), (0.0f64..=1.0), Just(1.0)],
        which in 0..MODELS.len(),
        gamma in 0.2f64..20.0,
    ) {
        let Some(ev) = common::evaluator() else { return Ok(()) };
        let mut m = Model::parse(MODELS[which]).unwrap();
        m.set("gamma", &[gamma]).unwrap();
        // The mirror at normal incidence joins the points: the lobe's peak sets the floor below
        // which values are judged absolutely (1e-6 of the slice's maximum, as `parity` judges);
        // 64 points in a narrow lobe's far tail alone would judge 1e-35 against 0 relatively.
        let pts: Vec<(f64, f64, f64)> = pts.into_iter().chain([(1.0, 1.0, 0.0)]).collect();
        let recs: Vec<f32> = pts.iter().flat_map(|&(a, b, p)| record(a, b, p).map(|x| x as f32)).collect();
        let rt = rough_table(&rough_values(&[alpha], true));
        let mat = ev.prepare(&m).unwrap();
        let gpu = ev.eval_points(&mat, &recs, &rt).unwrap().values;
        let r64: Vec<f64> = recs.iter().map(|&x| f64::from(x)).collect();
        let cpu: Vec<f64> = eval_cpu_at(&mat, &r64, Layout::Points(pts.len()), &rt);
        let peak = cpu.iter().fold(0.0f64, |a, &b| a.max(b));
        let floor = (1e-6 * peak).max(vkbrdf::analysis::stress::F32_FLOOR);
        for (g, c) in gpu.iter().zip(&cpu) {
            prop_assert!(g.is_finite() && *g >= 0.0, "gpu value {g}");
            prop_assert!(c.is_finite() && *c >= 0.0, "cpu value {c}");
            // As the stress suite judges: a subnormal the device flushes reads as 0 on both sides.
            let rel = vkbrdf::analysis::stress::floored_rel(f64::from(*g), *c, floor);
            prop_assert!(rel <= m.tolerance(), "{}: rel {rel:.3e} (gpu {g}, ref {c})", m.name);
        }
    }

    #[test]
    fn cpu_reference_is_reciprocal_finite_and_non_negative(
        ci in corner_cos(), co in corner_cos(), phi in corner_phi(),
        alpha in prop_oneof![(0.0f64..1e-6), (0.0f64..=1.0)],
        which in 0..MODELS.len(),
    ) {
        let m = Model::parse(MODELS[which]).unwrap();
        let rt = rough_table(&rough_values(&[alpha], true));
        let mat = vkbrdf::Material::new(&m).unwrap();
        let a = record(ci, co, phi);
        let b = vkbrdf::grid::record_cs(a[2], a[3], a[0], a[1], a[4], -a[5], a[6]);
        let fa: Vec<f64> = eval_cpu_at(&mat, &a, Layout::Points(1), &rt);
        let fb: Vec<f64> = eval_cpu_at(&mat, &b, Layout::Points(1), &rt);
        for (x, y) in fa.iter().zip(&fb) {
            prop_assert!(x.is_finite() && *x >= 0.0);
            if m.reciprocal() {
                prop_assert!((x - y).abs() <= 1e-12 * x.abs().max(1e-300), "{}: {x} vs {y}", m.name);
            }
        }
    }
}
