//! The driver's VkPipelineCache blob on disk, one file per device and driver build, so a second run
//! creates its pipelines fast. A file is checked before use (our header, then the Vulkan header
//! against this device); a stale or corrupt one is ignored with a warning, never trusted.

use std::hash::{Hash, Hasher};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{WarnFn, warn};

/// Identity of a device for the pipeline cache: vendor, device, driver version and pipeline-cache UUID.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceIdentity {
    /// VkPhysicalDeviceProperties::vendorID.
    pub vendor_id: u32,
    /// deviceID.
    pub device_id: u32,
    /// driverVersion.
    pub driver_version: u32,
    /// pipelineCacheUUID.
    pub uuid: [u8; 16],
}

const PC_MAGIC: &[u8; 8] = b"VKBRDFP2";

/// The pipeline-cache file of one device in a cache folder.
pub(super) struct PipelineCacheFile {
    path: PathBuf,
    id: DeviceIdentity,
    warn: Option<WarnFn>,
}

fn body_hash(blob: &[u8]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    blob.hash(&mut h);
    h.finish()
}

impl PipelineCacheFile {
    /// The file for `id` in `dir` (created if missing); `None` when the folder cannot be made.
    pub(super) fn new(dir: &Path, id: DeviceIdentity, warn: Option<WarnFn>) -> Option<Self> {
        std::fs::create_dir_all(dir).ok()?;
        let uuid: String = id.uuid[..8].iter().map(|b| format!("{b:02x}")).collect();
        // One file per device and driver build: two drivers of one device (Mesa 25 and the Mesa 26
        // runtime, say) keep their caches instead of replacing each other's.
        let path = dir.join(format!(
            "pipelines-{:08x}-{:08x}-{:08x}-{uuid}.bin",
            id.vendor_id, id.device_id, id.driver_version
        ));
        Some(PipelineCacheFile { path, id, warn })
    }

    /// Our header: magic, crate version, device identity, a hash of the blob; then the blob.
    fn header(&self, blob: &[u8]) -> Vec<u8> {
        let mut h = Vec::new();
        h.extend_from_slice(PC_MAGIC);
        let v = env!("CARGO_PKG_VERSION").as_bytes();
        h.extend_from_slice(&(v.len() as u32).to_le_bytes());
        h.extend_from_slice(v);
        for x in [self.id.vendor_id, self.id.device_id, self.id.driver_version] {
            h.extend_from_slice(&x.to_le_bytes());
        }
        h.extend_from_slice(&self.id.uuid);
        h.extend_from_slice(&body_hash(blob).to_le_bytes());
        h
    }

    /// The cached blob if the file is valid for this device; a stale or corrupt file warns.
    pub(super) fn load(&self) -> Option<Vec<u8>> {
        let bytes = std::fs::read(&self.path).ok()?;
        let blob = decode(&bytes, |b| self.header(b));
        match &blob {
            Some(b) if blob_matches(b, &self.id) => {}
            _ => {
                warn(
                    self.warn.as_ref(),
                    &format!(
                        "ignoring pipeline cache {} (written by another driver, device or vkbrdf version, or corrupt)",
                        self.path.display()
                    ),
                );
                return None;
            }
        }
        blob
    }

    /// Stores the driver's blob (best effort).
    pub(super) fn store(&self, blob: &[u8]) {
        if !blob_matches(blob, &self.id) {
            return;
        }
        let mut bytes = self.header(blob);
        bytes.extend_from_slice(blob);
        let _ = write_atomic(&self.path, &bytes);
    }
}

/// Writes a cache file beside `path` and renames it into place, so a reader never sees half a
/// file (the SPIR-V cache writes its files the same way).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(".vkbrdf-partial-")
        .tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map(|_| ()).map_err(|e| e.error)
}

/// The blob of a file whose header (as `header` of the blob gives it) matches.
fn decode(bytes: &[u8], header: impl Fn(&[u8]) -> Vec<u8>) -> Option<Vec<u8>> {
    // The header's length does not depend on the blob; its hash field does.
    let n = header(&[]).len();
    let blob = bytes.get(n..).filter(|b| !b.is_empty())?;
    (bytes[..n] == header(blob)[..]).then(|| blob.to_vec())
}

/// Checks the Vulkan header at the start of a pipeline-cache blob (VkPipelineCacheHeaderVersionOne:
/// length ≥ 32, version 1, vendor, device, UUID).
pub fn blob_matches(blob: &[u8], id: &DeviceIdentity) -> bool {
    if blob.len() < 32 {
        return false;
    }
    let u = |o: usize| u32::from_le_bytes([blob[o], blob[o + 1], blob[o + 2], blob[o + 3]]);
    u(0) >= 32
        && u(4) == 1
        && u(8) == id.vendor_id
        && u(12) == id.device_id
        && blob[16..32] == id.uuid
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flipped_bit_anywhere_is_rejected() {
        let id = DeviceIdentity {
            vendor_id: 0x10005,
            device_id: 0,
            driver_version: 7,
            uuid: [3; 16],
        };
        let dir = tempfile::tempdir().unwrap();
        let f = PipelineCacheFile::new(dir.path(), id, None).unwrap();
        let mut blob = vec![0u8; 64];
        blob[0] = 32;
        blob[4] = 1;
        blob[8..12].copy_from_slice(&id.vendor_id.to_le_bytes());
        blob[16..32].copy_from_slice(&id.uuid);
        blob[40] = 9;
        f.store(&blob);
        assert_eq!(f.load(), Some(blob.clone()));
        let bytes = std::fs::read(&f.path).unwrap();
        for i in [0, 20, bytes.len() - 1, bytes.len() - 30] {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            std::fs::write(&f.path, &b).unwrap();
            assert_eq!(f.load(), None, "byte {i} flipped");
        }
    }
}
