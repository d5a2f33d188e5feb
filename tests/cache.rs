//! On-disk caches: a second run reuses SPIR-V and the pipeline cache; stale or corrupt files are
//! ignored with a warning and the run still succeeds with the same values.

mod common;

use std::process::Command;

fn eval(cache: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args([
            "eval",
            "--model",
            "ue4",
            "--theta-i",
            "0:90:7",
            "--theta-o",
            "0:90:7",
            "--phi",
            "0:360:9",
            "--roughness",
            "0.3",
            "--out",
        ])
        .arg(out)
        .env("VKBRDF_CACHE_DIR", cache)
        .output()
        .unwrap()
}

#[test]
fn caches_are_reused_and_bad_ones_ignored() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let (a, b) = (dir.path().join("a.npy"), dir.path().join("b.npy"));
    assert!(eval(&cache, &a).status.success());
    let files: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(files.iter().any(|f| f.starts_with("spirv-")), "{files:?}");
    assert!(
        files.iter().any(|f| f.starts_with("pipelines-")),
        "{files:?}"
    );
    // Warm run: no warning, same values.
    let r = eval(&cache, &b);
    assert!(
        r.status.success() && r.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // Corrupt every cache file: the run warns, ignores them and gives the same values.
    for f in std::fs::read_dir(&cache).unwrap() {
        let p = f.unwrap().path();
        let mut bytes = std::fs::read(&p).unwrap();
        let n = bytes.len();
        bytes[n / 2] ^= 0xff;
        bytes[3] ^= 0x55;
        std::fs::write(&p, &bytes).unwrap();
    }
    let r = eval(&cache, &b);
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{e}");
    assert!(e.contains("warning: ignoring"), "{e}");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn a_blob_from_another_device_is_rejected() {
    use vkbrdf::vk::{DeviceIdentity, blob_matches};
    let id = DeviceIdentity {
        vendor_id: 0x10005,
        device_id: 0,
        driver_version: 1,
        uuid: [7; 16],
    };
    let mut blob = vec![0u8; 48];
    blob[0..4].copy_from_slice(&32u32.to_le_bytes());
    blob[4..8].copy_from_slice(&1u32.to_le_bytes());
    blob[8..12].copy_from_slice(&0x10005u32.to_le_bytes());
    blob[16..32].copy_from_slice(&[7; 16]);
    assert!(blob_matches(&blob, &id));
    let other = DeviceIdentity {
        uuid: [8; 16],
        ..id
    };
    assert!(
        !blob_matches(&blob, &other),
        "another pipelineCacheUUID (driver build)"
    );
    assert!(!blob_matches(&blob[..20], &id), "truncated header");
}
