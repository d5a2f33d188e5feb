//! Writing results: every file goes to a temporary name in the target folder, is synced, then
//! renamed, so an interrupted run never leaves a truncated file under the final name.

use std::io::Write;

use npyz::WriterBuilder;
use std::path::Path;

use crate::error::{Error, Result};

/// Where an output goes.
enum Output {
    /// A regular file (or a new name): written beside it and renamed into place. A symbolic link
    /// is followed, so the file it points to is replaced and the link kept.
    Replace(std::path::PathBuf),
    /// A character device or a pipe (`/dev/null`, a terminal, a FIFO, `/dev/stdout` into a pipe):
    /// written directly, since renaming over it would replace the node and a stream has no partial
    /// state to hide.
    Stream,
}

/// Where `path` writes to; a folder, a socket, a block device and a dangling link are refused.
fn resolve_output(path: &Path) -> Result<Output> {
    let Ok(m) = std::fs::symlink_metadata(path) else {
        return Ok(Output::Replace(path.to_path_buf()));
    };
    let (m, target) = if m.file_type().is_symlink() {
        let t = std::fs::metadata(path)
            .map_err(|_| Error::io(path, "is a symbolic link to nothing"))?;
        let target = if t.is_file() {
            std::fs::canonicalize(path).map_err(|e| Error::io(path, e))?
        } else {
            path.to_path_buf()
        };
        (t, target)
    } else {
        (m, path.to_path_buf())
    };
    if m.is_dir() {
        return Err(Error::io(path, "is a folder"));
    }
    if m.is_file() {
        return Ok(Output::Replace(target));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_char_device() || t.is_fifo() {
            return Ok(Output::Stream);
        }
    }
    Err(Error::io(
        path,
        "is neither a regular file nor a character device or pipe (a socket or a disk): not written",
    ))
}

/// The JSON sidecar of a result written to `out` (`x.npy` → `x.json`); none when `out` is a
/// character device or pipe, whose folder (`/dev`) is no place for one.
///
/// ```
/// use std::path::Path;
/// assert_eq!(vkbrdf::io::sidecar_path(Path::new("run/ue4.npy")).unwrap(), Path::new("run/ue4.json"));
/// # #[cfg(unix)]
/// assert!(vkbrdf::io::sidecar_path(Path::new("/dev/null")).is_none());
/// ```
pub fn sidecar_path(out: &Path) -> Option<std::path::PathBuf> {
    (!matches!(resolve_output(out), Ok(Output::Stream))).then(|| out.with_extension("json"))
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
/// and renamed over `path`. A character device or pipe is written directly.
pub fn atomic_write(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let target = match resolve_output(path)? {
        Output::Replace(t) => t,
        Output::Stream => {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| Error::io(path, e))?;
            let mut w = std::io::BufWriter::new(f);
            fill(&mut w).map_err(|e| Error::io(path, e))?;
            return w.flush().map_err(|e| Error::io(path, e));
        }
    };
    let dir = existing_parent(&target)?;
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
    tmp.persist(&target).map_err(|e| Error::io(path, e.error))?;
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
    let target = match resolve_output(path)? {
        Output::Replace(t) => t,
        Output::Stream => return Ok(()),
    };
    let dir = existing_parent(&target)?;
    tempfile::Builder::new()
        .prefix(".vkbrdf-probe-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| Error::io(path, format!("not writable: {e}")))
}
