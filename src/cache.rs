//! On-disk caches that make a second run start fast: compiled SPIR-V per (shader, variant, crate
//! version), and the driver's VkPipelineCache blob per device. Every file is checked before use — a
//! stale or corrupt one is ignored with a one-line warning, never trusted.
//!
//! Location: `$VKBRDF_CACHE_DIR`, else `$XDG_CACHE_HOME/vkbrdf`, else `~/.cache/vkbrdf`;
//! `VKBRDF_NO_CACHE=1` turns both caches off.

use std::hash::{Hash, Hasher};
use std::path::PathBuf;

/// The cache folder, or None when caching is off or no folder can be found.
pub fn dir() -> Option<PathBuf> {
    if std::env::var("VKBRDF_NO_CACHE").is_ok_and(|v| v == "1") {
        return None;
    }
    let base = std::env::var_os("VKBRDF_CACHE_DIR")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CACHE_HOME").map(|x| PathBuf::from(x).join("vkbrdf")))
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/vkbrdf")))?;
    std::fs::create_dir_all(&base).ok()?;
    Some(base)
}

fn key_hash(parts: &[&str]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    env!("CARGO_PKG_VERSION").hash(&mut h);
    for p in parts {
        p.hash(&mut h);
    }
    h.finish()
}

const SPV_MAGIC: &[u8; 8] = b"VKBRDFSV";

/// A cached SPIR-V module for this exact source text and defines, if a valid one exists.
pub fn load_spirv(source: &str, defines: &str) -> Option<Vec<u32>> {
    let path = dir()?.join(format!("spirv-{:016x}.bin", key_hash(&[source, defines])));
    let bytes = std::fs::read(&path).ok()?;
    let valid = bytes.len() > 16
        && &bytes[..8] == SPV_MAGIC
        && (bytes.len() - 16) % 4 == 0
        && u64::from_le_bytes(bytes[8..16].try_into().ok()?) == key_hash(&[source, defines]);
    if !valid {
        eprintln!(
            "vkbrdf: warning: ignoring corrupt SPIR-V cache file {}",
            path.display()
        );
        return None;
    }
    let words: Vec<u32> = bytes[16..]
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // SPIR-V magic number.
    (words.first() == Some(&0x0723_0203)).then_some(words)
}

/// Stores a SPIR-V module (best effort: a cache that cannot be written is skipped).
pub fn store_spirv(source: &str, defines: &str, words: &[u32]) {
    let Some(d) = dir() else { return };
    let h = key_hash(&[source, defines]);
    let mut bytes = Vec::with_capacity(16 + words.len() * 4);
    bytes.extend_from_slice(SPV_MAGIC);
    bytes.extend_from_slice(&h.to_le_bytes());
    bytes.extend_from_slice(bytemuck::cast_slice(words));
    let _ = crate::output::write_bytes(&d.join(format!("spirv-{h:016x}.bin")), &bytes);
}

const PC_MAGIC: &[u8; 8] = b"VKBRDFPC";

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

/// One file per device and driver build, so two drivers of one device (Mesa 25 and the Mesa 26
/// runtime, say) keep their caches instead of replacing each other's.
fn pc_path(id: &DeviceIdentity) -> Option<PathBuf> {
    let uuid: String = id.uuid[..8].iter().map(|b| format!("{b:02x}")).collect();
    Some(dir()?.join(format!(
        "pipelines-{:08x}-{:08x}-{:08x}-{uuid}.bin",
        id.vendor_id, id.device_id, id.driver_version
    )))
}

/// Our header: magic, crate version, device identity; then the driver's blob.
fn pc_header(id: &DeviceIdentity) -> Vec<u8> {
    let mut h = Vec::new();
    h.extend_from_slice(PC_MAGIC);
    let v = env!("CARGO_PKG_VERSION").as_bytes();
    h.extend_from_slice(&(v.len() as u32).to_le_bytes());
    h.extend_from_slice(v);
    for x in [id.vendor_id, id.device_id, id.driver_version] {
        h.extend_from_slice(&x.to_le_bytes());
    }
    h.extend_from_slice(&id.uuid);
    h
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

/// The cached blob for this device if it is valid; a stale or corrupt file gives a warning.
pub fn load_pipeline_cache(id: &DeviceIdentity) -> Option<Vec<u8>> {
    let path = pc_path(id)?;
    let bytes = std::fs::read(&path).ok()?;
    let header = pc_header(id);
    if bytes.len() <= header.len() || bytes[..header.len()] != header[..] {
        eprintln!(
            "vkbrdf: warning: ignoring pipeline cache {} (written by another driver, device or vkbrdf version, or corrupt)",
            path.display()
        );
        return None;
    }
    let blob = bytes[header.len()..].to_vec();
    if !blob_matches(&blob, id) {
        eprintln!(
            "vkbrdf: warning: ignoring pipeline cache {} (its Vulkan header does not match this device)",
            path.display()
        );
        return None;
    }
    Some(blob)
}

/// Stores the driver's blob for this device (best effort).
pub fn store_pipeline_cache(id: &DeviceIdentity, blob: &[u8]) {
    let Some(path) = pc_path(id) else { return };
    if !blob_matches(blob, id) {
        return;
    }
    let mut bytes = pc_header(id);
    bytes.extend_from_slice(blob);
    let _ = crate::output::write_bytes(&path, &bytes);
}
