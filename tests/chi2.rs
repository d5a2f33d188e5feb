//! The χ² harness catches planted bugs and passes correct samplers: samples drawn on the device,
//! densities from the f64 twins. Each wrong density below is a bug a renderer really ships.

mod common;

use vkbrdf::analysis::chi2::{AnisoDensity, Chi2Options, Sampler, run};
use vkbrdf::cpu::sample as twin;

type Pdf = dyn Fn([f64; 3], [f64; 3], f64) -> f64 + Sync;

fn opts(samples: u64, tests: usize) -> Chi2Options {
    Chi2Options {
        samples,
        tests,
        ..Chi2Options::default()
    }
}

fn half(v: [f64; 3], l: [f64; 3]) -> [f64; 3] {
    let h = [v[0] + l[0], v[1] + l[1], v[2] + l[2]];
    let n = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    [h[0] / n, h[1] / n, h[2] / n]
}

/// The density's integral is the sampler's acceptance (within the binomial noise).
fn assert_integral_is_acceptance(r: &vkbrdf::analysis::chi2::Chi2Row) {
    let sigma = (r.acceptance * (1.0 - r.acceptance) / r.samples as f64).sqrt();
    assert!(
        (r.pdf_integral - r.acceptance).abs() < 5.0 * sigma + 1e-6 + r.pdf_integral_err,
        "{} θi {} α {} / {}: ∫pdf {} vs accepted {}",
        r.sampler.name(),
        r.theta_i,
        r.alpha,
        r.alpha_y,
        r.pdf_integral,
        r.acceptance
    );
}

#[test]
fn correct_samplers_pass_at_1e6_and_1e8() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut cases = Vec::new();
    for s in [
        Sampler::Cosine,
        Sampler::GgxNdf,
        Sampler::GgxVndf,
        Sampler::GgxCaps,
        Sampler::GgxBounded,
        Sampler::BeckmannNdf,
        Sampler::BeckmannVndf,
    ] {
        for (t, a) in [(15.0, 0.125), (30.0, 0.5), (80.0, 0.125), (89.0, 0.05)] {
            cases.push((s, t, a, 1_000_000));
        }
    }
    cases.push((Sampler::GgxVndf, 30.0, 0.125, 100_000_000));
    cases.push((Sampler::BeckmannNdf, 80.0, 0.5, 100_000_000));
    cases.push((Sampler::GgxBounded, 15.0, 0.5, 100_000_000));
    // The case that caught the Beckmann inversion's loose tolerance (1e-5 of the CDF).
    cases.push((Sampler::BeckmannVndf, 15.0, 0.125, 100_000_000));
    // The case that caught the cut lower tail of its visible slopes (1 + erf x resolved in f32).
    cases.push((Sampler::BeckmannVndf, 89.0, 0.05, 100_000_000));
    let n = cases.len();
    for (s, t, a, samples) in cases {
        let r = run(ev, s, t, a, &opts(samples, n), None).unwrap();
        assert!(r.pass, "{} θi {t} α {a} at {samples}: {r:?}", s.name());
        assert_eq!(r.nan, 0);
        assert_integral_is_acceptance(&r);
    }
    common::assert_no_validation_messages(ev);
}

#[test]
fn planted_bugs_are_rejected_at_1e6() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    fn vndf(v: [f64; 3], l: [f64; 3], a: f64) -> f64 {
        Sampler::GgxVndf.pdf(v, l, a)
    }
    let no_g1: &Pdf = &|v, l, a| {
        if l[2] <= 0.0 {
            return 0.0;
        }
        let h = half(v, l);
        vkbrdf::cpu::ndf::d_ggx(h[2], h[0] * h[0] + h[1] * h[1], a) / (4.0 * v[2])
    };
    let scaled: &Pdf = &|v, l, a| 0.93 * vndf(v, l, a);
    let wrong_alpha: &Pdf = &|v, l, a| vndf(v, l, 1.1 * a);
    // The reflection sampler's density without its horizon cut: mass where nothing is sampled.
    let no_cut: &Pdf = &|v, l, a| {
        let h = half(v, l);
        let vh = v[0] * h[0] + v[1] * h[1] + v[2] * h[2];
        twin::pdf_ggx_ndf(1.0, h[2], h[0] * h[0] + h[1] * h[1], vh, a)
    };
    // The bounded sampler checked against the plain VNDF density (its k left out).
    let unbounded: &Pdf = &|v, l, a| vndf(v, l, a);
    let bugs: [(&str, Sampler, &Pdf); 5] = [
        ("G1 dropped from the VNDF pdf", Sampler::GgxVndf, no_g1),
        (
            "the bounded cap's density without k",
            Sampler::GgxBounded,
            unbounded,
        ),
        ("pdf scaled by 0.93", Sampler::GgxVndf, scaled),
        (
            "samples from alpha, pdf from 1.1 alpha",
            Sampler::GgxVndf,
            wrong_alpha,
        ),
        ("pdf ignores the below-horizon cut", Sampler::GgxNdf, no_cut),
    ];
    for (what, s, pdf) in bugs {
        for (t, a) in [(30.0, 0.5), (80.0, 0.125)] {
            let r = run(ev, s, t, a, &opts(1_000_000, 8), Some(pdf)).unwrap();
            assert!(!r.pass, "{what} at θi {t} α {a} passed: {r:?}");
            assert!(r.failure.is_some());
        }
    }
}

#[test]
fn the_chi2_command_writes_its_rows_and_refuses_bad_input() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("c.json");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["chi2", "--sampler", "ggx-vndf", "--sampler", "cosine"])
        .args([
            "--theta-i",
            "30",
            "--alpha",
            "0.5",
            "--samples",
            "200000",
            "--json",
        ])
        .arg(&j)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    assert!(v["device"].is_string() && v["seconds"].as_f64().unwrap() > 0.0);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for k in [
        "sampler",
        "theta_i",
        "alpha",
        "samples",
        "res",
        "chi2",
        "dof",
        "p_value",
        "significance",
        "pdf_integral",
        "pass",
        "failure",
    ] {
        assert!(rows[0].get(k).is_some(), "missing {k}");
    }
    // Two tests at 0.01: each judged at 1 - 0.99^(1/2).
    let s = rows[0]["significance"].as_f64().unwrap();
    assert!((s - (1.0 - 0.99f64.sqrt())).abs() < 1e-12);
    // A model's sampler, with its pictures (one per test, numbered).
    let png = dir.path().join("m.png");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["chi2", "--model", "ue4", "--set", "metallic=0.5"])
        .args([
            "--theta-i",
            "30,70",
            "--roughness",
            "0.6",
            "--samples",
            "200000",
        ])
        .arg("--json")
        .arg(&j)
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for r in rows {
        assert_eq!(r["model"], "ue4");
        assert_eq!(r["sampler"], "mix");
        assert_eq!(r["lobe"], "ggx-bounded");
        assert!((r["roughness"].as_f64().unwrap() - 0.6).abs() < 1e-12);
        let w = r["model_sampler"]["weight"].as_f64().unwrap();
        assert!(
            w > 0.05 && w < 0.95 && r["weight"].as_f64() == Some(w),
            "{r}"
        );
    }
    for k in ["m-1.png", "m-2.png"] {
        let b = std::fs::read(dir.path().join(k)).unwrap();
        assert!(b.starts_with(b"\x89PNG") && b.len() > 10_000, "{k}");
    }
    // Bad input: a one-line error, or clap's usage error for flags that do not go together.
    for (args, clap) in [
        (&["chi2", "--model", "ue4", "--sampler", "cosine"][..], true),
        (&["chi2", "--model", "ue4", "--alpha", "0.5"], true),
        (&["chi2", "--model", "ue4", "--roughness", "0"], false),
        (
            &["chi2", "--model", "ue4", "--set", "anisotropy=0.5"],
            false,
        ),
        (
            &["chi2", "--sampler", "cosine", "--set", "metallic=1"],
            false,
        ),
        (&["chi2", "--sampler", "ggx-vndff"], false),
        (&["chi2", "--sampler", "cosine", "--res", "100"], false),
        (&["chi2", "--sampler", "cosine", "--theta-i", "90"], false),
        (&["chi2", "--sampler", "cosine", "--alpha", "0"], false),
    ] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .args(args)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        let shaped = if clap {
            e.starts_with("error:")
        } else {
            e.trim().lines().count() == 1
        };
        assert!(!o.status.success() && shaped, "{args:?}: {e}");
    }
}

#[test]
fn every_sampler_has_its_bench_row_counted_cost_and_roofline_fraction() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let roof = vkbrdf::analysis::bench::Roofline {
        flops_per_s: 1e11,
        write_bytes_per_s: 1e10,
    };
    let rows = vkbrdf::analysis::bench::sampler_bench(ev, roof, 1 << 16, 1).unwrap();
    assert_eq!(rows.len(), vkbrdf::analysis::chi2::SAMPLERS.len());
    for r in &rows {
        assert!(r.samples_per_s > 0.0 && r.cost.flops > 10.0, "{r:?}");
        assert!((r.fraction_of_roofline - r.samples_per_s / (1e11 / r.cost.flops)).abs() < 1e-9);
        // A whole test holds its sampling and its integrals.
        assert!(r.test_s >= r.kernel_s && r.test_s >= r.integrals_s && r.integrals_s > 0.0);
    }
    // Specialised per sampler: the VNDF's loop holds more than the cosine sampler's.
    let flops = |n: &str| rows.iter().find(|r| r.sampler == n).unwrap().cost.flops;
    assert!(flops("ggx-vndf") > flops("cosine"));
}

#[test]
fn eval_term_pdf_gives_each_samplers_density_over_the_grid() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::grid::Axis;
    // Midpoints over the hemisphere of ω_o at θi = 30°: ∫ pdf dω_o is the mass above the horizon.
    let ax = |s: &str, hi: f64| Axis::parse("x", s, true, (0.0, hi)).unwrap();
    let g = vkbrdf::Grid::new(
        Axis::parse("theta-i", "30", false, (0.0, 90.0)).unwrap(),
        ax("0:90:180", 90.0),
        ax("0:360:360", 360.0),
        &[0.25],
        true,
    )
    .unwrap();
    let (dt, dp) = (90f64.to_radians() / 180.0, 360f64.to_radians() / 360.0);
    let to = g.theta_o.values();
    for (s, name) in [
        (0.0, "cosine"),
        (2.0, "ggx-vndf"),
        (5.0, "ggx-bounded"),
        (6.0, "beckmann-vndf"),
        (9.0, "phong"),
        (10.0, "blinn-phong"),
        (11.0, "berry"),
        (12.0, "gtr"),
        (14.0, "gaussian"),
    ] {
        let mut m = vkbrdf::Model::parse("d=ggx").unwrap();
        m.set("sampler", &[s]).unwrap();
        let mat = ev
            .prepare(&m)
            .unwrap()
            .with_output(vkbrdf::model::Output::Pdf)
            .unwrap();
        let v = ev.eval(&mat, &g).unwrap().values;
        let np = g.phi.count;
        let mass: f64 = (0..g.dirs())
            .map(|d| f64::from(v[d * 3]) * to[d / np].to_radians().sin() * dt * dp)
            .sum();
        // The mass above the horizon, from the twin by the χ² harness's cell rule (GTR at γ 2).
        let sampler: Sampler = name.parse().unwrap();
        let w = vkbrdf::analysis::chi2::incident(30.0).unwrap();
        let want: f64 = vkbrdf::analysis::chi2::cell_integrals(&|l| sampler.pdf(w, l, 0.25), 51)
            .iter()
            .sum();
        assert!(
            mass <= 1.0 + 2e-3 && (mass - want).abs() < 3e-3,
            "{name}: ∫ pdf = {mass}, the twin's {want}"
        );
        if s == 0.0 {
            assert!((mass - 1.0).abs() < 1e-3, "cosine: ∫ pdf = {mass}");
        }
    }
}

#[test]
fn every_samplers_density_on_the_device_matches_its_twin() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let g = common::grid("0:90:13", "0:90:13", "0:360:25", &[1e-3, 0.1, 0.5, 1.0]);
    for s in (0..=6).chain(9..=12).chain([14]) {
        let mut m = vkbrdf::Model::parse("d=ggx").unwrap();
        m.set("sampler", &[f64::from(s)]).unwrap();
        m.set("gamma", &[1.5]).unwrap();
        let mat = ev
            .prepare(&m)
            .unwrap()
            .with_output(vkbrdf::model::Output::Pdf)
            .unwrap();
        let rep = vkbrdf::analysis::parity::run(ev, &mat, &g).unwrap();
        assert!(rep.pass, "sampler {s}: max rel {:e}", rep.max_rel_err);
    }
}

#[test]
fn the_anisotropic_vndf_passes_and_a_swapped_density_is_rejected() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::analysis::chi2::run_at;
    let s = Sampler::GgxVndfAniso;
    let wi = [1.0, 1.0, 1.0];
    // The pair and pbrt-v4's, at 10⁶ and 10⁸ samples, and θi = 80° along the tangent.
    let cases = [
        (wi, [0.2, 0.05], 1_000_000),
        (wi, [0.3, 0.15], 1_000_000),
        (wi, [0.2, 0.05], 100_000_000),
        (wi, [0.3, 0.15], 100_000_000),
        ([0.985, 0.0, 0.174], [0.05, 0.5], 1_000_000),
    ];
    for (v, a, n) in cases {
        let r = run_at(ev, s, v, a, &opts(n, cases.len() + 1), None).unwrap();
        assert!(r.pass, "{a:?} at {v:?}, {n}: {:?}", r.failure);
        assert!((r.acceptance - r.pdf_integral).abs() < 1e-3, "{r:?}");
    }
    // The density with α_x and α_y swapped, the samples right: rejected.
    let swapped = |v: [f64; 3], l: [f64; 3], a: [f64; 2]| s.pdf_aniso(v, l, [a[1], a[0]]);
    let r = run_at(ev, s, wi, [0.2, 0.05], &opts(1_000_000, 1), Some(&swapped)).unwrap();
    assert!(!r.pass, "a swapped density passed: {r:?}");
    // Isotropic α: the anisotropic sampler is the isotropic one.
    let iso = run_at(
        ev,
        s,
        [0.5, 0.0, 0.75f64.sqrt()],
        [0.3, 0.3],
        &opts(1_000_000, 1),
        None,
    )
    .unwrap();
    assert!(iso.pass, "{:?}", iso.failure);
    let l = [0.3, -0.2, (1.0f64 - 0.13).sqrt()];
    let v = [0.5, 0.0, 0.75f64.sqrt()];
    let (p1, p2) = (
        s.pdf_aniso(v, l, [0.3, 0.3]),
        Sampler::GgxVndf.pdf(v, l, 0.3),
    );
    assert!((p1 - p2).abs() <= 1e-12 * p2, "{p1} vs {p2}");
}

#[test]
fn the_phong_blinn_phong_gtr_and_anisotropic_beckmann_samplers_pass_and_their_bugs_fail() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::analysis::chi2::run_at;
    let mut cases: Vec<(Sampler, [f64; 3], [f64; 2], u64)> = Vec::new();
    for t in [30.0, 80.0] {
        let w = vkbrdf::analysis::chi2::incident(t).unwrap();
        for a in [0.05, 0.3, 1.0] {
            for s in [
                Sampler::Phong,
                Sampler::BlinnPhong,
                Sampler::Berry,
                Sampler::Gaussian,
            ] {
                cases.push((s, w, [a, a], 1_000_000));
            }
            for g in [0.5, 1.5, 3.0] {
                cases.push((Sampler::Gtr, w, [a, g], 1_000_000));
            }
            cases.push((Sampler::BeckmannNdfAniso, w, [a, a], 1_000_000));
        }
    }
    let wi = [1.0, 1.0, 1.0];
    for a in [[0.2, 0.05], [0.3, 0.15], [0.05, 1.0]] {
        cases.push((Sampler::BeckmannNdfAniso, wi, a, 1_000_000));
    }
    cases.push((
        Sampler::Phong,
        [0.5, 0.0, 0.75f64.sqrt()],
        [0.3, 0.3],
        100_000_000,
    ));
    cases.push((
        Sampler::Gtr,
        [0.5, 0.0, 0.75f64.sqrt()],
        [0.3, 1.5],
        100_000_000,
    ));
    cases.push((Sampler::BeckmannNdfAniso, wi, [0.2, 0.05], 100_000_000));
    cases.push((
        Sampler::Gaussian,
        [0.5, 0.0, 0.75f64.sqrt()],
        [0.3, 0.3],
        100_000_000,
    ));
    let n = cases.len() + 4;
    for &(s, w, a, samples) in &cases {
        let r = run_at(ev, s, w, a, &opts(samples, n), None).unwrap();
        assert!(
            r.pass,
            "{} {w:?} {a:?} at {samples}: {:?}",
            s.name(),
            r.failure
        );
        assert_integral_is_acceptance(&r);
    }
    // Planted: GTR judged at γ + 0.25, Phong at n + 1, the anisotropic Beckmann with its axes
    // swapped in the density alone.
    let v = [0.5, 0.0, 0.75f64.sqrt()];
    let gtr =
        |v: [f64; 3], l: [f64; 3], a: [f64; 2]| Sampler::Gtr.pdf_aniso(v, l, [a[0], a[1] + 0.25]);
    let phong = |v: [f64; 3], l: [f64; 3], a: [f64; 2]| {
        let (n, m) = (
            Sampler::Phong.exponent(a[0]),
            Sampler::Phong.exponent(a[0]) + 1.0,
        );
        let r = [-v[0], -v[1], v[2]];
        let rl = r[0] * l[0] + r[1] * l[1] + r[2] * l[2];
        if l[2] <= 0.0 || rl <= 0.0 {
            return 0.0;
        }
        // The sampler's own density, its exponent one higher.
        Sampler::Phong.pdf_aniso(v, l, a) * (m + 1.0) / (n + 1.0) * rl
    };
    let swapped = |v: [f64; 3], l: [f64; 3], a: [f64; 2]| {
        Sampler::BeckmannNdfAniso.pdf_aniso(v, l, [a[1], a[0]])
    };
    // The Gaussian's samples judged by D cos θh, the density a sampler of D would have: the
    // small-angle measure's θh/sin θh is what makes the sampler exact.
    let d_cos = |v: [f64; 3], l: [f64; 3], a: [f64; 2]| {
        let h = half(v, l);
        let vh = v[0] * h[0] + v[1] * h[1] + v[2] * h[2];
        let norm = vkbrdf::cpu::ndf::gaussian_norm(a[0]);
        let d = vkbrdf::cpu::ndf::d_gaussian(h[2], h[0] * h[0] + h[1] * h[1], a[0], norm);
        twin::pdf_reflected_ndf(l[2], d, h[2], vh)
    };
    type Bug<'a> = (&'a str, Sampler, [f64; 3], [f64; 2], &'a AnisoDensity<'a>);
    let bugs: [Bug<'_>; 4] = [
        (
            "gaussian judged by D cos",
            Sampler::Gaussian,
            v,
            [0.3, 0.3],
            &d_cos,
        ),
        ("gtr at gamma + 0.25", Sampler::Gtr, v, [0.3, 1.5], &gtr),
        ("phong at n + 1", Sampler::Phong, v, [0.3, 0.3], &phong),
        (
            "beckmann-ndf-aniso swapped",
            Sampler::BeckmannNdfAniso,
            wi,
            [0.2, 0.05],
            &swapped,
        ),
    ];
    for (what, s, w, a, pdf) in bugs {
        let r = run_at(ev, s, w, a, &opts(1_000_000, n), Some(pdf)).unwrap();
        assert!(!r.pass, "{what} passed: {r:?}");
    }
    // GTR at γ = 1 and γ = 2 is Berry's and GGX's NDF density.
    let l = [0.3, -0.2, (1.0f64 - 0.13).sqrt()];
    for (g, other) in [(1.0, Sampler::Berry), (2.0, Sampler::GgxNdf)] {
        let (p1, p2) = (Sampler::Gtr.pdf_aniso(v, l, [0.3, g]), other.pdf(v, l, 0.3));
        assert!((p1 - p2).abs() <= 1e-9 * p2, "gamma {g}: {p1} vs {p2}");
    }
}

#[test]
fn the_one_sample_mixture_passes_and_a_wrong_weight_is_rejected() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::analysis::chi2::run_at;
    let s = Sampler::Mix;
    let mut cases = Vec::new();
    for t in [30.0, 80.0] {
        for a in [0.1, 0.5] {
            for w in [0.15, 0.6, 1.0] {
                cases.push((vkbrdf::analysis::chi2::incident(t).unwrap(), [a, w]));
            }
        }
    }
    let n = cases.len() + 2;
    for &(v, a) in &cases {
        let r = run_at(ev, s, v, a, &opts(1_000_000, n), None).unwrap();
        assert!(r.pass, "{v:?} {a:?}: {:?}", r.failure);
        assert_eq!(r.weight, Some(a[1]));
        assert_integral_is_acceptance(&r);
    }
    // The samples judged by the density of another weight: rejected.
    let v = vkbrdf::analysis::chi2::incident(30.0).unwrap();
    let wrong = |v: [f64; 3], l: [f64; 3], a: [f64; 2]| s.pdf_aniso(v, l, [a[0], 0.7]);
    let r = run_at(ev, s, v, [0.1, 0.6], &opts(1_000_000, n), Some(&wrong)).unwrap();
    assert!(!r.pass, "a wrong weight passed: {r:?}");
    // w = 1 is the bounded VNDF's density, w = 0 the cosine's.
    let l = [0.3, -0.2, (1.0f64 - 0.13).sqrt()];
    assert_eq!(
        s.pdf_aniso(v, l, [0.3, 1.0]),
        Sampler::GgxBounded.pdf(v, l, 0.3)
    );
    assert_eq!(
        s.pdf_aniso(v, l, [0.3, 0.0]),
        Sampler::Cosine.pdf(v, l, 0.3)
    );
    assert!(run_at(ev, s, v, [0.3, 1.5], &opts(1000, 1), None).is_err());
}

#[test]
fn whole_model_samplers_pass_with_weights_from_their_lobes_albedos() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::analysis::chi2::{Lobe, mixture_pdf, model_sampler, run_model};
    use vkbrdf::analysis::physics::albedo_quadrature;
    use vkbrdf::grid::rough_values;
    let material = |spec: &str, set: &[&str]| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        vkbrdf::Material::new(&vkbrdf::io::brdf::load_model(spec, &set, None).unwrap()).unwrap()
    };
    let ggx = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";
    let cases: Vec<(&str, Vec<&str>, Sampler, f64, f64)> = vec![
        ("ue4", vec![], Sampler::GgxBounded, 0.35, 15.0),
        ("ue4", vec![], Sampler::GgxBounded, 0.7, 80.0),
        (ggx, vec!["metallic=1"], Sampler::GgxBounded, 0.5, 30.0),
        (
            "diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick",
            vec![],
            Sampler::BeckmannVndf,
            0.5,
            30.0,
        ),
        (
            "diffuse=burley,d=berry,g=smith-correlated,f=schlick",
            vec![],
            Sampler::Berry,
            0.5,
            60.0,
        ),
        (
            "diffuse=lambert,d=gtr,g=smith-correlated,f=schlick",
            vec!["gamma=1.5"],
            Sampler::Gtr,
            0.4,
            45.0,
        ),
        (
            "diffuse=lambert,specular=phong-normalized",
            vec!["specular=0.3"],
            Sampler::Phong,
            0.5,
            30.0,
        ),
        (
            "diffuse=lambert,specular=blinn-phong-normalized",
            vec!["exponent=80"],
            Sampler::BlinnPhong,
            0.5,
            70.0,
        ),
        (
            "diffuse=none,specular=ward-bounded",
            vec![],
            Sampler::BeckmannNdf,
            0.4,
            30.0,
        ),
        (
            "diffuse=burley,specular=none",
            vec![],
            Sampler::Cosine,
            0.5,
            30.0,
        ),
    ];
    let n = cases.len() + 1;
    for (spec, set, lobe, r, t) in &cases {
        let m = material(spec, set);
        let rv = rough_values(&[*r], false)[0];
        let row = run_model(ev, &m, rv, *t, &opts(1_000_000, n), None).unwrap();
        let ms = row.model_sampler.unwrap();
        assert!(row.pass, "{spec} {set:?} r {r} θi {t}: {row:?}");
        assert_eq!(ms.lobe.sampler, *lobe, "{spec}");
        assert_integral_is_acceptance(&row);
        // The two albedos split the model's whole albedo at ω_i.
        let lum = vkbrdf::analysis::chi2::luminance(albedo_quadrature(&m, *t, rv));
        assert!(
            (ms.albedo_specular + ms.albedo_rest - lum).abs() < 1e-9,
            "{spec}: {ms:?} vs {lum}"
        );
    }
    // The weights follow the lobes: none without a lobe, all without the other, the floor where
    // one is faint, and Fresnel's rise towards grazing.
    let at = |spec: &str, set: &[&str], t: f64| {
        model_sampler(&material(spec, set), rough_values(&[0.5], false)[0], t)
            .unwrap()
            .weight
    };
    assert_eq!(at("diffuse=burley,specular=none", &[], 30.0), 0.0);
    assert_eq!(at("diffuse=none,specular=ward-bounded", &[], 30.0), 1.0);
    assert_eq!(at(ggx, &["metallic=1"], 30.0), 1.0);
    assert!((at(ggx, &["f0=0.004"], 10.0) - 0.05).abs() < 1e-12);
    let (w30, w85) = (
        at(ggx, &["albedo=0.2"], 30.0),
        at(ggx, &["albedo=0.2"], 85.0),
    );
    assert!(w30 > 0.05 && w85 > 2.0 * w30, "{w30} {w85}");
    // Judged by the density of a weight 0.1 too high: rejected.
    let m = material(ggx, &["albedo=0.2"]);
    let rv = rough_values(&[0.5], false)[0];
    let lobe = Lobe {
        sampler: Sampler::GgxBounded,
        second: 0.25,
    };
    let wrong: &AnisoDensity = &|v, l, a| mixture_pdf(lobe, v, l, a[0], a[1] + 0.1);
    let row = run_model(ev, &m, rv, 60.0, &opts(1_000_000, n), Some(wrong)).unwrap();
    assert!(!row.pass, "a wrong weight passed: {row:?}");
    // A user file has no sampler, an anisotropic model's lobe is tested by --sampler.
    let aniso = material(ggx, &["anisotropy=0.5"]);
    assert!(model_sampler(&aniso, rv, 30.0).is_err());
}

/// The integrals to what the verdict needs ([`Integrals::Noise`]) against the certified 1e-7 path:
/// every cell's expected count within κ = 1/100 of its Poisson σ (and of one sample in a cell
/// expecting fewer), and Pearson's statistic moved by at most κ² per cell, on the hard cases:
/// grazing, narrow and wide lobes, at 10⁶ and 10⁸ samples.
#[test]
fn integrals_to_the_sampling_noise_stay_within_their_bound() {
    use vkbrdf::analysis::chi2::{Integrals, NOISE_FRACTION, cell_integrals_to, incident};
    let res = 101;
    for (s, theta, alpha) in [
        (Sampler::GgxVndf, 30.0, 0.5),
        (Sampler::GgxVndf, 80.0, 0.125),
        (Sampler::GgxVndf, 89.0, 0.01),
        (Sampler::BeckmannVndf, 89.0, 0.05),
        (Sampler::GgxNdf, 60.0, 0.002),
        (Sampler::Cosine, 0.0, 1.0),
    ] {
        let v = incident(theta).unwrap();
        let pdf = |l: [f64; 3]| s.pdf(v, l, alpha);
        let exact = cell_integrals_to(&pdf, res, Integrals::Exact);
        for n in [1_000_000u64, 100_000_000] {
            let loose = cell_integrals_to(&pdf, res, Integrals::Noise { samples: n });
            let nf = n as f64;
            let (mut shift, mut worst) = (0.0f64, 0.0f64);
            for (e, l) in exact.iter().zip(&loose) {
                let d = nf * (e - l).abs();
                worst = worst.max(d / (nf * e).max(1.0).sqrt());
                if *e > 0.0 {
                    shift += d * d / (nf * e);
                }
            }
            let what = format!("{} θi {theta} α {alpha} at {n}", s.name());
            assert!(worst <= NOISE_FRACTION, "{what}: {worst:.2e} σ");
            assert!(
                shift <= NOISE_FRACTION.powi(2) * (res * res) as f64,
                "{what}: shift {shift:.2e}"
            );
        }
    }
}

/// Where the first pass leaves the rejected samples' cell too uncertain (a narrow lobe near the
/// normal, where almost nothing is rejected), the cells with the largest errors are integrated
/// again, not the whole sphere to 1e-7: the row says how many, its integrals stay "noise", and
/// against the certified integrals the rejected cell's expectation and every cell stay within the
/// bound the rule states (a tenth of the statistic's spread in all).
#[test]
fn the_rejected_cells_share_refines_only_the_cells_that_need_it() {
    use vkbrdf::analysis::chi2::{Integrals, cell_integrals_to, incident, run_at};
    let Some(ev) = common::evaluator() else {
        return;
    };
    let (s, theta, alpha) = (Sampler::BeckmannNdf, 10.0, 0.05);
    let n = 1_000_000u64;
    let o = Chi2Options {
        keep_cells: true,
        ..opts(n, 1)
    };
    let r = run_at(ev, s, incident(theta).unwrap(), [alpha; 2], &o, None).unwrap();
    assert!(r.pass, "{r:?}");
    assert_eq!(r.integrals, "noise");
    let cells = r.res * r.res;
    assert!(
        r.refined_cells > 0 && r.refined_cells < cells / 20,
        "{}",
        r.refined_cells
    );
    let v = r.wi;
    let exact = cell_integrals_to(&|l| s.pdf(v, l, alpha), r.res, Integrals::Exact);
    let got = r.cells.as_ref().unwrap();
    let nf = n as f64;
    let mut shift = 0.0;
    for (e, g) in exact.iter().zip(&got.expected) {
        if *e > 0.0 {
            let d = nf * e - g;
            shift += d * d / (nf * e);
        }
    }
    let e_rej = (1.0 - exact.iter().sum::<f64>()) * nf;
    let d_rej = e_rej - (nf - got.expected.iter().sum::<f64>());
    shift += d_rej * d_rej / e_rej.max(5.0);
    let live = exact.iter().filter(|&&p| p > 0.0).count() as f64;
    assert!(
        shift <= 0.1 * (2.0 * live).sqrt(),
        "shift {shift:.3e} (rejected cell {d_rej:.3e} of {e_rej:.3e})"
    );
}

/// A batch of tests in one call gives each test's row as a call of its own does.
#[test]
fn a_batch_of_tests_equals_each_test_alone() {
    use vkbrdf::analysis::chi2::{
        Chi2Test, incident, run_at, run_batch, run_batch_with, test_params,
    };
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut tests = Vec::new();
    for s in [Sampler::GgxVndf, Sampler::BeckmannNdf, Sampler::Gtr] {
        for theta in [20.0, 85.0] {
            for params in test_params(s, &[0.1, 0.6], None, None, None).unwrap() {
                tests.push(Chi2Test {
                    sampler: s,
                    wi: incident(theta).unwrap(),
                    params,
                });
            }
        }
    }
    let o = opts(200_000, tests.len());
    let seen = std::sync::Mutex::new(Vec::new());
    let rows = run_batch_with(ev, &tests, &o, &|k| seen.lock().unwrap().push(k)).unwrap();
    assert_eq!(rows.len(), tests.len());
    // Progress is reported once per test, in order.
    assert_eq!(*seen.lock().unwrap(), (1..=tests.len()).collect::<Vec<_>>());
    for (t, b) in tests.iter().zip(&rows) {
        let one = run_at(ev, t.sampler, t.wi, t.params, &o, None).unwrap();
        assert_eq!(
            (b.chi2, b.dof, b.p_value, b.pdf_integral, b.rejected, b.pass),
            (
                one.chi2,
                one.dof,
                one.p_value,
                one.pdf_integral,
                one.rejected,
                one.pass
            ),
            "{t:?}"
        );
    }
    // A bad test anywhere in the batch is refused before any work, in one line.
    let mut bad = tests.clone();
    bad[3].params = [0.0, 0.0];
    let e = run_batch(ev, &bad, &o).unwrap_err().to_string();
    assert!(e.contains("alpha") && !e.contains('\n'), "{e}");
}

/// `cost` has a χ² axis: samples × integration tolerance against the time of a test and the
/// smallest planted bug (α off by ε in the density) it rejects, at the grazing case.
#[test]
fn the_cost_report_has_a_chi2_axis() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let rows = vkbrdf::analysis::cost::chi2_rows(ev, true).unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert!(r.axis.starts_with("chi2"), "{}", r.axis);
        assert!(
            r.note.contains("passes"),
            "the right density is rejected: {r:?}"
        );
        assert!(r.time_s > 0.0 && r.per_s > 0.0);
    }
    // More samples catch a smaller bug; the tolerance of the integrals does not change what is
    // caught, and the certified integrals cost more.
    assert!(rows[2].max_rel_err <= rows[0].max_rel_err);
    assert!(rows[2].max_rel_err <= 0.05, "{:?}", rows[2]);
    for k in [0, 2] {
        assert_eq!(
            rows[k].max_rel_err,
            rows[k + 1].max_rel_err,
            "{:?}",
            rows[k]
        );
    }
}

/// At 10⁸ samples the integrals to the sampling noise still see bugs the size of the noise: on
/// the same samples, the right density passes and the density at α (1 + 0.002) is rejected, at
/// a moderate angle, at grazing and near the horizon, and so are the planted bugs of
/// `planted_bugs_are_rejected_at_1e6`.
#[test]
fn small_and_planted_bugs_are_rejected_at_1e8() {
    use vkbrdf::analysis::chi2::{incident, run_against};
    let Some(ev) = common::evaluator() else {
        return;
    };
    let s = Sampler::GgxVndf;
    let off: &AnisoDensity = &|v, l, a| s.pdf_aniso(v, l, [a[0] * 1.002, a[1] * 1.002]);
    let scaled: &AnisoDensity = &|v, l, a| 0.93 * s.pdf_aniso(v, l, a);
    let no_g1: &AnisoDensity = &|v, l, a| {
        if l[2] <= 0.0 {
            return 0.0;
        }
        let h = half(v, l);
        vkbrdf::cpu::ndf::d_ggx(h[2], h[0] * h[0] + h[1] * h[1], a[0]) / (4.0 * v[2])
    };
    let cases = [(30.0, 0.5), (80.0, 0.125), (89.0, 0.05)];
    let o = opts(100_000_000, cases.len());
    for (theta, alpha) in cases {
        let rows = run_against(
            ev,
            s,
            incident(theta).unwrap(),
            [alpha; 2],
            &o,
            &[None, Some(off), Some(scaled), Some(no_g1)],
        )
        .unwrap();
        assert!(rows[0].pass, "θi {theta} α {alpha}: {:?}", rows[0]);
        assert_eq!(rows[0].integrals, "noise");
        for (what, r) in ["alpha 0.2 % off", "scaled by 0.93", "G1 dropped"]
            .iter()
            .zip(&rows[1..])
        {
            assert!(!r.pass, "{what} at θi {theta} α {alpha} passed: {r:?}");
        }
    }
}
