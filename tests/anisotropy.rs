//! Anisotropic GGX (α_x ≠ α_y): parity with φ_i, A = 0 is the isotropic code, −A is a 90° turn of
//! the tangent, and the (α_x, α_y) maps.

mod common;

use vkbrdf::Model;
use vkbrdf::cpu::brdf::{Params, aniso_alphas};
use vkbrdf::grid::Axis;

fn phi_i_grid(phi_i: &str, alphas: &[f64]) -> vkbrdf::Grid {
    common::grid("0:90:19", "0:90:19", "0:360:37", alphas)
        .with_phi_i(Axis::parse("phi-i", phi_i, false, (0.0, 360.0)).unwrap())
        .unwrap()
}

/// The parity cases of an anisotropic lobe: A = 0.7, α_x 1e-4 with α_y 1, the reverse turned 33°,
/// and Burley's map at A = −0.5.
fn hard_axes() -> [Vec<(&'static str, f64)>; 4] {
    [
        vec![("anisotropy", 0.7)],
        vec![("alpha_x", 1e-4), ("alpha_y", 1.0)],
        vec![
            ("alpha_x", 1.0),
            ("alpha_y", 1e-4),
            ("tangent_rotation", 33.0),
        ],
        vec![("anisotropy", -0.5), ("aniso_map", 1.0)],
    ]
}

fn model(sets: &[(&str, f64)]) -> Model {
    let mut m = Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
    for (k, v) in sets {
        m.set(k, &[*v]).unwrap();
    }
    m
}

#[test]
fn parity_with_phi_i_on_the_hard_grid() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    for g in ["smith-correlated", "smith-separable"] {
        let mut m = Model::parse(&format!("d=ggx,g={g},f=schlick")).unwrap();
        m.set("anisotropy", &[0.7]).unwrap();
        let grid = phi_i_grid("0:180:7", &[1e-4, 0.01, 0.1, 0.5, 1.0]);
        let rep = vkbrdf::analysis::parity::run(ev, &ev.prepare(&m).unwrap(), &grid).unwrap();
        assert!(
            rep.pass && rep.max_rel_err <= 1e-5,
            "{g}: {:e}",
            rep.max_rel_err
        );
    }
}

/// Parity of an anisotropic lobe: at the kernel's rounded inputs within `tol` always; end to end
/// (against the exact angles) within `tol` where every α the lobe sees is at least 1e-3 and the
/// axes differ by at most 100×, and within the documented 1e-3 beyond (`tiny`), where D's 1/α
/// sensitivity along the narrow axis multiplies the f32 rounding of sin φ and sin θo
/// (docs/anisotropy.md).
fn assert_parity(rep: &vkbrdf::analysis::parity::ParityReport, tol: f64, tiny: bool, what: &str) {
    assert!(
        rep.rounded_input_rel_err <= tol,
        "{what}: at the rounded inputs {:e}",
        rep.rounded_input_rel_err
    );
    assert!(
        rep.pass_at(f64::INFINITY),
        "{what}: NaN, Inf or negative values"
    );
    let bound = if tiny { 1e-3 } else { tol };
    eprintln!("{what}: end to end {:e}", rep.max_rel_err);
    assert!(
        rep.max_rel_err <= bound,
        "{what}: end to end {:e} (bound {bound:e})",
        rep.max_rel_err
    );
}

#[test]
fn extreme_axis_ratios_keep_parity_with_a_turned_tangent() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // α_x = 1e-4 with α_y = 1 and the reverse: D's sensitivity to the turned half vector is
    // 1/α_x², where the plain f32 turn reached 1.1e-4 (the compensated turn, brdf.glsl aniso_half).
    let grid = common::grid("0:90:31", "0:90:31", "0:360:37", &[0.5])
        .with_phi_i(Axis::parse("phi-i", "0:360:13", false, (0.0, 360.0)).unwrap())
        .unwrap();
    for (ax, ay, rot) in [
        (1e-4, 1.0, 0.0),
        (1.0, 1e-4, 0.0),
        (1e-4, 0.5, 33.0),
        (1e-3, 1.0, 0.0),
    ] {
        for g in ["smith-correlated", "smith-separable"] {
            let mut m = Model::parse(&format!("d=ggx,g={g},f=schlick")).unwrap();
            m.set("alpha_x", &[ax]).unwrap();
            m.set("alpha_y", &[ay]).unwrap();
            m.set("tangent_rotation", &[rot]).unwrap();
            let rep = vkbrdf::analysis::parity::run(ev, &ev.prepare(&m).unwrap(), &grid).unwrap();
            let what = format!("{g} alpha {ax} x {ay}, rotation {rot}");
            assert_parity(
                &rep,
                1e-5,
                ax.min(ay) < 1e-3 || ax.max(ay) > 100.0 * ax.min(ay),
                &what,
            );
        }
    }
    common::assert_no_validation_messages(ev);
}

#[test]
fn zero_anisotropy_is_the_isotropic_code_and_phi_i_does_not_matter() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let iso = model(&[]);
    let zero = model(&[("anisotropy", 0.0), ("tangent_rotation", 30.0)]);
    assert_eq!(iso.variant_key(), zero.variant_key());
    let g = phi_i_grid("0:90:4", &[0.3]);
    let a = ev.eval(&ev.prepare(&iso).unwrap(), &g).unwrap().values;
    let b = ev.eval(&ev.prepare(&zero).unwrap(), &g).unwrap().values;
    assert_eq!(a, b);
    let per = g.dirs() * 3;
    assert!((1..4).all(|k| a[k * per..(k + 1) * per] == a[..per]));
}

/// `plus` at φ_i 0:60:3 against `minus` at φ_i 90:150:3 (a quarter turn later): the values of
/// `plus` and the largest floored relative difference.
fn quarter_turn_error(ev: &vkbrdf::Evaluator, plus: &Model, minus: &Model) -> (Vec<f32>, f32) {
    let a = ev
        .eval(&ev.prepare(plus).unwrap(), &phi_i_grid("0:60:3", &[0.3]))
        .unwrap()
        .values;
    let b = ev
        .eval(&ev.prepare(minus).unwrap(), &phi_i_grid("90:150:3", &[0.3]))
        .unwrap()
        .values;
    let peak = a.iter().fold(0f32, |m, &x| m.max(x));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(1e-6 * peak))
        .fold(0f32, f32::max);
    (a, worst)
}

#[test]
fn a_sign_flip_of_the_anisotropy_is_a_quarter_turn_of_the_tangent() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    for map in [0.0, 1.0, 2.0] {
        let plus = model(&[("anisotropy", 0.6), ("aniso_map", map)]);
        let minus = model(&[("anisotropy", -0.6), ("aniso_map", map)]);
        let (a, worst) = quarter_turn_error(ev, &plus, &minus);
        assert!(worst < 1e-5, "map {map}: {worst:e}");
        assert!(
            a != ev
                .eval(&ev.prepare(&plus).unwrap(), &phi_i_grid("90:150:3", &[0.3]))
                .unwrap()
                .values
        );
    }
}

#[test]
fn the_maps_give_the_documented_axes() {
    let mut m = model(&[("anisotropy", 0.5)]);
    let p = |m: &Model| Params::<f64>::from_gpu(&m.gpu_params());
    let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6;
    assert!(close(aniso_alphas(0.2, &p(&m)), [0.3, 0.1]));
    m.set("aniso_map", &[1.0]).unwrap();
    let aspect = (1.0f64 - 0.45).sqrt();
    assert!(close(
        aniso_alphas(0.2, &p(&m)),
        [0.2 / aspect, 0.2 * aspect]
    ));
    m.set("aniso_map", &[2.0]).unwrap();
    let t = 0.2 * (2.0f64 / 1.25).sqrt();
    assert!(close(aniso_alphas(0.2, &p(&m)), [t, 0.5 * t]));
    m.set("alpha_x", &[0.05]).unwrap();
    m.set("alpha_y", &[0.4]).unwrap();
    assert!(close(aniso_alphas(0.2, &p(&m)), [0.05, 0.4]));
    // One axis alone, or anisotropy on a lobe that has none, is refused.
    let mut one = model(&[]);
    one.set("alpha_x", &[0.1]).unwrap();
    assert!(vkbrdf::Material::new(&one).is_err());
    let mut berry = Model::parse("d=berry").unwrap();
    berry.set("anisotropy", &[0.5]).unwrap();
    assert!(vkbrdf::Material::new(&berry).is_err());
    let mut ct = Model::parse("d=ggx,g=cook-torrance").unwrap();
    ct.set("anisotropy", &[0.5]).unwrap();
    assert!(vkbrdf::Material::new(&ct).is_err());
}

#[test]
fn the_f64_build_on_the_device_equals_the_twin_with_phi_i() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut beck = Model::parse("d=beckmann,g=smith-separable,f=schlick").unwrap();
    beck.set("anisotropy", &[0.6]).unwrap();
    for m in [
        model(&[("anisotropy", -0.8), ("tangent_rotation", 20.0)]),
        beck,
    ] {
        let g = phi_i_grid("0:180:5", &[1e-3, 0.2, 1.0]);
        let mat = ev.prepare(&m).unwrap();
        let gpu = ev.eval_f64(&mat, &g).unwrap().values;
        let cpu: Vec<f64> = vkbrdf::try_eval_cpu(&mat, &g, &vkbrdf::rounded_dirs(&g)).unwrap();
        let e = vkbrdf::analysis::parity::max_rel(&gpu, &cpu, g.dirs(), g.rows());
        assert!(e <= 1e-12, "{}: {e:e}", m.name);
    }
}

/// The weak white furnace (Heitz 2014 eq. 23): G1(ω_o) ∫ D(m) max(0, ω_o·m) dm = cos θ_o for the
/// anisotropic D and the Λ at the projected roughness, in f64 on the twin. In slope space scaled
/// by (α_x, α_y) the radial integral is closed-form, so only the azimuth is summed numerically.
#[test]
fn the_weak_white_furnace_holds_for_strong_anisotropy() {
    use vkbrdf::cpu::visibility::{alpha_projected, mu_lambda_ggx};
    for ratio in [1.0f64, 4.0, 16.0] {
        let (ax, ay) = (0.8, 0.8 / ratio);
        for (th, ph) in [(0.3f64, 0.2f64), (1.0, 1.1), (1.4, 2.5), (1.5, -0.7)] {
            let o = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
            let n = 200_000;
            let mut integral = 0.0;
            for k in 0..n {
                let phi = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
                let b = o[0] * ax * phi.cos() + o[1] * ay * phi.sin();
                integral += if b <= 0.0 {
                    o[2] / 2.0 - b * std::f64::consts::FRAC_PI_4
                } else {
                    let t0 = (o[2] / b).atan();
                    o[2] * t0.sin().powi(2) / 2.0 - b * (t0 / 2.0 - (2.0 * t0).sin() / 4.0)
                };
            }
            integral *= std::f64::consts::TAU / n as f64 / std::f64::consts::PI;
            let a0 = alpha_projected(ph.cos(), ph.sin(), ax, ay);
            let g1 = o[2] / (o[2] + mu_lambda_ggx(o[2], a0));
            let got = g1 * integral;
            assert!(
                (got - o[2]).abs() <= 1e-4 * o[2],
                "ratio {ratio}, θ {th}, φ {ph}: {got} vs cos θ {}",
                o[2]
            );
        }
    }
}

/// E(θo) of an anisotropic model by midpoint quadrature of the f64 twin over ω_i, each sample with
/// its own tangent frame (ω_o at azimuth 0 before the tangent's rotation).
fn albedo_by_quadrature(m: &Model, alpha: f64, theta_o_deg: f64) -> f64 {
    use vkbrdf::cpu::brdf::{Rough, aniso_row, eval_brdf};
    use vkbrdf::cpu::geometry::make_geom;
    let k = m.variant_key();
    let p = Params::<f64>::from_gpu(&m.gpu_params());
    let (co, so) = (
        theta_o_deg.to_radians().cos(),
        theta_o_deg.to_radians().sin(),
    );
    let (nt, np) = (600, 1200);
    let mut sum = 0.0;
    for it in 0..nt {
        let t = (it as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
        let (ci, si) = (t.cos(), t.sin());
        for ip in 0..np {
            let ph = (ip as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
            let (cp, sp) = (ph.cos(), ph.sin());
            let (frame, alphas) = aniso_row(cp, sp, alpha, &p);
            let re = Rough {
                frame,
                alphas,
                ..Rough::iso(alpha.sqrt(), alpha, 1.0)
            };
            let g = make_geom(ci, si, co, so, cp, -sp);
            sum += eval_brdf(&k, &g, &re, &p, None).0[1] * ci * si;
        }
    }
    sum * (std::f64::consts::FRAC_PI_2 / nt as f64) * (std::f64::consts::TAU / np as f64)
}

#[test]
fn the_white_furnace_of_an_anisotropic_lobe_matches_quadrature_in_every_tangent_direction() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // F = 1, α 0.25 with A = ±0.6 (α_x, α_y = 0.4, 0.1): the tangent turned 0°, 45° and 90° under
    // ω_o, so E depends on the direction of ω_o relative to the tangent.
    let grid = common::grid("0:90:4", "0:90:7", "0:360:4", &[0.25]);
    for (a, rot) in [(0.6, 0.0), (0.6, 45.0), (0.6, 90.0), (-0.6, 0.0)] {
        let m = model(&[("anisotropy", a), ("tangent_rotation", rot), ("f0", 1.0)]);
        let s = vkbrdf::analysis::physics::Sampling {
            samples: 1 << 16,
            replicas: 16,
            seed: 7,
        };
        let rep = vkbrdf::analysis::physics::check(ev, &ev.prepare(&m).unwrap(), &grid, s).unwrap();
        for row in rep.albedo.iter().filter(|r| r.theta_o < 89.0) {
            let want = albedo_by_quadrature(&m, 0.25, row.theta_o);
            let (e, err) = (row.albedo[1], row.albedo_err[1]);
            assert!(
                (e - want).abs() <= 5.0 * err + 5e-4,
                "A {a}, rotation {rot}, θo {}: {e} ± {err} against {want}",
                row.theta_o
            );
        }
    }
    // At normal incidence the direction of the tangent cannot matter.
    let e = |a: f64, rot: f64| {
        albedo_by_quadrature(
            &model(&[("anisotropy", a), ("tangent_rotation", rot), ("f0", 1.0)]),
            0.25,
            0.0,
        )
    };
    assert!((e(0.6, 0.0) - e(-0.6, 30.0)).abs() < 1e-6);
}

/// `check` at α 0.25 (2^16 samples in 16 replicas): reciprocity within 3e-5 and E(θo) within
/// 5σ + 1e-3 of the twin's quadrature with per-sample frames.
fn assert_furnace_matches_quadrature(
    ev: &vkbrdf::Evaluator,
    m: &Model,
    grid: &vkbrdf::Grid,
    what: &str,
) {
    let s = vkbrdf::analysis::physics::Sampling {
        samples: 1 << 16,
        replicas: 16,
        seed: 7,
    };
    let rep = vkbrdf::analysis::physics::check(ev, &ev.prepare(m).unwrap(), grid, s).unwrap();
    assert!(
        rep.reciprocity_max_rel <= 3e-5,
        "{what}: {:e}",
        rep.reciprocity_max_rel
    );
    for row in rep.albedo.iter().filter(|r| r.theta_o < 89.0) {
        let want = albedo_by_quadrature(m, 0.25, row.theta_o);
        let (e, err) = (row.albedo[1], row.albedo_err[1]);
        assert!(
            (e - want).abs() <= 5.0 * err + 1e-3,
            "{what}, θo {}: {e} ± {err} against {want}",
            row.theta_o
        );
    }
}

#[test]
fn check_judges_an_anisotropic_models_reciprocity_with_the_tangent_turned() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("0:90:10", "0:90:13", "0:360:12", &[0.01, 0.25]);
    let s = vkbrdf::analysis::physics::Sampling {
        samples: 1 << 12,
        replicas: 4,
        seed: 3,
    };
    for (a, rot) in [(0.8, 20.0), (-0.5, 0.0), (0.95, 137.0)] {
        let m = model(&[("anisotropy", a), ("tangent_rotation", rot)]);
        let rep = vkbrdf::analysis::physics::check(ev, &ev.prepare(&m).unwrap(), &grid, s).unwrap();
        assert!(
            rep.reciprocity_max_rel <= 1e-5 && rep.pass,
            "A {a}, rotation {rot}: asymmetry {:e}",
            rep.reciprocity_max_rel
        );
    }
}

#[test]
fn anisotropic_beckmann_keeps_parity_the_quarter_turn_the_isotropic_code_and_its_furnace() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let beck = |sets: &[(&str, f64)], g: &str| {
        let mut m = Model::parse(&format!("d=beckmann,g={g},f=schlick")).unwrap();
        for (k, v) in sets {
            m.set(k, &[*v]).unwrap();
        }
        m
    };
    // Parity with φ_i, moderate and extreme axis ratios, both Smith forms.
    let grid = phi_i_grid("0:360:13", &[1e-4, 0.01, 0.1, 0.5, 1.0]);
    for g in ["smith-correlated", "smith-separable"] {
        for sets in &hard_axes()[..3] {
            let m = beck(sets, g);
            let rep = vkbrdf::analysis::parity::run(ev, &ev.prepare(&m).unwrap(), &grid).unwrap();
            // The grid's α goes down to 1e-4.
            assert_parity(&rep, 1e-5, true, &format!("{g} {sets:?}"));
            assert!(
                rep.rounded_input_rel_err <= 1e-5,
                "{g} {sets:?}: {:e}",
                rep.rounded_input_rel_err
            );
        }
    }
    // −A is a 90° turn of the tangent.
    let plus = beck(&[("anisotropy", 0.6)], "smith-correlated");
    let minus = beck(&[("anisotropy", -0.6)], "smith-correlated");
    let (_, worst) = quarter_turn_error(ev, &plus, &minus);
    assert!(worst < 1e-5, "{worst:e}");
    // A = 0 compiles the isotropic Beckmann, bit for bit.
    let g = common::grid("0:90:10", "0:90:10", "0:360:12", &[0.05, 0.5]);
    let zero = beck(&[("anisotropy", 0.0)], "smith-correlated");
    let iso = beck(&[], "smith-correlated");
    assert!(!zero.variant_key().aniso);
    assert_eq!(
        ev.eval(&ev.prepare(&zero).unwrap(), &g).unwrap().values,
        ev.eval(&ev.prepare(&iso).unwrap(), &g).unwrap().values
    );
    // The white furnace against the twin's quadrature with per-sample frames.
    let grid = common::grid("0:90:4", "0:90:7", "0:360:4", &[0.25]);
    for rot in [0.0, 90.0] {
        let m = beck(
            &[("anisotropy", 0.6), ("tangent_rotation", rot), ("f0", 1.0)],
            "smith-correlated",
        );
        assert_furnace_matches_quadrature(ev, &m, &grid, &format!("rotation {rot}"));
    }
}

/// Ward's, the bounded Ward and Ashikhmin-Shirley's lobes (with its coupled diffuse), each with
/// `sets` applied.
fn empirical(sets: &[(&str, f64)]) -> Vec<Model> {
    [
        "specular=ward",
        "specular=ward-bounded",
        "diffuse=ashikhmin-shirley,specular=ashikhmin-shirley",
    ]
    .iter()
    .map(|spec| {
        let mut m = Model::parse(spec).unwrap();
        m.set("specular", &[0.5]).unwrap();
        for (k, v) in sets {
            m.set(k, &[*v]).unwrap();
        }
        m
    })
    .collect()
}

#[test]
fn ward_and_ashikhmin_shirley_keep_parity_the_quarter_turn_and_the_isotropic_code() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("0:90:31", "0:90:31", "0:360:37", &[0.01, 0.25, 1.0])
        .with_phi_i(Axis::parse("phi-i", "0:360:13", false, (0.0, 360.0)).unwrap())
        .unwrap();
    for sets in &hard_axes() {
        for m in empirical(sets) {
            assert!(m.variant_key().aniso);
            let rep = vkbrdf::analysis::parity::run(ev, &ev.prepare(&m).unwrap(), &grid).unwrap();
            let tiny = sets
                .iter()
                .any(|(k, v)| k.starts_with("alpha_") && *v < 1e-3);
            assert_parity(&rep, 1e-5, tiny, &format!("{} {sets:?}", m.name));
        }
    }
    let plus = empirical(&[("anisotropy", 0.6)]);
    let minus = empirical(&[("anisotropy", -0.6)]);
    for (p, m) in plus.iter().zip(&minus) {
        let (_, worst) = quarter_turn_error(ev, p, m);
        assert!(worst < 1e-5, "{}: {worst:e}", p.name);
    }
    let g = common::grid("0:90:10", "0:90:10", "0:360:12", &[0.05, 0.5]);
    for (zero, iso) in empirical(&[("anisotropy", 0.0)]).iter().zip(empirical(&[])) {
        assert!(!zero.variant_key().aniso);
        assert_eq!(
            ev.eval(&ev.prepare(zero).unwrap(), &g).unwrap().values,
            ev.eval(&ev.prepare(&iso).unwrap(), &g).unwrap().values
        );
    }
    common::assert_no_validation_messages(ev);
}

#[test]
fn the_furnace_and_reciprocity_of_ward_and_ashikhmin_shirley_with_a_tangent() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("0:90:4", "0:90:7", "0:360:4", &[0.25]);
    for rot in [0.0, 60.0] {
        for m in empirical(&[("anisotropy", 0.6), ("tangent_rotation", rot)]) {
            assert_furnace_matches_quadrature(ev, &m, &grid, &format!("{} rotation {rot}", m.name));
        }
    }
    // The bounded Ward's albedo stays below ρ_s where Ward's own grows at grazing.
    let bounded = &empirical(&[("anisotropy", 0.6)])[1];
    for t in [60.0, 80.0, 88.0] {
        assert!(
            albedo_by_quadrature(bounded, 0.25, t) <= 0.5 + 1e-3,
            "θo {t}"
        );
    }
}

#[test]
fn ashikhmin_shirley_checks_its_inputs() {
    let mut m = Model::parse("specular=ashikhmin-shirley").unwrap();
    m.set("specular", &[1.5]).unwrap();
    let e = vkbrdf::Material::new(&m).unwrap_err().to_string();
    assert!(e.contains("at most 1"), "{e}");
    let mut m = Model::parse("specular=ashikhmin-shirley").unwrap();
    m.set("anisotropy", &[0.5]).unwrap();
    m.set("exponent", &[100.0]).unwrap();
    let e = vkbrdf::Material::new(&m).unwrap_err().to_string();
    assert!(e.contains("alpha_x"), "{e}");
    let mut m = Model::parse("specular=phong").unwrap();
    m.set("anisotropy", &[0.5]).unwrap();
    assert!(vkbrdf::Material::new(&m).is_err());
}

#[test]
fn direction_pairs_of_an_anisotropic_model_keep_their_azimuth() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // The same pairs as a grid with φ_i and as vectors: a catalogue kernel reads records (ω_i at
    // azimuth 0), so the vectors are evaluated one ω_i azimuth at a time with the tangent turned.
    let grid = phi_i_grid("0:300:6", &[0.2, 0.6]);
    let (ti, to, ph, pi) = (
        grid.theta_i.values(),
        grid.theta_o.values(),
        grid.phi.values(),
        grid.phi_i_values(),
    );
    let mut v = Vec::new();
    for &fi in &pi {
        for &a in &ti {
            for &b in &to {
                for &p in &ph {
                    // Exact at 0° and 90° (cos 90° = 0: on the horizon, as the grid's tables).
                    let cs = vkbrdf::grid::cos_sin_deg;
                    let ((ca, sa), (cb, sb)) = (cs(a), cs(b));
                    let ((cfi, sfi), (cfo, sfo)) = (cs(fi), cs(fi + p));
                    v.extend([sa * cfi, sa * sfi, ca, sb * cfo, sb * sfo, cb]);
                }
            }
        }
    }
    let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
    let rt = vkbrdf::grid::rough_table(&grid.roughness);
    for spec in [
        "d=ggx,g=smith-correlated,f=schlick",
        "specular=ward-bounded",
    ] {
        let mut m = Model::parse(spec).unwrap();
        m.set("anisotropy", &[0.6]).unwrap();
        m.set("tangent_rotation", &[20.0]).unwrap();
        let mat = ev.prepare(&m).unwrap();
        let g = ev.eval(&mat, &grid).unwrap().values;
        let p = ev.eval_vectors(&mat, &v, &rt).unwrap().values;
        let c: Vec<f64> = vkbrdf::engine::try_eval_cpu_vectors(&mat, &v, &rt).unwrap();
        // Grid values are [roughness][φ_i][θi][θo][φ][3], the pairs' [roughness][pair][3] in the
        // same order.
        assert_eq!(g.len(), p.len());
        let peak = g.iter().fold(0f32, |a, &b| a.max(b));
        for k in 0..g.len() {
            let den = f64::from(g[k]).max(1e-6 * f64::from(peak));
            let e = (f64::from(p[k]) - f64::from(g[k])).abs() / den;
            assert!(e < 1e-4, "{spec} at {k}: pairs {} vs grid {}", p[k], g[k]);
            let ec = (c[k] - f64::from(g[k])).abs() / den;
            assert!(
                ec < 1e-4,
                "{spec} at {k}: cpu pairs {} vs grid {}",
                c[k],
                g[k]
            );
        }
    }
}

#[test]
fn rusinkiewicz_slices_take_phi_h() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::views::SlicePlan;
    let rt = vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[0.5], false));
    let at = |m: &Model, phi_h: f64| {
        let plan = SlicePlan::rusinkiewicz(24, 90.0, phi_h, 0.5).unwrap();
        let mat = ev.prepare(m).unwrap();
        ev.eval_vectors(&mat, plan.vectors.as_ref().unwrap(), &rt)
            .unwrap()
            .values
    };
    // Pairs off the horizon: at θd = 90° both directions graze (z ~ 6e-17), where f_r grows
    // without bound and a turn's rounding of z moves it arbitrarily.
    let plan = SlicePlan::rusinkiewicz(24, 90.0, 0.0, 0.5).unwrap();
    let lit: Vec<bool> = plan
        .vectors
        .as_ref()
        .unwrap()
        .chunks_exact(6)
        .map(|p| p[2].min(p[5]) > 1e-6)
        .collect();
    let worst = |a: &[f32], b: &[f32]| {
        let on = || (0..a.len()).filter(|&k| lit[k / 3]);
        let peak = on().fold(0f32, |m, k| m.max(a[k]));
        on().map(|k| (a[k] - b[k]).abs() / a[k].abs().max(1e-6 * peak))
            .fold(0f32, f32::max)
    };
    // φh = 90° with A is φh = 0 with −A (the axes swapped); without anisotropy φh changes nothing.
    let plus = model(&[("anisotropy", 0.6)]);
    let minus = model(&[("anisotropy", -0.6)]);
    let (a90, b0) = (at(&plus, 90.0), at(&minus, 0.0));
    assert!(worst(&a90, &b0) < 1e-4, "{:e}", worst(&a90, &b0));
    assert!(worst(&at(&plus, 0.0), &a90) > 1e-2);
    let iso = model(&[]);
    let e = worst(&at(&iso, 0.0), &at(&iso, 37.0));
    assert!(e < 1e-4, "{e:e}");
}

#[test]
fn check_runs_the_furnace_and_reciprocity_over_phi_i() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let s = vkbrdf::analysis::physics::Sampling {
        samples: 1 << 12,
        replicas: 4,
        seed: 5,
    };
    let m = model(&[("anisotropy", 0.6), ("tangent_rotation", 10.0), ("f0", 1.0)]);
    let grid = common::grid("0:90:4", "0:80:3", "0:360:8", &[0.25])
        .with_phi_i(Axis::parse("phi-i", "0:90:3", false, (0.0, 360.0)).unwrap())
        .unwrap();
    let rep = vkbrdf::analysis::physics::check(ev, &ev.prepare(&m).unwrap(), &grid, s).unwrap();
    assert!(
        rep.pass && rep.reciprocity_max_rel <= 1e-5,
        "{:e}",
        rep.reciprocity_max_rel
    );
    assert_eq!(rep.albedo.len(), 3 * 3);
    // ω_o at φ_i − 10° from the tangent: the same furnace as the tangent turned to 10° − φ_i.
    for (k, phi) in [0.0, 45.0, 90.0].into_iter().enumerate() {
        let turned = model(&[
            ("anisotropy", 0.6),
            ("tangent_rotation", 10.0 - phi),
            ("f0", 1.0),
        ]);
        let g0 = common::grid("0:90:4", "0:80:3", "0:360:8", &[0.25]);
        let one =
            vkbrdf::analysis::physics::check(ev, &ev.prepare(&turned).unwrap(), &g0, s).unwrap();
        for (a, b) in rep.albedo[3 * k..3 * k + 3].iter().zip(&one.albedo) {
            assert_eq!(a.azimuth, Some((phi - 10.0f64).rem_euclid(360.0)));
            assert!(
                (a.albedo[1] - b.albedo[1]).abs() < 1e-6,
                "{phi}: {a:?} vs {b:?}"
            );
        }
    }
    // ω_o's direction from the tangent matters at θo 80° (A = 0.6).
    assert!((rep.albedo[2].albedo[1] - rep.albedo[8].albedo[1]).abs() > 1e-2);
}
