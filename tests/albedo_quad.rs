//! The albedo quadrature (`albedo_quad.comp`), what the multiple-scattering tables are built
//! from: the device's f32 rule against its f64 twin at every node, the rule's own convergence
//! with panels, an independent f64 quadrature, and tables whose error is the interpolation's.

mod common;

use vkbrdf::Model;
use vkbrdf::engine::albedo::{albedo_quad_cpu, albedo_quad_gpu};
use vkbrdf::engine::tables::{LutSpec, build, quadrature_applies, single_scatter};
use vkbrdf::grid::rough_values;

const SMOOTH: [&str; 5] = [
    "d=ggx,g=smith-correlated",
    "d=ggx,g=smith-separable",
    "d=beckmann,g=smith-correlated",
    "d=gaussian,g=smith-correlated",
    "d=ggx,g=schlick-ue4",
];

fn nodes(mus: &[f64]) -> Vec<[f64; 2]> {
    mus.iter().map(|&m| [m, (1.0 - m * m).sqrt()]).collect()
}

#[test]
fn the_device_rule_equals_its_f64_twin_and_the_rule_has_converged() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mus = nodes(&[1e-5, 0.01, 0.1, 0.3, 0.5, 0.8, 1.0]);
    let rough = rough_values(&[1e-5, 1e-3, 0.05, 0.25, 0.6, 1.0], true);
    for spec in SMOOTH {
        let m = vkbrdf::Material::new(&single_scatter(&Model::parse(spec).unwrap())).unwrap();
        assert!(quadrature_applies(&m.key()), "{spec}");
        let gpu = albedo_quad_gpu(ev, &m, &mus, &rough, 16).unwrap();
        for (j, r) in rough.iter().enumerate() {
            for (i, mu) in mus.iter().enumerate() {
                let c16 = albedo_quad_cpu(&m, *mu, *r, 16);
                let c32 = albedo_quad_cpu(&m, *mu, *r, 32);
                let g = gpu[j * mus.len() + i];
                assert!(
                    (g - c16).abs() <= 1e-5,
                    "{spec} α {} μ {}: {g} vs {c16}",
                    r.alpha,
                    mu[0]
                );
                assert!(
                    (c32 - c16).abs() <= 1e-5,
                    "{spec} α {} μ {}: {c16} vs {c32}",
                    r.alpha,
                    mu[0]
                );
            }
        }
    }
    let m = vkbrdf::Material::new(&single_scatter(&Model::parse(SMOOTH[0]).unwrap())).unwrap();
    assert!(albedo_quad_gpu(ev, &m, &mus, &rough, 65).is_err());
    common::assert_no_validation_messages(ev);
}

#[test]
fn the_rule_agrees_with_an_independent_quadrature() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // physics::albedo_quadrature: another change of variables (tan θh = s u/(1 − u)) over the
    // whole half-vector hemisphere, in f64.
    let rough = rough_values(&[0.05, 0.25, 1.0], true);
    for spec in &SMOOTH[..3] {
        let m = vkbrdf::Material::new(&single_scatter(&Model::parse(spec).unwrap())).unwrap();
        for theta in [0.0f64, 45.0, 75.0] {
            let (c, s) = vkbrdf::grid::cos_sin_deg(theta);
            let e = albedo_quad_gpu(ev, &m, &[[c, s]], &rough, 16).unwrap();
            for (k, r) in rough.iter().enumerate() {
                let want = vkbrdf::analysis::physics::albedo_quadrature(&m, theta, *r)[0];
                assert!(
                    (e[k] - want).abs() < 1e-4,
                    "{spec} θ {theta} α {}: {} vs {want}",
                    r.alpha,
                    e[k]
                );
            }
        }
    }
}

#[test]
fn a_quadrature_table_is_limited_by_its_interpolation_alone() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // Bilinear interpolation: the error falls about 4x per doubling where a Monte Carlo table's
    // stalls at its noise (the cost report's albedo-table axis).
    let m = Model::parse("d=ggx,g=smith-correlated").unwrap();
    let err = |s: usize, quadrature: bool| {
        let spec = LutSpec {
            n_mu: s,
            n_alpha: s,
            quadrature,
            ..LutSpec::default()
        };
        let t = build(ev, &m, spec).unwrap();
        vkbrdf::analysis::lut::interpolation_error(ev, &m, &t, 1 << 12).unwrap()
    };
    let (e8, e16, e32) = (err(8, true), err(16, true), err(32, true));
    assert_eq!(e8.mc_sigma, 0.0);
    assert!(
        e8.rms > 3.0 * e16.rms && e16.rms > 3.0 * e32.rms,
        "{e8:?} {e16:?} {e32:?}"
    );
    // A lobe the quadrature does not cover is still built, by the furnace.
    let berry = Model::parse("d=berry,g=smith-correlated").unwrap();
    assert!(!quadrature_applies(&single_scatter(&berry).variant_key()));
    let spec = LutSpec {
        n_mu: 4,
        n_alpha: 4,
        samples: 1 << 10,
        ..LutSpec::default()
    };
    assert!(
        build(ev, &berry, spec)
            .unwrap()
            .data
            .iter()
            .all(|x| x.is_finite())
    );
}

#[test]
fn c_avg_between_rows_follows_the_lookups_own_integral() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // The compensation closes where C_avg(α) = 2∫C(μ, α) μ dμ of the same lookup; between rows it
    // is interpolated (C_avg/α on the masking axis), so check it against that integral.
    let m = Model::parse("d=ggx,g=smith-correlated").unwrap();
    let t = build(ev, &m, LutSpec::default()).unwrap();
    assert_eq!(
        vkbrdf::cpu::lut::lut_row_alpha::<f64>(&t, 0),
        vkbrdf::engine::albedo::ALBEDO_ALPHA_MIN
    );
    for a in [1e-4f64, 3e-4, 1.0406e-3, 2e-3, 0.01, 0.05, 0.2, 0.5, 0.9] {
        let n = 1 << 18;
        let direct: f64 = (0..n)
            .map(|k| {
                let mu = (k as f64 + 0.5) / n as f64;
                2.0 * vkbrdf::cpu::lut::lut_c::<f64>(&t, mu, a) * mu / n as f64
            })
            .sum();
        let look = vkbrdf::cpu::lut::lut_c_avg::<f64>(&t, a);
        assert!(
            (look - direct).abs() <= 0.03 * direct,
            "α {a}: {look} vs {direct}"
        );
    }
}
