//! Every compute shader described once: a [`KernelSpec`] names its entry point, the buffers the
//! host binds and its typed push block. The binding kinds and the push block's size are read back
//! from the compiled SPIR-V ([`KernelSpec::layout`]), so a shader and its host side cannot drift
//! apart silently; `tests/layout.rs` checks each push block's member offsets against its Pod.

use crate::error::{Error, Result};
use crate::shader::interface;
use crate::vk::Binding;

/// A compute shader's host-side interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelSpec {
    /// Entry point, a path in `shaders/`.
    pub entry: &'static str,
    /// Buffers the host binds at set 0, bindings `0..bindings`.
    pub bindings: u32,
    /// Bytes of the Rust push block.
    pub push_size: u32,
}

impl KernelSpec {
    const fn new<P: bytemuck::Pod>(entry: &'static str, bindings: u32) -> KernelSpec {
        KernelSpec {
            entry,
            bindings,
            push_size: std::mem::size_of::<P>() as u32,
        }
    }

    /// The pipeline layout of `spirv`, a module compiled from this kernel, with `bindings` buffers
    /// bound (at least [`KernelSpec::bindings`]): each binding's kind as the module declares it; a
    /// binding the module does not use (the optimiser removed it) is a storage buffer. An error
    /// when the module's push block is larger than the Rust one or it uses a binding the host
    /// does not bind.
    pub fn layout(&self, spirv: &[u32], bindings: u32) -> Result<Vec<Binding>> {
        let iface = interface(spirv)?;
        let bad = |what: String| Error::Shader {
            name: self.entry.to_string(),
            variant: String::new(),
            log: what,
        };
        if iface.push_size > self.push_size {
            return Err(bad(format!(
                "its push block is {} bytes, the host's {}",
                iface.push_size, self.push_size
            )));
        }
        let n = bindings.max(self.bindings);
        let mut kinds = vec![Binding::Storage; n as usize];
        for (b, kind) in iface.bindings {
            *kinds
                .get_mut(b as usize)
                .ok_or_else(|| bad(format!("it uses binding {b}, the host binds {n}")))? = kind;
        }
        Ok(kinds)
    }
}

/// Push constants of `eval.comp`, `user.comp`, `catalogue64.comp` and `bench_lambert.comp` (twin
/// of their `Push`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EvalPush {
    /// First direction pair of the chunk.
    pub dir_offset: u32,
    /// Direction pairs in the chunk.
    pub dir_count: u32,
    /// First roughness of the chunk.
    pub rough_offset: u32,
    /// Roughness values in the chunk.
    pub rough_count: u32,
    /// θi count.
    pub n_ti: u32,
    /// θo count.
    pub n_to: u32,
    /// φ count.
    pub n_phi: u32,
    /// Invocations per workgroup row (x extent × local size).
    pub row_invocations: u32,
}

/// Push constants of `albedo.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct AlbedoPush {
    /// μ values.
    pub n_mu: u32,
    /// Roughness values.
    pub n_rough: u32,
    /// Scrambled replicas.
    pub replicas: u32,
    /// Samples per part of a replica.
    pub samples: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// Scramble seed.
    pub seed: u32,
    /// Parts per replica.
    pub parts: u32,
    /// First task of this dispatch.
    pub id_offset: u32,
    /// Tasks in this dispatch.
    pub count: u32,
}

/// Push constants of `probe.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ProbePush {
    /// Samples.
    pub count: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// Which term.
    pub term: u32,
}

/// Push constants of `roofline_fma.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FmaPush {
    /// Invocations.
    pub count: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// FMA iterations per invocation.
    pub iters: u32,
}

/// Push constants of `roofline_write.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WritePush {
    /// Invocations.
    pub count: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// Planes written per invocation.
    pub per: u32,
}

/// Push constants of `chi2.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Chi2Push {
    /// ω_i (unit) and α.
    pub v_alpha: [f32; 4],
    /// Invocations in this dispatch.
    pub count: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// Samples per invocation.
    pub per: u32,
    /// First sample index of this dispatch.
    pub first: u32,
    /// Hash seed.
    pub seed: u32,
    /// The sampler (`analysis::chi2::Sampler`).
    pub which: u32,
    /// Cells in cos θ over [-1, 1].
    pub res_cos: u32,
    /// Cells in φ over [0, 2π).
    pub res_phi: u32,
    /// The sampler's second parameter: α_y of the anisotropic samplers (α_x is `v_alpha.w`), γ of
    /// GTR, the mixture's weight.
    pub second: f32,
    /// The mixture's lobe's second parameter (its α_y or γ).
    pub third: f32,
}

/// The evaluation kernel: params, direction tables, roughness table, output, albedo table (and
/// output parts 1.. at bindings 5.. with `OUT_PARTS`).
pub const EVAL: KernelSpec = KernelSpec::new::<EvalPush>("eval.comp", 5);
/// The hand-written Lambert kernel of the benchmark, with `eval.comp`'s interface.
pub const BENCH_LAMBERT: KernelSpec = KernelSpec::new::<EvalPush>("bench_lambert.comp", 5);
/// The white-furnace integrator: params, μ table, roughness table, partial sums, albedo table,
/// the lobe's share of the samples per node.
pub const ALBEDO: KernelSpec = KernelSpec::new::<AlbedoPush>("albedo.comp", 6);
/// The per-term probe: arguments, results.
pub const PROBE: KernelSpec = KernelSpec::new::<ProbePush>("probe.comp", 2);
/// The FMA roofline probe: output.
pub const ROOFLINE_FMA: KernelSpec = KernelSpec::new::<FmaPush>("roofline_fma.comp", 1);
/// The write-bandwidth roofline probe: output.
pub const ROOFLINE_WRITE: KernelSpec = KernelSpec::new::<WritePush>("roofline_write.comp", 1);

/// A user BRDF file in f32 (`USER_F64`: f64), with `eval.comp`'s interface (the albedo table
/// unused).
pub const USER: KernelSpec = KernelSpec::new::<EvalPush>("user.comp", 5);
/// The catalogue's terms built at f64 (the `brdf/` tree promoted, `math64.glsl`): params (the f32
/// block), f64 direction tables, f64 roughness table, f64 output.
pub const CATALOGUE64: KernelSpec = KernelSpec::new::<EvalPush>("catalogue64.comp", 4);
/// One f64 math function over a list of arguments: arguments, results.
pub const MATH64: KernelSpec = KernelSpec::new::<ProbePush>("math64.comp", 2);

/// The χ² sampler: the histogram (cells, then the NaN and rejected counters).
pub const CHI2: KernelSpec = KernelSpec::new::<Chi2Push>("chi2.comp", 1);

/// The χ² harness for a measured file's own sampler (`MEASURED_RGL`): the histogram, the file's
/// header, two unused bindings, and its table at binding 4 (where `user.comp` reads it).
pub const CHI2_MEASURED: KernelSpec = KernelSpec::new::<Chi2Push>("chi2.comp", 5);

/// The split-sum DFG table by quadrature: its output (a vec2 per texel).
pub const DFG: KernelSpec = KernelSpec::new::<DfgPush>("dfg.comp", 1);

/// `dfg.comp`'s push block.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DfgPush {
    /// Texels along μ.
    pub n_mu: u32,
    /// Texels along perceptual roughness.
    pub n_r: u32,
    /// Quadrature panels per axis (8 × 8 points each).
    pub panels: u32,
    /// Texels in this dispatch.
    pub count: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// First texel of this dispatch.
    pub first: u32,
}

/// The albedo quadrature (the multiple-scattering tables): params, μ nodes, roughness, output.
pub const ALBEDO_QUAD: KernelSpec = KernelSpec::new::<AlbedoQuadPush>("albedo_quad.comp", 4);

/// `albedo_quad.comp`'s push block.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct AlbedoQuadPush {
    /// μ nodes per roughness row.
    pub n_mu: u32,
    /// Roughness rows.
    pub n_rough: u32,
    /// Quadrature panels per axis (8 × 8 points each).
    pub panels: u32,
    /// Nodes in this dispatch.
    pub count: u32,
    /// Invocations per workgroup row.
    pub row_invocations: u32,
    /// First node of this dispatch.
    pub first: u32,
}

/// Every kernel, for the layout tests.
pub const ALL: [KernelSpec; 11] = [
    CHI2,
    DFG,
    ALBEDO_QUAD,
    CATALOGUE64,
    MATH64,
    EVAL,
    BENCH_LAMBERT,
    ALBEDO,
    PROBE,
    ROOFLINE_FMA,
    ROOFLINE_WRITE,
];
