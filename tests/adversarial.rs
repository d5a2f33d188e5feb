//! Bad input as a hostile user gives it, one test per rule of docs/faults.md: nothing read from disk
//! is trusted, every allocation a user controls is bounded first, outputs never overwrite an input
//! or each other, a result of several files is one result, documented parameters give numbers,
//! and the standard streams carry what they should.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

fn vkbrdf_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(args)
        .current_dir(dir)
        .env("VKBRDF_NO_CACHE", "1")
        .output()
        .unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A refusal: non-zero, one line naming `what`, and nothing computed first (no progress, no
/// output on stdout).
fn refused(o: &Output, what: &str, _started: Instant) {
    let e = err(o);
    assert!(!o.status.success(), "expected a refusal: {e}");
    assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
    assert!(e.contains(what), "`{what}` in: {e}");
    assert!(
        o.stdout.is_empty(),
        "refused after work: {}",
        String::from_utf8_lossy(&o.stdout)
    );
}

const SMALL: [&str; 8] = [
    "--theta-i",
    "0:90:4",
    "--theta-o",
    "0:90:4",
    "--phi",
    "0:360:8",
    "--roughness",
    "0.3,0.7",
];

fn eval_small(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["eval", "--out", out];
    args.extend(SMALL);
    args.extend(extra);
    vkbrdf_in(dir, &args)
}

// 1. Nothing read from disk is trusted.

#[test]
fn a_cache_file_with_any_changed_or_missing_byte_is_ignored_and_replaced() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let run = |out: &str| {
        let mut args = vec!["eval", "--out", out];
        args.extend(SMALL);
        Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .args(&args)
            .current_dir(dir.path())
            .env("VKBRDF_CACHE_DIR", &cache)
            .output()
            .unwrap()
    };
    assert!(run("a.npy").status.success());
    let reference = std::fs::read(dir.path().join("a.npy")).unwrap();
    let spirv: Vec<PathBuf> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("spirv-")
        })
        .collect();
    assert!(!spirv.is_empty());
    let original: Vec<Vec<u8>> = spirv.iter().map(|p| std::fs::read(p).unwrap()).collect();
    // A flipped bit deep in the body (the header intact), a body cut at a word boundary, a
    // constant changed in place: each is refused with a warning, and the values do not change.
    type Damage = fn(&mut Vec<u8>);
    let damages: [(&str, Damage); 3] = [
        ("bit flip", |b| {
            let i = b.len() - 41;
            b[i] ^= 0x04
        }),
        ("truncated", |b| {
            let n = b.len() - 64;
            b.truncate(n)
        }),
        ("constant edited", |b| {
            let i = (b.len() / 2) & !3;
            b[i..i + 4].copy_from_slice(&1.0f32.to_le_bytes())
        }),
    ];
    for (what, damage) in damages {
        for (p, bytes) in spirv.iter().zip(&original) {
            let mut b = bytes.clone();
            damage(&mut b);
            std::fs::write(p, &b).unwrap();
        }
        let r = run("b.npy");
        assert!(r.status.success(), "{what}: {}", err(&r));
        assert!(
            err(&r).contains("ignoring corrupt SPIR-V cache file"),
            "{what}: {}",
            err(&r)
        );
        assert_eq!(
            std::fs::read(dir.path().join("b.npy")).unwrap(),
            reference,
            "{what}"
        );
        // Replaced by a whole file: the next run is quiet.
        let r = run("c.npy");
        assert!(
            r.status.success() && r.stderr.is_empty(),
            "{what}: {}",
            err(&r)
        );
    }
}

#[test]
fn merl_files_are_judged_before_they_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let t = Instant::now();
    let o = vkbrdf_in(dir.path(), &["compare", "--merl", "/dev/zero"]);
    refused(&o, "not a MERL file", t);
    // A 1 GB (sparse) file is refused by its size, not read through.
    let big = dir.path().join("big.binary");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    let t = Instant::now();
    let o = vkbrdf_in(dir.path(), &["compare", "--merl", "big.binary"]);
    // Judged by its size (the message names it), not read through.
    refused(&o, "expected 34992012", t);
}

#[test]
fn a_merl_file_that_measures_nothing_is_no_match() {
    if common::evaluator().is_none() {
        return;
    }
    use vkbrdf::io::merl::{Merl, N};
    let dir = tempfile::tempdir().unwrap();
    Merl {
        values: vec![-1.0; 3 * N],
    }
    .write(&dir.path().join("none.binary"))
    .unwrap();
    let t = Instant::now();
    let o = vkbrdf_in(dir.path(), &["compare", "--merl", "none.binary"]);
    refused(&o, "no measured sample", t);
}

proptest! {
    #![proptest_config(common::proptest_config(2000))]

    /// The cache decoder and the MERL parser take any bytes without panicking, and accept none of
    /// these (a valid file needs a matching key and hash, or exact dimensions and length).
    #[test]
    fn readers_never_panic_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..4096), key in any::<u64>()) {
        prop_assert!(vkbrdf::shader::cache::decode(&bytes, key).is_none());
        prop_assert!(vkbrdf::io::merl::Merl::from_bytes(&bytes).is_err());
    }

    /// A real header with an arbitrary tail of any length is refused unless the length is exact.
    #[test]
    fn merl_with_a_valid_header_needs_the_exact_length(tail in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let mut b = Vec::new();
        for d in [90i32, 90, 180] {
            b.extend_from_slice(&d.to_le_bytes());
        }
        b.extend_from_slice(&tail);
        prop_assert!(vkbrdf::io::merl::Merl::from_bytes(&b).is_err());
    }
}

// 2. Every allocation a user controls is bounded before it is made.

#[test]
fn sizes_are_bounded_before_anything_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = Instant::now();
    refused(
        &vkbrdf_in(
            d,
            &[
                "slice",
                "--rusinkiewicz",
                "--size",
                "100000",
                "--out",
                "s.exr",
            ],
        ),
        "--size 100000",
        t,
    );
    let t = Instant::now();
    refused(
        &vkbrdf_in(
            d,
            &["eval", "--roughness", "0:1:1000000000000", "--out", "v.npy"],
        ),
        "COUNT 1000000000000",
        t,
    );
    let t = Instant::now();
    refused(
        &vkbrdf_in(
            d,
            &[
                "slice",
                "--theta-i",
                "45",
                "--roughness",
                "0.5",
                "--theta-o",
                "0:90:5000",
                "--phi",
                "0:360:5000",
                "--out",
                "s.exr",
            ],
        ),
        "pixels a slice may have",
        t,
    );
    let t = Instant::now();
    refused(
        &vkbrdf_in(d, &["sphere", "--size", "100000", "--out", "s.exr"]),
        "--size must be in",
        t,
    );
    assert!(
        std::fs::read_dir(d).unwrap().next().is_none(),
        "nothing written"
    );
}

// 3. Outputs never overwrite an input or each other.

#[test]
fn outputs_never_overwrite_an_input_or_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("in.binary"), b"measured").unwrap();
    std::fs::write(d.join("a.exr"), b"old").unwrap();
    std::os::unix::fs::symlink(d.join("a.exr"), d.join("link.png")).unwrap();
    let cases: [&[&str]; 6] = [
        &["compare", "--merl", "in.binary", "--exr", "in.binary"],
        &["compare", "--merl", "in.binary", "--json", "./in.binary"],
        &["eval", "--out", "v.json"],
        &["slice", "--out", "s.exr", "--png", "s.exr"],
        &["slice", "--out", "a.exr", "--png", "link.png"],
        &["check", "--json", "r.json", "--plot", "r.json"],
    ];
    for args in cases {
        let t = Instant::now();
        refused(&vkbrdf_in(d, args), "is also the", t);
    }
    assert_eq!(std::fs::read(d.join("in.binary")).unwrap(), b"measured");
    assert_eq!(std::fs::read(d.join("a.exr")).unwrap(), b"old");
    // A scene material named `report`: its sidecar would be the scene's report.
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[grid]\ntheta_i = \"0:90:3\"\ntheta_o = \"0:90:3\"\nphi = \"0:360:4\"\nroughness = \"0.5\"\n\
         [outputs]\nnpy = true\nreport = true\n[[material]]\nname = \"report\"\nmodel = \"ue4\"\n",
    )
    .unwrap();
    let t = Instant::now();
    refused(
        &vkbrdf_in(d, &["run", "s.toml", "--out", "out"]),
        "is also the output",
        t,
    );
}

// 4. A result that is several files is one result.

#[test]
fn a_npy_and_its_sidecar_are_written_together() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(eval_small(d, "v.npy", &[]).status.success());
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("v.json")).unwrap()).unwrap();
    let len = std::fs::metadata(d.join("v.npy")).unwrap().len();
    assert_eq!(side["npy_bytes"], len);
    // A name whose sidecar name is one byte too long is refused before anything is replaced.
    let long = format!("{}.npy", "x".repeat(251));
    std::fs::write(d.join(&long), b"old result").unwrap();
    let t = Instant::now();
    refused(&eval_small(d, &long, &[]), "over the 255", t);
    assert_eq!(std::fs::read(d.join(&long)).unwrap(), b"old result");
}

#[test]
fn concurrent_runs_into_one_name_never_mix_their_files() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let spawn = |phi: &str| {
        Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .args([
                "eval",
                "--out",
                "v.npy",
                "--theta-i",
                "0:90:8",
                "--theta-o",
                "0:90:8",
            ])
            .args(["--phi", phi, "--roughness", "0.3"])
            .current_dir(d)
            .env("VKBRDF_NO_CACHE", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    for _ in 0..12 {
        let (mut a, mut b) = (spawn("0:360:24"), spawn("0:360:40"));
        assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
        let side: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("v.json")).unwrap()).unwrap();
        let len = std::fs::metadata(d.join("v.npy")).unwrap().len();
        assert_eq!(
            side["npy_bytes"], len,
            "the sidecar describes the .npy beside it"
        );
        let phi = side["shape"][3].as_u64().unwrap();
        assert_eq!(
            len,
            128 + 8 * 8 * phi * 3 * 4,
            "shape {} vs {len} bytes",
            side["shape"]
        );
    }
}

#[test]
fn partial_files_of_killed_runs_are_removed_by_the_next_run() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let old = std::time::SystemTime::now() - Duration::from_secs(3600);
    // An orphan (its writer gone: nothing holds its lock) and a live writer's file (locked).
    let orphan = d.join(".vkbrdf-partial-orphan");
    std::fs::write(&orphan, vec![0u8; 4096]).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&orphan)
        .unwrap()
        .set_modified(old)
        .unwrap();
    let live = d.join(".vkbrdf-partial-live");
    let held = std::fs::File::create(&live).unwrap();
    held.set_modified(old).unwrap();
    held.lock().unwrap();
    assert!(eval_small(d, "v.npy", &[]).status.success());
    assert!(!orphan.exists(), "an orphaned partial file is removed");
    assert!(live.exists(), "a live writer's partial file is kept");
    drop(held);
}

// 5. Parameters inside their documented ranges give numbers, not NaN.

#[test]
fn documented_parameter_ranges_give_numbers_and_choices_are_whole() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let normal = [
        "--theta-i",
        "0:0:1",
        "--theta-o",
        "0:0:1",
        "--phi",
        "0:0:1",
        "--roughness",
        "0.5",
    ];
    for (model, set) in [
        ("d=ggx,f=dielectric", "ior=1e-6"),
        ("d=ggx,f=dielectric", "ior=1e-4"),
        ("d=ggx,f=dielectric", "ior=100"),
        ("d=ggx,f=conductor", "eta=1e-6"),
        ("d=ggx,f=conductor", "eta=100"),
    ] {
        for backend in ["gpu", "cpu-f64"] {
            let mut args = vec![
                "eval",
                "--out",
                "n.npy",
                "--model",
                model,
                "--backend",
                backend,
            ];
            args.extend(["--set", set]);
            if model.contains("conductor") {
                args.extend(["--set", "k=0"]);
            }
            args.extend(normal);
            let o = vkbrdf_in(d, &args);
            assert!(o.status.success(), "{model} {set} {backend}: {}", err(&o));
            let side: serde_json::Value =
                serde_json::from_slice(&std::fs::read(d.join("n.json")).unwrap()).unwrap();
            assert_eq!(
                side["extra"]["non_finite_values"], 0,
                "{model} {set} {backend}"
            );
        }
    }
    for set in ["blinn_norm=0.7", "oren_nayar_l2=0.3", "ior=1e-7"] {
        let t = Instant::now();
        refused(
            &vkbrdf_in(d, &["eval", "--out", "x.npy", "--set", set]),
            "parameter",
            t,
        );
    }
    let t = Instant::now();
    refused(
        &vkbrdf_in(
            d,
            &[
                "slice",
                "--rusinkiewicz",
                "--phi-d",
                "nan",
                "--out",
                "s.exr",
            ],
        ),
        "--phi-d",
        t,
    );
}

// 6. Standard streams.

#[test]
fn standard_streams_carry_what_they_should() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A reader that is gone (`| head -1` after its line): quiet, no panic. The pipe's read end is
    // closed before the run starts, so its first write meets the closed pipe whatever the timing.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .arg("models")
        .stdout(writer)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", err(&o));
    assert!(o.stderr.is_empty(), "{}", err(&o));
    // A full disk under stdout: one line, exit 1.
    let full = std::fs::File::options()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .arg("models")
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("cannot write to stdout") && err(&o).trim().lines().count() == 1);
    // An empty cache variable is unset: nothing lands in the working folder.
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["eval", "--out", "v.npy"])
        .args(SMALL)
        .current_dir(d)
        .env("VKBRDF_CACHE_DIR", "")
        .env("XDG_CACHE_HOME", d.join("xdg"))
        .output()
        .unwrap();
    if common::evaluator().is_some() {
        assert!(o.status.success(), "{}", err(&o));
        let mut names: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["v.json", "v.npy", "xdg"]);
        // When stdout is the data, the summary goes to stderr: the stream is the .npy alone.
        let piped = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .args(["eval", "--out", "/dev/stdout"])
            .args(SMALL)
            .env("VKBRDF_NO_CACHE", "1")
            .output()
            .unwrap();
        assert!(piped.status.success(), "{}", err(&piped));
        assert_eq!(piped.stdout, std::fs::read(d.join("v.npy")).unwrap());
        assert!(err(&piped).contains("points by gpu"));
    }
}
