//! Measured materials as models: the RGL-EPFL reader judged on every field, the reconstruction on
//! the device against its CPU twin (the seven shared RGL-EPFL files and synthetic ones), MERL
//! files exported from a model read back as that model, and the commands that take them.

// Channel loops index several arrays at once.
#![allow(clippy::needless_range_loop)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use vkbrdf::Model;
use vkbrdf::measured::tensor::TensorFile;
use vkbrdf::model::measured::Tabulated;

/// The shared RGL-EPFL files (`../shared/data/rgl/`, or `VKBRDF_RGL_DIR`); a missing folder
/// fails, naming where they are read from.
fn rgl_files() -> Vec<PathBuf> {
    let dir = std::env::var("VKBRDF_RGL_DIR").map_or_else(
        |_| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/rgl"),
        PathBuf::from,
    );
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| {
            panic!(
                "the RGL-EPFL measurements are read from {} (VKBRDF_RGL_DIR sets another folder): {e}",
                dir.display()
            )
        })
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "bsdf"))
        .collect();
    v.sort();
    assert_eq!(v.len(), 7, "seven RGL files in {}", dir.display());
    v
}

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

/// A tensor file from (name, dtype code, shape, bytes) fields.
fn tensor_bytes(fields: &[(&str, u8, Vec<u64>, Vec<u8>)]) -> Vec<u8> {
    let mut head = b"tensor_file\0".to_vec();
    head.extend([1, 0]);
    head.extend((fields.len() as u32).to_le_bytes());
    let header_len: usize = head.len()
        + fields
            .iter()
            .map(|(n, _, s, _)| 2 + n.len() + 2 + 1 + 8 + 8 * s.len())
            .sum::<usize>();
    let mut data: Vec<u8> = Vec::new();
    for (name, dtype, shape, bytes) in fields {
        head.extend((name.len() as u16).to_le_bytes());
        head.extend(name.as_bytes());
        head.extend((shape.len() as u16).to_le_bytes());
        head.push(*dtype);
        head.extend(((header_len + data.len()) as u64).to_le_bytes());
        for e in shape {
            head.extend(e.to_le_bytes());
        }
        data.extend(bytes);
    }
    head.extend(data);
    head
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A tensor file's fields as written: name, dtype code, shape, bytes.
type Fields = Vec<(&'static str, u8, Vec<u64>, Vec<u8>)>;

/// An edit of a synthetic file's fields.
type Tweak = Box<dyn FnOnce(&mut Fields)>;

/// A small synthetic isotropic RGL file: 3 θi nodes, 6 × 5 VNDF, 4 × 4 RGB, with smooth
/// positive tables (`tweak` edits the fields before they are written).
fn synthetic(tweak: impl FnOnce(&mut Fields)) -> Vec<u8> {
    let n = 3usize;
    let theta = [0.0f32, 0.7, std::f32::consts::FRAC_PI_2];
    let (vw, vh) = (6usize, 5usize);
    let vndf: Vec<f32> = (0..n * vw * vh)
        .map(|i| 1.0 + 0.5 * ((i as f32) * 0.37).sin())
        .collect();
    let r = 4usize;
    let rgb: Vec<f32> = (0..n * 3 * r * r)
        .map(|i| 0.2 + 0.15 * ((i as f32) * 0.53).cos())
        .collect();
    let lum: Vec<f32> = (0..n * r * r).map(|i| 0.5 + 0.01 * i as f32).collect();
    let ndf: Vec<f32> = (0..2 * 8).map(|i| 1.0 + 0.1 * i as f32).collect();
    let sigma: Vec<f32> = (0..2 * 8).map(|i| 0.8 + 0.02 * i as f32).collect();
    let mut f = vec![
        (
            "version",
            5u8,
            vec![2u64],
            [1u32, 0].iter().flat_map(|x| x.to_le_bytes()).collect(),
        ),
        ("description", 1, vec![9], b"synthetic".to_vec()),
        ("phi_i", 10, vec![1], f32s(&[0.0])),
        ("theta_i", 10, vec![n as u64], f32s(&theta)),
        ("sigma", 10, vec![2, 8], f32s(&sigma)),
        ("ndf", 10, vec![2, 8], f32s(&ndf)),
        (
            "vndf",
            10,
            vec![1, n as u64, vh as u64, vw as u64],
            f32s(&vndf),
        ),
        (
            "luminance",
            10,
            vec![1, n as u64, r as u64, r as u64],
            f32s(&lum),
        ),
        (
            "rgb",
            10,
            vec![1, n as u64, 3, r as u64, r as u64],
            f32s(&rgb),
        ),
        ("jacobian", 1, vec![1], vec![1]),
        ("valid", 1, vec![(r * r) as u64], vec![1; r * r]),
    ];
    tweak(&mut f);
    tensor_bytes(&f)
}

fn rgl_of(bytes: &[u8]) -> Result<vkbrdf::measured::rgl::Rgl, String> {
    vkbrdf::measured::rgl::Rgl::from_tensor(&TensorFile::parse(bytes)?)
}

#[test]
fn the_tensor_reader_judges_every_field_before_it_reads_it() {
    assert!(rgl_of(&synthetic(|_| ())).is_ok());
    let bytes = synthetic(|_| ());
    // Truncated anywhere: a clear error, never a panic.
    for cut in [0, 5, 12, 14, 18, 40, bytes.len() / 2, bytes.len() - 1] {
        let e = rgl_of(&bytes[..cut]).unwrap_err();
        assert!(!e.is_empty() && !e.contains('\n'), "{cut}: {e}");
    }
    let cases: Vec<(&str, Tweak)> = vec![
        (
            "field `rgb` is Float64",
            Box::new(|f: &mut Fields| {
                f[8].1 = 11;
                let n = f[8].3.len();
                f[8].3.extend(vec![0; n]);
            }),
        ),
        (
            "field `vndf` is [1, 2,",
            Box::new(|f: &mut Fields| {
                f[6].2[1] = 2;
                f[6].3.truncate(2 * 30 * 4);
            }),
        ),
        (
            "field `rgb` is [1, 3, 4,",
            Box::new(|f: &mut Fields| {
                f[8].2[2] = 4;
                // 3 θi × 4 channels × 16 cells as f32, from 3 × 3 × 16.
                f[8].3.extend(vec![0; 3 * 16 * 4]);
            }),
        ),
        (
            "has NaN",
            Box::new(|f: &mut Fields| {
                f[8].3[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
            }),
        ),
        (
            "phi_i has 4 values",
            Box::new(|f: &mut Fields| {
                f[2].2[0] = 4;
                f[2].3 = f32s(&[0.0, 1.0, 2.0, 3.0]);
            }),
        ),
        (
            "theta_i",
            Box::new(|f: &mut Fields| {
                f[3].3 = f32s(&[0.0, 0.7, 0.5]);
            }),
        ),
        (
            "no `jacobian` field",
            Box::new(|f: &mut Fields| {
                f.remove(9);
            }),
        ),
        (
            "no positive mass",
            Box::new(|f: &mut Fields| {
                for b in f[6].3.iter_mut() {
                    *b = 0;
                }
            }),
        ),
    ];
    for (want, tweak) in cases {
        let e = match TensorFile::parse(&synthetic(tweak)) {
            Ok(tf) => vkbrdf::measured::rgl::Rgl::from_tensor(&tf).unwrap_err(),
            Err(e) => e,
        };
        assert!(e.contains(want), "want `{want}`: {e}");
    }
    // A header that promises more than the file holds.
    let mut b = b"tensor_file\0".to_vec();
    b.extend([1, 0]);
    b.extend(u32::MAX.to_le_bytes());
    assert!(TensorFile::parse(&b).unwrap_err().contains("cannot fit"));
    let mut huge = synthetic(|_| ());
    // The first field's offset moved past the end.
    let at = 12 + 2 + 4 + 2 + "version".len() + 2 + 1;
    huge[at..at + 8].copy_from_slice(&(u64::MAX - 3).to_le_bytes());
    assert!(TensorFile::parse(&huge).unwrap_err().contains("runs past"));
}

#[test]
fn a_bad_rgl_file_is_one_line_and_a_non_zero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.bsdf");
    let b = synthetic(|_| ());
    std::fs::write(&p, &b[..b.len() / 2]).unwrap();
    let out = dir.path().join("o.npy");
    let o = vkbrdf(&[
        "eval",
        "--model",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("not a valid tensor file"), "{e}");
    assert!(!out.exists());
}

/// GPU values of `m` over a grid against the twin at the kernel's inputs.
fn parity(m: &Model, grid: &vkbrdf::Grid) -> vkbrdf::analysis::parity::ParityReport {
    let ev = common::evaluator().unwrap();
    let mat = ev.prepare(m).unwrap();
    vkbrdf::analysis::parity::run(ev, &mat, grid).unwrap()
}

fn small_grid() -> vkbrdf::Grid {
    vkbrdf::Grid::parse("0:90:19", "0:90:19", "0:360:37", "1")
        .unwrap()
        .with_sweep(&[0.0])
        .unwrap()
}

#[test]
fn every_shared_rgl_file_reads_and_the_device_agrees_with_its_twin() {
    if common::evaluator().is_none() {
        return;
    }
    for f in rgl_files() {
        let spec = f.to_str().unwrap();
        let m = vkbrdf::measured::load(spec, &[]).unwrap();
        let t = &m.measured.as_ref().unwrap().table;
        assert_eq!(t.format(), "rgl");
        let d = t.describe();
        assert!(
            d.iter().any(|(k, v)| k == "description" && !v.is_empty()),
            "{d:?}"
        );
        let rep = parity(&m, &small_grid());
        assert!(
            rep.pass && rep.rounded_input_rel_err <= 1e-5,
            "{spec}: {} at rounded inputs, {} end to end",
            rep.rounded_input_rel_err,
            rep.max_rel_err
        );
        assert_eq!(rep.gpu_nan + rep.gpu_inf + rep.gpu_negative, 0);
        // Values below the horizon are 0, and the mirror direction is finite and positive.
        let ev = common::evaluator().unwrap();
        let mat = ev.prepare(&m).unwrap();
        let v = [
            0.5f32.sin(),
            0.0,
            0.5f32.cos(),
            -(0.5f32.sin()),
            0.0,
            0.5f32.cos(),
            0.6,
            0.0,
            0.8,
            0.6,
            0.0,
            -0.8,
        ];
        let out = ev.eval_vectors(&mat, &v, &[[0.0; 4]]).unwrap().values;
        assert!(
            out[..3].iter().all(|&x| x >= 0.0 && x.is_finite())
                && out[..3].iter().sum::<f32>() > 0.0,
            "{out:?}"
        );
        assert_eq!(&out[3..], &[0.0; 3]);
    }
}

#[test]
fn a_synthetic_rgl_file_reconstructs_on_the_device_as_its_twin() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("syn.bsdf");
    std::fs::write(&p, synthetic(|_| ())).unwrap();
    let m = vkbrdf::measured::load(p.to_str().unwrap(), &[]).unwrap();
    let rep = parity(&m, &small_grid());
    assert!(rep.pass, "{}", rep.rounded_input_rel_err);
    // Random pairs: the device and the twin at the same f32 vectors.
    let ev = common::evaluator().unwrap();
    let mat = ev.prepare(&m).unwrap();
    let mut rng = 0x1234_5678_9abc_def0u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut v = Vec::new();
    for _ in 0..2000 {
        for _ in 0..2 {
            let z: f64 = next();
            let p = 2.0 * std::f64::consts::PI * next();
            let r = (1.0 - z * z).sqrt();
            v.extend([(r * p.cos()) as f32, (r * p.sin()) as f32, z as f32]);
        }
    }
    let gpu = ev.eval_vectors(&mat, &v, &[[0.0; 4]]).unwrap().values;
    let twin: Vec<f64> = vkbrdf::engine::cpu::try_eval_cpu_vectors(&mat, &v, &[[0.0; 4]]).unwrap();
    let peak = twin.iter().cloned().fold(0.0, f64::max);
    for (k, (g, t)) in gpu.iter().zip(&twin).enumerate() {
        let rel = (f64::from(*g) - t).abs() / t.abs().max(1e-4 * peak);
        assert!(rel <= 1e-5, "pair {}: {g} vs {t}", k / 3);
    }
}

#[test]
fn without_the_jacobian_flag_the_table_is_the_value() {
    let a = rgl_of(&synthetic(|_| ())).unwrap();
    let b = rgl_of(&synthetic(|f| f[9].3 = vec![0])).unwrap();
    assert!(a.jacobian && !b.jacobian);
    let wi = [0.3f64.sin(), 0.0, 0.3f64.cos()];
    let wo = [-(0.5f64.sin()), 0.1, 0.5f64.cos()];
    let norm = |w: [f64; 3]| {
        let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        w.map(|c| c / l)
    };
    let (fa, fb) = (a.eval(wi, norm(wo)), b.eval(wi, norm(wo)));
    // The flag multiplies every channel by the same D/(4σ).
    let k = fa[0] / fb[0];
    assert!(k.is_finite() && k > 0.0 && (k - 1.0).abs() > 1e-3);
    for c in 1..3 {
        assert!((fa[c] / fb[c] - k).abs() < 1e-12 * k);
    }
}

/// Writes `model` as MERL into `dir` with the CLI; its path.
fn export(dir: &Path, model: &str) -> PathBuf {
    let p = dir.join("m.binary");
    let o = vkbrdf(&[
        "export-merl",
        "--model",
        model,
        "--roughness",
        "0.5",
        "--out",
        p.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    p
}

#[test]
fn a_merl_file_exported_from_a_model_reads_back_as_that_model() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";
    let p = export(dir.path(), spec);
    let ps = p.to_str().unwrap();
    let ev = common::evaluator().unwrap();
    let model = vkbrdf::io::brdf::load_model(spec, &[], None).unwrap();
    let analytic = ev.prepare(&model).unwrap();
    let rt = vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[0.5], false));
    for (lookup, tol) in [("nearest", 1e-3), ("trilinear", 1e-3)] {
        let m = vkbrdf::measured::load(ps, &[format!("lookup={lookup}")]).unwrap();
        let mat = ev.prepare(&m).unwrap();
        // Just inside each sampled bin (0.02 of a bin above its lower edge, where the exporter
        // samples it), over a spread of bins away from the horizon.
        let mut v = Vec::new();
        for i in (2..80).step_by(7) {
            for j in (1..80).step_by(9) {
                for k in (0..180).step_by(23) {
                    let th = ((i as f64 + 0.02) / 90.0).powi(2) * std::f64::consts::FRAC_PI_2;
                    let td = (j as f64 + 0.02) / 90.0 * std::f64::consts::FRAC_PI_2;
                    let pd = (k as f64 + 0.02) / 180.0 * std::f64::consts::PI;
                    let (wi, wo) = vkbrdf::views::rusinkiewicz(th, td, pd);
                    if wi.z > 0.05 && wo.z > 0.05 {
                        v.extend([wi.x, wi.y, wi.z, wo.x, wo.y, wo.z].map(|x| x as f32));
                    }
                }
            }
        }
        let got = ev.eval_vectors(&mat, &v, &[[0.0; 4]]).unwrap().values;
        let want = ev.eval_vectors(&analytic, &v, &rt).unwrap().values;
        let mut rel: Vec<f64> = got
            .iter()
            .zip(&want)
            .map(|(g, w)| f64::from((g - w).abs() / w.abs().max(1e-6)))
            .collect();
        rel.sort_by(f64::total_cmp);
        let median = rel[rel.len() / 2];
        assert!(median <= tol, "{lookup}: median {median}");
        // The twin agrees with the device.
        let rep = parity(&m, &small_grid());
        assert!(rep.pass, "{lookup}: {}", rep.rounded_input_rel_err);
    }
}

#[test]
fn measured_files_take_no_parameters_no_roughness_axis_and_no_phi_i() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("syn.bsdf");
    std::fs::write(&p, synthetic(|_| ())).unwrap();
    let ps = p.to_str().unwrap();
    let out = dir.path().join("o.npy");
    let os = out.to_str().unwrap();
    for (extra, want) in [
        (vec!["--set", "albedo=0.5"], "takes only lookup="),
        (vec!["--roughness", "0.2,0.4"], "no roughness axis"),
        (vec!["--phi-i", "0:90:3"], "isotropic"),
        (vec!["--set", "lookup=trilinear"], "an RGL file has its own"),
    ] {
        let mut args = vec!["eval", "--model", ps, "--out", os];
        args.extend(extra);
        let o = vkbrdf(&args);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(e.contains(want) && e.trim_end().lines().count() == 1, "{e}");
    }
    let o = vkbrdf(&["models", "--file", ps]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("synthetic") && s.contains("device memory"),
        "{s}"
    );
}

#[test]
fn every_command_takes_a_measured_file() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("syn.bsdf");
    std::fs::write(&p, synthetic(|_| ())).unwrap();
    let ps = p.to_str().unwrap();
    let d = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let grid = [
        "--theta-i",
        "0:90:7",
        "--theta-o",
        "0:90:7",
        "--phi",
        "0:360:9",
    ];
    let runs: Vec<Vec<String>> = vec![
        vec![
            "eval".into(),
            "--model".into(),
            ps.into(),
            "--out".into(),
            d("e.npy"),
        ],
        vec!["parity".into(), "--model".into(), ps.into()],
        vec![
            "slice".into(),
            "--model".into(),
            ps.into(),
            "--rusinkiewicz".into(),
            "--size".into(),
            "32".into(),
            "--out".into(),
            d("s.exr"),
        ],
        vec![
            "sphere".into(),
            "--model".into(),
            ps.into(),
            "--size".into(),
            "32".into(),
            "--out".into(),
            d("sp.exr"),
        ],
        vec!["check".into(), "--model".into(), ps.into()],
        vec![
            "compare".into(),
            "--model".into(),
            ps.into(),
            "--against".into(),
            "ue4".into(),
        ],
        vec![
            "export-merl".into(),
            "--model".into(),
            ps.into(),
            "--out".into(),
            d("x.binary"),
        ],
        vec!["stress".into(), "--model".into(), ps.into()],
        vec!["cost".into(), "--model".into(), ps.into(), "--quick".into()],
        vec![
            "bench".into(),
            "--model".into(),
            ps.into(),
            "--pairs".into(),
            "4096".into(),
            "--runs".into(),
            "1".into(),
        ],
    ];
    for mut r in runs {
        if matches!(
            r[0].as_str(),
            "eval" | "parity" | "check" | "compare" | "cost"
        ) {
            r.extend(grid.iter().map(|s| s.to_string()));
        }
        let args: Vec<&str> = r.iter().map(String::as_str).collect();
        let o = vkbrdf(&args);
        assert!(o.status.success(), "{}: {}", r[0], stderr(&o));
    }
    // check reports the reciprocity of the data as a measurement, not a verdict.
    let o = vkbrdf(&[
        "check",
        "--model",
        ps,
        "--theta-i",
        "0:90:7",
        "--theta-o",
        "0:90:7",
        "--phi",
        "0:360:9",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("a measurement of the data"));
    // The stability suite's measured cases hold on a real file too.
    let real = rgl_files()[0].to_str().unwrap().to_string();
    let o = vkbrdf(&["stress", "--model", &real]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("0 failures"), "{out}");
    // The exported MERL reads back through the same path.
    let o = vkbrdf(&[
        "parity",
        "--model",
        &d("x.binary"),
        "--theta-i",
        "0:90:7",
        "--theta-o",
        "0:90:7",
        "--phi",
        "0:360:9",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_rgl_sampler_passes_chi2_on_the_device() {
    if common::evaluator().is_none() {
        return;
    }
    let ev = common::evaluator().unwrap();
    let o = vkbrdf::analysis::chi2::Chi2Options {
        samples: 1_000_000,
        res: 51,
        tests: 2,
        ..Default::default()
    };
    for f in [rgl_files()[0].clone(), rgl_files()[4].clone()] {
        let m = vkbrdf::measured::load(f.to_str().unwrap(), &[]).unwrap();
        let mat = ev.prepare(&m).unwrap();
        for th in [20.0, 75.0] {
            let r = vkbrdf::analysis::chi2::run_measured(ev, &mat, th, &o).unwrap();
            assert!(r.pass, "{} at {th}: {:?}", f.display(), r.failure);
            assert!(
                r.pdf_integral > 0.95 && r.pdf_integral <= 1.0 + 1e-3,
                "{}",
                r.pdf_integral
            );
        }
    }
    // The twin's sampler returns the density its pdf gives.
    let rgl = vkbrdf::measured::rgl::Rgl::read(&rgl_files()[2]).unwrap();
    let wi = [0.5f64.sin(), 0.0, 0.5f64.cos()];
    let mut hits = 0;
    for k in 0..64 {
        let u = [
            (k as f64 + 0.5) / 64.0,
            ((k * 37) % 64) as f64 / 64.0 + 0.01,
        ];
        if let Some((wo, pdf)) = rgl.sample(wi, u) {
            let p = rgl.pdf(wi, wo);
            assert!((pdf - p).abs() <= 1e-6 * p.max(1e-3), "{pdf} vs {p}");
            hits += 1;
        }
    }
    assert!(hits > 50);
}

#[test]
fn the_furnace_of_an_rgl_file_uses_its_sampler_and_agrees_with_quadrature() {
    if common::evaluator().is_none() {
        return;
    }
    let ev = common::evaluator().unwrap();
    let f = rgl_files()[4].clone(); // paper white: smooth, so the quadrature is exact enough
    let m = vkbrdf::measured::load(f.to_str().unwrap(), &[]).unwrap();
    let mat = ev.prepare(&m).unwrap();
    let s = vkbrdf::engine::albedo::Sampling {
        samples: 1 << 16,
        replicas: 16,
        seed: 7,
    };
    let rows = vkbrdf::analysis::physics::albedo_sampled(ev, &mat, &[0.0, 40.0], s)
        .unwrap()
        .expect("an RGL file has a sampler");
    let t = &m.measured.as_ref().unwrap().table;
    for r in rows {
        let (c, sn) = vkbrdf::grid::cos_sin_deg(r.theta_o);
        let wi = [sn, 0.0, c];
        // Midpoint rule in (cos θo, φ): ∫ f cos dω = ∫∫ f μ dμ dφ.
        let (nm, np) = (400, 400);
        let mut e = [0.0f64; 3];
        for i in 0..nm {
            let mu = (i as f64 + 0.5) / nm as f64;
            let st = (1.0 - mu * mu).sqrt();
            for j in 0..np {
                let ph = (j as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                let v = t.eval(wi, [st * ph.cos(), st * ph.sin(), mu]);
                for ch in 0..3 {
                    e[ch] += v[ch] * mu;
                }
            }
        }
        let w = std::f64::consts::TAU / (nm * np) as f64;
        for ch in 0..3 {
            let q = e[ch] * w;
            let tol = 5.0 * r.albedo_err[ch] + 2e-3 * q;
            assert!(
                (r.albedo[ch] - q).abs() <= tol,
                "θi {}: sampled {} ± {} vs quadrature {q}",
                r.theta_o,
                r.albedo[ch],
                r.albedo_err[ch]
            );
        }
    }
}
