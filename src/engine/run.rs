//! One GPU evaluation, in four steps: resolve (tuning and pipeline), bind (upload the inputs),
//! plan (the dispatches and the output buffer), execute (each dispatch's values into the target).

use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use super::plan::{
    Chunk, ChunkOrder, DIRS_PER_INVOCATION, MIN_CHUNK_BYTES, MIN_OUTPUT_BYTES, chunk_bytes,
    dir_stride, groups_for_size, in_place_chunks, in_place_parts, plan_chunks,
};
use super::tuning::Tuning;
use super::{ChunkSink, DeviceArray, Evaluator, GpuRun, Kernel, Layout, Material, OutputLoan};
use crate::error::{Error, Result};
use crate::kernels::EvalPush;
use crate::shader::user::Precision;
use crate::vk::{Bind, Buffer, BufferUse, Pipeline};

/// Where a run's values go.
pub(super) enum Target<'s, 'f> {
    /// A fresh array, returned in [`GpuRun::values`].
    Own,
    /// The caller's array ([`Evaluator::eval_into`]).
    Into(&'s mut [f32]),
    /// A device array, written in place where the layout allows ([`Evaluator::eval_in_place`]).
    InPlace(&'s mut DeviceArray),
    /// Chunk by chunk to a sink ([`Evaluator::stream`]).
    Sink(&'s mut ChunkSink<'f>),
}

impl Target<'_, '_> {
    /// The same target, borrowed for one run that may be followed by another.
    pub(super) fn reborrow(&mut self) -> Target<'_, '_> {
        match self {
            Target::Own => Target::Own,
            Target::Into(o) => Target::Into(o),
            Target::InPlace(a) => Target::InPlace(a),
            Target::Sink(s) => Target::Sink(s),
        }
    }
}

/// What one evaluation asks for.
struct Request<'a> {
    m: &'a Material,
    table: &'a [f32],
    layout: Layout,
    rough: &'a [[f32; 4]],
    /// A point table of vector pairs for the catalogue kernel (`POINT_VECTORS`: it makes the
    /// records itself).
    vectors: bool,
    /// Writes the point table of pairs [first, first + len / words) straight into a chunk's
    /// upload buffer (`table` is then empty): the caller's arrays are checked as they are copied.
    fill: Option<&'a PointFill<'a>>,
    /// The caller's vector arrays, imported where they lie, in place of a point table.
    imports: Option<&'a PairImports<'a>>,
    /// Parameter blocks, one per roughness row, in place of the material's own
    /// ([`Evaluator::eval_batch`]; the kernel is built with `PARAMS_ROWS`).
    params: Option<&'a [u8]>,
}

/// The caller's f32 vector arrays imported where they lie ([`crate::vk::Gpu::import_host`]): the
/// kernel reads them with no copy between.
pub(super) struct PairImports<'a> {
    /// ω_i's (N, 3) array, or the one (N, 6) array of pairs.
    first: crate::vk::HostImport<'a>,
    /// ω_o's (N, 3) array where the two are apart (the kernel's `POINT_SPLIT`, binding 5).
    second: Option<crate::vk::HostImport<'a>>,
    /// Bytes from one pair to the next in each.
    stride: u64,
    /// The kernel's flag (`POINT_CHECK`): set where a vector is not finite and unit.
    check: Buffer,
}

impl PairImports<'_> {
    /// The flag's binding: after ω_o's array where there is one.
    fn check_binding(&self) -> usize {
        5 + usize::from(self.second.is_some())
    }
}

/// Fills a chunk's point table from pair `first` on ([`Evaluator::eval_pairs`]).
pub(super) type PointFill<'a> = dyn Fn(usize, &mut [f32]) -> Result<()> + Sync + 'a;

impl<'a> Request<'a> {
    /// A request of `kernel` with the material's own parameters and its table as given.
    fn new(
        kernel: &Kernel,
        m: &'a Material,
        table: &'a [f32],
        layout: Layout,
        rough: &'a [[f32; 4]],
    ) -> Request<'a> {
        Request {
            m,
            table,
            layout,
            rough,
            vectors: kernel.extra.defines("POINT_VECTORS"),
            fill: None,
            imports: None,
            params: None,
        }
    }

    fn points(&self) -> bool {
        matches!(self.layout, Layout::Points(_))
    }

    /// Words per pair of a point table: a user file and `POINT_VECTORS` read the vectors (6), the
    /// catalogue otherwise records.
    fn point_words(&self) -> usize {
        if self.vectors {
            6
        } else {
            super::point_words(self.m)
        }
    }
}

/// The pipeline and the tuning it was compiled with.
struct Resolved {
    pipe: Arc<Pipeline>,
    tuning: Tuning,
    /// An in-place dispatch over several output parts: (parts, rows per part).
    parts: Option<(usize, usize)>,
}

/// The uploaded inputs: params, the direction tables (none for a point list, uploaded per chunk),
/// the roughness table and the albedo table.
struct Inputs {
    params: Buffer,
    tables: Option<Buffer>,
    rough: Buffer,
    lut: Buffer,
}

/// One dispatch of an in-place evaluation: its chunk and the (offset, range) in bytes of each of
/// its output parts in the device array.
type InPlaceDispatch = (Chunk, Vec<(u64, u64)>);

impl Evaluator {
    /// The general entry: `table` holds the direction tables of `layout`, `rough` the roughness
    /// table; the values go to `target`.
    pub(super) fn run(
        &self,
        kernel: &Kernel,
        m: &Material,
        table: &[f32],
        layout: Layout,
        rough: &[[f32; 4]],
        target: Target<'_, '_>,
    ) -> Result<GpuRun> {
        self.run_filled(kernel, m, table, None, layout, rough, target)
    }

    /// [`Evaluator::run`] with a point table written chunk by chunk by `fill` where one is given.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run_filled(
        &self,
        kernel: &Kernel,
        m: &Material,
        table: &[f32],
        fill: Option<&PointFill<'_>>,
        layout: Layout,
        rough: &[[f32; 4]],
        target: Target<'_, '_>,
    ) -> Result<GpuRun> {
        let req = Request {
            fill,
            ..Request::new(kernel, m, table, layout, rough)
        };
        self.run_request(kernel, req, target)
    }

    /// [`Evaluator::run`] over the caller's vector arrays imported where they lie; `None` where
    /// the kernel found a vector that is not finite and unit (the caller then takes the checked
    /// copy, which normalises it or names it).
    pub(super) fn run_imported(
        &self,
        kernel: &Kernel,
        m: &Material,
        imports: &PairImports<'_>,
        layout: Layout,
        rough: &[[f32; 4]],
        target: Target<'_, '_>,
    ) -> Result<Option<GpuRun>> {
        let req = Request {
            imports: Some(imports),
            ..Request::new(kernel, m, &[], layout, rough)
        };
        let run = self.run_request(kernel, req, target)?;
        let flag = imports.check.read()?;
        Ok((flag[..4] == [0; 4]).then_some(run))
    }

    /// ω_i's and ω_o's f32 arrays (one array from its first and its fourth value where `step` is
    /// 6) imported for the catalogue's pair kernel, or `None` where the device cannot read them
    /// where they lie: no import, or a start the kernel's vec4 loads and the device's binding
    /// offsets cannot take (every chunk starts at a multiple of 8 pairs).
    pub(super) fn import_pairs<'a>(
        &self,
        wi: &'a [f32],
        wo: &'a [f32],
        step: usize,
    ) -> Option<PairImports<'a>> {
        // A binding starts at the slice's start plus a whole number of invocations' pairs. Both
        // alignments are powers of two, so a start aligned to this one also has an aligned
        // offset from its import's aligned base: checked before anything is imported.
        let align = self.device().min_storage_buffer_offset_alignment.max(16);
        let stride: u64 = if step == 6 { 24 } else { 12 };
        let aligned = |s: &[f32]| (s.as_ptr() as u64).is_multiple_of(align);
        if !(stride * DIRS_PER_INVOCATION as u64).is_multiple_of(align)
            || !aligned(wi)
            || (step != 6 && !aligned(wo))
        {
            return None;
        }
        let first = self.gpu.import_host(bytemuck::cast_slice(wi))?;
        let second = if step == 6 {
            None
        } else {
            Some(self.gpu.import_host(bytemuck::cast_slice(wo))?)
        };
        let mut check = self
            .gpu
            .buffer(16, BufferUse::Readback, "pair check")
            .ok()?;
        check.fill(0).ok()?;
        Some(PairImports {
            first,
            second,
            stride,
            check,
        })
    }

    /// [`Evaluator::run`] with one parameter block per roughness row (`params`, the blocks of
    /// materials of `m`'s variant, back to back).
    pub(super) fn run_rows(
        &self,
        kernel: &Kernel,
        m: &Material,
        table: &[f32],
        layout: Layout,
        rough: &[[f32; 4]],
        params: &[u8],
    ) -> Result<GpuRun> {
        let req = Request {
            params: Some(params),
            ..Request::new(kernel, m, table, layout, rough)
        };
        self.run_request(kernel, req, Target::Own)
    }

    fn run_request(
        &self,
        kernel: &Kernel,
        req: Request<'_>,
        mut target: Target<'_, '_>,
    ) -> Result<GpuRun> {
        let m = req.m;
        let t0 = Instant::now();
        let res = self.resolve(kernel, &req, &target)?;
        let inputs = self.bind(&req, &res.tuning)?;
        if let Target::InPlace(arr) = &mut target
            && let Some(plan) = self.plan_in_place(&req, res.parts, arr.buf.size())
        {
            let (kernel_s, chunks) = self
                .execute_in_place(&req, &res, &inputs, arr, &plan)
                .map_err(|e| m.explain(e))?;
            return Ok(GpuRun {
                values: Vec::new(),
                kernel_s,
                wall_s: t0.elapsed().as_secs_f64(),
                chunks,
                alloc_retries: 0,
                read_in_place: req.imports.is_some(),
            });
        }
        // Any other layout reaches a device array through the chunk buffer, as for eval_into.
        let order = if matches!(target, Target::Sink(_)) {
            ChunkOrder::File
        } else {
            ChunkOrder::AllRoughness
        };
        let (chunks, obuf, alloc_retries) = self.plan(&req, order)?;
        let (values, kernel_s) = self
            .execute(&req, &res, &inputs, &chunks, obuf, &mut target)
            .map_err(|e| m.explain(e))?;
        Ok(GpuRun {
            values,
            kernel_s,
            wall_s: t0.elapsed().as_secs_f64(),
            chunks: chunks.len(),
            alloc_retries,
            read_in_place: req.imports.is_some(),
        })
    }

    /// The tuning for this device and request, and its pipeline. Into a device array whose rows
    /// need more than one binding the pipeline is the variant with several output bindings.
    fn resolve(
        &self,
        kernel: &Kernel,
        req: &Request<'_>,
        target: &Target<'_, '_>,
    ) -> Result<Resolved> {
        let mut tuning = Tuning::new(
            self.device(),
            self.stores,
            self.local_size,
            req.table.len(),
            req.rough.len(),
            req.points(),
        );
        // A user file's material runs the user kernel in eval.comp's place.
        let spec = match (req.m.is_user(), kernel.spec == crate::kernels::EVAL) {
            (false, _) => kernel.spec,
            (true, true) => crate::kernels::USER,
            (true, false) => {
                return Err(Error::invalid(format!(
                    "{}: a user file evaluates with its own kernel, not {}",
                    req.m.label(),
                    kernel.spec.entry
                )));
            }
        };
        let bound = spec.bindings as usize;
        let parts = match (target, req.layout) {
            (Target::InPlace(_), Layout::Grid { .. }) if spec == crate::kernels::EVAL => {
                in_place_parts(
                    req.layout.dirs(),
                    req.rough.len(),
                    self.chunk_bytes,
                    self.device().min_storage_buffer_offset_alignment,
                )
                .filter(|&(parts, _)| {
                    // The storage buffers (output part 0, the albedo table, the inputs not in
                    // uniform blocks) and the further parts, within the device's count.
                    let storage =
                        2 + usize::from(!tuning.tables_ubo) + usize::from(!tuning.rough_ubo);
                    storage + parts - 1 <= self.device().max_per_stage_storage_buffers as usize
                })
            }
            _ => None,
        };
        tuning.out_parts = parts.map(|p| p.0);
        let preamble = req
            .m
            .preamble(Precision::F32)
            .with(&tuning.preamble())
            .with(&kernel.extra);
        let split = req.imports.is_some_and(|i| i.second.is_some());
        let mut preamble = preamble
            .flag(
                "MEASURED_F64",
                req.m.measured_f64(self.device().float64, &kernel.extra),
            )
            .flag("POINT_SPLIT", split);
        // Imported arrays: ω_o's at binding 5 where they are apart, then the check's flag (a
        // point list never has output parts).
        let mut bindings = bound + parts.map_or(0, |p| p.0 - 1);
        if let Some(i) = req.imports {
            preamble = preamble.define("POINT_CHECK", i.check_binding());
            bindings = i.check_binding() + 1;
        }
        let pipe = self
            .kernel_with(&spec, &preamble, &req.m.label(), bindings as u32)
            .map_err(|e| req.m.explain(e))?;
        Ok(Resolved {
            pipe,
            tuning,
            parts,
        })
    }

    /// Uploads the inputs. A uniform block is declared at its full size, so its buffer is padded to
    /// it; a storage buffer takes the data as it is. A point list (24 bytes per pair) is uploaded
    /// chunk by chunk, so a long one never needs a binding beyond the storage-buffer range; the
    /// separable grid tables are small.
    fn bind(&self, req: &Request<'_>, tuning: &Tuning) -> Result<Inputs> {
        let g = &self.gpu;
        // Refused before any upload: a roughness table beyond one storage binding.
        let rough_bytes = std::mem::size_of_val(req.rough) as u64;
        if rough_bytes > self.device().max_storage_buffer_range {
            return Err(Error::invalid(format!(
                "{} roughness values ({rough_bytes} bytes) are over this device's binding range of {} bytes",
                req.rough.len(),
                self.device().max_storage_buffer_range
            )));
        }
        let upload = |bytes: &[u8], ubo: bool, what| {
            if ubo {
                let mut v = bytes.to_vec();
                v.resize(tuning.ubo_vec4s * 16, 0);
                g.upload(&v, what)
            } else {
                g.upload(bytes, what)
            }
        };
        let lut = self.lut_buffer(req.m)?;
        let params = match req.params {
            Some(b) => g.upload(b, "parameter rows")?,
            None => g.upload(&req.m.param_bytes(), "params")?,
        };
        let tables = if req.points() {
            None
        } else {
            Some(upload(
                bytemuck::cast_slice(req.table),
                tuning.tables_ubo,
                "direction tables",
            )?)
        };
        let rough = upload(
            bytemuck::cast_slice(req.rough),
            tuning.rough_ubo,
            "roughness table",
        )?;
        Ok(Inputs {
            params,
            tables,
            rough,
            lut,
        })
    }

    /// The dispatches of an in-place evaluation: one over the whole grid with `parts` output
    /// bindings, or one chunk of whole rows per dispatch; `None` when the layout needs the copy,
    /// or a chunk's output (its padding included) would reach past the array's `room` bytes.
    fn plan_in_place(
        &self,
        req: &Request<'_>,
        parts: Option<(usize, usize)>,
        room: u64,
    ) -> Option<Vec<InPlaceDispatch>> {
        let (dirs, roughs) = (req.layout.dirs(), req.rough.len());
        // Whole rows from pair dir0 (whole invocations, no padding).
        let row_bytes = dirs * 12;
        match parts {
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
            None => {
                // A point chunk's table (24 bytes a pair) is twice its output: a quarter of the
                // range for the output keeps both within it, as in `plan`.
                let cap = if req.points() {
                    self.chunk_bytes
                        .min(self.device().max_storage_buffer_range as usize / 4)
                } else {
                    self.chunk_bytes
                };
                let chunks = in_place_chunks(
                    req.points(),
                    dirs,
                    roughs,
                    cap,
                    self.device().max_workgroup_count_x as usize,
                    self.device().min_storage_buffer_offset_alignment,
                )?;
                let plan: Vec<InPlaceDispatch> = chunks
                    .into_iter()
                    .map(|c| {
                        let at = ((c.rough0 * dirs + c.dir0) * 12) as u64;
                        (c, vec![(at, chunk_bytes(&c) as u64)])
                    })
                    .collect();
                plan.iter()
                    .all(|(_, o)| o[0].0 + o[0].1 <= room)
                    .then_some(plan)
            }
        }
    }

    /// The direction tables chunk `c` binds at binding 1, and the bindings after the others: the
    /// grid's tables; the chunk's part of the caller's imported arrays (then ω_o's where they are
    /// apart and the check's flag); or its point table uploaded into `loan`.
    fn chunk_binds<'s: 'b, 'b>(
        &'s self,
        req: &'b Request<'_>,
        inputs: &'b Inputs,
        c: &Chunk,
        loan: &'b mut Option<OutputLoan<'s>>,
    ) -> Result<(Bind<'b>, Vec<Bind<'b>>)> {
        if let Some(t) = &inputs.tables {
            return Ok((t.into(), Vec::new()));
        }
        if let Some(imp) = req.imports {
            let (at, range) = (imp.stride * c.dir0 as u64, imp.stride * c.dirs as u64);
            let mut extra = Vec::new();
            if let Some(s) = &imp.second {
                extra.push(s.bind(at, range)?);
            }
            extra.push((&imp.check).into());
            return Ok((imp.first.bind(at, range)?, extra));
        }
        Ok((
            (&**loan.insert(self.chunk_points(req, c)?)).into(),
            Vec::new(),
        ))
    }

    /// A point chunk's table in its upload buffer: written by the request's fill (the caller's
    /// arrays checked as they are copied) or copied from its table.
    fn chunk_points(&self, req: &Request<'_>, c: &Chunk) -> Result<OutputLoan<'_>> {
        let w = req.point_words();
        // Whole vec4s: POINT_VECTORS reads the table as vec4s.
        let bytes = w * c.dirs * 4;
        let mut buf = self.point_buffer(bytes.next_multiple_of(16) as u64)?;
        let dst = &mut buf.read_mut()?[..bytes];
        match req.fill {
            Some(fill) => {
                let words = bytemuck::try_cast_slice_mut(dst)
                    .map_err(|_| Error::invalid("point table memory is not 4-byte aligned"))?;
                fill(c.dir0, words)?;
            }
            None => dst.copy_from_slice(bytemuck::cast_slice(
                &req.table[w * c.dir0..w * (c.dir0 + c.dirs)],
            )),
        }
        Ok(buf)
    }

    /// The chunks and the output buffer. An allocation failure retries with smaller chunks (a
    /// quarter each time). A point chunk's table (a record, 44 bytes per pair; a user file's
    /// vectors, 24) is at most 4× its output with one roughness value (12 bytes): a quarter of the
    /// range for the output keeps both within it.
    fn plan(
        &self,
        req: &Request<'_>,
        order: ChunkOrder,
    ) -> Result<(Vec<Chunk>, OutputLoan<'_>, usize)> {
        let range = self.device().max_storage_buffer_range as usize;
        let mut cap = self.chunk_bytes;
        let mut retries = 0;
        loop {
            let plan_cap = if req.points() {
                cap.min(range / 4)
            } else {
                cap
            };
            let chunks = plan_chunks(
                req.layout.dirs(),
                req.rough.len(),
                plan_cap,
                self.device().max_workgroup_count_x as usize,
                order,
            );
            let max_out = chunks
                .iter()
                .map(chunk_bytes)
                .max()
                .unwrap_or(MIN_OUTPUT_BYTES);
            match self.output_buffer(max_out as u64) {
                Ok(b) => return Ok((chunks, b, retries)),
                Err(Error::Alloc { .. }) if cap > MIN_CHUNK_BYTES => {
                    cap = (cap / 4).max(MIN_CHUNK_BYTES);
                    retries += 1;
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The push block of a chunk.
    fn push_for(req: &Request<'_>, c: &Chunk, row: u32) -> EvalPush {
        req.layout.push(c, row)
    }

    fn groups_of(&self, c: &Chunk) -> ([u32; 3], u32) {
        groups_for_size(
            c.dirs.div_ceil(DIRS_PER_INVOCATION),
            self.device().max_workgroup_count_x,
            self.local_size,
        )
    }

    fn progress(&self, done: u64, total: u64) {
        if let Some(p) = &self.opts.on_progress {
            p(done, total);
        }
    }

    /// The in-place dispatches: output part 0 at binding 3, the albedo table at 4, further parts
    /// at 5.. . Returns the kernel time and the dispatch count.
    fn execute_in_place(
        &self,
        req: &Request<'_>,
        res: &Resolved,
        inputs: &Inputs,
        arr: &mut DeviceArray,
        plan: &[InPlaceDispatch],
    ) -> Result<(f64, usize)> {
        if self.opts.poison_output {
            arr.buf.fill(0xff)?;
        }
        let total = (req.layout.dirs() * req.rough.len()) as u64;
        let (mut done, mut kernel_s) = (0u64, 0.0);
        for (c, outs) in plan {
            let (groups, row) = self.groups_of(c);
            let part = |&(offset, range): &(u64, u64)| Bind {
                buffer: &arr.buf,
                offset,
                range,
            };
            let mut loan = None;
            let (tables, wo) = self.chunk_binds(req, inputs, c, &mut loan)?;
            let mut binds = vec![
                (&inputs.params).into(),
                tables,
                (&inputs.rough).into(),
                part(&outs[0]),
                (&inputs.lut).into(),
            ];
            binds.extend(outs[1..].iter().map(part));
            binds.extend(wo);
            kernel_s += self.gpu.dispatch_bound(
                &res.pipe,
                &binds,
                bytemuck::bytes_of(&Self::push_for(req, c, row)),
                groups,
            )?;
            done += (c.dirs * c.roughs) as u64;
            self.progress(done, total);
        }
        Ok((kernel_s, plan.len()))
    }

    /// The chunked dispatches through the output buffer, each chunk's planes copied to the target.
    fn execute(
        &self,
        req: &Request<'_>,
        res: &Resolved,
        inputs: &Inputs,
        chunks: &[Chunk],
        mut obuf: OutputLoan<'_>,
        target: &mut Target<'_, '_>,
    ) -> Result<(Vec<f32>, f64)> {
        let (dirs, roughs) = (req.layout.dirs(), req.rough.len());
        // Fresh zero pages backed by huge pages (vk::host); every element is overwritten below.
        let mut values = if matches!(target, Target::Own) {
            crate::vk::host::try_zeroed_vec(dirs * roughs * 3).ok_or_else(|| {
                Error::invalid(format!(
                    "cannot allocate {} bytes of host memory (use --stream to write the grid chunk by chunk)",
                    dirs * roughs * 12
                ))
            })?
        } else {
            Vec::new()
        };
        let total = (dirs * roughs) as u64;
        let (mut done, mut kernel_s) = (0u64, 0.0);
        for c in chunks {
            let (groups, row) = self.groups_of(c);
            let mut loan = None;
            let (tables, wo) = self.chunk_binds(req, inputs, c, &mut loan)?;
            if self.opts.poison_output {
                obuf.fill(0xff)?;
            }
            let mut binds = vec![
                (&inputs.params).into(),
                tables,
                (&inputs.rough).into(),
                (&*obuf).into(),
                (&inputs.lut).into(),
            ];
            binds.extend(wo);
            kernel_s += self.gpu.dispatch_bound(
                &res.pipe,
                &binds,
                bytemuck::bytes_of(&Self::push_for(req, c, row)),
                groups,
            )?;
            let out: &[f32] = bytemuck::cast_slice(&obuf.read()?[..chunk_bytes(c)]);
            deliver(c, dirs, out, target, &mut values)?;
            done += (c.dirs * c.roughs) as u64;
            self.progress(done, total);
        }
        Ok((values, kernel_s))
    }
}

/// Hands a chunk's planes to the target: plane j goes to row rough0 + j, columns dir0.. of the
/// result, copied in parallel (a 280 MB result is ~35 ms of memcpy on one core); a sink receives
/// the file-order planes as they are.
fn deliver(
    c: &Chunk,
    dirs: usize,
    out: &[f32],
    target: &mut Target<'_, '_>,
    own: &mut [f32],
) -> Result<()> {
    let plane = dir_stride(c.dirs) * 3;
    let dest: &mut [f32] = match target {
        Target::Sink(f) => {
            for j in 0..c.roughs {
                f(&out[j * plane..j * plane + c.dirs * 3])?;
            }
            return Ok(());
        }
        Target::Own => own,
        Target::Into(o) => o,
        Target::InPlace(a) => a.values_mut(),
    };
    dest.par_chunks_mut(dirs * 3)
        .skip(c.rough0)
        .take(c.roughs)
        .zip(out.par_chunks(plane))
        .for_each(|(row, src)| {
            row[c.dir0 * 3..(c.dir0 + c.dirs) * 3].copy_from_slice(&src[..c.dirs * 3]);
        });
    Ok(())
}
