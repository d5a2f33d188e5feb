//! `cargo xtask demo` and `cargo xtask test`: install the system packages vkbrdf needs (apt, when
//! root; otherwise print the command), then run the demo or the whole test suite.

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
    "fonts-dejavu-core",
];

fn missing() -> Option<Vec<&'static str>> {
    if Command::new("dpkg-query")
        .arg("--version")
        .output()
        .is_err()
    {
        return None; // not Debian-like: nothing we can check
    }
    Some(
        PACKAGES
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

fn setup() -> Result<(), String> {
    let Some(miss) = missing() else {
        eprintln!(
            "xtask: no dpkg here; make sure these are installed: {}",
            PACKAGES.join(" ")
        );
        return Ok(());
    };
    if miss.is_empty() {
        return Ok(());
    }
    let line = format!("apt-get install -y {}", miss.join(" "));
    if !is_root() {
        return Err(format!(
            "missing system packages; run: sudo apt-get update && sudo {line}"
        ));
    }
    let env = [("DEBIAN_FRONTEND", "noninteractive")];
    if !run(Command::new("apt-get").args(["update", "-q"]).envs(env)) {
        return Err("apt-get update failed".into());
    }
    let mut c = Command::new("apt-get");
    c.args(["install", "-y", "-q", "--no-install-recommends"])
        .args(&miss)
        .envs(env);
    if !run(&mut c) {
        return Err(format!("`{line}` failed"));
    }
    Ok(())
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let rest: Vec<String> = std::env::args().skip(2).collect();
    let ok = match task.as_str() {
        "demo" | "test" | "setup" => {
            if let Err(e) = setup() {
                eprintln!("xtask: {e}");
                return ExitCode::FAILURE;
            }
            match task.as_str() {
                "demo" => run(cargo()
                    .args(["run", "--release", "-p", "vkbrdf", "--", "demo"])
                    .args(&rest)),
                "test" => run(cargo()
                    .args(["test", "--release", "--workspace"])
                    .args(&rest)),
                _ => true,
            }
        }
        _ => {
            eprintln!("usage: cargo xtask demo|test|setup [extra args]");
            false
        }
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
