//! Files in and out: atomic outputs, `.npy` with its sidecar, EXR, PNG, MERL, scene files. Nothing
//! read is trusted before it is checked.

pub mod brdf;
pub mod exr;
pub mod lut;
pub mod merl;
mod output;
pub mod png;
pub mod scene;
pub mod sidecar;

pub use output::*;
