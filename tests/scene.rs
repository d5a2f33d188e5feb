//! Scene files: specialisation (a material's SPIR-V holds only its terms), the run end to end,
//! culling never drops an effect above the budget, and bad files name the file, line and key.

mod common;

use std::path::Path;
use std::process::Command;

use proptest::prelude::*;
use vkbrdf::Model;
use vkbrdf::io::scene::load_str;

fn functions(spec: &str) -> Vec<String> {
    let key = Model::parse(spec).unwrap().variant_key();
    let preamble = vkbrdf::engine::tuning::variant_preamble(&key);
    let spirv =
        vkbrdf::shader::compile("eval.comp", &preamble, &key.to_string(), false, None).unwrap();
    vkbrdf::shader::function_names(&spirv).unwrap()
}

#[test]
fn lambert_only_spirv_contains_no_microfacet_code() {
    let lambert = functions("diffuse=lambert");
    assert!(lambert.contains(&"fd_lambert".to_string()), "{lambert:?}");
    for f in &lambert {
        assert!(
            !(f.starts_with("d_")
                || f.starts_with("v_")
                || f.starts_with("f_")
                || f.starts_with("mu_lambda")
                || f.starts_with("fs_")),
            "Lambert-only SPIR-V contains {f}: {lambert:?}"
        );
    }
    let full = functions("diffuse=burley,d=gtr,g=smith-correlated,f=conductor");
    for f in [
        "d_gtr",
        "v_smith_correlated",
        "mu_lambda_ggx",
        "f_conductor",
        "fd_burley",
    ] {
        assert!(full.contains(&f.to_string()), "{f} missing from {full:?}");
    }
    assert!(
        !full.contains(&"d_ggx".to_string()) && !full.contains(&"f_schlick".to_string()),
        "{full:?}"
    );
}

#[test]
fn the_example_scene_runs_end_to_end() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scene.toml");
    let r = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["run", "--explain", "--tolerance", "0.2", "--out"])
        .arg(dir.path())
        .arg(&scene)
        .env("VKBRDF_VALIDATION", "1")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(out.contains("not compiled: no microfacet lobe"), "{out}");
    let rep: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("report.json")).unwrap()).unwrap();
    let mats = rep["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 4);
    for m in mats {
        assert_eq!(m["parity"]["pass"], true, "{m}");
        for d in m["culling"].as_array().unwrap() {
            if d["kept"] == true && d["axis"] != "precision" {
                assert!(
                    d["error"].as_f64().unwrap() <= 0.2,
                    "kept an effect above the budget: {d}"
                );
            }
            if d["error"].as_f64().unwrap() > 0.2 && d["axis"] != "precision" {
                assert_eq!(d["kept"], false, "{d}");
            }
        }
    }
    for f in [
        "gold.npy",
        "gold.json",
        "chalk-rusinkiewicz.exr",
        "plaster-theta-o-phi.png",
    ] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
}

#[test]
fn bad_scenes_name_the_file_line_and_key() {
    let p = Path::new("bad.toml");
    let base = "[grid]\nroughness = \"0.5\"\n\n[[material]]\nname = \"m\"\nmodel = \"ue4\"\n";
    let cases: &[(String, &str, &str)] = &[
        (format!("{base}colour = 1\n"), "bad.toml:7", "colour"),
        (
            "[grid]\nthetai = \"0:90:3\"\n".to_string(),
            "bad.toml:2",
            "thetai",
        ),
        (
            format!("{base}params = {{ metallic = 2 }}\n"),
            "bad.toml:7",
            "metallic",
        ),
        (
            format!("{base}params = {{ albedo = \"red\" }}\n"),
            "bad.toml:7",
            "albedo",
        ),
        (
            base.replace("ue4", "d=gxx"),
            "bad.toml:6",
            "did you mean `ggx`",
        ),
        (
            base.replace("roughness = \"0.5\"", "roughness = \"2\""),
            "bad.toml:1",
            "outside [0, 1]",
        ),
        (
            base.replace("name = \"m\"", "name = 3"),
            "bad.toml:5",
            "name",
        ),
        ("[grid]\n".to_string(), "bad.toml", "material"),
        (
            format!("{base}[outputs]\nslices = [\"sideways\"]\n"),
            "bad.toml:8",
            "sideways",
        ),
        (
            format!("{base}[budget]\ntolerance = -1\n"),
            "bad.toml",
            "tolerance",
        ),
    ];
    for (text, loc, key) in cases {
        let e = load_str(p, text).unwrap_err().to_string();
        assert!(
            e.contains(loc) && e.contains(key),
            "`{text}` -> {e} (wanted {loc} and {key})"
        );
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    let r = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["run", "/nonexistent/scene.toml"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(
        !r.status.success() && e.contains("/nonexistent/scene.toml"),
        "{e}"
    );
}

proptest! {
    #![proptest_config(common::proptest_config(1500))]
    #[test]
    fn the_scene_parser_never_panics(s in "(\\[grid\\]|\\[\\[material\\]\\]|name|model|params|= |\"ue4\"|\"d=ggx\"|\\{ |\\}|albedo|[0-9.,\\-]|\n){0,40}") {
        let _ = load_str(Path::new("f.toml"), &s);
    }
}

#[test]
fn the_hand_written_lambert_kernel_gives_the_same_values() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // 1300 pairs: not a whole number of invocations, so the last one pads. The shared evaluator
    // poisons its reused output buffer before every dispatch, so anything the hand-written kernel
    // fails to write reads back NaN rather than the generated kernel's values.
    let grid = common::grid("0:90:10", "0:90:10", "0:360:13", &[0.1, 0.5]);
    let m = vkbrdf::Material::new(&Model::parse("diffuse=lambert").unwrap()).unwrap();
    let hand = ev
        .eval_kernel(
            &vkbrdf::engine::Kernel {
                spec: vkbrdf::kernels::BENCH_LAMBERT,
                ..Default::default()
            },
            &m,
            &grid,
        )
        .unwrap()
        .values;
    let ours = ev.eval(&m, &grid).unwrap().values;
    assert_eq!(ours.len(), hand.len());
    for (a, b) in ours.iter().zip(&hand) {
        assert!((a - b).abs() <= 1e-7 * b.abs(), "{a} vs {b}");
    }
}
