//! `cargo xtask mesa-runtime`: a private copy of a newer lavapipe than the system's, from Debian's
//! own archive, for measuring on it. Debian 12's newest Mesa is 25.0.7 (bookworm-backports); Debian
//! 13's backports carry Mesa 26, built against glibc 2.41, so it cannot load into a Debian 12
//! process. The runtime is that Mesa with its whole dependency closure (glibc, LLVM, the Vulkan
//! loader) unpacked under `target/mesa-runtime/`, and a `run` script that starts a program with the
//! runtime's dynamic loader (`ld-linux … --library-path`), so the whole process uses those
//! libraries. Nothing is installed on the system and no root is needed; delete the folder to undo.
//! Programs that process starts run on the system's libraries again (the library path is not
//! inherited), so they use the system's lavapipe.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The suite Mesa comes from; its dependencies come from the release itself.
const SUITE: &str = "trixie-backports";
const RELEASE: &str = "trixie";
const KEYRING: &str = "/usr/share/keyrings/debian-archive-keyring.gpg";
/// The packages asked for; apt adds everything they depend on (an empty package status).
const PACKAGES: &[&str] = &["mesa-vulkan-drivers", "libvulkan1"];
/// Written last: a folder without it is an interrupted fetch, never used.
const READY: &str = "mesa-version";

/// The runtime's folder: `target/mesa-runtime` of the workspace.
pub fn dir() -> PathBuf {
    let ws = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    ws.join("target").join("mesa-runtime")
}

/// The launcher script of a fetched runtime.
pub fn launcher(root: &Path) -> PathBuf {
    root.join("run")
}

/// `super::run` (prints the command, runs it) with an error naming `what` when it fails.
fn run_ok(cmd: &mut Command, what: &str) -> Result<(), String> {
    if super::run(cmd) {
        Ok(())
    } else {
        Err(format!("{what} failed"))
    }
}

/// The Mesa version of a complete runtime at `root`; None for a missing or interrupted one.
fn ready_version(root: &Path) -> Option<String> {
    let v = std::fs::read_to_string(root.join(READY)).ok()?;
    let v = v.trim();
    (!v.is_empty() && launcher(root).exists()).then(|| v.to_string())
}

/// Fetches the runtime unless a complete one is there; returns its Mesa version.
pub fn ensure(root: &Path) -> Result<String, String> {
    if let Some(v) = ready_version(root) {
        return Ok(v);
    }
    if std::env::consts::ARCH != "x86_64" {
        return Err("mesa-runtime fetches amd64 packages and runs only on x86_64".into());
    }
    if !Path::new(KEYRING).exists() {
        return Err(format!(
            "mesa-runtime needs Debian's archive keyring ({KEYRING}: apt-get install debian-archive-keyring)"
        ));
    }
    for tool in ["apt-get", "dpkg-deb"] {
        if Command::new(tool).arg("--version").output().is_err() {
            return Err(format!(
                "mesa-runtime needs `{tool}` (a Debian/Ubuntu machine)"
            ));
        }
    }
    // Built beside the final folder and renamed into place when complete.
    let tmp = root.with_extension("partial");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)
            .map_err(|e| format!("cannot remove {}: {e}", tmp.display()))?;
    }
    let apt = tmp.join("apt");
    let io = |e: std::io::Error| format!("cannot write under {}: {e}", tmp.display());
    for d in [
        "etc/apt/sources.list.d",
        "etc/apt/preferences.d",
        "etc/apt/apt.conf.d",
        "etc/apt/trusted.gpg.d",
        "var/lib/apt/lists/partial",
        "var/cache/apt/archives/partial",
        "var/lib/dpkg",
    ] {
        std::fs::create_dir_all(apt.join(d)).map_err(io)?;
    }
    std::fs::write(apt.join("var/lib/dpkg/status"), "").map_err(io)?;
    let sources: String = [RELEASE, SUITE]
        .iter()
        .map(|s| format!("deb [signed-by={KEYRING}] http://deb.debian.org/debian {s} main\n"))
        .collect();
    std::fs::write(apt.join("etc/apt/sources.list"), sources).map_err(io)?;
    let conf = apt.join("apt.conf");
    std::fs::write(
        &conf,
        format!(
            "Dir \"{}/\";\nDir::State::status \"{}\";\nAPT::Architecture \"amd64\";\n\
             APT::Sandbox::User \"root\";\n",
            apt.display(),
            apt.join("var/lib/dpkg/status").display()
        ),
    )
    .map_err(io)?;
    let apt_get = || {
        let mut c = Command::new("apt-get");
        c.env("APT_CONFIG", &conf)
            .env("DEBIAN_FRONTEND", "noninteractive");
        c
    };
    run_ok(
        apt_get().args(["update", "-q"]),
        "apt-get update (private, for the runtime)",
    )?;
    run_ok(
        apt_get()
            .args([
                "install",
                "-y",
                "-q",
                "--download-only",
                "--no-install-recommends",
                "-t",
                SUITE,
            ])
            .args(PACKAGES),
        "apt-get install --download-only (private, for the runtime)",
    )?;
    let archives = apt.join("var/cache/apt/archives");
    let mut debs: Vec<PathBuf> = std::fs::read_dir(&archives)
        .map_err(|e| format!("cannot read {}: {e}", archives.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "deb"))
        .collect();
    debs.sort();
    let fs_root = tmp.join("root");
    eprintln!("xtask: unpacking {} packages with dpkg-deb -x", debs.len());
    for d in &debs {
        let ok = Command::new("dpkg-deb")
            .arg("-x")
            .arg(d)
            .arg(&fs_root)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            return Err(format!("dpkg-deb -x {} failed", d.display()));
        }
    }
    let version = debs
        .iter()
        .filter_map(|d| d.file_name()?.to_str())
        .find_map(|n| n.strip_prefix("mesa-vulkan-drivers_"))
        .and_then(|n| n.split('_').next())
        .map(|v| v.replace("%3a", ":"))
        .ok_or("the download holds no mesa-vulkan-drivers package")?;
    for need in [
        "usr/lib64/ld-linux-x86-64.so.2",
        "usr/lib/x86_64-linux-gnu/libvulkan_lvp.so",
        "usr/lib/x86_64-linux-gnu/libvulkan.so.1",
        "usr/share/vulkan/icd.d/lvp_icd.json",
    ] {
        if !fs_root.join(need).exists() {
            return Err(format!("the unpacked runtime lacks {need}"));
        }
    }
    // The package cache is not needed once unpacked (about 60 MB).
    let _ = std::fs::remove_dir_all(&apt);
    write_launcher(&tmp, &version).map_err(io)?;
    std::fs::write(tmp.join(READY), format!("{version}\n")).map_err(io)?;
    if root.exists() {
        std::fs::remove_dir_all(root)
            .map_err(|e| format!("cannot remove {}: {e}", root.display()))?;
    }
    std::fs::rename(&tmp, root)
        .map_err(|e| format!("cannot rename into {}: {e}", root.display()))?;
    eprintln!(
        "xtask: Mesa {version} lavapipe runtime in {}",
        root.display()
    );
    Ok(version)
}

/// `run PROGRAM [ARGS…]`: PROGRAM (a path, or a name looked up in PATH) under the runtime.
fn write_launcher(root: &Path, version: &str) -> std::io::Result<()> {
    let text = format!(
        "#!/bin/sh\n\
         # Runs PROGRAM [ARGS...] on this folder's libraries: Debian {RELEASE}'s glibc and Mesa {version}'s\n\
         # lavapipe ({SUITE}), through their own dynamic loader. Written by `cargo xtask mesa-runtime`.\n\
         here=$(cd \"$(dirname \"$0\")\" && pwd)\n\
         [ $# -ge 1 ] || {{ echo \"usage: $0 PROGRAM [ARGS...]\" >&2; exit 2; }}\n\
         prog=$1; shift\n\
         case $prog in */*) ;; *) prog=$(command -v \"$prog\") || {{ echo \"$0: $prog: not found\" >&2; exit 127; }} ;; esac\n\
         VK_ICD_FILENAMES=\"$here/root/usr/share/vulkan/icd.d/lvp_icd.json\" \\\n\
         exec \"$here/root/usr/lib64/ld-linux-x86-64.so.2\" --library-path \"$here/root/usr/lib/x86_64-linux-gnu\" \"$prog\" \"$@\"\n"
    );
    let path = launcher(root);
    std::fs::write(&path, text)?;
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &Path, args: &[&str]) -> std::process::Output {
        Command::new("sh").arg(script).args(args).output().unwrap()
    }

    #[test]
    fn the_launcher_checks_its_arguments() {
        let dir = std::env::temp_dir().join(format!("vkbrdf-xtask-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_launcher(&dir, "26.0").unwrap();
        let run = launcher(&dir);
        let o = sh(&run, &[]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("usage"));
        let o = sh(&run, &["no-such-program-vkbrdf"]);
        assert_eq!(o.status.code(), Some(127));
        assert!(String::from_utf8_lossy(&o.stderr).contains("not found"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_a_complete_runtime_is_used() {
        let dir = std::env::temp_dir().join(format!("vkbrdf-xtask-ready-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(ready_version(&dir), None); // nothing there
        write_launcher(&dir, "26.0").unwrap();
        assert_eq!(ready_version(&dir), None); // interrupted before the marker
        std::fs::write(dir.join(READY), "26.0\n").unwrap();
        assert_eq!(ready_version(&dir).as_deref(), Some("26.0"));
        std::fs::remove_file(launcher(&dir)).unwrap();
        assert_eq!(ready_version(&dir), None); // a marker without its launcher
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
