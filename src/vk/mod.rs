//! The Vulkan runtime, the host-memory advice of [`host`] and the bounded child process of
//! [`child`]: the only module with `unsafe`.
//! Split by object as wgpu-hal does: the instance and device choice ([`DeviceInfo`],
//! [`DeviceSelector`]), the open device ([`Gpu`]), buffers ([`Buffer`], [`Bind`]), pipelines
//! ([`Pipeline`]), one dispatch (`command.rs`), the translations of Vulkan enums (`conv.rs`), the
//! pipeline-cache file, and fault injection for tests ([`fault`]). Every handle is owned by one RAII
//! value; the private `Shared` is dropped last, after every buffer and pipeline that holds it.

pub mod child;
mod command;
mod conv;
mod device;
pub mod fault;
pub mod host;
mod instance;
mod memory;
mod pipeline;
mod pipeline_cache;

use ash::vk;

use crate::error::Error;
pub use conv::DeviceKind;
pub use device::{Gpu, GpuOptions, open_devices};
pub use fault::FaultPlan;
pub use instance::{
    DeviceInfo, DeviceSelector, list_devices, validation_layer_installed, validation_message_count,
};
pub use memory::{Bind, Buffer, BufferUse, HostImport};
pub use pipeline::{Binding, Pipeline};
pub(crate) use pipeline_cache::write_atomic;
pub use pipeline_cache::{DeviceIdentity, blob_matches};

/// How long a fence wait may take before the run is reported as hung.
pub const FENCE_TIMEOUT_S: u64 = 120;

/// The error of a failed Vulkan call, naming it.
fn vkerr(call: &'static str) -> impl FnOnce(vk::Result) -> Error {
    move |result| Error::Vk { call, result }
}
