//! The library's one error type. Every variant renders as a single line a user can act on.

use std::path::PathBuf;

/// Everything that can go wrong in vkbrdf.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The Vulkan loader library could not be opened.
    #[error(
        "no Vulkan loader (libvulkan.so.1): {0}; install it with `apt-get install libvulkan1 mesa-vulkan-drivers`"
    )]
    NoLoader(String),
    /// The loader found no usable Vulkan 1.2 device.
    #[error(
        "no Vulkan 1.2 device found{0}; install a driver (for a CPU device: `apt-get install mesa-vulkan-drivers`)"
    )]
    NoDevice(String),
    /// `--device` did not match any device.
    #[error("no Vulkan device matches `{wanted}`; available: {available}")]
    DeviceNotFound {
        /// What the user asked for.
        wanted: String,
        /// The devices that exist, as `INDEX: NAME`.
        available: String,
    },
    /// A Vulkan call failed.
    #[error("Vulkan call {call} failed: {result:?}{}", if *result == ash::vk::Result::ERROR_DEVICE_LOST { " (the device was lost: the driver reset or crashed; results of this run are incomplete and were not written)" } else { "" })]
    Vk {
        /// The failing entry point.
        call: &'static str,
        /// Its result code.
        result: ash::vk::Result,
    },
    /// A fence wait ran past its timeout.
    #[error(
        "GPU work did not finish within {0} s (fence wait timed out; the device was abandoned)"
    )]
    Timeout(u64),
    /// The caller's cancel flag ([`crate::EvalOptions::cancel`]) was set: the run stopped before
    /// its next dispatch.
    #[error("cancelled: the run stopped before its next dispatch")]
    Cancelled,
    /// gpu-allocator refused an allocation.
    #[error("GPU memory allocation of {bytes} bytes for {what} failed: {msg}")]
    Alloc {
        /// What the buffer was for.
        what: &'static str,
        /// Requested size.
        bytes: u64,
        /// The allocator's message.
        msg: String,
    },
    /// shaderc rejected a shader.
    #[error("shader {name} (variant {variant}) failed to compile: {log}")]
    Shader {
        /// Shader file name.
        name: String,
        /// The variant key.
        variant: String,
        /// Compiler log, folded to one line.
        log: String,
    },
    /// A model, parameter or grid was rejected.
    #[error("{0}")]
    Invalid(String),
    /// A size over the memory budget ([`crate::grid::memory_budget`]); nothing was allocated.
    #[error("{0}")]
    OverBudget(String),
    /// File I/O failed.
    #[error("{path}: {msg}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }
    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        Error::Io {
            path: path.into(),
            msg: e.to_string(),
        }
    }
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Where the library sends a warning it recovers from (a stale cache file, say): the CLI prints
/// it; a library user decides. Without one, warnings are dropped.
pub type WarnFn = std::sync::Arc<dyn Fn(&str) + Send + Sync>;

/// Sends `msg` to `warn`, if there is one.
pub(crate) fn warn(warn: Option<&WarnFn>, msg: &str) {
    if let Some(w) = warn {
        w(msg);
    }
}
