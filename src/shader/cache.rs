//! The on-disk SPIR-V cache, which makes a second run start fast: one file per compiled module,
//! keyed by the crate version, the entry point, the optimiser setting, the whole embedded source
//! tree and the preamble. A file is checked whole before use (header, key, length and a hash of
//! its body); a stale or corrupt one is ignored with a warning and replaced, never trusted.

use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

use crate::error::{WarnFn, warn};

/// A folder of cached SPIR-V modules.
#[derive(Clone)]
pub struct SpirvCache {
    dir: PathBuf,
    warn: Option<WarnFn>,
}

const SPV_MAGIC: &[u8; 8] = b"VKBRDFS2";
/// Magic, key, body hash, word count.
const HEADER: usize = 32;

/// A hash of `parts`, prefixed by the crate version (a new version never reads an old file).
pub(crate) fn key_hash(parts: &[&[u8]]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    env!("CARGO_PKG_VERSION").hash(&mut h);
    for p in parts {
        p.hash(&mut h);
    }
    h.finish()
}

impl SpirvCache {
    /// A cache in `dir`, created if missing; `None` when it cannot be.
    pub fn new(dir: &Path, warn: Option<WarnFn>) -> Option<SpirvCache> {
        std::fs::create_dir_all(dir).ok()?;
        Some(SpirvCache {
            dir: dir.to_path_buf(),
            warn,
        })
    }

    fn path(&self, key: u64) -> PathBuf {
        self.dir.join(format!("spirv-{key:016x}.bin"))
    }

    /// The cached module for `key`, if a file for it exists and is whole.
    pub fn load(&self, key: u64) -> Option<Vec<u32>> {
        let path = self.path(key);
        let bytes = std::fs::read(&path).ok()?;
        let words = decode(&bytes, key);
        if words.is_none() {
            warn(
                self.warn.as_ref(),
                &format!("ignoring corrupt SPIR-V cache file {}", path.display()),
            );
        }
        words
    }

    /// Stores a module (best effort: a cache that cannot be written is skipped).
    pub fn store(&self, key: u64, words: &[u32]) {
        let body: &[u8] = bytemuck::cast_slice(words);
        let mut bytes = Vec::with_capacity(HEADER + body.len());
        bytes.extend_from_slice(SPV_MAGIC);
        bytes.extend_from_slice(&key.to_le_bytes());
        bytes.extend_from_slice(&key_hash(&[body]).to_le_bytes());
        bytes.extend_from_slice(&(words.len() as u64).to_le_bytes());
        bytes.extend_from_slice(body);
        let _ = crate::vk::write_atomic(&self.path(key), &bytes);
    }

    /// Removes the file for `key` (a module the driver rejected).
    pub(crate) fn evict(&self, key: u64) {
        let _ = std::fs::remove_file(self.path(key));
    }
}

/// The words of a cache file for `key`, or `None` unless magic, key, length, body hash and the
/// SPIR-V magic number all check out.
pub fn decode(bytes: &[u8], key: u64) -> Option<Vec<u32>> {
    let field = |k: usize| -> Option<u64> {
        Some(u64::from_le_bytes(
            bytes.get(8 * k..8 * k + 8)?.try_into().ok()?,
        ))
    };
    if bytes.get(..8)? != SPV_MAGIC || field(1)? != key {
        return None;
    }
    let n = usize::try_from(field(3)?).ok()?;
    let body = bytes.get(HEADER..)?;
    if body.len() != n.checked_mul(4)? || field(2)? != key_hash(&[body]) {
        return None;
    }
    let words: Vec<u32> = body
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    (words.first() == Some(&0x0723_0203)).then_some(words)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_used_only_when_whole() {
        let dir = tempfile::tempdir().unwrap();
        let c = SpirvCache::new(dir.path(), None).unwrap();
        let words = vec![0x0723_0203, 1, 2, 3, 4];
        c.store(7, &words);
        assert_eq!(c.load(7), Some(words.clone()));
        assert_eq!(c.load(8), None);
        let bytes = std::fs::read(c.path(7)).unwrap();
        for bit in [HEADER * 8 + 40, HEADER * 8 + 150, 70] {
            let mut b = bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            assert_eq!(decode(&b, 7), None, "bit {bit} flipped");
        }
        assert_eq!(decode(&bytes[..bytes.len() - 4], 7), None);
        assert_eq!(decode(&[], 7), None);
    }
}
