//! Shared test helpers: one validated device per test binary, grids, and the skip rule.
#![allow(dead_code)]

use std::sync::OnceLock;

use vkbrdf::grid::{Axis, Grid};
use vkbrdf::{EvalOptions, Evaluator};

/// The options of every test evaluator: VK_LAYER_KHRONOS_validation on when installed, and the
/// output poisoned before every dispatch, so unwritten output reads back NaN, never a previous
/// run's values.
pub fn options() -> EvalOptions {
    EvalOptions {
        validation: true,
        poison_output: true,
        ..EvalOptions::default()
    }
}

/// A test evaluator with `options()` and a chunk cap of `chunk_bytes`.
pub fn evaluator_with_chunk(chunk_bytes: usize) -> Evaluator {
    Evaluator::new(&EvalOptions {
        chunk_bytes: Some(chunk_bytes),
        ..options()
    })
    .unwrap()
}

/// The device under test (lavapipe in CI), opened with [`options`].
/// Without a device the test fails saying what to install, unless VKBRDF_SKIP_GPU_TESTS=1.
pub fn evaluator() -> Option<&'static Evaluator> {
    static EV: OnceLock<Result<Evaluator, String>> = OnceLock::new();
    let ev = EV.get_or_init(|| Evaluator::new(&options()).map_err(|e| e.to_string()));
    match ev {
        Ok(e) => Some(e),
        Err(e) if std::env::var("VKBRDF_SKIP_GPU_TESTS").is_ok_and(|v| v == "1") => {
            eprintln!("skipping GPU test (VKBRDF_SKIP_GPU_TESTS=1): {e}");
            None
        }
        Err(e) => panic!(
            "no Vulkan device for the GPU tests: {e}\n\
             install one: sudo apt-get install mesa-vulkan-drivers libvulkan1 vulkan-validationlayers\n\
             (or set VKBRDF_SKIP_GPU_TESTS=1 to skip the GPU tests)"
        ),
    }
}

/// Fails if the validation layer reported anything.
pub fn assert_no_validation_messages(ev: &Evaluator) {
    let msgs = ev.gpu().take_validation_messages();
    assert!(
        msgs.is_empty(),
        "validation layer messages:\n{}",
        msgs.join("\n")
    );
}

/// A grid from axis strings and α values.
pub fn grid(ti: &str, to: &str, phi: &str, alphas: &[f64]) -> Grid {
    Grid::new(
        Axis::parse("theta-i", ti, false, (0.0, 90.0)).unwrap(),
        Axis::parse("theta-o", to, false, (0.0, 90.0)).unwrap(),
        Axis::parse("phi", phi, false, (0.0, 360.0)).unwrap(),
        alphas,
        true,
    )
    .unwrap()
}

/// The hard grid of the parity requirement: 0° and 90° included, α from 1e-4 to 1.
pub fn hard_grid() -> Grid {
    grid(
        "0:90:31",
        "0:90:31",
        "0:360:37",
        &[1e-4, 1e-3, 1e-2, 0.1, 0.3, 0.6, 1.0],
    )
}

/// Runs the `vkbrdf` binary with `args` and returns its output.
pub fn vkbrdf(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(args)
        .output()
        .unwrap()
}

/// Property tests' configuration: `cases` cases drawn from a fixed stream, so every run (CI's
/// included) tries the same inputs and a pass is not luck; `PROPTEST_RNG_SEED` names another
/// stream to explore with. A failure found is kept in the file's `.proptest-regressions` and
/// replayed first.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, RngSeed};
    let base = Config::default();
    let rng_seed = match base.rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x5eed_b4df),
        named => named,
    };
    Config {
        cases,
        rng_seed,
        ..base
    }
}
