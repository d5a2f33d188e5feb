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

/// A file written in full beside its final name and not yet renamed into place ([`stage`]); a
/// stream (device or pipe) was written directly and has nothing left to commit.
pub struct Staged {
    target: std::path::PathBuf,
    tmp: Option<tempfile::NamedTempFile>,
}

impl Staged {
    /// Bytes written.
    pub fn len(&self) -> u64 {
        self.tmp
            .as_ref()
            .and_then(|t| t.as_file().metadata().ok())
            .map_or(0, |m| m.len())
    }

    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Prefix of every partial file; a name with it is never a result.
const PARTIAL: &str = ".vkbrdf-partial-";

/// How old an unlocked partial file must be before a sweep removes it: a live writer locks its
/// partial file the moment it creates it, so this only guards that instant.
const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(10);

/// Removes the partial files that runs killed while writing into `dir` left behind: each live
/// writer holds a lock on its own, so one that can be locked (and is not brand new) is an orphan.
pub fn sweep_partials(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        if !name.to_string_lossy().starts_with(PARTIAL) {
            continue;
        }
        let p = e.path();
        let old = e
            .metadata()
            .ok()
            .filter(|m| m.is_file())
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age >= STALE_AFTER);
        if !old {
            continue;
        }
        let orphan = std::fs::File::open(&p)
            .ok()
            .is_some_and(|f| f.try_lock().is_ok());
        if orphan && std::fs::remove_file(&p).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Writes `path`'s content into a locked temporary file beside it and syncs it, without renaming
/// it into place ([`commit`] does, for every file of one result together). A character device or
/// pipe is written directly. Orphaned partial files in the folder are removed first.
pub fn stage(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<Staged> {
    let target = match resolve_output(path)? {
        Output::Replace(t) => t,
        Output::Stream => {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| Error::io(path, e))?;
            let mut w = std::io::BufWriter::new(f);
            fill(&mut w).map_err(|e| Error::io(path, e))?;
            w.flush().map_err(|e| Error::io(path, e))?;
            return Ok(Staged {
                target: path.to_path_buf(),
                tmp: None,
            });
        }
    };
    let dir = existing_parent(&target)?;
    sweep_partials(dir);
    let mut tmp = tempfile::Builder::new()
        .prefix(PARTIAL)
        .tempfile_in(dir)
        .map_err(|e| {
            Error::io(
                path,
                format!("cannot create a file in {}: {e}", dir.display()),
            )
        })?;
    // Held until the file is renamed or dropped: a sweep never takes a live writer's file.
    let _ = tmp.as_file().try_lock();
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
    Ok(Staged {
        target,
        tmp: Some(tmp),
    })
}

/// Renames every staged file of one result into place, in order (data first, its sidecar last),
/// holding a lock on each target folder so that two runs writing the same names never interleave
/// their files. Everything was written before: a full disk or a bad name fails at [`stage`] or at
/// the up-front checks, before any old result is replaced.
pub fn commit(files: Vec<Staged>) -> Result<()> {
    let mut dirs: Vec<std::path::PathBuf> = Vec::new();
    for f in files.iter().filter(|f| f.tmp.is_some()) {
        let dir = existing_parent(&f.target)?;
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        // Each folder once: a second lock on it through another handle would wait on the first.
        if !dirs.contains(&dir) {
            dirs.push(dir);
        }
    }
    let mut locks = Vec::new();
    for dir in &dirs {
        if let Ok(d) = std::fs::File::open(dir) {
            // Best effort: a folder that cannot be locked is still written, just unserialised.
            if d.lock().is_ok() {
                locks.push(d);
            }
        }
    }
    for f in files {
        if let Some(tmp) = f.tmp {
            tmp.persist(&f.target)
                .map_err(|e| Error::io(&f.target, e.error))?;
        }
    }
    drop(locks);
    Ok(())
}

/// Writes a file atomically: `fill` writes into a temporary file beside `path`, then it is synced
/// and renamed over `path`. A character device or pipe is written directly.
pub fn atomic_write(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    commit(vec![stage(path, fill)?])
}

/// The npy bytes of a float32 array of the given shape (C order), staged at `path`.
pub fn stage_npy(path: &Path, shape: &[u64], data: &[f32]) -> Result<Staged> {
    let n: u64 = shape.iter().product();
    if n as usize != data.len() {
        return Err(Error::invalid("npy shape does not match the data"));
    }
    stage(path, |w| {
        let mut npy = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(shape)
            .writer(w)
            .begin_nd()?;
        npy.extend(data.iter().copied())?;
        npy.finish()
    })
}

/// Pretty JSON staged at `path`.
pub fn stage_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<Staged> {
    let s = serde_json::to_string_pretty(value).map_err(|e| Error::io(path, e))?;
    stage(path, |w| w.write_all((s + "\n").as_bytes()))
}

/// A `.npy` and its JSON sidecar (none beside a device or pipe) as one result: both written in
/// full, then renamed into place together, the sidecar last; the sidecar records the `.npy`'s
/// size (`npy_bytes`), so a reader can tell that the two belong together.
pub fn write_npy_with_sidecar(
    npy: &Path,
    shape: &[u64],
    data: &[f32],
    side: Option<&Path>,
    sidecar: serde_json::Value,
) -> Result<()> {
    commit_with_sidecar(stage_npy(npy, shape, data)?, side, sidecar)
}

/// Commits a staged `.npy` and its sidecar (none beside a device or pipe) as one result, the
/// sidecar recording the `.npy`'s size (`npy_bytes`) and renamed last.
pub fn commit_with_sidecar(
    npy: Staged,
    side: Option<&Path>,
    mut sidecar: serde_json::Value,
) -> Result<()> {
    let Some(side) = side else {
        return commit(vec![npy]);
    };
    if let Some(o) = sidecar.as_object_mut() {
        o.insert("npy_bytes".into(), npy.len().into());
    }
    let json = stage_json(side, &sidecar)?;
    commit(vec![npy, json])
}

/// Writes bytes atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write(path, |w| w.write_all(bytes))
}

/// Writes pretty JSON atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    commit(vec![stage_json(path, value)?])
}

/// Writes a float32 `.npy` of the given shape (C order) atomically.
pub fn write_npy(path: &Path, shape: &[u64], data: &[f32]) -> Result<()> {
    commit(vec![stage_npy(path, shape, data)?])
}

/// Longest file name (one path component) the common Linux file systems take, in bytes.
pub const NAME_MAX: usize = 255;

/// Fails early (before any work) when `path` cannot be written: its folder missing or read-only,
/// its name longer than [`NAME_MAX`], or a node that must not be replaced.
pub fn check_writable(path: &Path) -> Result<()> {
    let target = match resolve_output(path)? {
        Output::Replace(t) => t,
        Output::Stream => return Ok(()),
    };
    if let Some(name) = target.file_name()
        && name.len() > NAME_MAX
    {
        return Err(Error::io(
            path,
            format!(
                "file name is {} bytes, over the {NAME_MAX} a file system takes",
                name.len()
            ),
        ));
    }
    let dir = existing_parent(&target)?;
    tempfile::Builder::new()
        .prefix(".vkbrdf-probe-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| Error::io(path, format!("not writable: {e}")))
}

/// What a path names once links are followed: its canonical form, or its canonical folder and its
/// name when it does not exist yet. `None` for a device or pipe (two streams may share one).
fn identity(path: &Path) -> Option<std::path::PathBuf> {
    if matches!(resolve_output(path), Ok(Output::Stream)) {
        return None;
    }
    if let Ok(p) = std::fs::canonicalize(path) {
        return Some(p);
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(dir).ok()?.join(path.file_name()?))
}

/// Checks, before any work, that no output is also an input or another output, links followed:
/// `compare --merl X --exr X` would replace the measured file, `eval --out v.json` would replace
/// its `.npy` with its own sidecar.
///
/// ```
/// use std::path::Path;
/// use vkbrdf::io::check_distinct;
/// let dir = std::env::temp_dir();
/// let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
/// assert!(check_distinct(&[], &[&a, &b]).is_ok());
/// assert!(check_distinct(&[&a], &[&a]).is_err());
/// assert!(check_distinct(&[], &[&a, &dir.join(".").join("a.exr")]).is_err());
/// ```
pub fn check_distinct(inputs: &[&Path], outputs: &[&Path]) -> Result<()> {
    let mut seen: Vec<(std::path::PathBuf, &Path, bool)> = Vec::new();
    for (p, output) in inputs
        .iter()
        .map(|p| (*p, false))
        .chain(outputs.iter().map(|p| (*p, true)))
    {
        let Some(id) = identity(p) else { continue };
        if let Some((_, first, was_output)) = seen.iter().find(|(s, _, _)| *s == id) {
            if output {
                let what = if *was_output { "output" } else { "input" };
                return Err(Error::io(
                    p,
                    format!(
                        "is also the {what} {}: a run never overwrites its input or another of its outputs",
                        first.display()
                    ),
                ));
            }
            continue;
        }
        seen.push((id, p, output));
    }
    Ok(())
}

/// Direction pairs read from a `.npy` ([`read_direction_pairs`]).
#[derive(Clone, Debug)]
pub struct DirectionPairs {
    /// ω_i then ω_o per pair, unit length, f32.
    pub vectors: Vec<f32>,
    /// Pairs that had a vector of length other than 1 (normalised here).
    pub normalised: usize,
}

/// Most direction pairs one `--points` file holds.
pub const MAX_DIRECTION_PAIRS: u64 = crate::grid::MAX_PAIRS;

/// Reads an N×6 `.npy` of direction pairs (f32 or f64, C order): ω_i then ω_o in the local frame.
/// Vectors need not be unit length (they are normalised in f64 and counted); a zero, NaN or
/// infinite component is an error naming the pair.
pub fn read_direction_pairs(path: &Path) -> Result<DirectionPairs> {
    let name = path.display();
    let bad = |what: String| Error::invalid(format!("{name}: {what}"));
    let f = std::fs::File::open(path).map_err(|e| bad(format!("cannot open: {e}")))?;
    let npy = npyz::NpyFile::new(std::io::BufReader::new(f))
        .map_err(|e| bad(format!("not a .npy file: {e}")))?;
    let shape = npy.shape().to_vec();
    if shape.len() != 2 || shape[1] != 6 || shape[0] == 0 {
        return Err(bad(format!(
            "shape {shape:?}: direction pairs are N×6 (ω_i then ω_o), N ≥ 1"
        )));
    }
    if shape[0] > MAX_DIRECTION_PAIRS {
        return Err(bad(format!(
            "{} pairs are over the {MAX_DIRECTION_PAIRS} one file may hold",
            shape[0]
        )));
    }
    // Read as f64 (48 bytes a pair), kept as f32 vectors (24), made into records (44) and
    // evaluated into at least one RGB row (12): all of it within the budget before any is read.
    crate::grid::within_budget(
        &format!("{name}: {} direction pairs", shape[0]),
        u128::from(shape[0]) * 128,
    )?;
    if npy.order() != npyz::Order::C {
        return Err(bad("Fortran order: save the array in C order".into()));
    }
    let dtype = npy.dtype();
    let pairs = match dtype.descr().as_str() {
        "'<f4'" => direction_pairs(
            &npy.into_vec::<f32>()
                .map_err(|e| bad(format!("cannot read its f32 data: {e}")))?,
        ),
        "'<f8'" => direction_pairs(
            &npy.into_vec::<f64>()
                .map_err(|e| bad(format!("cannot read its f64 data: {e}")))?,
        ),
        d => return Err(bad(format!("dtype {d}: give float32 or float64"))),
    };
    pairs.map_err(|e| bad(e.to_string()))
}

/// `pairs` checked and made unit length on every core straight into fresh f32 vectors.
fn pairs_of<T: Copy + Into<f64> + Sync>(
    pairs: crate::grid::PairArrays<'_, T>,
) -> Result<DirectionPairs> {
    let (vectors, normalised) = pairs.to_vectors()?;
    Ok(DirectionPairs {
        vectors,
        normalised,
    })
}

/// Direction pairs from memory: `raw` holds N × 6 values (f32 or f64), ω_i then ω_o, checked and
/// normalised as [`read_direction_pairs`] does.
///
/// ```
/// let p = vkbrdf::io::direction_pairs(&[0.0, 0.0, 2.0, 0.0, 0.6, 0.8]).unwrap();
/// assert_eq!(p.vectors, vec![0.0, 0.0, 1.0, 0.0, 0.6, 0.8]);
/// assert_eq!(p.normalised, 1);
/// assert!(vkbrdf::io::direction_pairs(&[0.0; 6]).is_err());
/// ```
pub fn direction_pairs<T: Copy + Into<f64> + Sync>(raw: &[T]) -> Result<DirectionPairs> {
    pairs_of(crate::grid::PairArrays::interleaved(raw)?)
}

/// Direction pairs from two arrays of N × 3 values each (ω_i and ω_o, as a renderer holds them),
/// f32 or f64, checked and normalised as [`direction_pairs`] does, in one pass.
///
/// ```
/// let p = vkbrdf::io::direction_pairs_split(&[0.0f32, 0.0, 1.0], &[0.0f32, 0.6, 0.8]).unwrap();
/// assert_eq!(p.vectors, vec![0.0, 0.0, 1.0, 0.0, 0.6, 0.8]);
/// assert!(vkbrdf::io::direction_pairs_split(&[0.0f32; 3], &[0.0f32; 6]).is_err());
/// ```
pub fn direction_pairs_split<T: Copy + Into<f64> + Sync>(
    wi: &[T],
    wo: &[T],
) -> Result<DirectionPairs> {
    pairs_of(crate::grid::PairArrays::split(wi, wo)?)
}
