//! What vkbrdf measures on top of the engine: parity against the f64 twin, the physical checks, the
//! albedo tables' files and errors, the stability suite, the cost report, culling, throughput and
//! the per-term probe. Each takes an [`crate::Evaluator`] and returns a plain report.

pub mod bench;
pub mod chi2;
pub mod cost;
pub mod cull;
pub mod distance;
pub mod lut;
pub mod math64;
pub mod parity;
pub mod physics;
pub mod probe;
pub(crate) mod stats;
pub mod stress;
