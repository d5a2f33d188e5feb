//! Everything a caller may tune about an [`Evaluator`](super::Evaluator), as one value: the library
//! reads no environment variable (the CLI maps the documented `VKBRDF_*` variables onto this).

use std::path::PathBuf;
use std::sync::Arc;

use super::tuning::OutputStores;
use crate::error::WarnFn;
use crate::vk::{DeviceSelector, FaultPlan};

/// Receives the progress of a long evaluation: points done and points in all.
pub type ProgressFn = Arc<dyn Fn(u64, u64) + Send + Sync>;

/// How an evaluator opens its device and runs its dispatches. `Default` is a GPU if present, else a
/// CPU device, with every measured default and no disk cache.
///
/// ```
/// use vkbrdf::EvalOptions;
/// let opts = EvalOptions {
///     chunk_bytes: Some(1 << 20), // force chunking, as the tests do
///     ..EvalOptions::default()
/// };
/// assert!(opts.stores.is_none());
/// ```
#[derive(Clone, Default)]
pub struct EvalOptions {
    /// Which device to open.
    pub device: DeviceSelector,
    /// The Khronos validation layer (with synchronisation validation), when it is installed.
    pub validation: bool,
    /// A lower cap on one dispatch's output bytes (at least one invocation's worth); `None` is the
    /// device's binding range within a 256 MiB budget.
    pub chunk_bytes: Option<usize>,
    /// The output store form; `None` picks the one measured faster on the device.
    pub stores: Option<OutputStores>,
    /// Workgroup size of the evaluation kernels (8 … 1024, a power of two); `None` is 64.
    pub local_size: Option<usize>,
    /// Folder of the SPIR-V and pipeline caches; `None` keeps none.
    pub cache_dir: Option<PathBuf>,
    /// Fill every output buffer with NaN bits before each dispatch, so a kernel that leaves part of
    /// its output unwritten reads back NaN instead of a previous run's values (tests).
    pub poison_output: bool,
    /// Copy a caller's direction arrays to the device even where it could read them where they
    /// lie (VK_EXT_external_memory_host; `Evaluator::eval_pairs`): the copy's side of an A/B.
    pub copy_pairs: bool,
    /// Faults to inject (tests).
    pub faults: FaultPlan,
    /// Where warnings go (a corrupt cache file, say); `None` drops them.
    pub on_warning: Option<WarnFn>,
    /// Where the progress of work split into several dispatches goes; `None` reports none.
    pub on_progress: Option<ProgressFn>,
    /// Seconds one dispatch may run before the device is abandoned (a user shader that never
    /// ends); `None` is [`crate::vk::FENCE_TIMEOUT_S`].
    pub fence_timeout_s: Option<u64>,
    /// A flag the caller sets to stop a long run (an interrupt): every later dispatch fails with
    /// [`crate::Error::Cancelled`]; the caller clears it before the next run.
    pub cancel: Option<Arc<std::sync::atomic::AtomicBool>>,
}

impl std::fmt::Debug for EvalOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EvalOptions")
            .field("device", &self.device)
            .field("validation", &self.validation)
            .field("chunk_bytes", &self.chunk_bytes)
            .field("stores", &self.stores)
            .field("local_size", &self.local_size)
            .field("cache_dir", &self.cache_dir)
            .field("poison_output", &self.poison_output)
            .field("copy_pairs", &self.copy_pairs)
            .field("faults", &!self.faults.is_empty())
            .field("fence_timeout_s", &self.fence_timeout_s)
            .field("cancel", &self.cancel.is_some())
            .finish_non_exhaustive()
    }
}
