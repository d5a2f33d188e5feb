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
        let (mut kernel_s, mut chunks) = (0.0, 0);
        let grouped = by_azimuth(m, vectors, rough.len(), 0.0f64, |mm, sub| {
            let r = self.run_f64(mm, Table::F32(sub), Layout::Points(sub.len() / 6), rough)?;
            kernel_s += r.kernel_s;
            chunks += r.chunks;
            Ok(r.values)
        })?;
        if let Some(values) = grouped {
            return Ok(F64Run {
                values,
                kernel_s,
                chunks,
            });
        }
        self.run_f64(
            m,
            Table::F32(vectors),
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
        let records;
        let table = match (user, points, table) {
            (false, true, Table::F32(v)) => {
                records = vectors_to_records(v);
                Table::F32(&records)
            }
            (_, _, t) => t,
        };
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
        // Half the f32 path's budget: twice the bytes per value.
        let chunks = plan_chunks(
            dirs,
            rough.len(),
            self.chunk_bytes() / 2,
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
                    let part = table.bytes(6 * c.dir0, 6 * (c.dir0 + c.dirs));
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
    /// catalogue model (isotropic) at the same (θi, θo, φ_o − φ_i).
    pub fn eval_vectors(
        &self,
        m: &Material,
        vectors: &[f32],
        rough: &[[f32; 4]],
    ) -> Result<super::GpuRun> {
        let mut timing = (0.0, 0.0, 0, 0);
        let grouped = by_azimuth(m, vectors, rough.len(), 0.0f32, |mm, sub| {
            let r = self.eval_points(mm, &vectors_to_records(sub), rough)?;
            timing = (
                timing.0 + r.kernel_s,
                timing.1 + r.wall_s,
                timing.2 + r.chunks,
                timing.3 + r.alloc_retries,
            );
            Ok(r.values)
        })?;
        if let Some(values) = grouped {
            return Ok(super::GpuRun {
                values,
                kernel_s: timing.0,
                wall_s: timing.1,
                chunks: timing.2,
                alloc_retries: timing.3,
            });
        }
        if m.is_user() {
            self.run(
                &super::Kernel::default(),
                m,
                vectors,
                Layout::Points(vectors.len() / 6),
                rough,
                super::run::Target::Own,
            )
        } else {
            self.eval_points(m, &vectors_to_records(vectors), rough)
        }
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

/// Most distinct ω_i azimuths [`by_azimuth`] evaluates (one dispatch each): a 256² sphere's pixels.
pub const MAX_AZIMUTHS: usize = 1 << 16;

/// An anisotropic catalogue material at vector pairs: its kernels read records (ω_i at azimuth 0
/// from the tangent, ω_o relative to it), so the pairs are evaluated in groups of one ω_i azimuth
/// φ_i, each with the tangent turned by −φ_i (f(ω_i at φ_i, ω_o at φ_i + φ; ρ) = f(ω_i at 0, ω_o
/// at φ; ρ − φ_i)). `eval` takes a group's material and vectors and returns `[rows][group][3]`;
/// the result is `[rows][pairs][3]`. None for other materials (their records lose nothing).
pub(crate) fn by_azimuth<T: Copy>(
    m: &Material,
    vectors: &[f32],
    rows: usize,
    zero: T,
    mut eval: impl FnMut(&Material, &[f32]) -> Result<Vec<T>>,
) -> Result<Option<Vec<T>>> {
    if m.is_user() || !m.key().aniso {
        return Ok(None);
    }
    // ω_i's azimuth, to f32 (pairs on the normal: 0, as the records take it).
    let mut groups: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for (k, p) in vectors.chunks_exact(6).enumerate() {
        let (x, y) = (f64::from(p[0]), f64::from(p[1]));
        let az = if x.hypot(y) > 0.0 {
            y.atan2(x) as f32
        } else {
            0.0
        };
        groups.entry(az.to_bits()).or_default().push(k);
    }
    if groups.len() > MAX_AZIMUTHS {
        return Err(Error::invalid(format!(
            "an anisotropic catalogue model evaluates direction pairs one azimuth of ω_i at a time: {} distinct azimuths exceed {MAX_AZIMUTHS} (a grid with --phi-i evaluates any number)",
            groups.len()
        )));
    }
    let n = vectors.len() / 6;
    let mut out = vec![zero; rows * n * 3];
    for (bits, idx) in groups {
        let az = f64::from(f32::from_bits(bits));
        let mut model = m.model().clone();
        model.params.tangent_rotation -= az.to_degrees();
        let mm = Material::new(&model)?;
        let (s, c) = az.sin_cos();
        // Each pair turned by −φ_i about the normal: ω_i then at azimuth 0.
        let sub: Vec<f32> = idx
            .iter()
            .flat_map(|&k| {
                let p = &vectors[6 * k..6 * k + 6];
                let turn = |x: f32, y: f32| {
                    let (x, y) = (f64::from(x), f64::from(y));
                    [(c * x + s * y) as f32, (c * y - s * x) as f32]
                };
                let [ix, iy] = turn(p[0], p[1]);
                let [ox, oy] = turn(p[3], p[4]);
                [ix, iy, p[2], ox, oy, p[5]]
            })
            .collect();
        let v = eval(&mm, &sub)?;
        let g = idx.len();
        for r in 0..rows {
            for (j, &k) in idx.iter().enumerate() {
                out[(r * n + k) * 3..(r * n + k) * 3 + 3]
                    .copy_from_slice(&v[(r * g + j) * 3..(r * g + j) * 3 + 3]);
            }
        }
    }
    Ok(Some(out))
}

/// Point records (cos θi, sin θi, cos θo, sin θo, cos φ, sin φ) from vector pairs (ω_i, ω_o, unit),
/// φ the azimuth of ω_o relative to ω_i's, computed in f64 from the f32 inputs.
pub fn vectors_to_records(v: &[f32]) -> Vec<f32> {
    v.chunks_exact(6)
        .flat_map(|p| {
            let [lx, ly, lz, vx, vy, vz] = [p[0], p[1], p[2], p[3], p[4], p[5]].map(f64::from);
            let sl = lx.hypot(ly);
            let sv = vx.hypot(vy);
            // cos and sin of φ_o − φ_i from the two azimuth directions (1, 0) when on the pole.
            let (cl, sn) = if sl > 0.0 {
                (lx / sl, ly / sl)
            } else {
                (1.0, 0.0)
            };
            let (cv, snv) = if sv > 0.0 {
                (vx / sv, vy / sv)
            } else {
                (1.0, 0.0)
            };
            let cphi = cv * cl + snv * sn;
            let sphi = snv * cl - cv * sn;
            [lz, sl, vz, sv, cphi, sphi].map(|x| x as f32)
        })
        .collect()
}

/// Vector pairs (ω_i at φ_i = 0, ω_o) from point records: what a user file sees at a record.
pub fn records_to_vectors(r: &[f32]) -> Vec<f32> {
    r.chunks_exact(6)
        .flat_map(|p| {
            let [ci, si, co, so, cp, sp] = [p[0], p[1], p[2], p[3], p[4], p[5]].map(f64::from);
            [si, 0.0, ci, so * cp, so * sp, co].map(|x| x as f32)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_and_vectors_round_trip() {
        let (ti, to, phi) = (0.3f64, 1.1f64, 2.0f64);
        let rec = [ti.cos(), ti.sin(), to.cos(), to.sin(), phi.cos(), phi.sin()].map(|x| x as f32);
        let back = vectors_to_records(&records_to_vectors(&rec));
        for (a, b) in rec.iter().zip(&back) {
            assert!((a - b).abs() < 1e-6, "{rec:?} {back:?}");
        }
    }
}
