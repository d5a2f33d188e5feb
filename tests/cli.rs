//! The command line end to end: outputs, their contents, and every bad input giving a one-line
//! error, a non-zero exit and no output file.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn vkbrdf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(args)
        .env("VKBRDF_VALIDATION", "1")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn gpu() -> bool {
    common::evaluator().is_some()
}

#[test]
fn models_lists_every_term_parameter_and_preset() {
    let o = vkbrdf(&["models"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for name in [
        "lambert",
        "oren-nayar",
        "oren-nayar-fast",
        "burley",
        "frostbite",
        "phong",
        "phong-normalized",
        "blinn-phong",
        "blinn-phong-normalized",
        "gaussian",
        "beckmann",
        "berry",
        "ggx",
        "gtr",
        "cook-torrance",
        "smith-separable",
        "schlick",
        "schlick-ue4",
        "smith-correlated",
        "smith-correlated-fast",
        "dielectric",
        "conductor",
        "classic",
        "oren-nayar-blinn",
        "ue4",
        "albedo",
        "metallic",
        "f0",
        "f90",
        "ior",
        "eta",
        "exponent",
        "gamma",
        "oren_nayar_l2",
    ] {
        assert!(out.contains(name), "`models` does not list {name}");
    }
    let j = vkbrdf(&["models", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
    assert_eq!(v["presets"].as_array().unwrap().len(), 4);
}

#[test]
fn bad_inputs_fail_cleanly_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.npy");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["eval", "--model", "ue5", "--out", o],
            "did you mean `ue4`",
        ),
        (
            &["eval", "--model", "d=gxx", "--out", o],
            "did you mean `ggx`",
        ),
        (
            &["eval", "--model", "diffuse=lambret", "--out", o],
            "did you mean `lambert`",
        ),
        (
            &["eval", "--model", "specular=phong,d=ggx", "--out", o],
            "specular=microfacet only",
        ),
        (
            &["eval", "--set", "metallic=nan", "--out", o],
            "outside its range",
        ),
        (
            &["eval", "--set", "albedo=1.5", "--out", o],
            "outside its range",
        ),
        (
            &["eval", "--set", "gamma=0", "--out", o],
            "outside its range",
        ),
        (
            &["eval", "--set", "ior=inf", "--out", o],
            "outside its range",
        ),
        (
            &["eval", "--set", "albedo=0.1,0.2", "--out", o],
            "takes 1 or 3",
        ),
        (
            &["eval", "--set", "rougness=0.5", "--out", o],
            "unknown parameter",
        ),
        (
            &["eval", "--set", "metallic=abc", "--out", o],
            "not a number",
        ),
        (
            &["eval", "--theta-i", "0:90:0", "--out", o],
            "COUNT must be at least 1",
        ),
        (
            &["eval", "--theta-i", "60:30:4", "--out", o],
            "greater than END",
        ),
        (
            &["eval", "--theta-o", "0:100:4", "--out", o],
            "outside 0..90",
        ),
        (&["eval", "--phi", "0:360", "--out", o], "START:END:COUNT"),
        (
            &["eval", "--roughness", "0.5,2", "--out", o],
            "outside [0, 1]",
        ),
        (&["eval", "--alpha", "-0.1", "--out", o], "outside [0, 1]"),
        (
            &[
                "eval",
                "--theta-i",
                "0:90:100000",
                "--theta-o",
                "0:90:100000",
                "--phi",
                "0:360:100000",
                "--out",
                o,
            ],
            "direction pairs",
        ),
        (
            &["eval", "--out", "/nonexistent-dir/x.npy"],
            "does not exist",
        ),
        (
            &[
                "slice",
                "--x",
                "theta-o",
                "--y",
                "theta-o",
                "--out",
                "/tmp/never.exr",
            ],
            "different axes",
        ),
        (
            &[
                "slice",
                "--model",
                "diffuse=lambert",
                "--term",
                "d",
                "--out",
                "/tmp/never.exr",
            ],
            "no `d` term",
        ),
        (
            &["parity", "--device", "no-such-gpu"],
            "no Vulkan device matches",
        ),
        (
            &["bench", "--plot", "/nonexistent-dir/b.png"],
            "does not exist",
        ),
        // 1.6e10 points, 192 GB: refused by the kernel's default overcommit heuristic on any
        // test machine, so the CPU twin must report it instead of aborting.
        (
            &[
                "eval",
                "--backend",
                "cpu",
                "--theta-i",
                "0:90:1000",
                "--theta-o",
                "0:90:1000",
                "--phi",
                "0:360:1000",
                "--roughness",
                "0:1:16",
                "--out",
                o,
            ],
            "cannot allocate",
        ),
    ];
    for (args, want) in cases {
        let r = vkbrdf(args);
        let e = stderr(&r);
        assert!(!r.status.success(), "{args:?} should fail");
        assert!(e.contains(want), "{args:?}: stderr `{e}` lacks `{want}`");
        assert_eq!(
            e.trim_end().lines().count(),
            1,
            "{args:?}: error is not one line: {e}"
        );
        assert!(!e.contains("panicked"), "{args:?} panicked: {e}");
        assert!(!out.exists(), "{args:?} left an output file");
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no temporary files left"
    );
}

#[test]
fn no_device_names_the_package_to_install() {
    let r = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["parity"])
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let e = stderr(&r);
    assert!(!r.status.success());
    assert!(e.contains("mesa-vulkan-drivers"), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
}

fn read_npy(p: &Path) -> (Vec<u64>, Vec<f32>) {
    let bytes = std::fs::read(p).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec::<f32>().unwrap())
}

#[test]
fn eval_writes_npy_and_sidecar_matching_the_reference() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let gpu_out = dir.path().join("g.npy");
    let ref_out = dir.path().join("r.npy");
    let grid = [
        "--theta-i",
        "0:90:10",
        "--theta-o",
        "0:90:7",
        "--phi",
        "0:360:9",
        "--roughness",
        "0.01,0.5,1",
    ];
    let mut a = vec![
        "eval",
        "--model",
        "frostbite",
        "--out",
        gpu_out.to_str().unwrap(),
    ];
    a.extend(grid);
    assert!(vkbrdf(&a).status.success());
    let mut b = vec![
        "eval",
        "--model",
        "frostbite",
        "--backend",
        "cpu-f64",
        "--out",
        ref_out.to_str().unwrap(),
    ];
    b.extend(grid);
    assert!(vkbrdf(&b).status.success());
    let (shape, g) = read_npy(&gpu_out);
    assert_eq!(shape, vec![3, 10, 7, 9, 3]);
    let (_, r) = read_npy(&ref_out);
    for (x, y) in g.iter().zip(&r) {
        assert!((x - y).abs() <= 1e-5 * y.abs().max(1e-3), "{x} vs {y}");
    }
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("g.json")).unwrap()).unwrap();
    assert_eq!(side["shape"], serde_json::json!([3, 10, 7, 9, 3]));
    assert_eq!(side["backend"], "gpu");
    assert!(
        side["conventions"]
            .as_str()
            .unwrap()
            .contains("mirror plane")
    );
    assert!(side["device"].is_string());
    // numpy, when present, reads the same shape.
    let script = format!(
        "import numpy as n; a = n.load('{}'); print(a.shape, a.dtype)",
        gpu_out.display()
    );
    let py = ["python3", "/usr/bin/python3"]
        .iter()
        .map(|p| Command::new(p).args(["-c", &script]).output())
        .find(|o| o.as_ref().is_ok_and(|o| o.status.success()));
    match py.unwrap_or_else(|| Command::new("false").output()) {
        Ok(o) if o.status.success() => {
            let s = String::from_utf8_lossy(&o.stdout);
            assert!(s.contains("(3, 10, 7, 9, 3) float32"), "{s}");
        }
        _ => eprintln!("numpy not available: skipped the numpy read-back"),
    }
}

#[test]
fn parity_json_has_the_documented_keys() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("p.json");
    let r = vkbrdf(&[
        "parity",
        "--model",
        "ue4",
        "--theta-i",
        "0:90:10",
        "--theta-o",
        "0:90:10",
        "--phi",
        "0:360:12",
        "--alpha",
        "1e-4,0.01,1",
        "--json",
        j.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    for k in [
        "model",
        "points",
        "max_abs_err",
        "max_rel_err",
        "ulp_p50",
        "ulp_p99",
        "ulp_max",
        "gpu_nan",
        "gpu_inf",
        "gpu_negative",
        "cpu_nan",
        "cpu_inf",
        "cpu_negative",
        "worst",
        "device",
        "input_rounding_rel_err",
    ] {
        assert!(!v[k].is_null(), "missing key {k}");
    }
    assert_eq!(v["worst"].as_array().unwrap().len(), 10);
}

#[test]
fn slices_are_valid_exr_with_layers_and_attributes() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.exr");
    let b = dir.path().join("b.exr");
    let png = dir.path().join("b.png");
    let r = vkbrdf(&[
        "slice",
        "--model",
        "ue4",
        "--x",
        "theta-o",
        "--y",
        "phi",
        "--theta-o",
        "0:90:32",
        "--phi",
        "0:360:16",
        "--fix",
        "theta-i=30",
        "--layers",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let (w, h, _) = vkbrdf::io::exr::read_rgb(&a).unwrap();
    assert_eq!((w, h), (32, 16));
    let r = vkbrdf(&[
        "slice",
        "--model",
        "frostbite",
        "--rusinkiewicz",
        "--phi-d",
        "90",
        "--size",
        "64",
        "--term",
        "d",
        "--out",
        b.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(png.exists());
    let meta = exr::meta::MetaData::read_from_file(&a, false).unwrap();
    let ch: Vec<String> = meta.headers[0]
        .channels
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in ["R", "G", "B", "cpu.R", "diff.B"] {
        assert!(ch.contains(&want.to_string()), "channels {ch:?}");
    }
    let attrs: Vec<String> = meta.headers[0]
        .own_attributes
        .other
        .keys()
        .map(|k| k.to_string())
        .collect();
    for want in [
        "vkbrdf:model",
        "vkbrdf:params",
        "vkbrdf:axes",
        "vkbrdf:conventions",
    ] {
        assert!(attrs.contains(&want.to_string()), "attributes {attrs:?}");
    }
    match Command::new("exrheader").arg(&a).output() {
        Ok(o) => {
            assert!(o.status.success(), "exrheader rejected the file");
            let s = String::from_utf8_lossy(&o.stdout);
            assert!(s.contains("vkbrdf:model") && s.contains("cpu.R"), "{s}");
        }
        Err(_) => eprintln!(
            "exrheader not installed (apt-get install openexr): skipped the OpenEXR check"
        ),
    }
}

#[test]
fn sphere_renders_exr_and_png() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let e = dir.path().join("s.exr");
    let p = dir.path().join("s.png");
    let r = vkbrdf(&[
        "sphere",
        "--model",
        "ue4",
        "--light-theta",
        "30",
        "--size",
        "64",
        "--out",
        e.to_str().unwrap(),
        "--png",
        p.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let (w, h, v) = vkbrdf::io::exr::read_rgb(&e).unwrap();
    assert_eq!((w, h), (64, 64));
    // Corners are off the sphere (black); the centre is lit.
    assert_eq!(&v[0..3], &[0.0, 0.0, 0.0]);
    let c = (32 * 64 + 32) * 3;
    assert!(v[c] > 0.0 && v[c].is_finite());
    assert!(p.exists());
}

#[test]
fn streaming_gives_the_same_file_as_one_piece() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.npy"), dir.path().join("b.npy"));
    let grid = [
        "--model",
        "frostbite",
        "--theta-i",
        "0:90:17",
        "--theta-o",
        "0:90:13",
        "--phi",
        "0:360:29",
        "--roughness",
        "0.05:1:5",
    ];
    let mut one = vec!["eval", "--out", a.to_str().unwrap()];
    one.extend(grid);
    assert!(vkbrdf(&one).status.success());
    let mut st = vec!["eval", "--stream", "--out", b.to_str().unwrap()];
    st.extend(grid);
    // A tiny chunk budget forces many chunks, split over roughness and directions.
    let r = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(&st)
        .env("VKBRDF_CHUNK_BYTES", "12000")
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("b.json")).unwrap()).unwrap();
    assert!(side["extra"]["chunks"].as_u64().unwrap() > 5, "{side}");
    assert_eq!(side["extra"]["streamed"], true);
    let r = vkbrdf(&[
        "eval",
        "--stream",
        "--backend",
        "cpu",
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(!r.status.success() && stderr(&r).contains("--stream evaluates on the GPU"));
}

/// A grid small enough for `bench` in a test.
const SMALL_GRID: &[&str] = &[
    "--theta-i",
    "0:90:6",
    "--theta-o",
    "0:90:6",
    "--phi",
    "0:360:8",
    "--roughness",
    "0.2,0.7",
];

#[test]
fn bench_writes_its_json_and_plot() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (j, png) = (dir.path().join("b.json"), dir.path().join("b.png"));
    let mut args = vec!["bench", "--model", "ue4", "--model", "diffuse=lambert"];
    args.extend_from_slice(SMALL_GRID);
    args.extend(["--runs", "2", "--json", j.to_str().unwrap()]);
    args.extend(["--plot", png.to_str().unwrap()]);
    let r = vkbrdf(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(
        out.contains("e2e reuse/s") && out.contains("over the 2 runs"),
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    assert_eq!(v.as_array().map(Vec::len), Some(2));
    // A PNG of the plot's size (1000 × 560).
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h) = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!((w, h), (1000, 560));
}

#[test]
fn ab_compare_alternates_and_reports_ratios() {
    // benches/ab_compare.py with the same binary on both sides: the protocol's bookkeeping
    // (order, one figure per side and pair, ratios from those figures), not a speed claim.
    if !gpu() {
        return;
    }
    let Some(py) = ["python3", "/usr/bin/python3"]
        .into_iter()
        .find(|p| Command::new(p).arg("--version").output().is_ok())
    else {
        panic!("python3 is needed by benches/ab_compare.py (apt-get install python3)");
    };
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("ab.json");
    let bin = env!("CARGO_BIN_EXE_vkbrdf");
    let o = Command::new(py)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "benches/ab_compare.py",
            "--a",
            bin,
            "--b",
            bin,
            "--pairs",
            "2",
        ])
        .args(["--json", j.to_str().unwrap(), "--"])
        .args(["--model", "ue4", "--model", "diffuse=lambert"])
        .args(SMALL_GRID)
        .args(["--runs", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("pair 1/2 (A first)") && out.contains("pair 2/2 (B first)"),
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    for m in ["ue4", "diffuse=lambert"] {
        let r = &v["models"][m];
        let a = r["a_gpu_evals_per_s"].as_array().unwrap();
        let b = r["b_gpu_evals_per_s"].as_array().unwrap();
        let q = r["ratio_b_over_a"].as_array().unwrap();
        assert_eq!((a.len(), b.len(), q.len()), (2, 2, 2), "{m}");
        for i in 0..2 {
            let want = b[i].as_f64().unwrap() / a[i].as_f64().unwrap();
            assert!(
                (q[i].as_f64().unwrap() - want).abs() < 1e-12 * want,
                "{m} pair {i}"
            );
        }
        // The in-place end to end is compared the same way, from its own figures.
        let (ia, ib) = (
            r["a_in_place_evals_per_s"].as_array().unwrap(),
            r["b_in_place_evals_per_s"].as_array().unwrap(),
        );
        let iq = r["in_place_ratio_b_over_a"].as_array().unwrap();
        for i in 0..2 {
            let want = ib[i].as_f64().unwrap() / ia[i].as_f64().unwrap();
            assert!(
                (iq[i].as_f64().unwrap() - want).abs() < 1e-12 * want,
                "{m} in place, pair {i}"
            );
        }
        assert_eq!(r["pairs"], 2);
        assert!(r["b_faster"].as_u64().unwrap() <= 2);
    }
    // A side that cannot start is one line and a non-zero exit, found before anything is fetched
    // or run (the default B is the Mesa runtime).
    let o = Command::new(py)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "benches/ab_compare.py",
            "--a",
            "/nonexistent/vkbrdf",
            "--b",
            bin,
        ])
        .args(["--pairs", "1"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
}

#[cfg(unix)]
#[test]
fn outputs_keep_links_stream_into_pipes_and_refuse_sockets() {
    // Results are renamed into place; over a device, pipe, socket or link that would replace the
    // node itself (`/dev/null`, `/dev/stdout`).
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let grid = [
        "--theta-i",
        "0:90:3",
        "--theta-o",
        "0:90:3",
        "--phi",
        "0:360:4",
    ];
    let eval_to = |out: &str, extra: &[&str]| {
        let mut a = vec!["eval"];
        a.extend(grid);
        a.extend(extra);
        a.extend(["--out", out]);
        vkbrdf(&a)
    };
    // A socket (standing in for every node that is neither a file nor a stream) is refused
    // before any work, and left as it is.
    let node = dir.path().join("node");
    let _listener = std::os::unix::net::UnixListener::bind(&node).unwrap();
    let n = node.to_str().unwrap();
    for r in [
        eval_to(n, &[]),
        eval_to(n, &["--stream"]),
        vkbrdf(&["bench", "--model", "ue4", "--json", n]),
    ] {
        let e = stderr(&r);
        assert!(
            !r.status.success() && e.contains("neither a regular file"),
            "{e}"
        );
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        let kind = std::fs::symlink_metadata(&node).unwrap().file_type();
        assert!(kind.is_socket(), "the socket was replaced");
    }
    // A link to a file: the file is replaced, the link kept; a dangling link is refused.
    let real = dir.path().join("real.npy");
    std::fs::write(&real, b"old").unwrap();
    let link = dir.path().join("link.npy");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let r = eval_to(link.to_str().unwrap(), &[]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(&std::fs::read(&real).unwrap()[..6], b"\x93NUMPY");
    let dangling = dir.path().join("dangling.npy");
    std::os::unix::fs::symlink(dir.path().join("nothing"), &dangling).unwrap();
    let r = eval_to(dangling.to_str().unwrap(), &[]);
    assert!(stderr(&r).contains("link to nothing"), "{}", stderr(&r));
    // A pipe gets the .npy written straight into it, and no sidecar is put beside it.
    let fifo = dir.path().join("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let f2 = fifo.clone();
        let reader = std::thread::spawn(move || std::fs::read(f2).unwrap());
        let r = eval_to(fifo.to_str().unwrap(), &["--stream"]);
        assert!(r.status.success(), "{}", stderr(&r));
        let got = reader.join().unwrap();
        // The same bytes as the file written through the link above.
        assert_eq!(got, std::fs::read(&real).unwrap());
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
        assert!(!dir.path().join("fifo.json").exists());
    } else {
        eprintln!("mkfifo not available: skipped the pipe case");
    }
}

#[test]
fn alpha_x_and_alpha_y_give_one_roughness_row_and_refuse_a_list() {
    if !gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.npy");
    let o = out.to_str().unwrap();
    let base = [
        "eval",
        "--model",
        "d=ggx,g=smith-correlated,f=schlick",
        "--set",
        "alpha_x=0.1",
        "--set",
        "alpha_y=0.4",
        "--theta-i",
        "0:90:4",
        "--theta-o",
        "0:90:4",
        "--phi",
        "0:360:4",
        "--out",
        o,
    ];
    let r = vkbrdf(&base);
    assert!(r.status.success(), "{}", stderr(&r));
    // One row, the rank kept: [roughness, θi, θo, φ, rgb].
    assert_eq!(read_npy(&out).0, vec![1, 4, 4, 4, 3]);
    std::fs::remove_file(&out).unwrap();
    let r = vkbrdf(&[&base[..], &["--roughness", "0.2,0.5"]].concat());
    assert!(!r.status.success());
    let e = stderr(&r);
    assert!(
        e.contains("2 identical slices") && e.lines().count() == 1,
        "{e}"
    );
    assert!(!out.exists());
    // One value is taken as given; a rough diffuse lobe keeps the whole axis.
    let r = vkbrdf(&[&base[..], &["--roughness", "0.3"]].concat());
    assert!(r.status.success(), "{}", stderr(&r));
    let mut burley = base.to_vec();
    burley[2] = "diffuse=burley,d=ggx,g=smith-correlated,f=schlick";
    let r = vkbrdf(&[&burley[..], &["--roughness", "0.2,0.5"]].concat());
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(read_npy(&out).0, vec![2, 4, 4, 4, 3]);
}
