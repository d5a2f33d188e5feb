//! Writing results: every file goes to a temporary name in the target folder, is synced, then
//! renamed, so an interrupted run never leaves a truncated file under the final name.

pub mod exr_out;
pub mod plot;
pub mod png_out;

use std::io::Write;

use npyz::WriterBuilder;
use std::path::Path;

use crate::error::{Error, Result};

/// An existing `path` must be a regular file: a folder cannot be replaced, and renaming a result
/// over a device, pipe or socket (`/dev/null` for one) would replace the node itself.
fn refuse_non_file(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(Error::io(path, "is a folder")),
        Ok(m) if !m.is_file() => Err(Error::io(
            path,
            "is not a regular file (a device, pipe or socket): results are written as files",
        )),
        _ => Ok(()),
    }
}

/// The folder a file goes to (`.` for a bare name), which must exist.
fn existing_parent(path: &Path) -> Result<&Path> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::io(
            path,
            format!("folder {} does not exist", dir.display()),
        ));
    }
    Ok(dir)
}

/// Writes a file atomically: `fill` writes into a temporary file beside `path`, then it is synced
/// and renamed over `path`.
pub fn atomic_write(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = existing_parent(path)?;
    refuse_non_file(path)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".vkbrdf-partial-")
        .tempfile_in(dir)
        .map_err(|e| {
            Error::io(
                path,
                format!("cannot create a file in {}: {e}", dir.display()),
            )
        })?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(|e| Error::io(path, e))?;
        w.flush().map_err(|e| Error::io(path, e))?;
    }
    // tempfile creates 0600; results are ordinary files (0644 before the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = tmp
            .as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    tmp.as_file().sync_all().map_err(|e| Error::io(path, e))?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// Writes bytes atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write(path, |w| w.write_all(bytes))
}

/// Writes pretty JSON atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let s = serde_json::to_string_pretty(value).map_err(|e| Error::io(path, e))?;
    write_bytes(path, (s + "\n").as_bytes())
}

/// Writes a float32 `.npy` of the given shape (C order) atomically.
pub fn write_npy(path: &Path, shape: &[u64], data: &[f32]) -> Result<()> {
    let n: u64 = shape.iter().product();
    if n as usize != data.len() {
        return Err(Error::invalid("npy shape does not match the data"));
    }
    atomic_write(path, |w| {
        let mut npy = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(shape)
            .writer(w)
            .begin_nd()?;
        npy.extend(data.iter().copied())?;
        npy.finish()
    })
}

/// Fails early (before any work) when `path` cannot be written.
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = existing_parent(path)?;
    refuse_non_file(path)?;
    tempfile::Builder::new()
        .prefix(".vkbrdf-probe-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| Error::io(path, format!("not writable: {e}")))
}
