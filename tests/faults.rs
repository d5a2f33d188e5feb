//! Faults and bad input: injected driver failures give one-line errors naming the failing call and
//! never a partial file; an allocation failure retries with smaller chunks; runs killed at random
//! moments leave only complete outputs; no parser input panics.

mod common;

use std::process::Command;
use std::time::Duration;

use proptest::prelude::*;

fn eval_with_fault(fault: &str, out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args([
            "eval",
            "--model",
            "ue4",
            "--theta-i",
            "0:90:10",
            "--theta-o",
            "0:90:10",
            "--phi",
            "0:360:12",
            "--roughness",
            "0.1,0.5,1",
            "--out",
        ])
        .arg(out)
        .env("VKBRDF_FAULT", fault)
        .output()
        .unwrap()
}

#[test]
fn injected_faults_fail_cleanly_and_name_the_call() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.npy");
    for (fault, want) in [
        ("submit:1", "vkQueueSubmit failed: ERROR_DEVICE_LOST"),
        ("lost:1", "vkWaitForFences failed: ERROR_DEVICE_LOST"),
        ("fence:1", "fence wait timed out"),
        ("alloc:2", "allocation"),
    ] {
        let r = eval_with_fault(fault, &out);
        let e = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{fault} should fail");
        assert!(e.contains(want), "{fault}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{fault}: {e}");
        assert!(!e.contains("panicked"), "{fault}: {e}");
        assert!(!out.exists(), "{fault} left an output");
    }
}

#[test]
fn an_output_allocation_failure_retries_with_smaller_chunks() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.npy"), dir.path().join("b.npy"));
    assert!(eval_with_fault("", &a).status.success());
    // Allocation 5 is the output buffer (after the table, params, directions and roughness).
    let r = eval_with_fault("alloc:5", &b);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same values after the retry"
    );
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("b.json")).unwrap()).unwrap();
    assert_eq!(side["extra"]["alloc_retries"], 1);
}

#[test]
fn runs_killed_at_random_moments_leave_only_complete_outputs() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut s = 7u64;
    for round in 0..12 {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
        let delay = Duration::from_millis((s >> 33) % 600);
        let out = dir.path().join(format!("k{round}.npy"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
            .args([
                "eval",
                "--model",
                "frostbite",
                "--backend",
                if round % 2 == 0 { "gpu" } else { "cpu-f64" },
                "--theta-i",
                "0:90:46",
                "--theta-o",
                "0:90:46",
                "--phi",
                "0:360:90",
                "--roughness",
                "0.05:1:8",
                "--out",
            ])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(delay);
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        for entry in std::fs::read_dir(dir.path()).unwrap() {
            let p = entry.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with(".vkbrdf-partial-") {
                continue; // never under a final name
            }
            let bytes = std::fs::read(&p).unwrap();
            if name.ends_with(".npy") {
                let npy = npyz::NpyFile::new(&bytes[..]).unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!(npy.shape(), &[8, 46, 46, 90, 3]);
                assert_eq!(
                    npy.into_vec::<f32>().unwrap().len(),
                    8 * 46 * 46 * 90 * 3,
                    "{name} complete"
                );
            } else if name.ends_with(".json") {
                serde_json::from_slice::<serde_json::Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
            }
        }
    }
}

proptest! {
    #![proptest_config(common::proptest_config(2000))]

    #[test]
    fn model_spec_parser_never_panics(s in "[a-z=,.\\-0-9 ]{0,60}") {
        let _ = vkbrdf::Model::parse(&s);
    }

    #[test]
    fn set_parser_never_panics(s in "[a-z_0-9=,.eE+\\-]{0,40}", inf in any::<bool>()) {
        let mut m = vkbrdf::Model::preset("ue4").unwrap();
        let _ = m.set_str(&s);
        let _ = m.set_str(if inf { "metallic=inf" } else { "ior=1e-320" });
        // Whatever was accepted is finite and in range.
        let p = m.gpu_params();
        prop_assert!(p.metallic.is_finite() && (0.0..=1.0).contains(&p.metallic));
        prop_assert!(p.ior > 0.0 && p.ior.is_finite());
    }

    #[test]
    fn grid_parsers_never_panic(s in "[0-9:.,eE+\\-]{0,24}", mid in any::<bool>()) {
        let _ = vkbrdf::grid::Axis::parse("theta-i", &s, mid, (0.0, 90.0));
        let _ = vkbrdf::grid::parse_values("roughness", &s);
    }

    #[test]
    fn numbers_that_are_not_finite_or_out_of_range_are_rejected(v in prop_oneof![
        Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(-1.0), Just(1e300), Just(-1e-310)
    ]) {
        let mut m = vkbrdf::Model::preset("ue4").unwrap();
        for name in ["albedo", "metallic", "f0", "f90", "ior", "eta", "k", "exponent", "gamma", "specular"] {
            prop_assert!(m.set(name, &[v]).is_err(), "{name} = {v} accepted");
        }
        prop_assert!(vkbrdf::grid::parse_values("alpha", &v.to_string()).is_err());
    }
}

#[test]
fn a_set_cancel_flag_stops_the_next_dispatch_and_clearing_it_resumes() {
    if common::evaluator().is_none() {
        return;
    }
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    let cancel = Arc::new(AtomicBool::new(false));
    // The flag is set from inside the run, after its third dispatch: provably part-way through.
    let dispatches = Arc::new(AtomicU64::new(0));
    let (flag, seen) = (cancel.clone(), dispatches.clone());
    let armed = Arc::new(AtomicBool::new(false));
    let arm = armed.clone();
    let ev = vkbrdf::Evaluator::new(&vkbrdf::EvalOptions {
        chunk_bytes: Some(1 << 16),
        cancel: Some(cancel.clone()),
        on_progress: Some(Arc::new(move |_, _| {
            if arm.load(Ordering::Acquire) && seen.fetch_add(1, Ordering::AcqRel) + 1 == 3 {
                flag.store(true, Ordering::Release);
            }
        })),
        ..common::options()
    })
    .unwrap();
    let m = ev.prepare(&vkbrdf::Model::preset("ue4").unwrap()).unwrap();
    let grid = common::grid("0:90:30", "0:90:30", "0:360:60", &[0.3, 0.6]);
    let first = ev.eval(&m, &grid).unwrap().values;
    armed.store(true, Ordering::Release);
    let big = common::grid("0:90:91", "0:90:91", "0:360:180", &[0.1, 0.3, 0.5, 0.7]);
    let r = ev.eval(&m, &big);
    assert!(
        matches!(r, Err(vkbrdf::Error::Cancelled)),
        "{:?}",
        r.map(|_| ())
    );
    // The fourth dispatch was refused: no progress after the flag.
    assert_eq!(dispatches.load(Ordering::Acquire), 3);
    armed.store(false, Ordering::Release);
    cancel.store(false, Ordering::Release);
    assert_eq!(ev.eval(&m, &grid).unwrap().values, first);
    common::assert_no_validation_messages(&ev);
}
