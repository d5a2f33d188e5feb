//! User BRDF files (tests/data/brdf/*, written for these tests): every format feature loads and
//! compiles in both precisions, broken files fail with their own line numbers, a file that
//! re-implements a catalogue model equals it, parity of the f32 build against the f64 build, the
//! φ_i axis and anisotropy, direction lists, and every command on a file.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use vkbrdf::grid::Axis;
use vkbrdf::io::brdf;
use vkbrdf::{Grid, Model};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/brdf")
        .join(name)
}

fn load(name: &str) -> Model {
    brdf::read(&data(name)).unwrap()
}

fn vkbrdf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(args)
        .env("VKBRDF_NO_CACHE", "1")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// An f64 .npy (the CLI writes f32 ones; direction lists may be either).
fn write_npy64(path: &Path, shape: &[u64], data: &[f64]) {
    use npyz::WriterBuilder;
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(shape)
        .writer(std::fs::File::create(path).unwrap())
        .begin_nd()
        .unwrap();
    w.extend(data.iter().copied()).unwrap();
    w.finish().unwrap();
}

fn small_grid() -> Grid {
    Grid::parse("0:90:19", "0:90:19", "0:360:37", "0.5").unwrap()
}

#[test]
fn every_format_feature_loads_and_evaluates_finite() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    for f in [
        "features.brdf",
        "ggx_burley.brdf",
        "ward.brdf",
        "lambert.glsl",
    ] {
        let m = load(f);
        let mat = ev.prepare(&m).unwrap();
        let g = small_grid().with_sweep(&[0.0]).unwrap();
        let v = ev.eval(&mat, &g).unwrap().values;
        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{f}");
        assert!(v.iter().any(|&x| x > 0.0), "{f} evaluates to all zeros");
        let r = ev.eval_f64(&mat, &g).unwrap().values;
        assert_eq!(r.len(), v.len());
    }
}

#[test]
fn a_helper_that_redefines_a_builtin_wins() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // features.brdf's reflect is 2(I.N)N - I: with it the Phong lobe peaks at the mirror
    // direction; GLSL's reflect would put the peak at the retro direction instead.
    let mut m = load("features.brdf");
    m.set("kd", &[0.0]).unwrap();
    let mat = ev.prepare(&m).unwrap();
    let g = Grid::parse("45", "45", "0:180:2", "0.5")
        .unwrap()
        .with_sweep(&[0.0])
        .unwrap();
    let v = ev.eval(&mat, &g).unwrap().values;
    // φ = 0 (retro) then φ = 180 (mirror).
    assert!(v[3] > 100.0 * v[0].max(1e-30), "{v:?}");
    let t = vkbrdf::shader::user::translate(
        &m.user.as_ref().unwrap().brdf,
        None,
        vkbrdf::shader::user::Precision::F32,
    )
    .unwrap();
    assert_eq!(t.renamed, ["reflect"]);
}

#[test]
fn parameters_are_set_range_checked_and_bools_are_conditions() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut m = load("features.brdf");
    assert!(
        m.set("n", &[0.5])
            .unwrap_err()
            .to_string()
            .contains("outside")
    );
    assert!(m.set("mirror_lobe", &[0.5]).is_err());
    assert!(m.set("tint", &[0.1, 0.2]).is_err());
    assert!(
        m.set("nn", &[1.0])
            .unwrap_err()
            .to_string()
            .contains("did you mean `n`")
    );
    let g = small_grid().with_sweep(&[0.0]).unwrap();
    let on = ev.eval(&ev.prepare(&m).unwrap(), &g).unwrap().values;
    m.set("mirror_lobe", &[0.0]).unwrap();
    m.set("tint", &[0.5, 0.5, 0.5]).unwrap();
    let off = ev.eval(&ev.prepare(&m).unwrap(), &g).unwrap().values;
    let (a, b): (f32, f32) = (on.iter().sum(), off.iter().sum());
    assert!(
        a > 2.0 * b,
        "the lobe's bool does not switch it: {a} vs {b}"
    );
}

#[test]
fn broken_files_fail_with_their_own_line_and_text() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let m = load("broken_syntax.brdf");
    let e = ev
        .prepare(&m)
        .and_then(|mat| ev.eval(&mat, &small_grid()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("broken_syntax.brdf:8:"), "{e}");
    assert!(e.contains("undefined_name"), "{e}");
    assert!(e.contains("`float x = k * undefined_name;`"), "{e}");
    let m = brdf::read(&data("measured.brdf"));
    assert!(m.unwrap_err().to_string().contains("only `analytic` files"));
    let no_brdf = brdf::from_text(
        "x.brdf",
        "analytic\n::begin shader\nvec3 f(vec3 L) { return L; }\n::end shader\n",
    );
    assert!(no_brdf.unwrap_err().to_string().contains("no `vec3 BRDF"));
    assert!(brdf::read(&data("missing.brdf")).is_err());
}

#[test]
fn a_shader_that_never_ends_is_stopped_with_a_clear_message() {
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["eval", "--model"])
        .arg(data("forever.brdf"))
        .args([
            "--theta-i",
            "0:90:4",
            "--theta-o",
            "0:90:4",
            "--phi",
            "0:360:4",
        ])
        .arg("--out")
        .arg(std::env::temp_dir().join("vkbrdf-forever.npy"))
        .env("VKBRDF_NO_CACHE", "1")
        .env("VKBRDF_FENCE_TIMEOUT_S", "2")
        .output()
        .unwrap();
    if common::evaluator().is_none() {
        return;
    }
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("fence timeout") && e.contains("forever.brdf"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "{e}");
}

#[test]
fn parity_of_a_ggx_file_on_the_hard_grid() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // θ from 0 to 90 degrees included; α = r² from 1e-4 to 1.
    let mut m = load("ggx_burley.brdf");
    m.sweep("roughness").unwrap();
    let g = Grid::parse("0:90:31", "0:90:31", "0:360:37", "0.5")
        .unwrap()
        .with_sweep(&[0.01, 0.0316, 0.1, 0.3, 0.6, 1.0])
        .unwrap();
    let rep = vkbrdf::analysis::parity::run(ev, &ev.prepare(&m).unwrap(), &g).unwrap();
    // A file's own formulas decide its end-to-end error: its f32 build is judged against its
    // f64 build at the same inputs.
    assert_eq!(rep.judged, "rounded inputs");
    assert!(
        rep.pass,
        "at the rounded inputs {:e}",
        rep.rounded_input_rel_err
    );
    assert!(
        rep.rounded_input_rel_err <= 1e-5,
        "{:e}",
        rep.rounded_input_rel_err
    );
    assert!(rep.max_rel_err < 1e-3, "end to end {:e}", rep.max_rel_err);
}

#[test]
fn a_file_that_reimplements_a_catalogue_model_equals_it() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // Roughness values whose squares are exact in f32, so both sides see the same α.
    let rs = [0.25, 0.5, 0.75, 1.0];
    let mut file = load("ggx_burley.brdf");
    file.sweep("roughness").unwrap();
    let cat = Model::parse("diffuse=burley,d=ggx,g=smith-separable,f=schlick,weight=sum").unwrap();
    let g = Grid::parse("0:90:31", "0:90:31", "0:360:37", "0.25,0.5,0.75,1").unwrap();
    let gf = g.clone().with_sweep(&rs).unwrap();
    let fm = ev.prepare(&file).unwrap();
    let cm = ev.prepare(&cat).unwrap();
    // f64: the file's f64 build and the twin at the same exact directions.
    let a = ev.eval_f64_exact(&fm, &gf).unwrap().values;
    let b: Vec<f64> = vkbrdf::try_eval_cpu(&cm, &g, &g.dirs_f64()).unwrap();
    let d = vkbrdf::analysis::distance::distance(&g, "file", "catalogue", &a, &b);
    assert!(d.max_rel <= 1e-12, "f64: max rel {:e}", d.max_rel);
    // f32: two formulations on the device; near the grazing mirror the f32 tables (not exactly
    // unit vectors) and the two formulations' rounding part them by up to ~3e-5.
    let wide = |v: Vec<f32>| v.into_iter().map(f64::from).collect::<Vec<f64>>();
    let a = wide(ev.eval(&fm, &gf).unwrap().values);
    let b = wide(ev.eval(&cm, &g).unwrap().values);
    let d = vkbrdf::analysis::distance::distance(&g, "file", "catalogue", &a, &b);
    assert!(d.rms_rel <= 1e-6, "f32: rms rel {:e}", d.rms_rel);
    assert!(d.max_rel <= 5e-5, "f32: max rel {:e}", d.max_rel);
}

#[test]
fn the_phi_i_axis_shows_anisotropy_and_only_anisotropy() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let g = Grid::parse("30:60:3", "30:60:3", "0:360:13", "0.5")
        .unwrap()
        .with_phi_i(Axis::parse("phi-i", "0:90:4", false, (0.0, 360.0)).unwrap())
        .unwrap()
        .with_sweep(&[0.0])
        .unwrap();
    assert_eq!(g.shape(), [1, 4, 3, 3, 13, 3]);
    let spread = |m: &Model| {
        let v = ev.eval(&ev.prepare(m).unwrap(), &g).unwrap().values;
        let per = g.dirs() * 3;
        (1..4)
            .flat_map(|k| (0..per).map(move |i| (k, i)))
            .map(|(k, i)| ((v[k * per + i] - v[i]).abs() / v[i].abs().max(1e-6)) as f64)
            .fold(0.0, f64::max)
    };
    let aniso = load("ward.brdf");
    assert!(spread(&aniso) > 0.1, "ward does not vary with phi_i");
    let mut iso = load("ward.brdf");
    iso.set("alpha_y", &[0.15]).unwrap();
    assert!(
        spread(&iso) < 1e-5,
        "an isotropic ward varies with phi_i: {}",
        spread(&iso)
    );
}

#[test]
fn direction_lists_match_the_grid_and_bad_vectors_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let pts = dir.path().join("pts.npy");
    // (θi, θo, φ) = (30°, 60°, 90°) at φ_i = 0, the second pair twice as long (normalised).
    let (a, b) = (30f64.to_radians(), 60f64.to_radians());
    let l = [a.sin(), 0.0, a.cos()];
    let v = [0.0, b.sin(), b.cos()];
    let mut flat: Vec<f64> = l.iter().chain(&v).copied().collect();
    flat.extend(l.iter().chain(&v).map(|x| 2.0 * x));
    write_npy64(&pts, &[2, 6], &flat);
    let out = dir.path().join("o.npy");
    let o = vkbrdf(&[
        "eval",
        "--model",
        data("ward.brdf").to_str().unwrap(),
        "--points",
        pts.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    if common::evaluator().is_none() {
        return;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 of the 2 pairs had a non-unit vector"));
    let Some(ev) = common::evaluator() else {
        return;
    };
    let got: Vec<f32> = npyz::NpyFile::new(std::fs::File::open(&out).unwrap())
        .unwrap()
        .into_vec()
        .unwrap();
    let g = Grid::parse("30", "60", "90", "0.5")
        .unwrap()
        .with_sweep(&[0.0])
        .unwrap();
    let want = ev
        .eval(&ev.prepare(&load("ward.brdf")).unwrap(), &g)
        .unwrap()
        .values;
    for c in 0..3 {
        assert!(
            (got[c] - want[c]).abs() <= 1e-6 * want[c],
            "{got:?} vs {want:?}"
        );
        assert!((got[3 + c] - want[c]).abs() <= 1e-6 * want[c]);
    }
    vkbrdf::io::write_npy(&pts, &[1, 6], &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]).unwrap();
    let o = vkbrdf(&[
        "eval",
        "--points",
        pts.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("pair 0: ω_i is the zero vector"),
        "{}",
        stderr(&o)
    );
    vkbrdf::io::write_npy(&pts, &[2, 3], &[0.0; 6]).unwrap();
    let o = vkbrdf(&[
        "eval",
        "--points",
        pts.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(stderr(&o).contains("N×6"), "{}", stderr(&o));
}

#[test]
fn check_and_stress_run_on_a_file() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let s = vkbrdf::analysis::physics::Sampling {
        samples: 1 << 14,
        replicas: 16,
        seed: 7,
    };
    let g = Grid::parse("0:80:9", "0:80:9", "0:360:19", "0.5")
        .unwrap()
        .with_sweep(&[0.0])
        .unwrap();
    // Lambert at albedo 0.5: E = 0.5 exactly, reciprocal exactly.
    let rep =
        vkbrdf::analysis::physics::check(ev, &ev.prepare(&load("lambert.glsl")).unwrap(), &g, s)
            .unwrap();
    assert!(rep.pass);
    for r in &rep.albedo {
        for c in 0..3 {
            assert!(
                (r.albedo[c] - 0.5).abs() <= 4.0 * r.albedo_err[c] + 1e-6,
                "{r:?}"
            );
        }
    }
    assert_eq!(rep.reciprocity_max_rel, 0.0);
    // Ward: reciprocal (the swap is of the vectors, so anisotropy is judged as it is), E < 1.
    let rep = vkbrdf::analysis::physics::check(ev, &ev.prepare(&load("ward.brdf")).unwrap(), &g, s)
        .unwrap();
    assert!(
        rep.pass && rep.reciprocity_max_rel <= 1e-5,
        "{:e}",
        rep.reciprocity_max_rel
    );
    let st = vkbrdf::analysis::stress::run(ev, &[load("ward.brdf")], false).unwrap();
    assert_eq!(
        st.failures,
        0,
        "{:#?}",
        st.rows.iter().filter(|r| !r.pass).collect::<Vec<_>>()
    );
    // The GGX file at roughness 0 divides 0 by 0 at the mirror: the suite says so.
    let st = vkbrdf::analysis::stress::run(ev, &[load("ggx_burley.brdf")], false).unwrap();
    assert!(st.rows.iter().any(|r| r.case == "roughness = 0" && !r.pass));
}

#[test]
fn the_commands_take_files() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let ward = data("ward.brdf");
    let w = ward.to_str().unwrap();
    let small = [
        "--theta-i",
        "0:90:7",
        "--theta-o",
        "0:90:7",
        "--phi",
        "0:360:9",
    ];
    let runs: Vec<Vec<String>> = vec![
        vec!["models", "--file", w],
        vec!["parity", "--model", w],
        vec![
            "eval",
            "--model",
            w,
            "--backend",
            "gpu-f64",
            "--out",
            &p("a.npy"),
        ],
        vec![
            "eval",
            "--model",
            w,
            "--phi-i",
            "0:90:3",
            "--out",
            &p("b.npy"),
        ],
        vec!["slice", "--model", w, "--out", &p("s.exr"), "--layers"],
        vec![
            "slice",
            "--model",
            w,
            "--phi-i",
            "45",
            "--out",
            &p("s45.exr"),
        ],
        vec!["sphere", "--model", w, "--out", &p("s.png"), "--size", "32"],
        vec!["export-merl", "--model", w, "--out", &p("w.binary")],
        vec![
            "compare",
            "--model",
            w,
            "--against",
            "ue4",
            "--json",
            &p("c.json"),
        ],
        vec!["compare", "--model", w, "--against", &p("w.binary")],
        vec!["cost", "--model", w, "--quick"],
        vec!["check", "--model", w, "--samples", "4096"],
    ]
    .into_iter()
    .map(|v| {
        let mut v: Vec<String> = v.into_iter().map(String::from).collect();
        if !["models", "sphere", "export-merl", "cost"].contains(&v[0].as_str())
            && !v.contains(&"compare".to_string())
        {
            v.extend(small.iter().map(|s| s.to_string()));
        }
        v
    })
    .collect();
    for args in runs {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = vkbrdf(&a);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    let b: Vec<f32> = npyz::NpyFile::new(std::fs::File::open(p("b.npy")).unwrap())
        .unwrap()
        .into_vec()
        .unwrap();
    assert_eq!(b.len(), 3 * 7 * 7 * 9 * 3);
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("b.json")).unwrap()).unwrap();
    assert_eq!(side["shape"], serde_json::json!([1, 3, 7, 7, 9, 3]));
    assert_eq!(side["axes"][1], "phi_i");
    let c = std::fs::read_to_string(p("c.json")).unwrap();
    assert!(c.contains("ngan_l2") && c.contains("low_log"));
}

#[test]
fn a_scene_names_a_file_relative_to_itself() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(data("ward.brdf"), dir.path().join("ward.brdf")).unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(
        &scene,
        "[grid]\ntheta_i = \"0:90:5\"\ntheta_o = \"0:90:5\"\nphi = \"0:360:6\"\nroughness = \"0.5\"\n\n\
         [[material]]\nname = \"brushed\"\nmodel = \"ward.brdf\"\nparams = { alpha_x = 0.1 }\n",
    )
    .unwrap();
    let o = vkbrdf(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("[user file]"));
}

#[test]
fn a_file_runs_at_least_half_as_fast_as_its_catalogue_twin_is_benched_not_timed() {
    // The rate itself is a benchmark (benches/README.md); here only that bench takes a file and
    // reports its f64 build's rate in the reference column.
    if common::evaluator().is_none() {
        return;
    }
    let o = vkbrdf(&[
        "bench",
        "--model",
        data("ggx_burley.brdf").to_str().unwrap(),
        "--theta-i",
        "0:90:16",
        "--theta-o",
        "0:90:16",
        "--phi",
        "0:360:32",
        "--runs",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("ggx_burley.brdf"));
}
