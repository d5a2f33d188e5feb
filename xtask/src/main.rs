//! `cargo xtask demo` and `cargo xtask test`: install the system packages vkbrdf needs (apt, when
//! root; otherwise print the command), then run the demo or the whole test suite. On Debian 12 the
//! lavapipe driver comes from Debian's bookworm-backports (Mesa 25) unless `VKBRDF_SYSTEM_MESA=1`.
//! `cargo xtask mesa-runtime [cargo ARGS | PROGRAM ARGS]`: a private newer lavapipe (runtime.rs).

mod runtime;

use std::process::{Command, ExitCode};

/// Debian/Ubuntu packages: the Vulkan loader and lavapipe, shaderc/glslang/SPIRV-Tools static
/// libraries (linked into the binary), the validation layer, OpenEXR's tools (exrheader, used by a
/// test) and numpy (a test reads the .npy back with it).
const PACKAGES: &[&str] = &[
    "mesa-vulkan-drivers",
    "libvulkan1",
    "libshaderc-dev",
    "glslang-dev",
    "spirv-tools",
    "vulkan-validationlayers",
    "openexr",
    "python3-numpy",
    "python3-venv",
    "fonts-dejavu-core",
];

/// What only the tests need: headless Chromium and its WebDriver, which the explorer's and the
/// report's browser tests drive (python/tests/test_explore.py, with selenium from pip).
const TEST_PACKAGES: &[&str] = &["chromium", "chromium-driver"];

fn missing(packages: &[&'static str]) -> Option<Vec<&'static str>> {
    if Command::new("dpkg-query")
        .arg("--version")
        .output()
        .is_err()
    {
        return None; // not Debian-like: nothing we can check
    }
    Some(
        packages
            .iter()
            .copied()
            .filter(|p| {
                Command::new("dpkg-query")
                    .args(["-W", "-f=${Status}", p])
                    .output()
                    .map(|o| !String::from_utf8_lossy(&o.stdout).contains("install ok installed"))
                    .unwrap_or(true)
            })
            .collect(),
    )
}

/// Debian 12's own Mesa (22.3) compiles every storage-buffer store into a loop over the SIMD lanes;
/// Mesa 25, in Debian's bookworm-backports, unrolls it, and the evaluation kernels run about 1.8×
/// faster on it (benches/NOTES.md, attempt 23). Newer releases ship Mesa ≥ 24 already.
const BACKPORTS: &str = "bookworm-backports";
const BACKPORTS_SOURCE: &str = "/etc/apt/sources.list.d/vkbrdf-bookworm-backports.sources";

/// Whether lavapipe should come from bookworm-backports: Debian 12, not opted out, and not already.
fn wants_backports() -> bool {
    if std::env::var_os("VKBRDF_SYSTEM_MESA").is_some_and(|v| v != "0") {
        return false;
    }
    let os = std::fs::read_to_string("/etc/os-release").unwrap_or_default();
    let is_bookworm = os.lines().any(|l| l == "ID=debian")
        && os.lines().any(|l| l == "VERSION_CODENAME=bookworm");
    is_bookworm
        && !Command::new("dpkg-query")
            .args(["-W", "-f=${Version}", "mesa-vulkan-drivers"])
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).contains("bpo12"))
            .unwrap_or(false)
}

/// Adds Debian's bookworm-backports to apt's sources unless some source already names it; true
/// when it wrote the file.
fn add_backports_source() -> Result<bool, String> {
    let mut known = std::fs::read_to_string("/etc/apt/sources.list").unwrap_or_default();
    for e in std::fs::read_dir("/etc/apt/sources.list.d")
        .into_iter()
        .flatten()
        .flatten()
    {
        known += &std::fs::read_to_string(e.path()).unwrap_or_default();
    }
    if known.contains(BACKPORTS) {
        return Ok(false);
    }
    let text = format!(
        "# Added by vkbrdf's `cargo xtask setup` for Mesa 25's lavapipe; delete to undo.\n\
         Types: deb\nURIs: http://deb.debian.org/debian\nSuites: {BACKPORTS}\nComponents: main\n\
         Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg\n"
    );
    // Written beside and renamed: apt never reads a half-written source.
    let tmp = format!("{BACKPORTS_SOURCE}.tmp");
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, BACKPORTS_SOURCE))
        .map(|()| true)
        .map_err(|e| format!("cannot write {BACKPORTS_SOURCE}: {e}"))
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

fn run(cmd: &mut Command) -> bool {
    eprintln!("xtask: running {cmd:?}");
    cmd.status().map(|s| s.success()).unwrap_or(false)
}

fn setup(test: bool) -> Result<(), String> {
    let mut packages = PACKAGES.to_vec();
    if test {
        packages.extend(TEST_PACKAGES);
    }
    let Some(miss) = missing(&packages) else {
        eprintln!(
            "xtask: no dpkg here; make sure these are installed: {}",
            packages.join(" ")
        );
        return Ok(());
    };
    let mut backports = wants_backports();
    if miss.is_empty() && !backports {
        return Ok(());
    }
    let faster = format!(
        "for the faster lavapipe, enable {BACKPORTS} and run \
         `sudo apt-get install -t {BACKPORTS} mesa-vulkan-drivers`"
    );
    let line = format!("apt-get install -y {}", miss.join(" "));
    if !is_root() {
        if miss.is_empty() {
            // Everything needed is there; the newer Mesa is only faster.
            eprintln!("xtask: note: {faster}");
            return Ok(());
        }
        return Err(format!(
            "missing system packages; run: sudo apt-get update && sudo {line} ({faster})"
        ));
    }
    let env = [("DEBIAN_FRONTEND", "noninteractive")];
    let update = || run(Command::new("apt-get").args(["update", "-q"]).envs(env));
    let added = backports && add_backports_source()?;
    if !update() {
        // An unreachable backports suite must not stop the set-up: drop it, keep Mesa 22.3.
        if !added {
            return Err("apt-get update failed".into());
        }
        let _ = std::fs::remove_file(BACKPORTS_SOURCE);
        eprintln!("xtask: warning: apt-get update failed with {BACKPORTS}; using Debian 12's Mesa");
        backports = false;
        if !update() {
            return Err("apt-get update failed".into());
        }
    }
    let install = |target: Option<&str>, pkgs: &[&str]| {
        let mut c = Command::new("apt-get");
        c.args(["install", "-y", "-q", "--no-install-recommends"]);
        if let Some(t) = target {
            c.args(["-t", t]);
        }
        run(c.args(pkgs).envs(env))
    };
    // With backports, lavapipe is installed from there only (not first from bookworm).
    let first: Vec<&str> = miss
        .iter()
        .copied()
        .filter(|p| !backports || *p != "mesa-vulkan-drivers")
        .collect();
    if !first.is_empty() && !install(None, &first) {
        return Err(format!("`{line}` failed"));
    }
    if backports && !install(Some(BACKPORTS), &["mesa-vulkan-drivers"]) {
        // Our source is of no use then; apt should not warn about it on every update.
        let _ = std::fs::remove_file(BACKPORTS_SOURCE);
        eprintln!(
            "xtask: warning: `apt-get install -t {BACKPORTS} mesa-vulkan-drivers` failed; \
             using Debian 12's Mesa (VKBRDF_SYSTEM_MESA=1 skips the attempt)"
        );
        if miss.contains(&"mesa-vulkan-drivers") && !install(None, &["mesa-vulkan-drivers"]) {
            return Err("`apt-get install -y mesa-vulkan-drivers` failed".into());
        }
    }
    Ok(())
}

/// The Python module's tests (python/tests) in a venv of their own: the wheel built from
/// ./python, installed with its dependencies (and matplotlib, which the example notebook plots
/// with, and dask's distributed scheduler, which `fit_many`'s test runs on), run with pytest
/// against the release CLI. Skipped
/// only with `VKBRDF_SKIP_PYTHON=1`.
fn python_tests() -> bool {
    if std::env::var_os("VKBRDF_SKIP_PYTHON").is_some_and(|v| v == "1") {
        eprintln!("xtask: VKBRDF_SKIP_PYTHON=1: the Python module's tests are skipped");
        return true;
    }
    let ws = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(std::path::Path::new("."))
        .to_path_buf();
    let target = ws.join("target");
    let venv = target.join("py-test-venv");
    let python = std::env::var("VKBRDF_PYTHON").unwrap_or_else(|_| "python3".into());
    let vpy = venv.join("bin").join("python");
    if !vpy.is_file() && !run(Command::new(&python).args(["-m", "venv"]).arg(&venv)) {
        eprintln!(
            "xtask: `{python} -m venv` failed: install Python 3.9+ with venv (`apt-get install python3-venv`), or set VKBRDF_PYTHON"
        );
        return false;
    }
    let wheels = target.join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    let pip = |args: &[&str]| {
        run(Command::new(&vpy)
            .args(["-m", "pip", "--disable-pip-version-check", "-q"])
            .args(args))
    };
    // dask[distributed]: `fit_many`'s test spreads fits over a local cluster's workers; selenium
    // drives headless Chromium through the explorer's page and the report; scipy is the other
    // optimiser `fit` is checked against (python/tests/test_fit_oracle.py).
    if !pip(&[
        "install",
        "numpy>=1.22",
        "pytest>=7",
        "matplotlib>=3.5",
        "dask[distributed]>=2024.1",
        "selenium>=4.10",
        "scipy>=1.10",
    ]) {
        return false;
    }
    let wheels_s = wheels.to_string_lossy().to_string();
    let python_dir = ws.join("python").to_string_lossy().to_string();
    if !pip(&["wheel", "--no-deps", "-w", &wheels_s, &python_dir]) {
        return false;
    }
    let Some(wheel) = std::fs::read_dir(&wheels)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
    else {
        eprintln!("xtask: pip wheel wrote no wheel into {}", wheels.display());
        return false;
    };
    let wheel_s = wheel.to_string_lossy().to_string();
    if !pip(&["install", "--force-reinstall", "--no-deps", &wheel_s]) {
        return false;
    }
    run(Command::new(&vpy)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(ws.join("python").join("tests"))
        .current_dir(&target)
        .env("VKBRDF_BIN", target.join("release").join("vkbrdf"))
        .env("VKBRDF_WHEEL", &wheel))
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// Fetches the runtime if needed, then runs `cargo ARGS` with the runtime as cargo's runner (the
/// binaries cargo runs, tests and benchmarks included, start under it) or `PROGRAM ARGS` under it.
fn mesa_runtime(rest: &[String]) -> bool {
    let root = runtime::dir();
    let version = match runtime::ensure(&root) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("xtask: {e}");
            return false;
        }
    };
    let run_script = runtime::launcher(&root);
    match rest.split_first() {
        None => {
            eprintln!(
                "xtask: Mesa {version} lavapipe: `{} PROGRAM [ARGS…]`, or `cargo xtask mesa-runtime cargo test …`",
                run_script.display()
            );
            true
        }
        Some((c, args)) if c == "cargo" => run(cargo()
            .args(args)
            .env("CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUNNER", &run_script)),
        Some(_) => run(Command::new(&run_script).args(rest)),
    }
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let rest: Vec<String> = std::env::args().skip(2).collect();
    let ok = match task.as_str() {
        "demo" | "test" | "setup" => {
            if let Err(e) = setup(task == "test") {
                eprintln!("xtask: {e}");
                return ExitCode::FAILURE;
            }
            match task.as_str() {
                "demo" => run(cargo()
                    .args(["run", "--release", "-p", "vkbrdf", "--", "demo"])
                    .args(&rest)),
                "test" => {
                    run(cargo()
                        .args(["test", "--release", "--workspace"])
                        .args(["--exclude", "vkbrdf-python"])
                        .args(&rest))
                        && python_tests()
                }
                _ => true,
            }
        }
        "mesa-runtime" => mesa_runtime(&rest),
        _ => {
            eprintln!(
                "usage: cargo xtask demo|test|setup [extra args]\n       \
                 cargo xtask mesa-runtime [cargo ARGS… | PROGRAM ARGS…]"
            );
            false
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
