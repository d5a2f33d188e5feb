//! MERL interop: analytic → MERL → lookup round trip, an independent reader (numpy), and malformed
//! files rejected with a clear error.

mod common;

use std::process::Command;

use glam::DVec3;
use vkbrdf::io::merl::{Merl, N, half_diff, sample_records};

use common::vkbrdf;

#[test]
fn round_trip_at_the_samples_and_between_them() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("m.binary");
    let r = vkbrdf(&[
        "export-merl",
        "--model",
        "frostbite",
        "--roughness",
        "0.6",
        "--backend",
        "cpu-f64",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(std::fs::metadata(&f).unwrap().len(), 12 + 3 * N as u64 * 8);
    let m = Merl::read(&f).unwrap();
    // At the sample directions the lookup returns the model's value (f32 → f64 → /scale → ×scale).
    let model = vkbrdf::Material::new(&vkbrdf::Model::preset("frostbite").unwrap()).unwrap();
    let recs = sample_records();
    let rt = vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[0.6], false));
    let p64: Vec<f64> = recs
        .iter()
        .flat_map(|r| r.map(|x| f64::from(x as f32)))
        .collect();
    let v: Vec<f64> = vkbrdf::engine::eval_cpu_at(
        &model,
        &p64,
        vkbrdf::engine::Layout::Points(recs.len()),
        &rt,
    );
    for p in (0..N).step_by(997) {
        for c in 0..3 {
            let want = f64::from(v[p * 3 + c] as f32);
            let got = m.values[c * N + p];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-30),
                "sample {p} c{c}: {got} vs {want}"
            );
        }
    }
    // Between samples the nearest-bin lookup is off by at most the variation across one bin: for a
    // rough lobe (r = 0.6) the median relative error at random directions stays below 3%.
    let mut errs = Vec::new();
    let mut s = 12345u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..2000 {
        let (ti, to, ph) = (rnd() * 1.4, rnd() * 1.4, rnd() * std::f64::consts::TAU);
        let wi = DVec3::new(ti.sin(), 0.0, ti.cos());
        let wo = DVec3::new(to.sin() * ph.cos(), to.sin() * ph.sin(), to.cos());
        let rec = vkbrdf::views::record(wi, wo);
        let f: Vec<f64> =
            vkbrdf::engine::eval_cpu_at(&model, &rec, vkbrdf::engine::Layout::Points(1), &rt);
        let l = m.lookup(wi, wo);
        if f[1] > 0.0 {
            errs.push((l[1] - f[1]).abs() / f[1]);
        }
    }
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    assert!(median < 0.03, "median nearest-bin error {median}");
    // And the coordinates invert: half_diff(rusinkiewicz(x)) = x.
    let (wi, wo) = vkbrdf::views::rusinkiewicz(0.3, 1.1, 2.0);
    let (a, b, c) = half_diff(wi, wo);
    assert!((a - 0.3).abs() + (b - 1.1).abs() + (c - 2.0).abs() < 1e-12);
}

/// A reader written from the format description alone, in numpy, as BRDF Explorer's is in C++.
const NUMPY_READER: &str = r#"
import sys, numpy as np
f = open(sys.argv[1], 'rb')
dims = np.fromfile(f, dtype='<i4', count=3)
assert list(dims) == [90, 90, 180], dims
d = np.fromfile(f, dtype='<f8')
assert d.size == 3 * 90 * 90 * 180
scale = [1.0 / 1500, 1.15 / 1500, 1.66 / 1500]
def lookup(th, td, pd):
    ih = 0 if th <= 0 else min(int(np.sqrt(th / (np.pi / 2) * 90 * 90)), 89)
    idd = min(int(td / (np.pi / 2) * 90), 89)
    ip = min(int((pd + np.pi if pd < 0 else pd) / np.pi * 180), 179)
    i = ip + idd * 180 + ih * 180 * 90
    return [d[i + c * 90 * 90 * 180] * scale[c] for c in range(3)]
for line in sys.stdin:
    th, td, pd = map(float, line.split())
    print(' '.join('%.17g' % v for v in lookup(th, td, pd)))
"#;

#[test]
fn an_independent_numpy_reader_agrees() {
    if common::evaluator().is_none() {
        return;
    }
    let py = ["python3", "/usr/bin/python3"].into_iter().find(|p| {
        Command::new(p)
            .args(["-c", "import numpy"])
            .output()
            .is_ok_and(|o| o.status.success())
    });
    let Some(py) = py else {
        eprintln!(
            "numpy not available (apt-get install python3-numpy): skipped the independent reader"
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("u.binary");
    assert!(
        vkbrdf(&[
            "export-merl",
            "--model",
            "ue4",
            "--roughness",
            "0.3",
            "--out",
            f.to_str().unwrap()
        ])
        .status
        .success()
    );
    let m = Merl::read(&f).unwrap();
    let coords = [
        (0.01, 0.2, 1.0),
        (0.3, 0.7, 2.5),
        (0.9, 1.2, 0.1),
        (1.5, 0.05, 3.0),
        (0.2, 1.5, 1.6),
    ];
    let input: String = coords
        .iter()
        .map(|c| format!("{} {} {}\n", c.0, c.1, c.2))
        .collect();
    let mut child = Command::new(py)
        .args(["-c", NUMPY_READER, f.to_str().unwrap()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for (line, c) in text.lines().zip(coords) {
        let theirs: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let (wi, wo) = vkbrdf::views::rusinkiewicz(c.0, c.1, c.2);
        let ours = m.lookup(wi, wo);
        for k in 0..3 {
            assert!(
                (theirs[k] - ours[k]).abs() <= 1e-12 * ours[k].abs().max(1e-30),
                "{c:?}: {theirs:?} vs {ours:?}"
            );
        }
    }
}

#[test]
fn malformed_files_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let good = |vals: usize| -> Vec<u8> {
        let mut b = Vec::new();
        for d in [90i32, 90, 180] {
            b.extend_from_slice(&d.to_le_bytes());
        }
        b.resize(12 + vals * 8, 0);
        b
    };
    let mut wrong_dims = good(3 * N);
    wrong_dims[0..4].copy_from_slice(&91i32.to_le_bytes());
    let truncated = good(3 * N - 1);
    let mut nan = good(3 * N);
    nan[12 + 8 * 5..12 + 8 * 6].copy_from_slice(&f64::NAN.to_le_bytes());
    for (name, bytes, want) in [
        ("dims", wrong_dims, "dimensions"),
        ("short", truncated, "truncated"),
        ("nan", nan, "NaN"),
        ("tiny", vec![1, 2, 3], "shorter than its header"),
    ] {
        let p = dir.path().join(format!("{name}.binary"));
        std::fs::write(&p, &bytes).unwrap();
        let e = Merl::read(&p).unwrap_err().to_string();
        assert!(e.contains(want), "{name}: {e}");
        let r = vkbrdf(&["compare", "--merl", p.to_str().unwrap(), "--model", "ue4"]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            !r.status.success() && err.contains(want) && err.trim_end().lines().count() == 1,
            "{name}: {err}"
        );
    }
}
