//! Albedo tables and multiple-scattering compensation: the compensated white furnace closes, the
//! tables' interpolation error is what the README says, Kulla-Conty is reciprocal and Turquin is not.

mod common;

use vkbrdf::Model;
use vkbrdf::analysis::lut::interpolation_error;
use vkbrdf::analysis::physics::{Sampling, check};
use vkbrdf::engine::albedo::albedo_gpu;
use vkbrdf::engine::tables::{LutSpec, MuAxis, build};
use vkbrdf::grid::rough_values;

#[test]
fn compensated_ggx_furnace_stays_within_2e_3() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let m = ev
        .prepare(&Model::parse("d=ggx,g=smith-correlated,f=none,ms=kulla-conty").unwrap())
        .unwrap();
    let alphas = [0.0, 1e-4, 1e-3, 0.01, 0.1, 0.3, 0.5, 0.8, 1.0];
    let thetas: Vec<f64> = [1e-3f64, 0.01, 0.1, 0.5, 1.0]
        .iter()
        .map(|mu| mu.acos().to_degrees())
        .collect();
    let rows = albedo_gpu(
        ev,
        &m,
        &thetas,
        &rough_values(&alphas, true),
        Sampling {
            samples: 1 << 17,
            replicas: 16,
            seed: 99,
        },
    )
    .unwrap();
    for r in &rows {
        let e = r.albedo[0];
        assert!(e.is_finite(), "alpha {} mu {}: {e}", r.alpha, r.mu);
        // Below α = 0.01 at grazing the compensation lobe lives at μi ≲ 10 α, where neither the
        // cosine nor the visible-normal strategy puts samples: the furnace misses it there (at
        // α 1e-4, μ 1e-3 it read 0.9963 ± 5e-5), so that corner is judged below, by quadrature.
        if r.alpha < 0.01 && r.mu < 0.1 {
            continue;
        }
        assert!(
            (e - 1.0).abs() <= 2e-3 + 3.0 * r.albedo_err[0],
            "alpha {} mu {}: E = {e} ± {}",
            r.alpha,
            r.mu,
            r.albedo_err[0]
        );
    }
    // The corner: E = E_ss(μo) + the Kulla-Conty lobe's albedo, which is separable with F = 1,
    // C(μo) · 2∫C(μi) μi dμi / C_avg, each by quadrature (E_ss on the device, the rest of the
    // table's own interpolant in f64).
    let lut = m.table().unwrap();
    let ss = vkbrdf::Material::new(&vkbrdf::engine::tables::single_scatter(m.model())).unwrap();
    for &a in &[1e-4, 5e-4, 1e-3, 5e-3] {
        let rv = rough_values(&[a], true)[0];
        let n = 1 << 16;
        let c = |mu: f64| vkbrdf::cpu::lut::lut_c::<f64>(lut, mu, rv.alpha_eval as f32 as f64);
        let integral: f64 = (0..n)
            .map(|k| {
                let mu = (k as f64 + 0.5) / n as f64;
                2.0 * c(mu) * mu / n as f64
            })
            .sum();
        let c_avg = vkbrdf::cpu::lut::lut_c_avg::<f64>(lut, rv.alpha_eval as f32 as f64);
        for mu in [1e-3f64, 0.01] {
            let node = [mu, (1.0 - mu * mu).sqrt()];
            let e_ss =
                vkbrdf::engine::albedo::albedo_quad_gpu(ev, &ss, &[node], &[rv], 16).unwrap()[0];
            let e = e_ss + c(mu) * integral / c_avg;
            assert!((e - 1.0).abs() <= 2e-3, "alpha {a} mu {mu}: E = {e}");
        }
    }
    common::assert_no_validation_messages(ev);
}

#[test]
fn uncompensated_ggx_loses_energy_that_compensation_restores() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let s = Sampling {
        samples: 1 << 14,
        replicas: 16,
        seed: 5,
    };
    let plain = Model::parse("d=ggx,g=smith-correlated,f=none").unwrap();
    let plain = ev.prepare(&plain).unwrap();
    let e = albedo_gpu(ev, &plain, &[0.0], &rough_values(&[1.0], true), s).unwrap()[0].albedo[0];
    assert!(e < 0.35, "single scattering at alpha 1 keeps {e}");
    // With a coloured conductor the compensation adds F_avg-weighted energy: E_ms > E_ss.
    let mut gold = Model::parse("d=ggx,g=smith-correlated,f=conductor").unwrap();
    let ss = albedo_gpu(
        ev,
        &ev.prepare(&gold).unwrap(),
        &[30.0],
        &rough_values(&[0.8], true),
        s,
    )
    .unwrap()[0]
        .albedo;
    gold.ms = vkbrdf::model::MultiScatter::KullaConty;
    let ms = albedo_gpu(
        ev,
        &ev.prepare(&gold).unwrap(),
        &[30.0],
        &rough_values(&[0.8], true),
        s,
    )
    .unwrap()[0]
        .albedo;
    for c in 0..3 {
        assert!(
            ms[c] > ss[c] && ms[c] < 1.0,
            "channel {c}: {} -> {}",
            ss[c],
            ms[c]
        );
    }
}

#[test]
fn kulla_conty_is_reciprocal_and_turquin_is_not() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("0:90:10", "0:90:10", "0:360:8", &[0.0, 0.05, 0.5, 1.0]);
    let s = Sampling {
        samples: 1 << 10,
        replicas: 16,
        seed: 2,
    };
    for spec in [
        "d=ggx,g=smith-correlated,f=schlick,ms=kulla-conty",
        "d=beckmann,g=smith-separable,f=dielectric,ms=kulla-conty",
    ] {
        let r = check(
            ev,
            &ev.prepare(&Model::parse(spec).unwrap()).unwrap(),
            &grid,
            s,
        )
        .unwrap();
        assert!(
            r.reciprocal_by_design && r.reciprocity_max_rel <= 2e-5,
            "{spec}: {}",
            r.reciprocity_max_rel
        );
        assert_eq!(
            r.nan + r.inf + r.negative,
            0,
            "{spec}: alpha -> 0 gives no 0/0"
        );
    }
    let t = check(
        ev,
        &ev.prepare(&Model::parse("d=ggx,g=smith-correlated,f=schlick,ms=turquin").unwrap())
            .unwrap(),
        &grid,
        s,
    )
    .unwrap();
    assert!(
        !t.reciprocal_by_design && t.reciprocity_max_rel > 1e-3,
        "{}",
        t.reciprocity_max_rel
    );
    assert_eq!(t.nan + t.inf + t.negative, 0);
}

#[test]
fn compensated_models_pass_parity() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::hard_grid();
    for spec in [
        "d=ggx,g=smith-correlated,f=schlick,ms=kulla-conty",
        "diffuse=lambert,d=ggx,g=schlick-ue4,f=schlick,weight=ue4,ms=kulla-conty",
        "d=gtr,g=smith-correlated,f=conductor,ms=kulla-conty",
        "d=ggx,g=smith-correlated,f=dielectric,ms=turquin",
    ] {
        let rep = vkbrdf::analysis::parity::run(
            ev,
            &ev.prepare(&Model::parse(spec).unwrap()).unwrap(),
            &grid,
        )
        .unwrap();
        assert!(
            rep.pass,
            "{spec}: {:.3e} > {:.1e}; {:?}",
            rep.max_rel_err,
            rep.tolerance,
            rep.worst.first()
        );
    }
}

#[test]
fn default_table_interpolation_error_is_below_2e_3() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let m = Model::parse("d=ggx,g=smith-correlated").unwrap();
    let t = build(ev, &m, LutSpec::default()).unwrap();
    assert_eq!(LutSpec::default().mu_axis, MuAxis::Masking);
    let e = interpolation_error(ev, &m, &t, 1 << 15).unwrap();
    assert!(e.max < 2e-3, "{e:?}");
    // E_avg from the table: E_avg(α=1) of GGX with height-correlated Smith, F = 1, is about 0.42.
    let e_avg_1 = 1.0 - t.data[t.n_alpha * t.n_mu + t.n_alpha - 1];
    assert!((0.38..0.46).contains(&e_avg_1), "{e_avg_1}");
    let dir = tempfile::tempdir().unwrap();
    vkbrdf::io::lut::write(
        &t,
        &m,
        Some(&dir.path().join("t.exr")),
        Some(&dir.path().join("t.npy")),
    )
    .unwrap();
    let (w, h, _) = vkbrdf::io::exr::read_rgb(&dir.path().join("t.exr")).unwrap();
    assert_eq!((w, h), (32, 32));
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    assert_eq!(side["shape"], serde_json::json!([32, 32]));
}
