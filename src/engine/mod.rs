//! The engine: a [`Model`] is resolved once into a [`Material`] ([`Evaluator::prepare`]), then
//! evaluated over a [`Grid`] or a list of direction pairs on the GPU (chunked dispatch, pipelines
//! cached by the hash of their entry and preamble) or on the CPU twin (rayon, f32 or f64).
//!
//! Rooms: [`plan`] (pure planners), [`tuning`] (driver-specific choices), [`Material`],
//! [`EvalOptions`], `run` (resolve → bind → plan → execute into a sink), [`cpu`] (the twin over a grid),
//! [`albedo`] (the white-furnace integrator) and [`tables`] (the albedo tables it builds).

pub mod albedo;
pub mod cpu;
mod double;
mod material;
mod options;
pub mod plan;
mod run;
pub mod tables;
pub mod tuning;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use serde::Serialize;

use crate::cpu::lut::LutView;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::kernels::KernelSpec;
use crate::model::{Model, MultiScatter};
use crate::shader::{Preamble, SpirvCache};
use crate::vk::{Buffer, BufferUse, DeviceInfo, Gpu, GpuOptions, Pipeline};

pub use cpu::{
    eval_cpu, eval_cpu_at, rounded_dirs, try_eval_cpu, try_eval_cpu_at, try_eval_cpu_vectors,
    try_eval_cpu_vectors_exact,
};
pub use double::{F64Run, records_to_vectors, vectors_to_records, vectors_to_records_f64};
pub use material::Material;
pub use options::{EvalOptions, ProgressFn};
pub(crate) use plan::CHUNK_BUDGET;
pub use plan::{
    Chunk, ChunkOrder, DIRS_PER_INVOCATION, LOCAL_SIZE, MAX_OUT_PARTS, MAX_ROUGH_PER_INVOCATION,
    MIN_OUTPUT_BYTES, chunk_bytes, dir_stride, groups_for, in_place_chunks, in_place_parts,
    plan_chunks,
};
pub use tuning::{OutputStores, ubo_vec4s};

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
    /// The f64 build on the device: a user file's (its reference: it has no twin), or the
    /// catalogue's terms promoted (`catalogue64.comp`).
    GpuF64,
}

impl std::str::FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "gpu" => Ok(Backend::Gpu),
            "cpu" => Ok(Backend::Cpu),
            "cpu-f64" => Ok(Backend::CpuF64),
            "gpu-f64" => Ok(Backend::GpuF64),
            _ => Err(Error::invalid(format!(
                "unknown backend `{s}`; choose gpu, cpu, cpu-f64 or gpu-f64 (user files)"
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
            Backend::GpuF64 => "gpu-f64",
        })
    }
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

    /// The values, writable: memory a caller hands on (a NumPy array) without a copy.
    pub fn values_mut(&mut self) -> &mut [f32] {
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
    /// Whether the kernel read the caller's direction arrays where they lie (imported host
    /// memory, [`Evaluator::eval_pairs`]) rather than a copy.
    pub read_in_place: bool,
}

/// The GPU evaluator: an open device, its options, and its caches of pipelines and tables.
pub struct Evaluator {
    gpu: Gpu,
    opts: EvalOptions,
    spirv: Option<SpirvCache>,
    pipelines: Mutex<HashMap<(u64, u32), Arc<Pipeline>>>,
    tables: Mutex<HashMap<String, Arc<LutView>>>,
    /// The last run's output buffer, reused by the next run that fits in it: a fresh buffer pays
    /// the host's first-touch page faults again (on lavapipe about a third of a 280 MB run).
    spare_output: Mutex<Option<Buffer>>,
    /// The same for the point tables a list of direction pairs is uploaded through.
    spare_points: Mutex<Option<Buffer>>,
    chunk_bytes: usize,
    stores: OutputStores,
    local_size: usize,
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
        if let (Ok(mut slot), Some(b)) = (self.slot.lock(), self.buf.take())
            && slot.as_ref().is_none_or(|s| s.size() < b.size())
        {
            *slot = Some(b);
        }
    }
}

/// Which kernel evaluates: a spec with `eval.comp`'s interface, and extra defines (`USE_POW` for
/// the cost report, say).
#[derive(Clone, Debug)]
pub struct Kernel {
    /// The kernel.
    pub spec: KernelSpec,
    /// Extra defines, after the variant's and the tuning's.
    pub extra: Preamble,
}

impl Default for Kernel {
    fn default() -> Self {
        Kernel {
            spec: crate::kernels::EVAL,
            extra: Preamble::new(),
        }
    }
}

impl Kernel {
    /// `eval.comp` at a table of vector pairs: the catalogue's build makes each record itself
    /// (`POINT_VECTORS`); a user file's kernel reads the vectors as they are.
    pub(crate) fn pairs(user: bool) -> Kernel {
        Kernel {
            spec: crate::kernels::EVAL,
            extra: Preamble::new().flag("POINT_VECTORS", !user),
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
    /// One record per direction pair ([`crate::grid::RECORD_WORDS`] floats; a user file's
    /// kernel reads the two vectors, 6 floats).
    Points(usize),
}

/// Words per pair of a point table for material `m`: a user file's kernel reads the two vectors
/// (6), the catalogue's kernels a record ([`crate::grid::RECORD_WORDS`]).
pub(crate) fn point_words(m: &Material) -> usize {
    if m.is_user() {
        6
    } else {
        crate::grid::RECORD_WORDS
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

    /// (θi, θo, φ) counts as the push block carries them (a point list is one axis).
    pub fn counts(&self) -> [usize; 3] {
        match *self {
            Layout::Grid { ni, no, np } => [ni, no, np],
            Layout::Points(p) => [p, 1, 1],
        }
    }

    /// The push block of chunk `c` with `row` invocations per workgroup row; a point chunk's
    /// table starts at its first pair (it is uploaded chunk by chunk).
    pub(crate) fn push(&self, c: &Chunk, row: u32) -> crate::kernels::EvalPush {
        let n = self.counts();
        crate::kernels::EvalPush {
            dir_offset: if matches!(self, Layout::Points(_)) {
                0
            } else {
                c.dir0 as u32
            },
            dir_count: c.dirs as u32,
            rough_offset: c.rough0 as u32,
            rough_count: c.roughs as u32,
            n_ti: n[0] as u32,
            n_to: n[1] as u32,
            n_phi: n[2] as u32,
            row_invocations: row,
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

impl Evaluator {
    /// Opens a device with `opts`.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator};
    /// let ev = Evaluator::new(&EvalOptions::default())?; // a GPU if present, else a CPU device
    /// println!("{}", ev.device().name);
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn new(opts: &EvalOptions) -> Result<Evaluator> {
        let gpu = Gpu::open(
            &opts.device,
            &GpuOptions {
                validation: opts.validation,
                cache_dir: opts.cache_dir.clone(),
                faults: opts.faults.clone(),
                on_warning: opts.on_warning.clone(),
                fence_timeout_s: opts.fence_timeout_s.unwrap_or(0),
                cancel: opts.cancel.clone(),
            },
        )?;
        let mut chunk_bytes = CHUNK_BUDGET.min(gpu.info().max_storage_buffer_range as usize);
        if let Some(b) = opts.chunk_bytes {
            chunk_bytes = chunk_bytes.min(b.max(MIN_OUTPUT_BYTES));
        }
        let stores = opts
            .stores
            .unwrap_or_else(|| OutputStores::for_device(gpu.info()));
        if stores == OutputStores::Pairs64 && !gpu.info().int64 {
            return Err(Error::Invalid(
                "the pairs64 output stores need shaderInt64, which this device lacks".into(),
            ));
        }
        let local_size = tuning::check_local_size(opts.local_size.unwrap_or(LOCAL_SIZE))?;
        let spirv = opts
            .cache_dir
            .as_deref()
            .and_then(|d| SpirvCache::new(d, opts.on_warning.clone()));
        Ok(Evaluator {
            gpu,
            opts: opts.clone(),
            spirv,
            pipelines: Mutex::new(HashMap::new()),
            tables: Mutex::new(HashMap::new()),
            spare_output: Mutex::new(None),
            spare_points: Mutex::new(None),
            chunk_bytes,
            stores,
            local_size,
        })
    }

    /// The device.
    pub fn device(&self) -> &DeviceInfo {
        self.gpu.info()
    }

    /// The underlying device (for the kernels of the analyses).
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// The options it was opened with.
    pub fn options(&self) -> &EvalOptions {
        &self.opts
    }

    /// Largest output bytes per dispatch (device limit, memory budget and options).
    pub fn chunk_bytes(&self) -> usize {
        self.chunk_bytes
    }

    /// The output store form in use.
    pub fn stores(&self) -> OutputStores {
        self.stores
    }

    /// The evaluation kernels' workgroup size.
    pub fn local_size(&self) -> usize {
        self.local_size
    }

    /// SPIR-V of `entry` compiled (optimised) with `preamble`, through the disk cache when there is
    /// one; `label` names the variant in a compile error.
    pub fn compile(&self, entry: &str, preamble: &Preamble, label: &str) -> Result<Vec<u32>> {
        crate::shader::compile(entry, preamble, label, true, self.spirv.as_ref())
    }

    /// The pipeline of `spec` compiled with `preamble`, cached by the hash of both.
    pub fn kernel(
        &self,
        spec: &KernelSpec,
        preamble: &Preamble,
        label: &str,
    ) -> Result<Arc<Pipeline>> {
        self.kernel_with(spec, preamble, label, spec.bindings)
    }

    /// [`Evaluator::kernel`] with `bindings` buffers bound (more than the spec's, for eval.comp's
    /// extra output parts).
    pub(crate) fn kernel_with(
        &self,
        spec: &KernelSpec,
        preamble: &Preamble,
        label: &str,
        bindings: u32,
    ) -> Result<Arc<Pipeline>> {
        let key = (preamble.key(spec.entry), bindings);
        if let Some(p) = self
            .pipelines
            .lock()
            .ok()
            .and_then(|m| m.get(&key).cloned())
        {
            return Ok(p);
        }
        let build = |spirv: &[u32]| {
            let kinds = spec.layout(spirv, bindings)?;
            self.gpu.pipeline_with(spirv, &kinds, spec.push_size)
        };
        let p = match (
            build(&self.compile(spec.entry, preamble, label)?),
            &self.spirv,
        ) {
            (Ok(p), _) => p,
            // A cached module the driver rejects is evicted and compiled again.
            (Err(Error::Vk { .. }), Some(cache)) => {
                let key = crate::shader::module_key(spec.entry, preamble, true);
                cache.evict(key);
                let fresh = crate::shader::compile(spec.entry, preamble, label, true, None)?;
                let p = build(&fresh)?;
                cache.store(key, &fresh);
                p
            }
            (Err(e), _) => return Err(e),
        };
        let p = Arc::new(p);
        if let Ok(mut m) = self.pipelines.lock() {
            m.insert(key, p.clone());
        }
        Ok(p)
    }

    /// An output buffer of at least `size` bytes: the spare one when it is large enough (a smaller
    /// spare is freed first, so two output buffers are never held at once).
    fn output_buffer(&self, size: u64) -> Result<OutputLoan<'_>> {
        self.loan(&self.spare_output, size, BufferUse::Readback, "output")
    }

    /// A point-table upload buffer of at least `size` bytes, reused as [`Evaluator::output_buffer`]
    /// reuses the output's.
    fn point_buffer(&self, size: u64) -> Result<OutputLoan<'_>> {
        self.loan(&self.spare_points, size, BufferUse::Upload, "point table")
    }

    fn loan<'s>(
        &'s self,
        slot: &'s Mutex<Option<Buffer>>,
        size: u64,
        usage: BufferUse,
        what: &'static str,
    ) -> Result<OutputLoan<'s>> {
        let spare = slot.lock().ok().and_then(|mut s| s.take());
        let buf = match spare {
            Some(b) if b.size() >= size => b,
            _ => self.gpu.buffer(size, usage, what)?,
        };
        Ok(OutputLoan {
            slot,
            buf: Some(buf),
        })
    }

    /// A table from the in-memory cache, built by `make` on first use.
    pub(crate) fn cached_table(
        &self,
        key: &str,
        make: impl FnOnce() -> Result<LutView>,
    ) -> Result<Arc<LutView>> {
        if let Some(t) = self.tables.lock().ok().and_then(|m| m.get(key).cloned()) {
            return Ok(t);
        }
        let t = Arc::new(make()?);
        if let Ok(mut m) = self.tables.lock() {
            m.insert(key.to_string(), t.clone());
        }
        Ok(t)
    }

    /// The albedo-table buffer of a material (a 16-byte placeholder when its variant reads none).
    pub(crate) fn lut_buffer(&self, m: &Material) -> Result<Buffer> {
        if let Some(t) = m.measured() {
            let bytes: &[u8] = bytemuck::cast_slice(t.data());
            let max = self.device().max_storage_buffer_range;
            if bytes.len() as u64 > max {
                return Err(Error::invalid(format!(
                    "{}: its table is {} bytes, over the {max} one storage buffer holds on {}",
                    m.label(),
                    bytes.len(),
                    self.device().name
                )));
            }
            return self.gpu.upload(bytes, "measured table");
        }
        match m.table() {
            None => self.gpu.buffer(16, BufferUse::Upload, "no albedo table"),
            Some(t) => {
                let bytes = tables::lut_bytes(t);
                self.gpu.upload(&bytes, "albedo table")
            }
        }
    }

    /// Resolves a model once for evaluation: its variant key, its parameter block, and, for a
    /// multiple-scattering variant, its albedo table (built on the device on first use, then
    /// cached per D × G × γ on this evaluator).
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Grid, Model};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let gold = ev.prepare(&Model::parse("d=ggx,f=conductor,ms=kulla-conty")?)?;
    /// let run = ev.eval(&gold, &Grid::default_grid())?;
    /// assert!(run.values.iter().all(|v| v.is_finite()));
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn prepare(&self, model: &Model) -> Result<Material> {
        if model.variant_key().ms == MultiScatter::None {
            return Material::new(model);
        }
        let t = tables::for_model(self, model)?;
        Material::with_table(model, Some(Arc::new(t)))
    }

    /// Evaluates a material over `grid` in f32 on the device, chunked to its limits, into a fresh
    /// array.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Grid, Model};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let ue4 = ev.prepare(&Model::preset("ue4")?)?;
    /// let run = ev.eval(&ue4, &Grid::default_grid())?;
    /// println!("{:.3e} evaluations/s", run.values.len() as f64 / 3.0 / run.kernel_s);
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval(&self, m: &Material, grid: &Grid) -> Result<GpuRun> {
        self.run_grid(&Kernel::default(), m, grid, run::Target::Own)
    }

    /// Evaluates with another kernel of `eval.comp`'s interface, or extra defines (`USE_POW`).
    pub fn eval_kernel(&self, kernel: &Kernel, m: &Material, grid: &Grid) -> Result<GpuRun> {
        self.run_grid(kernel, m, grid, run::Target::Own)
    }

    /// Evaluates a material at a list of direction records ([`crate::grid::RECORD_WORDS`] floats
    /// each, [`crate::grid::record`]) for each entry of a roughness table. A user file's material
    /// sees each record as its two vectors ([`records_to_vectors`]).
    pub fn eval_points(&self, m: &Material, points: &[f32], rough: &[[f32; 4]]) -> Result<GpuRun> {
        if !points.len().is_multiple_of(crate::grid::RECORD_WORDS) {
            return Err(Error::invalid(format!(
                "{} floats are not whole direction records of {} words (grid::record)",
                points.len(),
                crate::grid::RECORD_WORDS
            )));
        }
        let vectors;
        let table = if m.is_user() {
            vectors = records_to_vectors(points);
            &vectors
        } else {
            points
        };
        self.run(
            &Kernel::default(),
            m,
            table,
            Layout::Points(points.len() / crate::grid::RECORD_WORDS),
            rough,
            run::Target::Own,
        )
    }

    /// Evaluates a material over `grid` chunk by chunk, handing each chunk's values to `sink` in
    /// the output's C order (`[roughness][θi][θo][φ][rgb]`) instead of keeping them: memory stays
    /// bounded by one chunk whatever the grid. The returned run has no values.
    pub fn stream(&self, m: &Material, grid: &Grid, sink: &mut ChunkSink<'_>) -> Result<GpuRun> {
        self.run_grid(&Kernel::default(), m, grid, run::Target::Sink(sink))
    }

    /// Evaluates a material over `grid` into `out` (`grid.points() * 3` values, the layout of
    /// [`GpuRun::values`]) instead of a fresh array; the returned run has no values. A caller that
    /// evaluates many grids of one size (a parameter sweep) reuses its array, so the readback
    /// writes memory that is already mapped instead of paying the first-touch page faults of a new
    /// allocation each time.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Grid, Model};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let grid = Grid::default_grid();
    /// let mut out = vec![0f32; grid.points() * 3];
    /// for metallic in [0.0, 0.5, 1.0] {
    ///     let mut m = Model::preset("ue4")?;
    ///     m.set("metallic", &[metallic])?;
    ///     ev.eval_into(&ev.prepare(&m)?, &grid, &mut out)?;
    ///     // … use `out` before the next evaluation overwrites it
    /// }
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_into(&self, m: &Material, grid: &Grid, out: &mut [f32]) -> Result<GpuRun> {
        let want = grid.points() * 3;
        if out.len() != want {
            return Err(Error::invalid(format!(
                "eval_into: the output holds {} values, the grid needs {want} ({} points × RGB)",
                out.len(),
                grid.points()
            )));
        }
        self.run_grid(&Kernel::default(), m, grid, run::Target::Into(out))
    }

    /// A [`DeviceArray`] for grids of `grid`'s size, zeroed (so its pages are mapped before the
    /// first evaluation).
    pub fn device_array(&self, grid: &Grid) -> Result<DeviceArray> {
        self.device_array_with_room(grid.points() * 3, grid.points() * 3)
    }

    /// A [`DeviceArray`] for `pairs` direction pairs at `roughs` roughness values, which
    /// [`Evaluator::eval_pairs_in_place`] writes: `roughs · pairs · 3` values, with room past the
    /// end for the last invocation's padding (up to 7 pairs the kernel writes and nothing reads).
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// assert_eq!(ev.pairs_array(1001, 2)?.len(), 6006);
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn pairs_array(&self, pairs: usize, roughs: usize) -> Result<DeviceArray> {
        let len = pairs * roughs * 3;
        crate::grid::within_budget(&format!("{pairs} × {roughs} values"), len as u128 * 4)?;
        self.device_array_with_room(len, len + DIRS_PER_INVOCATION * 3)
    }

    /// A zeroed, mapped array of `len` values in a buffer of `room ≥ len` values.
    fn device_array_with_room(&self, len: usize, room: usize) -> Result<DeviceArray> {
        let mut buf = self
            .gpu
            .buffer((room * 4) as u64, BufferUse::Readback, "device array")?;
        let bytes = buf.read_mut()?;
        crate::vk::host::advise_huge_pages(bytes);
        bytes.fill(0);
        if bytemuck::try_cast_slice::<u8, f32>(bytes).is_err() {
            return Err(Error::invalid("device array memory is not 4-byte aligned"));
        }
        Ok(DeviceArray { buf, len })
    }

    /// Evaluates a material over `grid` into `out`, a [`DeviceArray`] of this evaluator: for a
    /// separable grid whose direction-pair count is a multiple of [`DIRS_PER_INVOCATION`] the
    /// kernel writes the result in place, in one dispatch with the array bound as up to
    /// [`MAX_OUT_PARTS`] parts ([`in_place_parts`]) or one part per dispatch
    /// ([`in_place_chunks`]), so nothing is copied back (`ue4` end to end 1.45–1.6×
    /// [`Evaluator::eval_into`]'s copy on lavapipe, at 0.91–0.98× the kernel's rate;
    /// benches/README.md); other grids are copied into it as `eval_into` does. The values, in the
    /// layout of [`GpuRun::values`], are [`DeviceArray::values`]; the returned run has none.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Grid, Model};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let grid = Grid::default_grid();
    /// let mut out = ev.device_array(&grid)?;
    /// for metallic in [0.0, 0.5, 1.0] {
    ///     let mut m = Model::preset("ue4")?;
    ///     m.set("metallic", &[metallic])?;
    ///     ev.eval_in_place(&ev.prepare(&m)?, &grid, &mut out)?;
    ///     let peak = out.values().iter().cloned().fold(0f32, f32::max);
    ///     println!("metallic {metallic}: peak f_r {peak}");
    /// }
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_in_place(
        &self,
        m: &Material,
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
        self.run_grid(&Kernel::default(), m, grid, run::Target::InPlace(out))
    }

    /// A grid's tables and layout through [`Evaluator::run`].
    fn run_grid(
        &self,
        kernel: &Kernel,
        m: &Material,
        grid: &Grid,
        target: run::Target<'_, '_>,
    ) -> Result<GpuRun> {
        let t = grid.tables();
        self.run(kernel, m, &t.dirs, Layout::of(grid), &t.rough, target)
    }
}
