//! Evaluation of a model over a grid on the GPU (chunked dispatch, pipelines cached by variant) and
//! on the CPU twin (rayon, f32 or f64).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::cpu::brdf::{Params, Rough, eval_brdf};
use crate::cpu::geometry::make_geom;
use crate::cpu::real::Real;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::model::{Model, VariantKey};
use crate::vk::{Bind, Binding, Buffer, BufferUse, DeviceInfo, DeviceSelector, Gpu, Pipeline};

/// Who evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The Vulkan device, f32.
    Gpu,
    /// The CPU twin in f32 (all cores).
    Cpu,
    /// The CPU twin in f64 (the reference).
    CpuF64,
}

impl std::str::FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "gpu" => Ok(Backend::Gpu),
            "cpu" => Ok(Backend::Cpu),
            "cpu-f64" => Ok(Backend::CpuF64),
            _ => Err(Error::invalid(format!(
                "unknown backend `{s}`; choose gpu, cpu or cpu-f64"
            ))),
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
            Backend::CpuF64 => "cpu-f64",
        })
    }
}

/// Push constants of `eval.comp` (std430; twin of its `Push` block).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DispatchPush {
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

/// A block of the grid evaluated by one dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// First direction pair.
    pub dir0: usize,
    /// Direction pairs.
    pub dirs: usize,
    /// First roughness index.
    pub rough0: usize,
    /// Roughness values.
    pub roughs: usize,
}

/// Most roughness values one invocation loops over (see [`plan_chunks`]).
pub const MAX_ROUGH_PER_INVOCATION: usize = 4096;

/// Consecutive direction pairs per invocation of `eval.comp` (its `EVAL_DIRS`, a multiple of 8):
/// their RGB floats are `3 · DIRS_PER_INVOCATION / 4` 16-byte words per roughness value, stored 32
/// bytes at a time.
pub const DIRS_PER_INVOCATION: usize = 8;
const _: () = assert!(
    DIRS_PER_INVOCATION % 8 == 0,
    "store.glsl stores 32 bytes at a time"
);

/// The `#define`s the evaluation kernels (`eval.comp`, `bench_lambert.comp`) and the write probe
/// take from this module's constants.
pub fn kernel_defines() -> String {
    format!("#define EVAL_DIRS {DIRS_PER_INVOCATION}u\n")
}

/// The `#define` preamble of `eval.comp` for a variant: its terms and [`kernel_defines`].
pub fn eval_defines(key: &VariantKey) -> String {
    format!("{}{}", key.defines(), kernel_defines())
}

/// Local size of the evaluation kernels.
pub const LOCAL_SIZE: usize = 64;

/// Direction pairs a chunk's output plane holds: `dirs` rounded up to whole invocations.
pub fn dir_stride(dirs: usize) -> usize {
    dirs.next_multiple_of(DIRS_PER_INVOCATION)
}

/// Bytes of a chunk's output: `roughs` planes of [`dir_stride`] RGB f32 values.
pub fn chunk_bytes(c: &Chunk) -> usize {
    dir_stride(c.dirs) * c.roughs * 12
}

/// Smallest output a chunk can have (one invocation's directions, one roughness value).
pub const MIN_OUTPUT_BYTES: usize = DIRS_PER_INVOCATION * 12;

/// In which order [`plan_chunks`] cuts the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChunkOrder {
    /// Chunks follow the file's order (roughness-major), so each can be written as it arrives.
    File,
    /// Every chunk holds all roughness values (up to [`MAX_ROUGH_PER_INVOCATION`]) of a block of
    /// direction pairs: each invocation's geometry then serves the whole roughness loop.
    AllRoughness,
}

/// Splits a grid into chunks whose output ([`chunk_bytes`]) fits `cap_bytes` (at least
/// [`MIN_OUTPUT_BYTES`]) and the workgroup-count limit. Direction splits fall on whole invocations.
pub fn plan_chunks(
    dirs: usize,
    roughs: usize,
    cap_bytes: usize,
    max_groups: usize,
    order: ChunkOrder,
) -> Vec<Chunk> {
    let per = 12usize; // RGB f32
    let cap_bytes = cap_bytes.max(MIN_OUTPUT_BYTES);
    let q = DIRS_PER_INVOCATION;
    // At most MAX_ROUGH_PER_INVOCATION roughness values per invocation: llvmpipe's loop limiter
    // ends a loop after ~65535 iterations per invocation.
    let all = roughs.clamp(1, MAX_ROUGH_PER_INVOCATION);
    // Most direction pairs (whole invocations, within the workgroup-count limit) whose output fits
    // with `rough_per` roughness values each.
    let max_dirs = |rough_per: usize| {
        ((cap_bytes / (per * rough_per)) / q * q)
            .max(q)
            .min(q * LOCAL_SIZE * max_groups * max_groups)
    };
    let (rough_per, dir_per) = match order {
        ChunkOrder::File => {
            let rough_per = (cap_bytes / (per * dir_stride(dirs.max(1)))).clamp(1, all);
            let dir_per = if rough_per > 1 {
                dirs
            } else {
                dirs.min(max_dirs(1))
            };
            (rough_per, dir_per)
        }
        ChunkOrder::AllRoughness => {
            // As many whole invocations as fit with every roughness value, then fewer roughness
            // values only if even one invocation's worth does not fit.
            let rough_per = (cap_bytes / (per * q)).clamp(1, all);
            (rough_per, dirs.min(max_dirs(rough_per)))
        }
    };
    let mut out = Vec::new();
    let mut r0 = 0;
    while r0 < roughs {
        let rn = rough_per.min(roughs - r0);
        let mut d0 = 0;
        while d0 < dirs {
            let dn = dir_per.min(dirs - d0);
            out.push(Chunk {
                dir0: d0,
                dirs: dn,
                rough0: r0,
                roughs: rn,
            });
            d0 += dn;
        }
        r0 += rn;
    }
    out
}

/// The chunks of an in-place evaluation into a device array ([`Evaluator::eval_in_place`]):
/// [`ChunkOrder::File`] chunks of at most `cap_bytes`, each a contiguous part of the result
/// (whole roughness rows, as evenly split as the cap allows, or whole invocations of one row),
/// bound at byte `(rough0 · dirs + dir0) · 12`. `None` unless the grid is separable (`!points`), its pair count
/// is a multiple of [`DIRS_PER_INVOCATION`] (a row then has no padding past its last invocation)
/// and every chunk starts at a multiple of the device's storage offset alignment `align`.
///
/// ```
/// use vkbrdf::eval::in_place_chunks;
/// // 90 × 90 × 180 pairs, 16 roughness values, 128 MiB bindings (7 rows): rows 0..6, 6..12, 12..16.
/// let c = in_place_chunks(false, 1_458_000, 16, 128 << 20, 65535, 16).unwrap();
/// let rows: Vec<_> = c.iter().map(|c| (c.rough0, c.roughs)).collect();
/// assert_eq!(rows, [(0, 6), (6, 6), (12, 4)]);
/// assert!(in_place_chunks(false, 1_458_001, 16, 128 << 20, 65535, 16).is_none());
/// // Row 7 starts at byte 122 472 000, not a multiple of 256.
/// assert!(in_place_chunks(false, 1_458_000, 16, 128 << 20, 65535, 256).is_none());
/// ```
pub fn in_place_chunks(
    points: bool,
    dirs: usize,
    roughs: usize,
    cap_bytes: usize,
    max_groups: usize,
    align: u64,
) -> Option<Vec<Chunk>> {
    if points || dirs == 0 || dirs % DIRS_PER_INVOCATION != 0 {
        return None;
    }
    // Whole rows split evenly (16 rows at 7 per binding: 6 + 6 + 4, not 7 + 7 + 2), since each
    // invocation's geometry serves only its chunk's roughness values.
    let row = dirs * 12;
    let max_rows = (cap_bytes / row).clamp(1, roughs.clamp(1, MAX_ROUGH_PER_INVOCATION));
    let rows = roughs.div_ceil(roughs.div_ceil(max_rows)).max(1);
    let cap = if cap_bytes >= row {
        rows * row
    } else {
        cap_bytes
    };
    let chunks = plan_chunks(dirs, roughs, cap, max_groups, ChunkOrder::File);
    let align = align.max(1) as usize;
    chunks
        .iter()
        .all(|c| (c.rough0 * dirs + c.dir0) * 12 % align == 0)
        .then_some(chunks)
}

/// Most output bindings of one in-place dispatch (`OUT_PARTS` in eval.comp: bindings 3, 5, 6, 7).
pub const MAX_OUT_PARTS: usize = 4;

/// An in-place evaluation as one dispatch over the whole grid whose output is `parts` bindings of
/// `per` roughness rows each (the last may hold fewer), so every invocation serves all roughness
/// values: `Some((parts, per))` when the rows do not fit one binding of `cap_bytes`, fit
/// [`MAX_OUT_PARTS`], and every part starts at a multiple of `align`; the pair count must be a
/// multiple of [`DIRS_PER_INVOCATION`]. The shader derives `per` as `ceil(roughs / parts)`.
///
/// ```
/// use vkbrdf::eval::in_place_parts;
/// // 90 × 90 × 180 pairs (17.5 MB rows), 16 roughness values, 128 MiB bindings: 6 + 6 + 4 rows.
/// assert_eq!(in_place_parts(1_458_000, 16, 128 << 20, 16), Some((3, 6)));
/// assert_eq!(in_place_parts(1_458_000, 7, 128 << 20, 16), None); // one binding holds them
/// assert_eq!(in_place_parts(1_458_000, 64, 128 << 20, 16), None); // more than 4 parts
/// ```
pub fn in_place_parts(
    dirs: usize,
    roughs: usize,
    cap_bytes: usize,
    align: u64,
) -> Option<(usize, usize)> {
    let row = dirs * 12;
    if dirs == 0 || dirs % DIRS_PER_INVOCATION != 0 || row > cap_bytes {
        return None;
    }
    let first = roughs.div_ceil(cap_bytes / row);
    let per = roughs.div_ceil(first);
    let parts = roughs.div_ceil(per);
    let align = align.max(1) as usize;
    (parts > 1
        && parts <= MAX_OUT_PARTS
        && per <= MAX_ROUGH_PER_INVOCATION
        && roughs.div_ceil(parts) == per
        && (0..parts).all(|q| q * per * row % align == 0))
    .then_some((parts, per))
}

/// Workgroup counts for `n` invocations within a per-dimension limit: (x, y, invocations per row).
pub fn groups_for(n: usize, max: u32) -> ([u32; 3], u32) {
    groups_for_size(n, max, LOCAL_SIZE)
}

/// [`groups_for`] with another local size.
pub fn groups_for_size(n: usize, max: u32, local: usize) -> ([u32; 3], u32) {
    let groups = n.div_ceil(local).max(1);
    let gx = groups.min(max as usize);
    let gy = groups.div_ceil(gx);
    ([gx as u32, gy as u32, 1], (gx * local) as u32)
}

/// A result array in host-visible device memory ([`Evaluator::device_array`]), which the kernel
/// writes in place ([`Evaluator::eval_in_place`]): evaluations repeated over grids of one size (a
/// parameter sweep) then neither copy the values back nor fault fresh pages in.
pub struct DeviceArray {
    buf: Buffer,
    len: usize,
}

impl DeviceArray {
    /// Values held: `grid.points() * 3`.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds no values.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The last evaluation's values (zeros before the first), in the layout of
    /// [`GpuRun::values`]. The mapping and its alignment were checked when the array was made.
    pub fn values(&self) -> &[f32] {
        let n = self.len * 4;
        self.buf
            .read()
            .ok()
            .and_then(|b| bytemuck::try_cast_slice(&b[..n]).ok())
            .unwrap_or_default()
    }

    fn values_mut(&mut self) -> &mut [f32] {
        let n = self.len * 4;
        self.buf
            .read_mut()
            .ok()
            .and_then(|b| bytemuck::try_cast_slice_mut(&mut b[..n]).ok())
            .unwrap_or_default()
    }
}

/// Result of a GPU evaluation.
#[derive(Clone, Debug)]
pub struct GpuRun {
    /// f_r, `[roughness][dirs][3]`.
    pub values: Vec<f32>,
    /// Sum of kernel times (timestamps), seconds.
    pub kernel_s: f64,
    /// Upload + dispatch + readback, seconds.
    pub wall_s: f64,
    /// Dispatches used.
    pub chunks: usize,
    /// Times the output allocation failed and was retried with smaller chunks.
    pub alloc_retries: usize,
}

/// The GPU evaluator: an open device plus its pipeline cache.
pub struct Evaluator {
    gpu: Gpu,
    pipelines: Mutex<HashMap<String, Arc<Pipeline>>>,
    tables: Mutex<HashMap<String, Arc<crate::cpu::lut::LutView>>>,
    /// The last run's output buffer, reused by the next run that fits in it: a fresh buffer pays
    /// the host's first-touch page faults again (on lavapipe about a third of a 280 MB run).
    spare_output: Mutex<Option<Buffer>>,
    /// Largest output bytes per dispatch (device limit and memory budget).
    pub chunk_bytes: usize,
    /// The output store form: [`OutputStores::for_device`] unless `VKBRDF_STORES` names one.
    pub stores: OutputStores,
    /// Fill the output buffer with NaN bits (all bytes 0xFF) before every dispatch, so a kernel
    /// that leaves part of its output unwritten reads back NaN, not the reused buffer's previous
    /// values, and fails parity (a device array is filled once, before its in-place dispatches).
    /// For tests (one fill pass per dispatch); off by default.
    pub poison_output: bool,
}

/// An output buffer on loan from [`Evaluator::output_buffer`]; goes back to the spare slot on drop.
struct OutputLoan<'a> {
    slot: &'a Mutex<Option<Buffer>>,
    buf: Option<Buffer>,
}

impl std::ops::Deref for OutputLoan<'_> {
    type Target = Buffer;
    fn deref(&self) -> &Buffer {
        self.buf.as_ref().expect("present until drop")
    }
}

impl std::ops::DerefMut for OutputLoan<'_> {
    fn deref_mut(&mut self) -> &mut Buffer {
        self.buf.as_mut().expect("present until drop")
    }
}

impl Drop for OutputLoan<'_> {
    fn drop(&mut self) {
        if let (Ok(mut slot), Some(b)) = (self.slot.lock(), self.buf.take()) {
            if slot.as_ref().is_none_or(|s| s.size() < b.size()) {
                *slot = Some(b);
            }
        }
    }
}

/// Capacity in vec4s of `eval.comp`'s uniform blocks on this device (64 KiB at most).
pub fn ubo_vec4s(info: &DeviceInfo) -> usize {
    (info.max_uniform_buffer_range.min(65536) / 16) as usize
}

/// How `eval.comp` and the write probe store their output, 32 bytes at a time
/// (`shaders/store.glsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputStores {
    /// Two vec4 stores: the coalesced store on GPUs, and the faster form on Mesa 22's llvmpipe.
    Vec4,
    /// One store of four 64-bit words, bits unchanged: Mesa 25's llvmpipe compiles each stored
    /// component into a bounds-checked scalar store per lane and each store into a per-lane mask
    /// test, so few, wide components are cheapest (`ue4` about 1.2× faster with two 64-bit words
    /// per 16 bytes, about 1.06× more with four per 32; benches/NOTES.md attempts 24 and 32).
    /// Mesa 26 turns each component into an AVX-512 scatter instead, and there too it beats
    /// [`OutputStores::Vec4`] (attempt 42). Needs shaderInt64.
    Pairs64,
}

impl OutputStores {
    /// The form measured faster on `info`'s device: [`OutputStores::Pairs64`] on llvmpipe from
    /// Mesa 25 on (where int64 is supported), [`OutputStores::Vec4`] elsewhere.
    pub fn for_device(info: &DeviceInfo) -> OutputStores {
        let llvmpipe = info.name.starts_with("llvmpipe");
        match OutputStores::mesa_major(&info.driver) {
            Some(m) if llvmpipe && m >= 25 && info.int64 => OutputStores::Pairs64,
            _ => OutputStores::Vec4,
        }
    }

    /// The Mesa major version in a driver string ("… Mesa 25.0.7 …"), if it names one.
    ///
    /// ```
    /// use vkbrdf::eval::OutputStores;
    /// let lvp = "llvmpipe Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)";
    /// assert_eq!(OutputStores::mesa_major(lvp), Some(25));
    /// assert_eq!(OutputStores::mesa_major("NVIDIA 550.54"), None);
    /// ```
    pub fn mesa_major(driver: &str) -> Option<u32> {
        let rest = &driver[driver.find("Mesa ")? + 5..];
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        digits.parse().ok()
    }

    /// Parses `vec4` or `pairs64`.
    pub fn parse(s: &str) -> Result<OutputStores> {
        match s {
            "vec4" => Ok(OutputStores::Vec4),
            "pairs64" => Ok(OutputStores::Pairs64),
            _ => Err(Error::Invalid(format!(
                "unknown output store form {s:?} (expected vec4 or pairs64)"
            ))),
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            OutputStores::Vec4 => "vec4",
            OutputStores::Pairs64 => "pairs64",
        }
    }

    /// The shader defines that select this form.
    pub fn defines(self) -> &'static str {
        match self {
            OutputStores::Vec4 => "",
            OutputStores::Pairs64 => "#define STORE_PAIRS64 1\n",
        }
    }
}

/// Smallest chunk an allocation failure retries down to.
pub const MIN_CHUNK_BYTES: usize = 64 << 10;

/// Memory budget of one dispatch's output buffer.
pub const CHUNK_BUDGET: usize = 256 << 20;

impl Evaluator {
    /// Opens a device. `VKBRDF_CHUNK_BYTES` lowers the chunk size (tests use it to force chunking).
    pub fn new(sel: &DeviceSelector) -> Result<Evaluator> {
        Evaluator::with_validation(sel, false)
    }

    /// Like [`Evaluator::new`], with the Khronos validation layer on when it is installed.
    pub fn with_validation(sel: &DeviceSelector, validation: bool) -> Result<Evaluator> {
        let gpu = Gpu::open_with(sel, validation)?;
        let mut chunk_bytes = CHUNK_BUDGET.min(gpu.info().max_storage_buffer_range as usize);
        if let Some(b) = std::env::var("VKBRDF_CHUNK_BYTES")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
        {
            chunk_bytes = chunk_bytes.min(b.max(MIN_OUTPUT_BYTES));
        }
        let mut stores = OutputStores::for_device(gpu.info());
        if let Ok(v) = std::env::var("VKBRDF_STORES") {
            stores = OutputStores::parse(&v)?;
        }
        if stores == OutputStores::Pairs64 && !gpu.info().int64 {
            return Err(Error::Invalid(
                "VKBRDF_STORES=pairs64 needs shaderInt64, which this device lacks".into(),
            ));
        }
        Ok(Evaluator {
            stores,
            gpu,
            pipelines: Mutex::new(HashMap::new()),
            tables: Mutex::new(HashMap::new()),
            spare_output: Mutex::new(None),
            chunk_bytes,
            poison_output: false,
        })
    }

    /// The device.
    pub fn device(&self) -> &DeviceInfo {
        self.gpu.info()
    }

    /// The underlying device (for other kernels).
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// A cached pipeline for `entry` compiled with `defines`, `bindings` storage buffers.
    pub fn pipeline(
        &self,
        entry: &str,
        defines: &str,
        variant: &str,
        bindings: u32,
        push_size: u32,
    ) -> Result<Arc<Pipeline>> {
        let kinds = vec![Binding::Storage; bindings as usize];
        self.pipeline_kinds(entry, defines, variant, &kinds, push_size)
    }

    /// [`Evaluator::pipeline`] with the kind of each binding.
    pub fn pipeline_kinds(
        &self,
        entry: &str,
        defines: &str,
        variant: &str,
        kinds: &[Binding],
        push_size: u32,
    ) -> Result<Arc<Pipeline>> {
        let key = format!("{entry}|{variant}");
        if let Some(p) = self
            .pipelines
            .lock()
            .ok()
            .and_then(|m| m.get(&key).cloned())
        {
            return Ok(p);
        }
        let spirv = crate::shader::compile(entry, defines, variant)?;
        let p = Arc::new(self.gpu.pipeline_with(&spirv, kinds, push_size)?);
        if let Ok(mut m) = self.pipelines.lock() {
            m.insert(key, p.clone());
        }
        Ok(p)
    }

    /// An output buffer of at least `size` bytes: the spare one when it is large enough (a smaller
    /// spare is freed first, so two output buffers are never held at once).
    fn output_buffer(&self, size: u64) -> Result<OutputLoan<'_>> {
        let spare = self.spare_output.lock().ok().and_then(|mut s| s.take());
        let buf = match spare {
            Some(b) if b.size() >= size => b,
            _ => self.gpu.buffer(size, BufferUse::Readback, "output")?,
        };
        Ok(OutputLoan {
            slot: &self.spare_output,
            buf: Some(buf),
        })
    }

    /// A table from the in-memory cache, built by `make` on first use.
    pub fn cached_table(
        &self,
        key: &str,
        make: impl FnOnce() -> Result<crate::cpu::lut::LutView>,
    ) -> Result<Arc<crate::cpu::lut::LutView>> {
        if let Some(t) = self.tables.lock().ok().and_then(|m| m.get(key).cloned()) {
            return Ok(t);
        }
        let t = Arc::new(make()?);
        if let Ok(mut m) = self.tables.lock() {
            m.insert(key.to_string(), t.clone());
        }
        Ok(t)
    }

    /// The albedo-table buffer of a model (a 16-byte placeholder when it has none).
    pub fn lut_buffer(&self, model: &Model) -> Result<crate::vk::Buffer> {
        let key = model.variant_key();
        match (&model.lut, key.ms) {
            (_, crate::model::MultiScatter::None) => {
                self.gpu.buffer(16, BufferUse::Upload, "no albedo table")
            }
            (Some(t), _) => {
                let bytes = crate::lut::lut_bytes(t);
                let mut b =
                    self.gpu
                        .buffer(bytes.len() as u64, BufferUse::Upload, "albedo table")?;
                b.write(&bytes)?;
                Ok(b)
            }
            (None, _) => Err(Error::invalid(format!(
                "model {} uses ms={} and needs its albedo table (Evaluator::attach_lut)",
                model.name, key.ms
            ))),
        }
    }

    /// Builds (or takes from the cache) the albedo table a multiple-scattering model needs and
    /// attaches it to the model; a no-op for other models.
    pub fn attach_lut(&self, model: &mut Model) -> Result<()> {
        if model.variant_key().ms == crate::model::MultiScatter::None || model.lut.is_some() {
            return Ok(());
        }
        let t = crate::lut::for_model(self, model)?;
        model.lut = Some(std::sync::Arc::new(t));
        Ok(())
    }

    /// Evaluates `model` over `grid` in f32 on the device, chunked to its limits.
    pub fn eval(&self, model: &Model, grid: &Grid) -> Result<GpuRun> {
        self.run_grid(Kernel::default(), model, grid, Target::Own)
    }

    /// A grid's tables and layout through [`Evaluator::run_core`].
    fn run_grid(
        &self,
        kernel: Kernel<'_>,
        model: &Model,
        grid: &Grid,
        target: Target<'_, '_>,
    ) -> Result<GpuRun> {
        let t = grid.tables();
        let key = model.variant_key();
        self.run_core(
            kernel,
            &key,
            model,
            &t.dirs,
            Layout::of(grid),
            &t.rough,
            target,
        )
    }

    /// Evaluates a variant at a list of direction pairs (6 floats each: cos/sin θi, θo, φ).
    pub fn eval_points(
        &self,
        key: &VariantKey,
        model: &Model,
        points: &[f32],
        rough: &[[f32; 4]],
    ) -> Result<GpuRun> {
        self.run(key, model, points, Layout::Points(points.len() / 6), rough)
    }

    /// The general dispatch loop over chunks.
    pub fn run(
        &self,
        key: &VariantKey,
        model: &Model,
        table: &[f32],
        layout: Layout,
        rough: &[[f32; 4]],
    ) -> Result<GpuRun> {
        self.run_with(Kernel::default(), key, model, table, layout, rough)
    }

    /// Evaluates `model` over `grid` with a kernel variant (another entry point with the same
    /// interface, or extra defines such as `USE_POW` for the cost report).
    pub fn eval_kernel(&self, kernel: Kernel<'_>, model: &Model, grid: &Grid) -> Result<GpuRun> {
        self.run_grid(kernel, model, grid, Target::Own)
    }

    /// [`Evaluator::run`] with a kernel variant.
    pub fn run_with(
        &self,
        kernel: Kernel<'_>,
        key: &VariantKey,
        model: &Model,
        table: &[f32],
        layout: Layout,
        rough: &[[f32; 4]],
    ) -> Result<GpuRun> {
        self.run_core(kernel, key, model, table, layout, rough, Target::Own)
    }

    /// Evaluates `model` over `grid` chunk by chunk, handing each chunk's values to `sink` in the
    /// output's C order (`[roughness][θi][θo][φ][rgb]`) instead of keeping them: memory stays
    /// bounded by one chunk whatever the grid. The returned run has no values.
    pub fn stream(&self, model: &Model, grid: &Grid, sink: &mut ChunkSink<'_>) -> Result<GpuRun> {
        self.run_grid(Kernel::default(), model, grid, Target::Sink(sink))
    }

    /// Evaluates `model` over `grid` into `out` (`grid.points() * 3` values, the layout of
    /// [`GpuRun::values`]) instead of a fresh array; the returned run has no values. A caller that
    /// evaluates many grids of one size (a parameter sweep) reuses its array, so the readback
    /// writes memory that is already mapped instead of paying the first-touch page faults of a new
    /// allocation each time.
    ///
    /// ```no_run
    /// use vkbrdf::{Evaluator, Grid, Model};
    /// let ev = Evaluator::new(&Default::default())?; // a GPU if present, else a CPU device
    /// let grid = Grid::default_grid();
    /// let mut out = vec![0f32; grid.points() * 3];
    /// for metallic in [0.0, 0.5, 1.0] {
    ///     let mut m = Model::preset("ue4")?;
    ///     m.set("metallic", &[metallic])?;
    ///     ev.eval_into(&m, &grid, &mut out)?;
    ///     // … use `out` before the next evaluation overwrites it
    /// }
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_into(&self, model: &Model, grid: &Grid, out: &mut [f32]) -> Result<GpuRun> {
        let want = grid.points() * 3;
        if out.len() != want {
            return Err(Error::invalid(format!(
                "eval_into: the output holds {} values, the grid needs {want} ({} points × RGB)",
                out.len(),
                grid.points()
            )));
        }
        self.run_grid(Kernel::default(), model, grid, Target::Into(out))
    }

    /// A [`DeviceArray`] for grids of `grid`'s size, zeroed (so its pages are mapped before the
    /// first evaluation).
    pub fn device_array(&self, grid: &Grid) -> Result<DeviceArray> {
        let len = grid.points() * 3;
        let mut buf = self
            .gpu
            .buffer((len * 4) as u64, BufferUse::Readback, "device array")?;
        let bytes = buf.read_mut()?;
        crate::vk::host::advise_huge_pages(bytes);
        bytes.fill(0);
        if bytemuck::try_cast_slice::<u8, f32>(bytes).is_err() {
            return Err(Error::invalid("device array memory is not 4-byte aligned"));
        }
        Ok(DeviceArray { buf, len })
    }

    /// Evaluates `model` over `grid` into `out`, a [`DeviceArray`] of this evaluator: for a
    /// separable grid whose direction-pair count is a multiple of [`DIRS_PER_INVOCATION`] the
    /// kernel writes the result in place, in one dispatch with the array bound as up to
    /// [`MAX_OUT_PARTS`] parts ([`in_place_parts`]) or one part per dispatch
    /// ([`in_place_chunks`]), so nothing is copied back (`ue4` end to end 1.45–1.6×
    /// [`Evaluator::eval_into`]'s copy on lavapipe, at 0.91–0.98× the kernel's rate;
    /// benches/NOTES.md attempts 54 and 55); other grids are copied into it as `eval_into` does. The
    /// values, in the layout of [`GpuRun::values`], are [`DeviceArray::values`]; the returned run
    /// has none.
    ///
    /// ```no_run
    /// use vkbrdf::{Evaluator, Grid, Model};
    /// let ev = Evaluator::new(&Default::default())?;
    /// let grid = Grid::default_grid();
    /// let mut out = ev.device_array(&grid)?;
    /// for metallic in [0.0, 0.5, 1.0] {
    ///     let mut m = Model::preset("ue4")?;
    ///     m.set("metallic", &[metallic])?;
    ///     ev.eval_in_place(&m, &grid, &mut out)?;
    ///     let peak = out.values().iter().cloned().fold(0f32, f32::max);
    ///     println!("metallic {metallic}: peak f_r {peak}");
    /// }
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_in_place(
        &self,
        model: &Model,
        grid: &Grid,
        out: &mut DeviceArray,
    ) -> Result<GpuRun> {
        let want = grid.points() * 3;
        if out.len != want {
            return Err(Error::invalid(format!(
                "eval_in_place: the device array holds {} values, the grid needs {want} ({} points × RGB)",
                out.len,
                grid.points()
            )));
        }
        if !self.gpu.owns(&out.buf) {
            return Err(Error::invalid(
                "eval_in_place: the device array belongs to another evaluator's device",
            ));
        }
        self.run_grid(Kernel::default(), model, grid, Target::InPlace(out))
    }

    #[allow(clippy::too_many_arguments)]
    fn run_core(
        &self,
        kernel: Kernel<'_>,
        key: &VariantKey,
        model: &Model,
        table: &[f32],
        layout: Layout,
        rough: &[[f32; 4]],
        mut target: Target<'_, '_>,
    ) -> Result<GpuRun> {
        let t0 = Instant::now();
        let (variant, defines) = match layout {
            Layout::Grid { .. } => (key.to_string(), eval_defines(key)),
            Layout::Points(_) => (
                format!("{key},points"),
                format!("{}#define POINT_LIST 1\n", eval_defines(key)),
            ),
        };
        let local = std::env::var("VKBRDF_LOCAL_SIZE")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|l| [8, 16, 32, 64, 128, 256, 512, 1024].contains(l))
            .unwrap_or(LOCAL_SIZE);
        let g = &self.gpu;
        // Small read-only inputs go in uniform buffers when they fit (llvmpipe loads those without
        // its per-lane storage-buffer loop); each is padded to the block's declared size.
        let ubo_vec4s = ubo_vec4s(g.info());
        let tables_ubo = matches!(layout, Layout::Grid { .. }) && table.len() <= ubo_vec4s * 4;
        let rough_ubo = rough.len() <= ubo_vec4s;
        let mut extra = format!(
            "#define UBO_VEC4S {ubo_vec4s}\n#define EVAL_LOCAL_SIZE {local}\n{}",
            self.stores.defines()
        );
        if !tables_ubo {
            extra.push_str("#define TABLES_SSBO 1\n");
        }
        if !rough_ubo {
            extra.push_str("#define ROUGH_SSBO 1\n");
        }
        let mut variant = format!(
            "{variant}|{}|{}|{ubo_vec4s}|{local}|{tables_ubo}|{rough_ubo}|{}",
            kernel.entry,
            kernel.defines,
            self.stores.name()
        );
        let mut defines = format!("{defines}{}{extra}", kernel.defines);
        let kind = |ubo: bool| {
            if ubo {
                Binding::Uniform
            } else {
                Binding::Storage
            }
        };
        let mut kinds = vec![
            Binding::Uniform,
            kind(tables_ubo),
            kind(rough_ubo),
            Binding::Storage,
            Binding::Storage,
        ];
        // Into a device array whose rows need more than one binding: one dispatch over several
        // output bindings (eval.comp's OUT_PARTS, bindings 5..), so the pipeline is that variant.
        let storage = kinds.iter().filter(|k| **k == Binding::Storage).count();
        let parts = match (&target, layout, kernel.entry) {
            (Target::InPlace(_), Layout::Grid { .. }, "eval.comp") => in_place_parts(
                layout.dirs(),
                rough.len(),
                self.chunk_bytes,
                g.info().min_storage_buffer_offset_alignment,
            )
            .filter(|&(parts, _)| {
                storage + parts - 1 <= g.info().max_per_stage_storage_buffers as usize
            }),
            _ => None,
        };
        if let Some((parts, _)) = parts {
            defines.push_str(&format!("#define OUT_PARTS {parts}\n"));
            variant.push_str(&format!("|parts{parts}"));
            kinds.extend(std::iter::repeat_n(Binding::Storage, parts - 1));
        }
        let pipe = self.pipeline_kinds(
            kernel.entry,
            &defines,
            &variant,
            &kinds,
            std::mem::size_of::<DispatchPush>() as u32,
        )?;
        let lbuf = self.lut_buffer(model)?;
        let params = model.gpu_params();
        let pbuf = g.upload(bytemuck::bytes_of(&params), "params")?;
        // A uniform block is declared at its full size, so its buffer is padded to it; a storage
        // buffer takes the data as it is.
        let upload = |bytes: &[u8], ubo: bool, what| {
            if ubo {
                let mut v = bytes.to_vec();
                v.resize(ubo_vec4s * 16, 0);
                g.upload(&v, what)
            } else {
                g.upload(bytes, what)
            }
        };
        // A point list (24 bytes per pair) is uploaded chunk by chunk, so a long one never needs
        // a binding beyond the storage-buffer range; the separable grid tables are small.
        let points = matches!(layout, Layout::Points(_));
        let whole_tables = if points {
            None
        } else {
            Some(upload(
                bytemuck::cast_slice(table),
                tables_ubo,
                "direction tables",
            )?)
        };
        let rbuf = upload(bytemuck::cast_slice(rough), rough_ubo, "roughness table")?;
        let dirs = layout.dirs();
        let n = match layout {
            Layout::Grid { ni, no, np } => [ni, no, np],
            Layout::Points(p) => [p, 1, 1],
        };
        let roughs = rough.len();
        // An allocation failure first retries with smaller chunks (a quarter each time).
        let mut cap = self.chunk_bytes;
        let mut alloc_retries = 0;
        let order = if matches!(target, Target::Sink(_)) {
            ChunkOrder::File
        } else {
            ChunkOrder::AllRoughness
        };
        // A point chunk's table (24 bytes per pair) is at most twice its output with one roughness
        // value (12 bytes): half the range for the output keeps both within it.
        let range = g.info().max_storage_buffer_range as usize;
        let push_for = |c: &Chunk, row: u32| DispatchPush {
            // A point chunk's table starts at its first pair.
            dir_offset: if points { 0 } else { c.dir0 as u32 },
            dir_count: c.dirs as u32,
            rough_offset: c.rough0 as u32,
            rough_count: c.roughs as u32,
            n_ti: n[0] as u32,
            n_to: n[1] as u32,
            n_phi: n[2] as u32,
            row_invocations: row,
        };
        let groups_of = |c: &Chunk| {
            groups_for_size(
                c.dirs.div_ceil(DIRS_PER_INVOCATION),
                g.info().max_workgroup_count_x,
                local,
            )
        };
        if let Target::InPlace(arr) = &mut target {
            // Each dispatch: a chunk and the (offset, range) of its output parts in the array,
            // whole rows from pair dir0 (whole invocations, no padding).
            let row_bytes = dirs * 12;
            let plan: Option<Vec<InPlaceDispatch>> = match parts {
                Some((parts, per)) => {
                    let all = Chunk {
                        dir0: 0,
                        dirs,
                        rough0: 0,
                        roughs,
                    };
                    let outs = (0..parts)
                        .map(|q| {
                            let rows = per.min(roughs - q * per);
                            ((q * per * row_bytes) as u64, (rows * row_bytes) as u64)
                        })
                        .collect();
                    Some(vec![(all, outs)])
                }
                None => in_place_chunks(
                    points,
                    dirs,
                    roughs,
                    self.chunk_bytes,
                    g.info().max_workgroup_count_x as usize,
                    g.info().min_storage_buffer_offset_alignment,
                )
                .map(|chunks| {
                    chunks
                        .into_iter()
                        .map(|c| {
                            let at = ((c.rough0 * dirs + c.dir0) * 12) as u64;
                            (c, vec![(at, chunk_bytes(&c) as u64)])
                        })
                        .collect()
                }),
            };
            if let (Some(plan), Some(tbuf)) = (plan, &whole_tables) {
                if self.poison_output {
                    arr.buf.fill(0xff)?;
                }
                let bar = progress((dirs * roughs) as u64, "gpu points");
                let mut kernel_s = 0.0;
                for (c, outs) in &plan {
                    let (groups, row) = groups_of(c);
                    let part = |&(offset, range): &(u64, u64)| Bind {
                        buffer: &arr.buf,
                        offset,
                        range,
                    };
                    // Output part 0 at binding 3, the LUT at 4, further parts at 5.. .
                    let mut binds = vec![
                        (&pbuf).into(),
                        tbuf.into(),
                        (&rbuf).into(),
                        part(&outs[0]),
                        (&lbuf).into(),
                    ];
                    binds.extend(outs[1..].iter().map(part));
                    kernel_s += g.dispatch_bound(
                        &pipe,
                        &binds,
                        bytemuck::bytes_of(&push_for(c, row)),
                        groups,
                    )?;
                    bar.inc((c.dirs * c.roughs) as u64);
                }
                bar.finish_and_clear();
                return Ok(GpuRun {
                    values: Vec::new(),
                    kernel_s,
                    wall_s: t0.elapsed().as_secs_f64(),
                    chunks: plan.len(),
                    alloc_retries: 0,
                });
            }
        }
        // Any other layout reaches a device array through the chunk buffer, as for eval_into.
        let (chunks, mut obuf) = loop {
            let plan_cap = if points { cap.min(range / 2) } else { cap };
            let chunks = plan_chunks(
                dirs,
                roughs,
                plan_cap,
                g.info().max_workgroup_count_x as usize,
                order,
            );
            let max_out = chunks
                .iter()
                .map(chunk_bytes)
                .max()
                .unwrap_or(MIN_OUTPUT_BYTES);
            match self.output_buffer(max_out as u64) {
                Ok(b) => break (chunks, b),
                Err(Error::Alloc { .. }) if cap > MIN_CHUNK_BYTES => {
                    cap = (cap / 4).max(MIN_CHUNK_BYTES);
                    alloc_retries += 1;
                }
                Err(e) => return Err(e),
            }
        };
        let total = dirs * roughs * 3;
        // Fresh zero pages backed by huge pages (vk::host); every element is overwritten below.
        let mut values = if matches!(target, Target::Own) {
            crate::vk::host::try_zeroed_vec(total).ok_or_else(|| {
                Error::invalid(format!(
                    "cannot allocate {} bytes of host memory (use --stream to write the grid chunk by chunk)",
                    total * 4
                ))
            })?
        } else {
            Vec::new()
        };
        let bar = progress((dirs * roughs) as u64, "gpu points");
        let mut kernel_s = 0.0;
        for c in &chunks {
            let (groups, row) = groups_of(c);
            let chunk_tables;
            let tbuf = match &whole_tables {
                Some(t) => t,
                None => {
                    let part = &table[6 * c.dir0..6 * (c.dir0 + c.dirs)];
                    chunk_tables = g.upload(bytemuck::cast_slice(part), "point table")?;
                    &chunk_tables
                }
            };
            let push = push_for(c, row);
            if self.poison_output {
                obuf.fill(0xff)?;
            }
            kernel_s += g.dispatch(
                &pipe,
                &[&pbuf, tbuf, &rbuf, &obuf, &lbuf],
                bytemuck::bytes_of(&push),
                groups,
            )?;
            let out: &[f32] = bytemuck::cast_slice(&obuf.read()?[..chunk_bytes(c)]);
            let plane = dir_stride(c.dirs) * 3;
            let dest: &mut [f32] = match &mut target {
                // File-order chunks: roughness-major, directions in order.
                Target::Sink(f) => {
                    for j in 0..c.roughs {
                        f(&out[j * plane..j * plane + c.dirs * 3])?;
                    }
                    &mut []
                }
                Target::Own => &mut values,
                Target::Into(o) => o,
                Target::InPlace(a) => a.values_mut(),
            };
            // Plane j of the chunk goes to rows rough0 + j, columns dir0.. of the result; copied
            // in parallel (a 280 MB result is ~35 ms of memcpy on one core). Nothing for a sink.
            dest.par_chunks_mut(dirs * 3)
                .skip(c.rough0)
                .take(c.roughs)
                .zip(out.par_chunks(plane))
                .for_each(|(row, src)| {
                    row[c.dir0 * 3..(c.dir0 + c.dirs) * 3].copy_from_slice(&src[..c.dirs * 3]);
                });
            bar.inc((c.dirs * c.roughs) as u64);
        }
        bar.finish_and_clear();
        Ok(GpuRun {
            values,
            kernel_s,
            wall_s: t0.elapsed().as_secs_f64(),
            chunks: chunks.len(),
            alloc_retries,
        })
    }
}

impl Layout {
    /// Direction pairs of the layout.
    pub fn dirs(&self) -> usize {
        match *self {
            Layout::Grid { ni, no, np } => ni * no * np,
            Layout::Points(p) => p,
        }
    }

    /// The separable layout of a grid's direction tables.
    pub fn of(grid: &Grid) -> Layout {
        Layout::Grid {
            ni: grid.theta_i.count,
            no: grid.theta_o.count,
            np: grid.phi.count,
        }
    }
}

/// Receives a streamed evaluation's values, chunk by chunk, in file order.
pub type ChunkSink<'a> = dyn FnMut(&[f32]) -> Result<()> + 'a;

/// One dispatch of an in-place evaluation: its chunk and the (offset, range) in bytes of each of
/// its output parts in the device array.
type InPlaceDispatch = (Chunk, Vec<(u64, u64)>);

/// Where a run's values go.
enum Target<'s, 'f> {
    /// A fresh array, returned in [`GpuRun::values`].
    Own,
    /// The caller's array ([`Evaluator::eval_into`]).
    Into(&'s mut [f32]),
    /// A device array, written in place where the layout allows ([`Evaluator::eval_in_place`]).
    InPlace(&'s mut DeviceArray),
    /// Chunk by chunk to a sink ([`Evaluator::stream`]).
    Sink(&'s mut ChunkSink<'f>),
}

/// Which entry point evaluates, with extra defines.
#[derive(Clone, Copy, Debug)]
pub struct Kernel<'a> {
    /// Entry point in `shaders/` (same bindings and push block as `eval.comp`).
    pub entry: &'a str,
    /// Extra `#define` lines.
    pub defines: &'a str,
}

impl Default for Kernel<'_> {
    fn default() -> Self {
        Kernel {
            entry: "eval.comp",
            defines: "",
        }
    }
}

/// How the direction table is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Separable axes: cos/sin of θi (ni), θo (no), φ (np).
    Grid {
        /// θi count.
        ni: usize,
        /// θo count.
        no: usize,
        /// φ count.
        np: usize,
    },
    /// One 6-float record per direction pair.
    Points(usize),
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
pub fn progress(len: u64, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:30}] {pos}/{len} {per_sec} eta {eta}",
    ) {
        bar.set_style(style);
    }
    bar.set_prefix(what.to_string());
    bar
}

/// Evaluates on the CPU twin in T at the given direction table (f32-rounded for parity, or exact
/// f64 to measure input rounding). Output layout `[roughness][dirs][3]`.
pub fn eval_cpu<T: Real>(model: &Model, grid: &Grid, dirs_table: &[f64]) -> Vec<T> {
    let layout = Layout::of(grid);
    eval_cpu_key(
        &model.variant_key(),
        model,
        dirs_table,
        layout,
        &grid.tables().rough,
    )
}

/// [`eval_cpu`] that reports a grid too large for the host's memory as an error instead of
/// aborting the process.
pub fn try_eval_cpu<T: Real>(model: &Model, grid: &Grid, dirs_table: &[f64]) -> Result<Vec<T>> {
    try_eval_cpu_key(
        &model.variant_key(),
        model,
        dirs_table,
        Layout::of(grid),
        &grid.tables().rough,
    )
}

/// [`eval_cpu_key`] that reports a result too large for the host's memory as an error.
pub fn try_eval_cpu_key<T: Real>(
    key: &VariantKey,
    model: &Model,
    table: &[f64],
    layout: Layout,
    rough_table: &[[f32; 4]],
) -> Result<Vec<T>> {
    let n = layout.dirs() * rough_table.len() * 3;
    let mut out = crate::vk::host::try_zeroed_vec(n).ok_or_else(|| {
        Error::invalid(format!(
            "cannot allocate {} bytes of host memory for the CPU evaluation (a smaller grid, or the GPU backend with --stream)",
            n * std::mem::size_of::<T>()
        ))
    })?;
    eval_cpu_fill(key, model, table, layout, rough_table, &mut out);
    Ok(out)
}

/// The CPU twin for any variant and layout.
pub fn eval_cpu_key<T: Real>(
    key: &VariantKey,
    model: &Model,
    table: &[f64],
    layout: Layout,
    rough_table: &[[f32; 4]],
) -> Vec<T> {
    // The same huge-page backing as the GPU path's result, so the two compare like for like.
    let mut out = crate::vk::host::zeroed_vec(layout.dirs() * rough_table.len() * 3);
    eval_cpu_fill(key, model, table, layout, rough_table, &mut out);
    out
}

/// Fills `out` (`[roughness][dirs][3]`) with the CPU twin's values.
fn eval_cpu_fill<T: Real>(
    key: &VariantKey,
    model: &Model,
    table: &[f64],
    layout: Layout,
    rough_table: &[[f32; 4]],
    out: &mut [T],
) {
    let params: Params<T> = Params::from_gpu(&model.gpu_params());
    let rough: Vec<Rough<T>> = rough_table
        .iter()
        .map(|r| Rough {
            r: T::from_f32(r[0]),
            alpha: T::from_f32(r[1]),
            gauss_norm: if std::mem::size_of::<T>() == 8 {
                T::lit(crate::cpu::ndf::gaussian_norm(f64::from(r[1])))
            } else {
                T::from_f32(r[2])
            },
        })
        .collect();
    let t = |i: usize| T::lit(table[i]);
    let dirs = layout.dirs();
    const BLOCK: usize = 4096;
    for (j, plane) in out.chunks_mut((dirs * 3).max(1)).enumerate() {
        let re = rough[j];
        plane
            .par_chunks_mut(BLOCK * 3)
            .enumerate()
            .for_each(|(b, blk)| {
                for (k, px) in blk.chunks_mut(3).enumerate() {
                    let d = b * BLOCK + k;
                    let g = match layout {
                        Layout::Grid { ni, no, np } => {
                            let (iti, ito, iphi) = (d / (np * no), (d / np) % no, d % np);
                            let o_to = 2 * ni;
                            let o_phi = o_to + 2 * no;
                            make_geom(
                                t(iti),
                                t(ni + iti),
                                t(o_to + ito),
                                t(o_to + no + ito),
                                t(o_phi + iphi),
                                t(o_phi + np + iphi),
                            )
                        }
                        Layout::Points(_) => {
                            let b = 6 * d;
                            make_geom(t(b), t(b + 1), t(b + 2), t(b + 3), t(b + 4), t(b + 5))
                        }
                    };
                    let f = eval_brdf(key, &g, &re, &params, model.lut.as_deref());
                    px.copy_from_slice(&f.0);
                }
            });
    }
}

/// The f32-rounded direction table as f64 (what both backends evaluate at).
pub fn rounded_dirs(grid: &Grid) -> Vec<f64> {
    grid.tables().dirs.iter().map(|&x| f64::from(x)).collect()
}
