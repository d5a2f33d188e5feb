//! The CPU twin over a grid or a list of direction pairs, on every core (rayon), in f32 or f64: the
//! reference the GPU is checked against.

use rayon::prelude::*;

use super::{Layout, Material};
use crate::cpu::brdf::{Params, Rough, eval_brdf};
use crate::cpu::geometry::{geom_of_record, make_geom_wc};
use crate::cpu::real::Real;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::grid::RECORD_WORDS;

/// Evaluates on the CPU twin in T at the given direction table (f32-rounded for parity, or exact
/// f64 to measure input rounding). Output layout `[roughness][dirs][3]`.
pub fn eval_cpu<T: Real>(m: &Material, grid: &Grid, dirs_table: &[f64]) -> Vec<T> {
    eval_cpu_at(m, dirs_table, Layout::of(grid), &grid.tables().rough)
}

/// [`eval_cpu`] that reports a grid too large for the host's memory as an error instead of
/// aborting the process.
pub fn try_eval_cpu<T: Real>(m: &Material, grid: &Grid, dirs_table: &[f64]) -> Result<Vec<T>> {
    try_eval_cpu_at(m, dirs_table, Layout::of(grid), &grid.tables().rough)
}

/// [`eval_cpu_at`] that reports a result too large for the host's memory as an error.
pub fn try_eval_cpu_at<T: Real>(
    m: &Material,
    table: &[f64],
    layout: Layout,
    rough_table: &[[f32; 4]],
) -> Result<Vec<T>> {
    if m.is_user() {
        return Err(Error::invalid(format!(
            "{}: a user file has no CPU twin; its reference is the f64 build of the same source on the device",
            m.label()
        )));
    }
    let n = layout.dirs() * rough_table.len() * 3;
    let mut out = crate::vk::host::try_zeroed_vec(n).ok_or_else(|| {
        Error::invalid(format!(
            "cannot allocate {} bytes of host memory for the CPU evaluation (a smaller grid, or the GPU backend with --stream)",
            n * std::mem::size_of::<T>()
        ))
    })?;
    eval_cpu_fill(m, table, layout, rough_table, &mut out);
    Ok(out)
}

/// The CPU twin at direction pairs given as unit vectors (ω_i then ω_o, 6 floats a pair), at the
/// records the GPU's catalogue kernels read ([`super::vectors_to_records`]).
pub fn try_eval_cpu_vectors<T: Real>(
    m: &Material,
    vectors: &[f32],
    rough_table: &[[f32; 4]],
) -> Result<Vec<T>> {
    let recs: Vec<f64> = super::vectors_to_records(vectors)
        .into_iter()
        .map(f64::from)
        .collect();
    try_eval_cpu_at(m, &recs, Layout::Points(vectors.len() / 6), rough_table)
}

/// The CPU twin at direction pairs given as unit vectors in f64 (ω_i then ω_o), at their exact
/// records: the end-to-end reference of a pair evaluation.
pub fn try_eval_cpu_vectors_exact<T: Real>(
    m: &Material,
    vectors: &[f64],
    rough_table: &[[f32; 4]],
) -> Result<Vec<T>> {
    let recs = super::vectors_to_records_f64(vectors);
    try_eval_cpu_at(m, &recs, Layout::Points(vectors.len() / 6), rough_table)
}

/// The CPU twin for any layout of directions (`table`) and roughness table.
pub fn eval_cpu_at<T: Real>(
    m: &Material,
    table: &[f64],
    layout: Layout,
    rough_table: &[[f32; 4]],
) -> Vec<T> {
    // The same huge-page backing as the GPU path's result, so the two compare like for like.
    let mut out = crate::vk::host::zeroed_vec(layout.dirs() * rough_table.len() * 3);
    eval_cpu_fill(m, table, layout, rough_table, &mut out);
    out
}

/// Fills `out` (`[roughness][dirs][3]`) with the CPU twin's values.
fn eval_cpu_fill<T: Real>(
    m: &Material,
    table: &[f64],
    layout: Layout,
    rough_table: &[[f32; 4]],
    out: &mut [T],
) {
    if m.is_user() {
        // No twin: NaN, never a catalogue model's values (the try_ forms say why).
        out.fill(T::lit(f64::NAN));
        return;
    }
    let key = &m.key();
    let params: Params<T> = Params::from_gpu(&m.params());
    // φ_i's (cos, sin) pairs follow the tables on a grid (row .w = 1 + the index); points carry
    // their own.
    let o_phi_i = match layout {
        Layout::Grid { ni, no, np } => Some(crate::grid::table_phi_i_offset(ni, no, np)),
        Layout::Points(_) => None,
    };
    let rough: Vec<Rough<T>> = rough_table
        .iter()
        .map(|r| {
            let alpha = T::from_f32(r[1]);
            let mut re = Rough::iso(
                T::from_f32(r[0]),
                alpha,
                if std::mem::size_of::<T>() == 8 {
                    T::lit(crate::cpu::ndf::gaussian_norm(f64::from(r[1])))
                } else {
                    T::from_f32(r[2])
                },
            );
            if key.aniso {
                let f = match o_phi_i {
                    Some(o) if r[3] >= 0.5 => {
                        let at = o + 4 * (r[3] as usize - 1);
                        [0, 1, 2, 3].map(|k| T::lit(table[at + k]))
                    }
                    _ => [T::one(), T::zero(), T::zero(), T::zero()],
                };
                (re.frame, re.alphas) =
                    crate::cpu::brdf::aniso_row_lo(f[0], f[1], f[2], f[3], alpha, &params);
            }
            re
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
                    let mut re = re;
                    let g = match layout {
                        Layout::Grid { ni, no, np } => {
                            let (iti, ito, iphi) = (d / (np * no), (d / np) % no, d % np);
                            let o_to = 2 * ni;
                            let o_phi = o_to + 2 * no;
                            let e0 = crate::grid::table_ext_offset(ni, no, np);
                            let e_to = e0 + 2 * ni;
                            let (cti, sti) = (t(iti), t(ni + iti));
                            let (cto, sto) = (t(o_to + ito), t(o_to + no + ito));
                            // The kernel's hi + lo differences (eval.comp, theta_diff).
                            let ds = (sti - sto) + (t(e0 + ni + iti) - t(e_to + no + ito));
                            let dz = (cti - cto) + (t(e0 + iti) - t(e_to + ito));
                            make_geom_wc(
                                cti,
                                sti,
                                cto,
                                sto,
                                t(o_phi + iphi),
                                t(o_phi + np + iphi),
                                t(e_to + 2 * no + iphi),
                                ds,
                                dz,
                            )
                        }
                        Layout::Points(_) => {
                            let b = RECORD_WORDS * d;
                            let r: [T; RECORD_WORDS] = std::array::from_fn(|i| t(b + i));
                            if key.aniso {
                                // The pair's own tangent frame (eval.comp, PAIR_FRAME).
                                (re.frame, re.alphas) =
                                    crate::cpu::brdf::aniso_row(r[9], r[10], re.alpha, &params);
                            }
                            geom_of_record(&r)
                        }
                    };
                    let f = eval_brdf(key, &g, &re, &params, m.table());
                    px.copy_from_slice(&f.0);
                }
            });
    }
}

/// The f32-rounded direction table as f64 (what both backends evaluate at).
pub fn rounded_dirs(grid: &Grid) -> Vec<f64> {
    grid.tables().dirs.iter().map(|&x| f64::from(x)).collect()
}
