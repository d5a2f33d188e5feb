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
        "evaluations",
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
