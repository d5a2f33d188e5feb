//! Evaluation in f64 on the device: a user file's f64 build (the same GLSL with `double` types and
//! `math64.glsl`), the reference its f32 build is checked against. Chunked like the f32 path, with
//! 24 bytes of output per point.

use super::plan::{ChunkOrder, plan_chunks};
use super::{Evaluator, Layout, Material};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::kernels::{CATALOGUE64, USER};
use crate::shader::user::Precision;
use crate::vk::BufferUse;

/// Result of an f64 evaluation on the device.
#[derive(Clone, Debug)]
pub struct F64Run {
    /// f_r, `[rows][dirs][3]` as [`super::GpuRun::values`].
    pub values: Vec<f64>,
    /// Sum of kernel times, seconds.
    pub kernel_s: f64,
    /// Dispatches used.
    pub chunks: usize,
}

impl Evaluator {
    /// Evaluates a material over `grid` in f64 on the device: a user file's f64 build, or the
    /// catalogue's terms built at f64 (`catalogue64.comp`; not the multiple-scattering variants).
    /// Both read the f32 path's inputs widened, so they compare with the f32 values and with the
    /// CPU f64 twin at the same inputs.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Grid};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let m = ev.prepare(&vkbrdf::io::brdf::read("mine.brdf".as_ref())?)?;
    /// let reference = ev.eval_f64(&m, &Grid::default_grid())?;
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_f64(&self, m: &Material, grid: &Grid) -> Result<F64Run> {
        let t = grid.tables();
        self.run_f64(m, Table::F32(&t.dirs), Layout::of(grid), &t.rough)
    }

    /// [`Evaluator::eval_f64`] at the grid's exact f64 directions ([`Grid::dirs_f64`]) rather
    /// than the f32-rounded tables: what a comparison with another model's f64 reference at the
    /// same exact directions needs (the rounded tables are not unit vectors to f64 precision).
    pub fn eval_f64_exact(&self, m: &Material, grid: &Grid) -> Result<F64Run> {
        let t = grid.tables();
        self.run_f64(m, Table::F64(&grid.dirs_f64()), Layout::of(grid), &t.rough)
    }

    /// [`Evaluator::eval_f64`] at direction pairs given as vectors: ω_i then ω_o, 6 floats a pair
    /// (the layout of [`Evaluator::eval_vectors`]), for each row of `rough`.
    pub fn eval_f64_vectors(
        &self,
        m: &Material,
        vectors: &[f32],
        rough: &[[f32; 4]],
    ) -> Result<F64Run> {
        self.run_f64(
            m,
            Table::F32(vectors),
            Layout::Points(vectors.len() / 6),
            rough,
        )
    }

    /// [`Evaluator::eval_f64_vectors`] at vectors given in f64: the catalogue's records made from
    /// them exactly, a user file's f64 build reading them as they are (the end-to-end reference).
    pub fn eval_f64_vectors_exact(
        &self,
        m: &Material,
        vectors: &[f64],
        rough: &[[f32; 4]],
    ) -> Result<F64Run> {
        self.run_f64(
            m,
            Table::F64(vectors),
            Layout::Points(vectors.len() / 6),
            rough,
        )
    }

    fn run_f64(
        &self,
        m: &Material,
        table: Table<'_>,
        layout: Layout,
        rough: &[[f32; 4]],
    ) -> Result<F64Run> {
        if let Some(t) = m.measured() {
            // A measured file's f64 reference is its CPU twin.
            let start = std::time::Instant::now();
            let (tab, round): (Vec<f64>, bool) = match table {
                Table::F32(v) => (v.iter().map(|&x| f64::from(x)).collect(), true),
                Table::F64(v) => (v.to_vec(), false),
            };
            let values = super::cpu::measured_values(t, &tab, layout, rough, round)?;
            return Ok(F64Run {
                values,
                kernel_s: start.elapsed().as_secs_f64(),
                chunks: 0,
            });
        }
        if !self.device().float64 {
            return Err(Error::invalid(
                "this device has no shaderFloat64: the f64 build cannot run on it",
            ));
        }
        let user = m.is_user();
        if !user && m.key().ms != crate::model::MultiScatter::None {
            return Err(Error::invalid(format!(
                "{}: the catalogue's f64 GPU build has no albedo tables yet (ms=); its f64 reference is the CPU twin",
                m.label()
            )));
        }
        let points = matches!(layout, Layout::Points(_));
        // The catalogue kernel reads records (cos, sin) where the user kernel reads vectors.
        let (records, exact);
        let table = match (user, points, table) {
            (false, true, Table::F32(v)) => {
                records = vectors_to_records(v);
                Table::F32(&records)
            }
            (false, true, Table::F64(v)) => {
                exact = vectors_to_records_f64(v);
                Table::F64(&exact)
            }
            (_, _, t) => t,
        };
        let words = super::point_words(m);
        let (spec, preamble, per_invocation) = if user {
            let p = m
                .preamble(Precision::F64)
                .define("EVAL_DIRS", format!("{}u", super::DIRS_PER_INVOCATION))
                .define("EVAL_LOCAL_SIZE", super::LOCAL_SIZE)
                .flag("POINT_LIST", points)
                .flag("USER_TABLES64", matches!(table, Table::F64(_)));
            (USER, p, super::DIRS_PER_INVOCATION)
        } else {
            let p = m
                .preamble(Precision::F32)
                .flag("VKB_F64_TERMS", true)
                .flag("POINT_LIST", points);
            (CATALOGUE64, p, 1)
        };
        let pipe = self
            .kernel(&spec, &preamble, &format!("{} (f64)", m.label()))
            .map_err(|e| m.explain(e))?;
        let g = self.gpu();
        let params = g.upload(&m.param_bytes(), "params")?;
        let rows = if user {
            g.upload(bytemuck::cast_slice(rough), "row table")?
        } else {
            // (r, α, the Gaussian normalisation in f64 at the f32 α), as the f64 twin takes them.
            let r64: Vec<[f64; 4]> = rough
                .iter()
                .map(|r| {
                    let a = f64::from(r[1]);
                    [
                        f64::from(r[0]),
                        a,
                        crate::cpu::ndf::gaussian_norm(a),
                        f64::from(r[3]),
                    ]
                })
                .collect();
            g.upload(bytemuck::cast_slice(&r64), "roughness table")?
        };
        // The catalogue kernel reads f64 tables: the f32 ones widened.
        let widened: Vec<f64>;
        let table = match (user, table) {
            (false, Table::F32(t)) => {
                widened = t.iter().map(|&x| f64::from(x)).collect();
                Table::F64(&widened)
            }
            (_, t) => t,
        };
        let lut = g.buffer(16, BufferUse::Upload, "no albedo table")?;
        let tables = if points {
            None
        } else {
            Some(g.upload(table.bytes(0, table.len()), "direction tables")?)
        };
        let dirs = layout.dirs();
        // Half the f32 path's budget: twice the bytes per value. A point chunk's table (a record
        // in f64, 88 bytes a pair) is kept within one binding as well: at most range / 96 pairs.
        let range = self.device().max_storage_buffer_range as usize;
        let cap = if points {
            (self.chunk_bytes() / 2).min(range / 8)
        } else {
            self.chunk_bytes() / 2
        };
        let chunks = plan_chunks(
            dirs,
            rough.len(),
            cap,
            self.device().max_workgroup_count_x as usize,
            ChunkOrder::AllRoughness,
        );
        let max_out = chunks
            .iter()
            .map(|c| c.dirs * c.roughs * 24)
            .max()
            .unwrap_or(24);
        let out = g.buffer(max_out as u64, BufferUse::Readback, "f64 output")?;
        let mut values =
            crate::vk::host::try_zeroed_vec(dirs * rough.len() * 3).ok_or_else(|| {
                Error::invalid(format!(
                    "cannot allocate {} bytes of host memory for the f64 values",
                    dirs * rough.len() * 24
                ))
            })?;
        let mut kernel_s = 0.0;
        for c in &chunks {
            let chunk_table;
            let tbuf = match &tables {
                Some(t) => t,
                None => {
                    let part = table.bytes(words * c.dir0, words * (c.dir0 + c.dirs));
                    chunk_table = g.upload(part, "point table")?;
                    &chunk_table
                }
            };
            let (groups, row) = super::groups_for(
                c.dirs.div_ceil(per_invocation),
                self.device().max_workgroup_count_x,
            );
            let push = layout.push(c, row);
            let binds: &[&crate::vk::Buffer] = if user {
                &[&params, tbuf, &rows, &out, &lut]
            } else {
                &[&params, tbuf, &rows, &out]
            };
            kernel_s += g
                .dispatch(&pipe, binds, bytemuck::bytes_of(&push), groups)
                .map_err(|e| m.explain(e))?;
            let got: &[f64] = bytemuck::try_cast_slice(&out.read()?[..c.dirs * c.roughs * 24])
                .map_err(|_| Error::invalid("f64 output memory is not 8-byte aligned"))?;
            for j in 0..c.roughs {
                let dst = ((c.rough0 + j) * dirs + c.dir0) * 3;
                values[dst..dst + c.dirs * 3]
                    .copy_from_slice(&got[j * c.dirs * 3..(j + 1) * c.dirs * 3]);
            }
        }
        Ok(F64Run {
            values,
            kernel_s,
            chunks: chunks.len(),
        })
    }

    /// Evaluates a material at direction pairs given as vectors in the local frame (ω_i then ω_o,
    /// 6 floats a pair, unit length), for each row of `rough`: a user file sees them as given; a
    /// catalogue model at their records ([`vectors_to_records`]: θi, θo, φ_o − φ_i, the
    /// well-conditioned differences, and ω_i's azimuth, which turns an anisotropic lobe's tangent
    /// frame pair by pair). With shaderFloat64 the kernel makes each record itself, in f64 as
    /// [`crate::grid::record`] does, from the 24 bytes of the pair; without it the host does.
    pub fn eval_vectors(
        &self,
        m: &Material,
        vectors: &[f32],
        rough: &[[f32; 4]],
    ) -> Result<super::GpuRun> {
        if !vectors.len().is_multiple_of(6) {
            return Err(Error::invalid(format!(
                "{} floats are not whole vector pairs of 6",
                vectors.len()
            )));
        }
        let user = m.is_user();
        if !user && !self.device().float64 {
            return self.eval_points(m, &vectors_to_records(vectors), rough);
        }
        let kernel = super::Kernel::pairs(user);
        self.run(
            &kernel,
            m,
            vectors,
            Layout::Points(vectors.len() / 6),
            rough,
            super::run::Target::Own,
        )
    }
}

impl Evaluator {
    /// Evaluates several materials of one variant (one model with different parameter values) at
    /// the same vector pairs in one dispatch: row j of `rough` with `mats[j]`'s parameters, values
    /// `[j][pair][rgb]` as [`Evaluator::eval_vectors`] gives them for one material and one row.
    /// What a fit's candidates need: a step's every finite-difference neighbour, or a start set,
    /// costs one launch instead of one each. Materials must share their variant, their albedo
    /// table and, for user files, their source to share a dispatch: a batch of several is one
    /// dispatch per group. A measured file has no parameters to vary.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Model};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let mats: Vec<_> = [0.0, 0.5, 1.0]
    ///     .iter()
    ///     .map(|&m| {
    ///         let mut ue4 = Model::preset("ue4")?;
    ///         ue4.set("metallic", &[m])?;
    ///         ev.prepare(&ue4)
    ///     })
    ///     .collect::<vkbrdf::Result<_>>()?;
    /// let pair = [0.0f32, 0.6, 0.8, 0.0, -0.6, 0.8];
    /// let run = ev.eval_batch(&mats, &pair, &[[0.5, 0.25, 0.0, 0.0]; 3])?;
    /// assert_eq!(run.values.len(), 9);
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_batch(
        &self,
        mats: &[Material],
        vectors: &[f32],
        rough: &[[f32; 4]],
    ) -> Result<super::GpuRun> {
        if mats.is_empty() {
            return Err(Error::invalid("a batch of no materials"));
        }
        if mats.len() != rough.len() {
            return Err(Error::invalid(format!(
                "a batch of {} materials has {} roughness rows (one each)",
                mats.len(),
                rough.len()
            )));
        }
        if !vectors.len().is_multiple_of(6) {
            return Err(Error::invalid(format!(
                "{} floats are not whole vector pairs of 6",
                vectors.len()
            )));
        }
        if let Some(m) = mats.iter().find(|m| m.is_measured()) {
            return Err(Error::invalid(format!(
                "{}: a measured file has no parameters to batch",
                m.label()
            )));
        }
        // Groups of one variant and one albedo table, each one dispatch.
        let key = |m: &Material| {
            (
                m.preamble(Precision::F32).identity(),
                m.table().map(|t| t as *const _ as usize),
            )
        };
        // (variant, albedo table's address) and the materials of that group.
        type Group = ((String, Option<usize>), Vec<usize>);
        let mut groups: Vec<Group> = Vec::new();
        for (j, m) in mats.iter().enumerate() {
            let k = key(m);
            match groups.iter_mut().find(|g| g.0 == k) {
                Some(g) => g.1.push(j),
                None => groups.push((k, vec![j])),
            }
        }
        if groups.len() == 1 {
            return self.eval_rows(mats, vectors, rough);
        }
        let per = vectors.len() / 2;
        let mut out = super::GpuRun {
            values: vec![0f32; mats.len() * per],
            kernel_s: 0.0,
            wall_s: 0.0,
            chunks: 0,
            alloc_retries: 0,
            read_in_place: false,
        };
        for (_, idx) in groups {
            let ms: Vec<Material> = idx.iter().map(|&j| mats[j].clone()).collect();
            let rs: Vec<[f32; 4]> = idx.iter().map(|&j| rough[j]).collect();
            let run = self.eval_rows(&ms, vectors, &rs)?;
            for (k, &j) in idx.iter().enumerate() {
                out.values[j * per..(j + 1) * per]
                    .copy_from_slice(&run.values[k * per..(k + 1) * per]);
            }
            out.kernel_s += run.kernel_s;
            out.wall_s += run.wall_s;
            out.chunks += run.chunks;
            out.alloc_retries += run.alloc_retries;
        }
        Ok(out)
    }

    /// One dispatch of [`Evaluator::eval_batch`]: materials of one variant and albedo table.
    fn eval_rows(
        &self,
        mats: &[Material],
        vectors: &[f32],
        rough: &[[f32; 4]],
    ) -> Result<super::GpuRun> {
        let first = &mats[0];
        let mut bytes = Vec::with_capacity(mats.len() * first.param_bytes().len());
        for m in mats {
            bytes.extend(m.param_bytes());
        }
        let user = first.is_user();
        let stride = first.param_bytes().len() / 4;
        // The catalogue's kernel makes each record from the vectors where it has f64; without
        // it the host makes them, as eval_vectors does.
        let in_kernel = user || self.device().float64;
        let kernel = super::Kernel {
            spec: crate::kernels::EVAL,
            extra: crate::shader::Preamble::new()
                .flag("POINT_VECTORS", !user && in_kernel)
                .flag("PARAMS_ROWS", true)
                .define("PARAMS_STRIDE", format!("{stride}u")),
        };
        let records;
        let (table, words) = if in_kernel {
            (vectors, 6)
        } else {
            records = vectors_to_records(vectors);
            (&records[..], crate::grid::RECORD_WORDS)
        };
        self.run_rows(
            &kernel,
            first,
            table,
            Layout::Points(table.len() / words),
            rough,
            &bytes,
        )
    }

    /// Evaluates a material at direction pairs as the caller holds them. Where the device
    /// imports host memory and the arrays are f32 on a 16-byte start, the kernel reads them
    /// where they lie and checks each vector itself ([`GpuRun::read_in_place`](super::GpuRun));
    /// otherwise, or where a vector is not finite and unit, each chunk's pairs are checked as
    /// they are copied straight into the device's upload buffer
    /// ([`crate::grid::PairArrays::check_into`]). The two give the same bits. Returns the run and
    /// how many pairs had a vector normalised. Values as [`Evaluator::eval_vectors`].
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Model, grid::PairArrays};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let m = ev.prepare(&Model::preset("ue4")?)?;
    /// let (wi, wo) = ([0.0f32, 0.6, 0.8], [0.0f32, -0.6, 0.8]);
    /// let (run, normalised) = ev.eval_pairs(&m, &PairArrays::split(&wi, &wo)?, &[[0.5, 0.25, 0.0, 0.0]])?;
    /// assert_eq!((run.values.len(), normalised), (3, 0));
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_pairs<T: crate::grid::PairScalar>(
        &self,
        m: &Material,
        pairs: &crate::grid::PairArrays<'_, T>,
        rough: &[[f32; 4]],
    ) -> Result<(super::GpuRun, usize)> {
        self.run_pairs(m, pairs, rough, super::run::Target::Own)
    }

    /// The pairs' run into `target`: read where they lie where the device can
    /// ([`Evaluator::pairs_in_place`]), else checked chunk by chunk into the upload buffer; on a
    /// device without shaderFloat64 the catalogue's records are made on the host
    /// ([`vectors_to_records`]), as [`Evaluator::eval_vectors`] makes them.
    fn run_pairs<T: crate::grid::PairScalar>(
        &self,
        m: &Material,
        pairs: &crate::grid::PairArrays<'_, T>,
        rough: &[[f32; 4]],
        mut target: super::run::Target<'_, '_>,
    ) -> Result<(super::GpuRun, usize)> {
        let n = pairs.len();
        if !m.is_user() && !self.device().float64 {
            let (v, normalised) = pairs.to_vectors()?;
            let records = vectors_to_records(&v);
            let run = self.run(
                &super::Kernel::default(),
                m,
                &records,
                Layout::Points(n),
                rough,
                target,
            )?;
            return Ok((run, normalised));
        }
        if let Some(imp) = self.pairs_in_place(m, pairs)
            && let Some(run) = self.run_imported(
                &super::Kernel::pairs(false),
                m,
                &imp,
                Layout::Points(n),
                rough,
                target.reborrow(),
            )?
        {
            return Ok((run, 0));
        }
        let normalised = std::sync::atomic::AtomicUsize::new(0);
        let fill = |first: usize, out: &mut [f32]| -> Result<()> {
            let k = pairs.check_into(first, out)?;
            normalised.fetch_add(k, std::sync::atomic::Ordering::Relaxed);
            Ok(())
        };
        let run = self.run_filled(
            &super::Kernel::pairs(m.is_user()),
            m,
            &[],
            Some(&fill),
            Layout::Points(n),
            rough,
            target,
        )?;
        Ok((run, normalised.into_inner()))
    }

    /// [`Evaluator::eval_pairs`] into `out`, an array of this evaluator made by
    /// [`Evaluator::pairs_array`] for these pairs and rows: the kernel writes each chunk's values
    /// in place, so nothing is copied back and no fresh page is touched (other layouts, such as
    /// several roughness rows of a pair count that is not a multiple of
    /// [`super::DIRS_PER_INVOCATION`], are copied into it). The values are
    /// [`super::DeviceArray::values`]; the returned run has none.
    ///
    /// ```no_run
    /// use vkbrdf::{EvalOptions, Evaluator, Model, grid::PairArrays};
    /// let ev = Evaluator::new(&EvalOptions::default())?;
    /// let m = ev.prepare(&Model::preset("ue4")?)?;
    /// let (wi, wo) = ([0.0f32, 0.6, 0.8], [0.0f32, -0.6, 0.8]);
    /// let pairs = PairArrays::split(&wi, &wo)?;
    /// let mut out = ev.pairs_array(1, 1)?;
    /// ev.eval_pairs_in_place(&m, &pairs, &[[0.5, 0.25, 0.0, 0.0]], &mut out)?;
    /// assert!(out.values()[0] > 0.0);
    /// # Ok::<(), vkbrdf::Error>(())
    /// ```
    pub fn eval_pairs_in_place<T: crate::grid::PairScalar>(
        &self,
        m: &Material,
        pairs: &crate::grid::PairArrays<'_, T>,
        rough: &[[f32; 4]],
        out: &mut super::DeviceArray,
    ) -> Result<(super::GpuRun, usize)> {
        let n = pairs.len();
        let want = n * rough.len() * 3;
        if out.len() != want {
            return Err(Error::invalid(format!(
                "eval_pairs_in_place: the device array holds {} values, the pairs need {want} ({n} pairs × {} roughness values × RGB)",
                out.len(),
                rough.len()
            )));
        }
        if !self.gpu.owns(&out.buf) {
            return Err(Error::invalid(
                "eval_pairs_in_place: the device array belongs to another evaluator's device",
            ));
        }
        self.run_pairs(m, pairs, rough, super::run::Target::InPlace(out))
    }
}

impl Evaluator {
    /// The caller's arrays imported for the catalogue's pair kernel where the device can read
    /// them where they lie: f32, and an import the device takes ([`Evaluator::import_pairs`]).
    /// The kernel checks every vector as the host's check would; where all are finite and unit
    /// the check's copy would hold the same floats, so the values are the same bits, and
    /// otherwise the run is done again through the copy.
    fn pairs_in_place<'a, T: crate::grid::PairScalar>(
        &self,
        m: &Material,
        pairs: &crate::grid::PairArrays<'a, T>,
    ) -> Option<super::run::PairImports<'a>> {
        if m.is_user() || !self.device().float64 || self.opts.copy_pairs {
            return None;
        }
        let (wi, wo, step) = pairs.f32_arrays()?;
        self.import_pairs(wi, wo, step)
    }
}

/// A direction table in f32 (as the f32 kernels read it) or exact f64.
#[derive(Clone, Copy)]
enum Table<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
}

impl Table<'_> {
    fn len(&self) -> usize {
        match self {
            Table::F32(t) => t.len(),
            Table::F64(t) => t.len(),
        }
    }

    /// Elements [a, b) as bytes.
    fn bytes(&self, a: usize, b: usize) -> &[u8] {
        match self {
            Table::F32(t) => bytemuck::cast_slice(&t[a..b]),
            Table::F64(t) => bytemuck::cast_slice(&t[a..b]),
        }
    }
}

/// The record of one vector pair, ω_i then ω_o ([`crate::grid::record`]).
fn pair_record(p: [f64; 6]) -> crate::grid::Record {
    crate::grid::record(
        glam::DVec3::new(p[0], p[1], p[2]),
        glam::DVec3::new(p[3], p[4], p[5]),
    )
}

/// Point records ([`crate::grid::record`]) from vector pairs (ω_i, ω_o), computed in f64 from the
/// f32 inputs and rounded once, on every core.
pub fn vectors_to_records(v: &[f32]) -> Vec<f32> {
    use rayon::prelude::*;
    let w = crate::grid::RECORD_WORDS;
    let mut out = vec![0f32; v.len() / 6 * w];
    out.par_chunks_mut(w)
        .zip(v.par_chunks_exact(6))
        .for_each(|(r, p)| {
            let p = [p[0], p[1], p[2], p[3], p[4], p[5]].map(f64::from);
            r.copy_from_slice(&crate::grid::record_f32(&pair_record(p)));
        });
    out
}

/// Point records in f64 from f64 vector pairs, on every core.
pub fn vectors_to_records_f64(v: &[f64]) -> Vec<f64> {
    use rayon::prelude::*;
    v.par_chunks_exact(6)
        .flat_map_iter(|p| pair_record([p[0], p[1], p[2], p[3], p[4], p[5]]))
        .collect()
}

/// Vector pairs (ω_i at azimuth φ_i, ω_o at φ_i + φ) from point records: what a user file sees at
/// a record.
pub fn records_to_vectors(r: &[f32]) -> Vec<f32> {
    r.chunks_exact(crate::grid::RECORD_WORDS)
        .flat_map(|p| {
            let q: Vec<f64> = p.iter().map(|&x| f64::from(x)).collect();
            let (ci, si, co, so, cp, sp, cpi, spi) =
                (q[0], q[1], q[2], q[3], q[4], q[5], q[9], q[10]);
            // ω_o's azimuth φ_i + φ.
            let (cx, cy) = (cpi * cp - spi * sp, spi * cp + cpi * sp);
            [si * cpi, si * spi, ci, so * cx, so * cy, co].map(|x| x as f32)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_and_vectors_round_trip() {
        let (ti, to, phi, phi_i) = (0.3f64, 1.1f64, 2.0f64, 0.7f64);
        let wi = glam::DVec3::new(ti.sin() * phi_i.cos(), ti.sin() * phi_i.sin(), ti.cos());
        let a = phi_i + phi;
        let wo = glam::DVec3::new(to.sin() * a.cos(), to.sin() * a.sin(), to.cos());
        let rec = crate::grid::record_f32(&crate::grid::record(wi, wo));
        assert!(
            (rec[4] as f64 - phi.cos()).abs() < 1e-7 && (rec[9] as f64 - phi_i.cos()).abs() < 1e-7
        );
        let back = vectors_to_records(&records_to_vectors(&rec));
        for (a, b) in rec.iter().zip(&back) {
            assert!((a - b).abs() < 1e-6, "{rec:?} {back:?}");
        }
    }
}
