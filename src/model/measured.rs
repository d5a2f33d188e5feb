//! A measured material as the rest of the crate sees it: a table on the device, a header of
//! numbers the kernel reads, the define that selects its reconstruction, and its CPU twin. The
//! readers and reconstructions live in [`crate::measured`]; this is the interface between them and
//! the engine (which sits below them).

use std::sync::Arc;

/// What a measured format provides to be evaluated like any model.
pub trait Tabulated: Send + Sync + std::fmt::Debug {
    /// The format's name (`rgl`, `merl`).
    fn format(&self) -> &'static str;
    /// The define that selects the reconstruction in `user.comp` (`MEASURED_RGL`).
    fn define(&self) -> &'static str;
    /// Extra defines (a lookup option such as `MERL_TRILINEAR`).
    fn flags(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// Whether the reconstruction runs in f64 on a device with shaderFloat64 (`MEASURED_F64`):
    /// where f32 cannot keep the kernel within 1e-5 of its twin.
    fn wants_f64(&self) -> bool {
        false
    }
    /// Bytes of the table one evaluation gathers (what the bench's roofline counts beside the
    /// output it writes).
    fn gathered_bytes(&self) -> u32;
    /// The polar angles (radians) the table is resolved at in θi, where interpolation changes
    /// cell (an RGL file's θi nodes; empty where there are none to name).
    fn theta_nodes(&self) -> Vec<f64> {
        Vec::new()
    }
    /// The density (solid angle) of the file's own importance sampler at ω_o given ω_i, where it
    /// has one (an RGL file's luminance-warped VNDF).
    fn sample_pdf(&self, _wi: [f64; 3], _wo: [f64; 3]) -> Option<f64> {
        None
    }
    /// ω_o drawn by the file's own sampler for ω_i from a point `u` of the unit square, with its
    /// density; `None` where it has no sampler or the sample is lost below the horizon.
    fn sample(&self, _wi: [f64; 3], _u: [f64; 2]) -> Option<([f64; 3], f64)> {
        None
    }
    /// The header binding 0 holds: sizes and offsets into [`Tabulated::data`], as f32 (each an
    /// integer below 2²⁴, so exact).
    fn header(&self) -> Vec<f32>;
    /// The table binding 4 holds.
    fn data(&self) -> &[f32];
    /// The twin: f_r (no cosine) at unit vectors `wi`, `wo` (local frame, z the normal) in f64,
    /// from the same f32 table the kernel reads.
    fn eval(&self, wi: [f64; 3], wo: [f64; 3]) -> [f64; 3];
    /// Lines that describe the file (`models --file`): name and value.
    fn describe(&self) -> Vec<(String, String)>;
}

/// A measured file as a model.
#[derive(Clone, Debug)]
pub struct MeasuredModel {
    /// The file's path.
    pub path: String,
    /// The reconstruction.
    pub table: Arc<dyn Tabulated>,
}

impl PartialEq for MeasuredModel {
    fn eq(&self, other: &Self) -> bool {
        self.path == other.path && Arc::ptr_eq(&self.table, &other.table)
    }
}

impl serde::Serialize for MeasuredModel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("MeasuredModel", 2)?;
        st.serialize_field("path", &self.path)?;
        st.serialize_field("format", self.table.format())?;
        st.end()
    }
}

impl MeasuredModel {
    /// Bytes the table takes on the device.
    pub fn device_bytes(&self) -> u64 {
        (self.table.data().len() * 4 + self.table.header().len() * 4) as u64
    }
}
