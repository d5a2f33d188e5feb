//! # vkbrdf
//!
//! A headless Vulkan compute BRDF evaluator. A [`Model`] (which term fills each role, plus its
//! numbers) is evaluated over a [`Grid`] of (θi, θo, φ, roughness) on any Vulkan 1.2 device with raw
//! ash compute pipelines, and on a CPU twin in f64 that serves as the reference.
//!
//! ```
//! use vkbrdf::{Grid, Model};
//! let model = Model::parse("diffuse=lambert,d=ggx,g=smith-correlated,f=schlick").unwrap();
//! let grid = Grid::default_grid();
//! // CPU f64 reference at the f32-rounded direction tables the GPU also reads:
//! let small = vkbrdf::grid::Grid::new(
//!     vkbrdf::grid::Axis::parse("theta-i", "0:90:4", false, (0.0, 90.0)).unwrap(),
//!     vkbrdf::grid::Axis::parse("theta-o", "0:90:4", false, (0.0, 90.0)).unwrap(),
//!     vkbrdf::grid::Axis::parse("phi", "0:360:4", false, (0.0, 360.0)).unwrap(),
//!     &[0.5], false).unwrap();
//! let values: Vec<f64> = vkbrdf::eval::eval_cpu(&model, &small, &vkbrdf::eval::rounded_dirs(&small));
//! assert_eq!(values.len(), small.points() * 3);
//! assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0));
//! # let _ = grid;
//! ```
//!
//! GPU evaluation goes through [`eval::Evaluator`], which needs a Vulkan device (lavapipe works):
//! [`Evaluator::eval`] into a fresh array, [`Evaluator::eval_into`] into the caller's,
//! [`Evaluator::stream`] chunk by chunk, and, for sweeps over grids of one size,
//! [`Evaluator::eval_in_place`] into a [`DeviceArray`] the kernel writes directly.

#![warn(missing_docs)]
#![deny(unsafe_code)]

pub mod bench;
pub mod cache;
pub mod cost;
pub mod cpu;
pub mod cull;
pub mod error;
pub mod eval;
pub mod grid;
pub mod lut;
pub mod merl;
pub mod model;
pub mod output;
pub mod parity;
pub mod physics;
pub mod probe;
pub mod scene;
pub mod shader;
pub mod slice;
pub mod stress;
#[allow(unsafe_code)]
pub mod vk;

pub use error::{Error, Result};
pub use eval::{Backend, DeviceArray, Evaluator};
pub use grid::Grid;
pub use model::Model;
