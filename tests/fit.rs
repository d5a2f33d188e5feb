//! `vkbrdf fit`: synthetic recovery (data made from the model itself), a measured file, the free
//! set's rules, and the command line's one-line refusals.

mod common;

use std::process::Command;

use vkbrdf::fit::{Data, FitOptions, Metric, data_values, fit, free_set, sample_pairs};

#[test]
fn a_model_fitted_to_itself_gives_back_its_parameters() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";
    let truth = vkbrdf::io::brdf::load_model(
        spec,
        &["albedo=0.3,0.5,0.7".into(), "f0=0.04,0.08,0.12".into()],
        None,
    )
    .unwrap();
    let model = vkbrdf::io::brdf::load_model(spec, &[], None).unwrap();
    let (free, notes) = free_set(&model, None).unwrap();
    let names: Vec<&str> = free.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["albedo", "f0", "roughness"], "{notes:?}");
    let opts = FitOptions {
        samples: 4096,
        starts: 4,
        ..FitOptions::default()
    };
    let pairs = sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let data = data_values(ev, &truth, 0.4, &pairs).unwrap();
    let d = Data {
        name: "truth",
        values: &data,
        pairs: &pairs,
    };
    let r = fit(ev, d, &model, (&free, notes), &opts).unwrap();
    let close = |name: &str, want: &[f64]| {
        for (g, w) in r.params[name].iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-3 * w,
                "{name}: {:?} vs {want:?}",
                r.params[name]
            );
        }
    };
    close("albedo", &[0.3, 0.5, 0.7]);
    close("f0", &[0.04, 0.08, 0.12]);
    close("roughness", &[0.4]);
    assert!(r.error < 1e-9, "{}", r.error);
    assert_eq!(r.errors.len(), Metric::ALL.len());
    assert!(
        r.command.contains("--roughness 0.39") || r.command.contains("--roughness 0.40"),
        "{}",
        r.command
    );
}

/// A user file's parameters are all free by default, whatever their names: Ward's `alpha_x` and
/// `alpha_y` are not the catalogue's anisotropic pair, so a fit of the file to itself recovers them.
#[test]
fn a_user_file_fitted_to_itself_frees_every_parameter() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let ward = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/brdf/ward.brdf");
    let truth = vkbrdf::io::brdf::load_model(
        ward,
        &[
            "alpha_x=0.2".into(),
            "alpha_y=0.35".into(),
            "rho_s=0.3".into(),
            "rho_d=0.15".into(),
        ],
        None,
    )
    .unwrap();
    let model = vkbrdf::io::brdf::load_model(ward, &[], None).unwrap();
    let (free, notes) = free_set(&model, None).unwrap();
    let names: Vec<&str> = free.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["alpha_x", "alpha_y", "rho_s", "rho_d"]);
    assert!(notes.is_empty(), "{notes:?}");
    let opts = FitOptions {
        samples: 4096,
        starts: 8,
        ..FitOptions::default()
    };
    let pairs = sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let data = data_values(ev, &truth, 0.5, &pairs).unwrap();
    let d = Data {
        name: "ward",
        values: &data,
        pairs: &pairs,
    };
    let r = fit(ev, d, &model, (&free, notes), &opts).unwrap();
    for (name, want) in [
        ("alpha_x", 0.2),
        ("alpha_y", 0.35),
        ("rho_s", 0.3),
        ("rho_d", 0.15),
    ] {
        let got = r.params[name][0];
        assert!((got - want).abs() <= 1e-3 * want, "{name}: {got} vs {want}");
    }
    assert!(r.error < 1e-9, "{}", r.error);
}

#[test]
fn a_measured_file_fits_better_than_the_models_defaults() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let dir = std::env::var("VKBRDF_RGL_DIR")
        .unwrap_or_else(|_| format!("{}/../shared/data/rgl", env!("CARGO_MANIFEST_DIR")));
    let file = format!("{dir}/paper_white_rgb.bsdf");
    let data_model = vkbrdf::measured::load(&file, &[]).unwrap();
    let model = vkbrdf::io::brdf::load_model(
        "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick",
        &[],
        None,
    )
    .unwrap();
    let (free, notes) = free_set(&model, None).unwrap();
    let opts = FitOptions {
        samples: 2048,
        starts: 2,
        iterations: 200,
        theta_max: 80.0,
        ..FitOptions::default()
    };
    let pairs = sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let data = data_values(ev, &data_model, 0.0, &pairs).unwrap();
    let d = Data {
        name: &file,
        values: &data,
        pairs: &pairs,
    };
    let r = fit(ev, d, &model, (&free, notes), &opts).unwrap();
    // The defaults' error on the same samples.
    let mat = ev.prepare(&model).unwrap();
    let rt = vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[0.5], false));
    let d = ev.eval_vectors(&mat, &pairs, &rt).unwrap().values;
    let default_err = Metric::LowLog.of(&d, &data, &pairs);
    assert!(
        r.error.is_finite() && r.error < 0.5 * default_err,
        "{} vs {default_err}",
        r.error
    );
    // Paper is bright and diffuse: the albedo comes out near its measured 0.85-0.9.
    assert!(
        r.params["albedo"].iter().all(|&a| a > 0.6 && a <= 1.0),
        "{:?}",
        r.params
    );
}

#[test]
fn the_free_set_refuses_what_cannot_be_told_apart() {
    let ue4 = vkbrdf::Model::preset("ue4").unwrap();
    let (free, notes) = free_set(&ue4, None).unwrap();
    assert!(free.iter().any(|f| f.name == "roughness"));
    assert!(!free.iter().any(|f| f.name == "exponent"));
    let _ = notes;
    let m = vkbrdf::io::brdf::load_model("diffuse=lambert,d=ggx,f=schlick", &[], None).unwrap();
    let both = ["f0".to_string(), "metallic".to_string()];
    assert!(
        free_set(&m, Some(&both))
            .unwrap_err()
            .to_string()
            .contains("cannot be told apart")
    );
    // Ashikhmin-Shirley has no f0: metallic only scales its diffuse, as albedo does.
    let a = vkbrdf::io::brdf::load_model(
        "diffuse=ashikhmin-shirley,specular=ashikhmin-shirley",
        &[],
        None,
    )
    .unwrap();
    let (free, notes) = free_set(&a, None).unwrap();
    assert!(!free.iter().any(|f| f.name == "metallic"), "{notes:?}");
    assert!(notes.iter().any(|n| n.starts_with("metallic fixed")));
    let both = ["albedo".to_string(), "metallic".to_string()];
    assert!(
        free_set(&a, Some(&both))
            .unwrap_err()
            .to_string()
            .contains("only scales the diffuse")
    );
    let nope = ["ior".to_string()];
    assert!(
        free_set(&m, Some(&nope))
            .unwrap_err()
            .to_string()
            .contains("does not read it")
    );
}

#[test]
fn the_fit_command_prints_the_fit_and_refuses_bad_input() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("f.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args([
            "fit",
            "--data",
            "diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick",
            "--data-roughness",
            "0.3",
            "--model",
            "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick",
            "--samples",
            "1024",
            "--starts",
            "2",
            "--iterations",
            "150",
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for k in [
        "data",
        "model",
        "metric",
        "params",
        "error",
        "errors",
        "starts",
        "optimiser",
        "evaluations",
        "dispatches",
        "values",
        "free",
        "seconds",
        "device",
        "command",
    ] {
        assert!(v.get(k).is_some(), "{k} missing: {v}");
    }
    let r = v["params"]["roughness"][0].as_f64().unwrap();
    assert!((0.2..0.45).contains(&r), "Beckmann r 0.3 as GGX: {r}");
    for (args, want) in [
        (vec!["fit"], "give --data"),
        (
            vec!["fit", "--data", "ue4", "--metric", "l3"],
            "unknown metric",
        ),
        (
            vec!["fit", "--data", "ue4", "--free", "ior"],
            "does not read it",
        ),
        (vec!["fit", "--data", "ue4", "--samples", "0"], "--samples"),
        (
            vec![
                "fit",
                "--data",
                "ue4",
                "--samples",
                "4194304",
                "--memory-budget",
                "100000000",
            ],
            "over the memory budget",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .args(&args)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && e.contains(want) && e.trim_end().lines().count() == 1,
            "{args:?}: {e}"
        );
    }
}

/// One dispatch of several parameter points (`eval_batch`) gives each point's values as its own
/// evaluation does: catalogue lobes (an anisotropic one, a multiple-scattering one) and a user
/// file, over more rows than one chunk of the kernel's row loop holds.
#[test]
fn a_batch_of_candidates_equals_each_candidate_alone() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let pairs = sample_pairs(333, 89.0, 3);
    let ward = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/brdf/ward.brdf");
    let cases: [(&str, &str, &[f64]); 4] = [
        ("ue4", "metallic", &[0.0, 0.3, 1.0]),
        (
            "d=ggx,g=smith-correlated,f=schlick",
            "anisotropy",
            &[-0.6, 0.0, 0.8],
        ),
        (
            "d=ggx,g=smith-correlated,f=conductor,ms=kulla-conty",
            "eta",
            &[0.2, 1.1, 2.5],
        ),
        (ward, "alpha_x", &[0.05, 0.2, 0.6]),
    ];
    for (spec, name, values) in cases {
        let mut mats = Vec::new();
        let mut rows = Vec::new();
        for (k, v) in values.iter().cycle().take(40).enumerate() {
            let mut m = vkbrdf::io::brdf::load_model(spec, &[], None).unwrap();
            let vals: Vec<f64> = if name == "eta" { vec![*v; 3] } else { vec![*v] };
            m.set(name, &vals).unwrap();
            mats.push(ev.prepare(&m).unwrap());
            let r = 0.2 + 0.015 * k as f64;
            rows.push(if m.is_user() {
                [r as f32, 0.0, 0.0, 0.0]
            } else {
                vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[r], false))[0]
            });
        }
        let batch = ev.eval_batch(&mats, &pairs, &rows).unwrap().values;
        let per = pairs.len() / 2;
        for (j, (m, row)) in mats.iter().zip(&rows).enumerate() {
            let one = ev.eval_vectors(m, &pairs, &[*row]).unwrap().values;
            let got = &batch[j * per..(j + 1) * per];
            for (a, b) in got.iter().zip(&one) {
                assert!(
                    (a - b).abs() <= 1e-6 * b.abs().max(1e-3),
                    "{spec} row {j}: {a} vs {b}"
                );
            }
        }
    }
    // Materials of different variants share the call, one dispatch per variant.
    let row = vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[0.5], false))[0];
    let mats: Vec<_> = ["ue4", "frostbite", "ue4"]
        .iter()
        .map(|p| ev.prepare(&vkbrdf::Model::preset(p).unwrap()).unwrap())
        .collect();
    let run = ev.eval_batch(&mats, &pairs, &[row; 3]).unwrap();
    assert_eq!(run.chunks, 2);
    let per = pairs.len() / 2;
    for (j, m) in mats.iter().enumerate() {
        let one = ev.eval_vectors(m, &pairs, &[row]).unwrap().values;
        assert_eq!(
            &run.values[j * per..(j + 1) * per],
            &one[..],
            "material {j}"
        );
    }
    let e = ev
        .eval_batch(&mats, &pairs, &[row; 2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("one each"), "{e}");
}

/// The cost report's fitting axis: the default configuration lands on the reference fit (its
/// held-out error within 1 % of the reference's), and every row carries its time and rate.
#[test]
fn the_cost_report_has_a_fitting_axis() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let rows = vkbrdf::analysis::cost::fit_rows(ev, true).unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        eprintln!(
            "{}: excess {:.3e}, param {:.3e}, {:.3} s, {:.3e}/s",
            r.config, r.max_rel_err, r.rms_rel_err, r.time_s, r.per_s
        );
        assert!(r.axis.starts_with("fitting"));
        assert!(r.time_s > 0.0 && r.per_s > 0.0 && r.max_rel_err.is_finite());
    }
    let default = rows
        .iter()
        .find(|r| r.config == "8192 samples, 8 starts")
        .unwrap();
    assert!(default.max_rel_err < 1e-2, "{}", default.max_rel_err);
}

/// `--exr`, `--png`, `--plot` of one fit and `--heatmap` of a table: each written, the EXR's main
/// layer the residual (fit − data) of its two other layers; `--optimiser nelder-mead` fits too.
#[test]
fn the_fit_command_writes_its_views_and_takes_either_optimiser() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let base = [
        "fit",
        "--data",
        "diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick",
        "--data-roughness",
        "0.3",
        "--samples",
        "1024",
        "--starts",
        "4",
    ];
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(base)
        .arg("--exr")
        .arg(p("r.exr"))
        .arg("--png")
        .arg(p("s.png"))
        .arg("--plot")
        .arg(p("p.svg"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, residual) = vkbrdf::io::exr::read_rgb(&p("r.exr")).unwrap();
    assert_eq!((w, h), (128, 128));
    assert!(residual.iter().all(|v| v.is_finite()));
    assert!(residual.iter().any(|v| *v != 0.0));
    let png = std::fs::read(p("s.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // 3 spheres of 256 side by side.
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 768);
    let svg = std::fs::read_to_string(p("p.svg")).unwrap();
    assert!(svg.contains("theta_d 30 deg"), "the plot's legend");
    // Views show one fit.
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(base)
        .args(["--model", "ue4", "--model", "frostbite", "--png"])
        .arg(p("x.png"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("show one fit"), "{e}");
    // The table's heatmap, and Nelder-Mead.
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(base)
        .args(["--model", "ue4", "--model", "frostbite", "--heatmap"])
        .arg(p("h.png"))
        .args(["--optimiser", "nelder-mead", "--iterations", "60", "--json"])
        .arg(p("t.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(p("h.png")).unwrap().len() > 1000);
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(p("t.json")).unwrap()).unwrap();
    let fits = v["fits"].as_array().unwrap();
    assert_eq!(fits.len(), 2);
    assert!(fits.iter().all(|f| f["optimiser"] == "nelder-mead"));
}

/// Starts probed together share their dispatches ([`fit`]'s batches): a fit of many starts takes
/// far fewer dispatches than evaluations, and gives the same result as the same fit again.
#[test]
fn probes_share_dispatches_and_fits_repeat_exactly() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";
    let data_model = vkbrdf::io::brdf::load_model(
        "diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick",
        &["albedo=0.2,0.3,0.4".into()],
        None,
    )
    .unwrap();
    let model = vkbrdf::io::brdf::load_model(spec, &[], None).unwrap();
    let opts = FitOptions {
        samples: 2048,
        ..FitOptions::default()
    };
    let pairs = sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let data = data_values(ev, &data_model, 0.45, &pairs).unwrap();
    let d = Data {
        name: "beckmann",
        values: &data,
        pairs: &pairs,
    };
    let (free, notes) = free_set(&model, None).unwrap();
    let run = || fit(ev, d, &model, (&free, notes.clone()), &opts).unwrap();
    let (a, b) = (run(), run());
    assert_eq!(a.params, b.params);
    assert_eq!(a.error, b.error);
    assert!(
        a.dispatches * 20 < a.evaluations,
        "{} dispatches for {} evaluations",
        a.dispatches,
        a.evaluations
    );
}

/// `bench --fit`: the row with its time, rate and roofline fraction, and a recovery.
#[test]
fn the_bench_has_a_fit_row() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["bench", "--fit", "1", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["free"], 7);
    assert!(v["median_s"].as_f64().unwrap() > 0.0);
    assert!(v["fraction_of_roofline"].as_f64().unwrap() > 0.0);
    assert!(v["max_param_rel_err"].as_f64().unwrap() < 1e-3, "{v}");
}

/// A MERL file exported from a model fits back to that model's parameters, on the uniform sample
/// set and on MERL's own bins (`--samples bins`), within the nearest-bin lookup's small error.
#[test]
fn an_exported_merl_file_fits_back_to_its_model() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let merl = dir.path().join("m.binary");
    let spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["export-merl", "--model", spec, "--roughness", "0.5"])
        .args(["--set", "albedo=0.3,0.5,0.7", "--set", "f0=0.04", "--out"])
        .arg(&merl)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for samples in ["2048", "bins"] {
        let json = dir.path().join(format!("{samples}.json"));
        let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .arg("fit")
            .arg("--data")
            .arg(&merl)
            .args(["--model", spec, "--samples", samples, "--theta-max", "60"])
            .args(["--starts", "4", "--json"])
            .arg(&json)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        let got = |k: &str| -> Vec<f64> {
            v["params"][k]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let r = got("roughness")[0];
        assert!((r - 0.5).abs() < 0.01, "{samples}: roughness {r}");
        for (a, want) in got("albedo").iter().zip([0.3, 0.5, 0.7]) {
            assert!(
                (a - want).abs() < 0.01 * want,
                "{samples}: albedo {a} vs {want}"
            );
        }
        let measure = v["samples"].as_str().unwrap();
        assert_eq!(
            samples == "bins",
            measure.contains("MERL's bins"),
            "{measure}"
        );
    }
}
