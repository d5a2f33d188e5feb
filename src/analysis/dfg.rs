//! The split-sum DFG table (Karis 2013; Filament's multiple-scattering form) of GGX with
//! height-correlated Smith, by deterministic quadrature on the device, with its f64 check and its
//! interpolation error per resolution: the table engines load for image-based lighting
//! (`vkbrdf lut --dfg`).
//!
//! Texel (i, j) holds μ = (i + 0.5) / n and perceptual roughness r = (j + 0.5) / n, α = r²:
//! DFG.x = ∫ Fc Gv, DFG.y = ∫ Gv (= E(μ) with F = 1), so Schlick's specular albedo is
//! mix(DFG.x, DFG.y, f0) and Filament's energy compensation is 1 + f0 (1 / DFG.y − 1).

use rayon::prelude::*;
use serde::Serialize;

use crate::cpu::dfg::dfg_node;
use crate::engine::{Evaluator, groups_for};
use crate::error::{Error, Result};
use crate::kernels::{DFG, DfgPush};
use crate::shader::Preamble;
use crate::vk::BufferUse;

/// Largest table side.
pub const MAX_SIZE: usize = 1024;

/// Most quadrature panels per axis (each 8 × 8 Gauss–Legendre points).
pub const MAX_PANELS: usize = crate::engine::albedo::QUAD_PANELS_MAX;

/// A DFG table: `values[j * n + i]` = (DFG.x, DFG.y) at μ node i, roughness node j.
#[derive(Clone, Debug)]
pub struct DfgTable {
    /// Texels per side.
    pub n: usize,
    /// Quadrature panels per axis.
    pub panels: usize,
    /// (x, y) per texel, roughness-major.
    pub values: Vec<[f32; 2]>,
    /// Kernel seconds.
    pub gpu_s: f64,
}

/// μ of texel column i (and r of row j) in a table of side n.
pub fn node(i: usize, n: usize) -> f64 {
    (i as f64 + 0.5) / n as f64
}

fn check(n: usize, panels: usize) -> Result<()> {
    if !(2..=MAX_SIZE).contains(&n) || !(1..=MAX_PANELS).contains(&panels) {
        return Err(Error::invalid(format!(
            "the DFG table takes a size in 2..={MAX_SIZE} and 1..={MAX_PANELS} panels"
        )));
    }
    Ok(())
}

/// The table computed on the device in f32.
pub fn gpu(ev: &Evaluator, n: usize, panels: usize) -> Result<DfgTable> {
    check(n, panels)?;
    let pipe = ev.kernel(&DFG, &Preamble::new(), "dfg")?;
    let g = ev.gpu();
    let texels = n * n;
    let buf = g.buffer((texels * 8) as u64, BufferUse::Readback, "dfg table")?;
    // Dispatches of at most 2^16 texels, so one dispatch stays well inside the fence timeout.
    let per = 1usize << 16;
    let mut gpu_s = 0.0;
    let mut values = Vec::with_capacity(texels);
    let mut first = 0;
    while first < texels {
        let count = per.min(texels - first);
        let (groups, row) = groups_for(count, g.info().max_workgroup_count_x);
        let push = DfgPush {
            n_mu: n as u32,
            n_r: n as u32,
            panels: panels as u32,
            count: count as u32,
            row_invocations: row,
            first: first as u32,
        };
        gpu_s += g.dispatch(&pipe, &[&buf], bytemuck::bytes_of(&push), groups)?;
        let out: &[f32] = bytemuck::cast_slice(&buf.read()?[..count * 8]);
        values.extend(out.chunks_exact(2).map(|p| [p[0], p[1]]));
        first += count;
    }
    Ok(DfgTable {
        n,
        panels,
        values,
        gpu_s,
    })
}

/// The same rule in f64 on the CPU twin, at the same texels.
pub fn reference(n: usize, panels: usize) -> Result<Vec<[f64; 2]>> {
    check(n, panels)?;
    Ok((0..n * n)
        .into_par_iter()
        .map(|t| {
            let (i, j) = (t % n, t / n);
            let r = node(j, n);
            dfg_node(node(i, n), r * r, panels)
        })
        .collect())
}

/// Bilinear interpolation of a table of side n at (μ, r), texel centres, clamped to the edge
/// texels (what a GPU sampler with clamp-to-edge addressing returns).
pub fn bilinear(values: &[[f32; 2]], n: usize, mu: f64, r: f64) -> [f64; 2] {
    let coord = |x: f64| {
        let c = (x * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
        let i0 = (c.floor() as usize).min(n - 1);
        let i1 = (i0 + 1).min(n - 1);
        (i0, i1, c - i0 as f64)
    };
    let (i0, i1, fx) = coord(mu);
    let (j0, j1, fy) = coord(r);
    let at = |i: usize, j: usize, c: usize| f64::from(values[j * n + i][c]);
    std::array::from_fn(|c| {
        let a = at(i0, j0, c) * (1.0 - fx) + at(i1, j0, c) * fx;
        let b = at(i0, j1, c) * (1.0 - fx) + at(i1, j1, c) * fx;
        a * (1.0 - fy) + b * fy
    })
}

/// Interpolation error of one resolution.
#[derive(Clone, Debug, Serialize)]
pub struct InterpolationRow {
    /// Table side.
    pub size: usize,
    /// Largest |bilinear − reference| over both channels.
    pub max_abs: f64,
    /// The same inside the coarse table's texel centres (no clamped edge extrapolation).
    pub max_abs_inside: f64,
    /// RMS of the same.
    pub rms: f64,
}

/// What `lut --dfg --measure` reports.
#[derive(Clone, Debug, Serialize)]
pub struct DfgReport {
    /// Device.
    pub device: String,
    /// Table side.
    pub size: usize,
    /// Panels per axis (8 × 8 points each): (8 panels)² points per texel.
    pub panels: usize,
    /// Kernel seconds of the table.
    pub gpu_s: f64,
    /// Largest |GPU f32 − f64| over the texels and both channels (the same rule).
    pub max_abs_vs_f64: f64,
    /// Largest change of the f64 rule from `panels` to 2 × `panels` panels, over a 32 × 32
    /// subset of texels: the rule's own error.
    pub rule_change: f64,
    /// Bilinear interpolation error of tables of 16 … 128 texels a side at the texel centres of a
    /// 256 one (all from the device).
    pub interpolation: Vec<InterpolationRow>,
    /// Quadrature points per second on the device (2 (8 panels)² a texel).
    pub points_per_s: f64,
    /// Counted float operations per point (the loop nest of the optimised SPIR-V).
    pub flops_per_point: f64,
    /// points_per_s × flops_per_point over the FMA roofline measured in the same run.
    pub fraction_of_roofline: f64,
}

/// The table with its checks: f32 against f64 at every texel, the rule's convergence, and the
/// interpolation error per resolution.
pub fn measure(ev: &Evaluator, t: &DfgTable) -> Result<DfgReport> {
    let f64_values = reference(t.n, t.panels)?;
    let max_abs_vs_f64 = t
        .values
        .iter()
        .zip(&f64_values)
        .flat_map(|(a, b)| {
            [
                (f64::from(a[0]) - b[0]).abs(),
                (f64::from(a[1]) - b[1]).abs(),
            ]
        })
        .fold(0.0, f64::max);
    let m = t.n.min(32);
    let step = t.n / m;
    let rule_change = (0..m * m)
        .into_par_iter()
        .map(|k| {
            let (i, j) = ((k % m) * step, (k / m) * step);
            let (mu, r) = (node(i, t.n), node(j, t.n));
            let a = dfg_node(mu, r * r, t.panels);
            let b = dfg_node(mu, r * r, 2 * t.panels);
            (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
        })
        .reduce(|| 0.0, f64::max);
    let fine = 256;
    let reference_table = gpu(ev, fine, t.panels)?;
    let mut interpolation = Vec::new();
    for size in [16, 32, 64, 128] {
        let coarse = gpu(ev, size, t.panels)?;
        let (mut max_abs, mut inside, mut sq, mut count) = (0.0f64, 0.0f64, 0.0, 0usize);
        let (lo, hi) = (node(0, size), node(size - 1, size));
        for j in 0..fine {
            for i in 0..fine {
                let want = reference_table.values[j * fine + i];
                let (mu, r) = (node(i, fine), node(j, fine));
                let got = bilinear(&coarse.values, size, mu, r);
                let within = (lo..=hi).contains(&mu) && (lo..=hi).contains(&r);
                for c in 0..2 {
                    let e = (got[c] - f64::from(want[c])).abs();
                    max_abs = max_abs.max(e);
                    if within {
                        inside = inside.max(e);
                    }
                    sq += e * e;
                    count += 1;
                }
            }
        }
        interpolation.push(InterpolationRow {
            size,
            max_abs,
            max_abs_inside: inside,
            rms: (sq / count as f64).sqrt(),
        });
    }
    let spirv = ev.compile(DFG.entry, &Preamble::new(), "dfg")?;
    let cost = super::bench::counted_spirv(&spirv, 1.0)?;
    let roof = super::bench::roofline(ev)?;
    let points = (t.n * t.n) as f64 * 2.0 * (8.0 * t.panels as f64).powi(2);
    let points_per_s = points / t.gpu_s.max(1e-12);
    Ok(DfgReport {
        device: ev.device().name.clone(),
        size: t.n,
        panels: t.panels,
        gpu_s: t.gpu_s,
        max_abs_vs_f64,
        rule_change,
        interpolation,
        points_per_s,
        flops_per_point: cost.flops,
        fraction_of_roofline: points_per_s * cost.flops / roof.flops_per_s,
    })
}
