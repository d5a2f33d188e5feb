//! The split-sum DFG table by quadrature on the device: f32 against the same rule in f64, the rule
//! against an independent f64 quadrature of the white furnace, its convergence, and the files.

mod common;

use vkbrdf::analysis::dfg::{DfgTable, gpu, node, reference};
use vkbrdf::cpu::dfg::dfg_node;
use vkbrdf::grid::rough_values;

#[test]
fn the_device_table_equals_the_f64_rule_at_every_texel() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let t: DfgTable = gpu(ev, 32, 8).unwrap();
    let r = reference(32, 8).unwrap();
    let worst = t
        .values
        .iter()
        .zip(&r)
        .flat_map(|(a, b)| {
            [
                (f64::from(a[0]) - b[0]).abs(),
                (f64::from(a[1]) - b[1]).abs(),
            ]
        })
        .fold(0.0, f64::max);
    assert!(worst <= 1e-5, "max |f32 - f64| {worst:e}");
    common::assert_no_validation_messages(ev);
}

#[test]
fn dfg_y_is_the_white_furnace_and_schlick_mixes_the_two_channels() {
    // E(μ) with F = 1, and with Schlick's f0 = 0.5, by the furnace's own f64 quadrature (another
    // rule, over the half-vector hemisphere): DFG.y and mix(DFG.x, DFG.y, f0).
    let n = 16;
    for (i, j) in [(1, 3), (4, 8), (8, 2), (12, 12), (15, 15), (6, 14)] {
        let (mu, r) = (node(i, n), node(j, n));
        let d = dfg_node(mu, r * r, 16);
        let rough = rough_values(&[r], false)[0];
        let theta = mu.acos().to_degrees();
        let mut white = vkbrdf::Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
        white.set("f0", &[1.0]).unwrap();
        let e = vkbrdf::analysis::physics::albedo_quadrature(
            &vkbrdf::Material::new(&white).unwrap(),
            theta,
            rough,
        )[1];
        assert!(
            (d[1] - e).abs() < 2e-4,
            "mu {mu} r {r}: DFG.y {} vs E {e}",
            d[1]
        );
        white.set("f0", &[0.5]).unwrap();
        let e5 = vkbrdf::analysis::physics::albedo_quadrature(
            &vkbrdf::Material::new(&white).unwrap(),
            theta,
            rough,
        )[1];
        let mix = d[0] + 0.5 * (d[1] - d[0]);
        assert!(
            (mix - e5).abs() < 2e-4,
            "mu {mu} r {r}: mix {mix} vs E {e5}"
        );
    }
}

#[test]
fn the_rule_converges() {
    // The grazing column and the rough rows are the hardest: from 8 to 16 panels the largest change
    // stays near 1e-5, and from 16 to 32 it falls by an order of magnitude.
    let n = 16;
    let mut d8: f64 = 0.0;
    let mut d16: f64 = 0.0;
    for k in 0..n * n {
        let (mu, r) = (node(k % n, n), node(k / n, n));
        let a = dfg_node(mu, r * r, 8);
        let b = dfg_node(mu, r * r, 16);
        let c = dfg_node(mu, r * r, 32);
        d8 = d8.max((a[1] - b[1]).abs()).max((a[0] - b[0]).abs());
        d16 = d16.max((b[1] - c[1]).abs()).max((b[0] - c[0]).abs());
    }
    assert!(d8 < 3e-5 && d16 < 0.3 * d8, "changes {d8:e}, {d16:e}");
}

#[test]
fn lut_dfg_writes_the_two_channel_exr_and_npy_engines_load() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (exr, npy) = (dir.path().join("dfg.exr"), dir.path().join("dfg.npy"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(["lut", "--dfg", "--size", "16", "--half", "--out"])
        .arg(&exr)
        .arg("--npy")
        .arg(&npy)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&exr).unwrap();
    // Two half-float channels (pixel type 1), R and G.
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(2000)]).to_string();
    assert!(header.contains("channels") && header.contains("vkbrdf:table"));
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("dfg.json")).unwrap()).unwrap();
    assert_eq!(side["shape"], serde_json::json!([16, 16, 2]));
    let f = std::fs::File::open(&npy).unwrap();
    let arr = npyz::NpyFile::new(std::io::BufReader::new(f)).unwrap();
    assert_eq!(arr.shape(), &[16, 16, 2]);
    let v: Vec<f32> = arr.into_vec().unwrap();
    // μ → 1, r → 0: E = 1 and no Fresnel weight.
    let last = &v[(15 * 2)..(15 * 2 + 2)];
    assert!(last[0] < 1e-4 && (last[1] - 1.0).abs() < 1e-4, "{last:?}");
    for bad in [
        &["--dfg", "--model", "d=beckmann"][..],
        &["--dfg", "--size", "4096"][..],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .arg("lut")
            .args(bad)
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
