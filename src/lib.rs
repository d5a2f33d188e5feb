//! # vkbrdf
//!
//! A headless Vulkan compute BRDF evaluator. A [`Model`] (which term fills each role, plus its
//! numbers) is resolved once into a [`Material`] and evaluated over a [`Grid`] of
//! (θi, θo, φ, roughness) on any Vulkan 1.2 device with raw ash compute pipelines, and on a CPU twin
//! in f64 that serves as the reference.
//!
//! ```
//! use vkbrdf::{Grid, Material, Model};
//! let model = Model::parse("diffuse=lambert,d=ggx,g=smith-correlated,f=schlick").unwrap();
//! let grid = Grid::parse("0:90:4", "0:90:4", "0:360:4", "0.5").unwrap();
//! // CPU f64 reference at the f32-rounded direction tables the GPU also reads:
//! let m = Material::new(&model).unwrap();
//! let values: Vec<f64> = vkbrdf::eval_cpu(&m, &grid, &vkbrdf::rounded_dirs(&grid));
//! assert_eq!(values.len(), grid.points() * 3);
//! assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0));
//! ```
//!
//! GPU evaluation goes through an [`Evaluator`] opened with [`EvalOptions`] (lavapipe works):
//! [`Evaluator::prepare`] resolves a model (building the albedo table a multiple-scattering
//! variant reads), then [`Evaluator::eval`] evaluates into a fresh array,
//! [`Evaluator::eval_into`] into the caller's, [`Evaluator::stream`] chunk by chunk, and, for
//! sweeps over grids of one size, [`Evaluator::eval_in_place`] into a [`DeviceArray`] the kernel
//! writes directly.
//!
//! ```no_run
//! use vkbrdf::{EvalOptions, Evaluator, Grid, Model};
//! let ev = Evaluator::new(&EvalOptions::default())?;
//! let ue4 = ev.prepare(&Model::preset("ue4")?)?;
//! let run = ev.eval(&ue4, &Grid::default_grid())?;
//! let report = vkbrdf::analysis::parity::run(&ev, &ue4, &Grid::default_grid())?;
//! assert!(report.pass, "max rel err {}", report.max_rel_err);
//! # let _ = run;
//! # Ok::<(), vkbrdf::Error>(())
//! ```
//!
//! Layers, each importing only those before it (`docs/architecture.md`, checked by
//! `tests/architecture.rs`): [`model`], [`grid`], [`cpu`] (data and the twin); [`vk`], [`shader`],
//! [`kernels`] (the device); [`engine`]; [`measured`]; [`fit`]; [`analysis`]; [`io`], [`plot`],
//! [`views`]; [`serve`] (the explorer's server and the report page).

#![warn(missing_docs)]
#![deny(unsafe_code)]

pub mod analysis;
pub mod cpu;
pub mod engine;
pub mod error;
pub mod fit;
pub mod grid;
pub mod io;
pub mod kernels;
pub mod measured;
pub mod model;
pub mod plot;
pub mod serve;
pub mod shader;
pub mod views;
#[allow(unsafe_code)]
pub mod vk;

pub use engine::{
    Backend, DeviceArray, EvalOptions, Evaluator, GpuRun, Material, eval_cpu, rounded_dirs,
    try_eval_cpu,
};
pub use error::{Error, Result};
pub use grid::Grid;
pub use model::Model;
