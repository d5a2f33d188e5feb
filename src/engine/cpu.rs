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
    if m.is_user() && !m.is_measured() {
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
    // A measured file's kernel reads the vectors as given.
    let recs: Vec<f64> = if m.is_measured() {
        vectors.iter().map(|&x| f64::from(x)).collect()
    } else {
        super::vectors_to_records(vectors)
            .into_iter()
            .map(f64::from)
            .collect()
    };
    try_eval_cpu_at(m, &recs, Layout::Points(vectors.len() / 6), rough_table)
}

/// The CPU twin at direction pairs given as unit vectors in f64 (ω_i then ω_o), at their exact
/// records: the end-to-end reference of a pair evaluation.
pub fn try_eval_cpu_vectors_exact<T: Real>(
    m: &Material,
    vectors: &[f64],
    rough_table: &[[f32; 4]],
) -> Result<Vec<T>> {
    if m.is_measured() {
        return try_eval_cpu_at(m, vectors, Layout::Points(vectors.len() / 6), rough_table);
    }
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
    if let Some(t) = m.measured() {
        measured_fill(t, table, layout, rough_table, out, true);
        return;
    }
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

/// A measured file's twin over `grid` at its exact angles (the end-to-end reference; the f64
/// table read without rounding the vectors the kernel forms).
pub fn try_eval_measured_exact(m: &Material, grid: &Grid) -> Result<Vec<f64>> {
    let t = m
        .measured()
        .ok_or_else(|| Error::invalid(format!("{} is not a measured file", m.label())))?;
    measured_values(
        t,
        &grid.dirs_f64(),
        Layout::of(grid),
        &grid.tables().rough,
        false,
    )
}

/// A measured file's twin over `layout` in f64; `round`: the grid's vectors made in f32 as the
/// kernel makes them (the rounded tables), or exactly (the exact ones).
pub(crate) fn measured_values(
    t: &dyn crate::model::measured::Tabulated,
    table: &[f64],
    layout: Layout,
    rows: &[[f32; 4]],
    round: bool,
) -> Result<Vec<f64>> {
    let n = layout.dirs() * rows.len() * 3;
    let mut out = crate::vk::host::try_zeroed_vec(n)
        .ok_or_else(|| Error::invalid("cannot allocate host memory for the CPU evaluation"))?;
    measured_fill(t, table, layout, rows, &mut out, round);
    Ok(out)
}

/// A measured file's twin over `layout`, at the vectors `user.comp` forms: on a grid ω_i at azimuth
/// φ_i (the row's, from the tables' φ_i quadruples) and ω_o at φ_i + φ, made in f32 from the table
/// as the kernel makes them; a point list's vectors as given (6 words a pair).
fn measured_fill<T: Real>(
    t: &dyn crate::model::measured::Tabulated,
    table: &[f64],
    layout: Layout,
    rows: &[[f32; 4]],
    out: &mut [T],
    round: bool,
) {
    let dirs = layout.dirs();
    for (j, plane) in out.chunks_mut((dirs * 3).max(1)).enumerate() {
        let (cpi, spi) = match layout {
            Layout::Grid { ni, no, np } if rows[j][3] >= 0.5 => {
                let at =
                    crate::grid::table_phi_i_offset(ni, no, np) + 4 * (rows[j][3] as usize - 1);
                (table[at], table[at + 1])
            }
            _ => (1.0, 0.0),
        };
        plane.par_chunks_mut(3).enumerate().for_each(|(d, px)| {
            let (wi, wo) = match layout {
                Layout::Grid { ni, no, np } => {
                    let (iti, ito, iphi) = (d / (np * no), (d / np) % no, d % np);
                    let (o_to, o_phi) = (2 * ni, 2 * ni + 2 * no);
                    let (cti, sti) = (table[iti], table[ni + iti]);
                    let (cto, sto) = (table[o_to + ito], table[o_to + no + ito]);
                    let (cph, sph) = (table[o_phi + iphi], table[o_phi + np + iphi]);
                    if round {
                        // The kernel forms the two vectors in f32: they are its inputs.
                        let f = |x: f64| x as f32;
                        let (cpi, spi) = (f(cpi), f(spi));
                        let (co, so) = (cpi * f(cph) - spi * f(sph), spi * f(cph) + cpi * f(sph));
                        let w = |v: [f32; 3]| v.map(f64::from);
                        (
                            w([f(sti) * cpi, f(sti) * spi, f(cti)]),
                            w([f(sto) * co, f(sto) * so, f(cto)]),
                        )
                    } else {
                        let (co, so) = (cpi * cph - spi * sph, spi * cph + cpi * sph);
                        ([sti * cpi, sti * spi, cti], [sto * co, sto * so, cto])
                    }
                }
                Layout::Points(_) => {
                    let b = 6 * d;
                    (
                        [table[b], table[b + 1], table[b + 2]],
                        [table[b + 3], table[b + 4], table[b + 5]],
                    )
                }
            };
            let v = t.eval(wi, wo);
            for c in 0..3 {
                px[c] = T::lit(v[c]);
            }
        });
    }
}

/// The f32-rounded direction table as f64 (what both backends evaluate at).
pub fn rounded_dirs(grid: &Grid) -> Vec<f64> {
    grid.tables().dirs.iter().map(|&x| f64::from(x)).collect()
}
