//! The CPU twin: the same functions as `shaders/brdf/*.glsl`, file for file and name for name,
//! generic over f32 (mirrors the GPU) and f64 (the reference).

pub mod brdf;
pub mod cell;
pub mod common;
pub mod dfg;
pub mod diffuse;
pub mod fresnel;
pub mod geometry;
pub mod lut;
pub mod multiscatter;
pub mod ndf;
pub mod phong;
pub mod real;
pub mod sample;
pub mod visibility;
pub mod ward;

pub use real::{Real, Rgb};
