//! How far one BRDF is from another over a grid: floored relative differences with the worst
//! points, and the model-distance metrics of the BRDF fitting literature as the BRDF benchmark
//! (bsdfbenchmark/bbm, `lossfunction/cosine_weighted_l2.h` and `cosine_weighted_log.h`) defines
//! them per sample:
//! - Ngan et al. 2005's cosine-weighted L2: Σ_c ((a_c − b_c) cos θi)² sin θi sin θo;
//! - Löw et al. 2012's log metric: Σ_c (ln(1 + a_c cos θi) − ln(1 + b_c cos θi))² sin θi.
//!
//! Both are averaged over the grid's samples (uniform in θi, θo, φ: the sines make the average a
//! solid-angle integral, up to the constant (π/2)²·2π of the domain), so two runs on one grid
//! compare directly.

use serde::Serialize;

use crate::analysis::parity::{REL_FLOOR, floors};
use crate::grid::Grid;

/// One of the worst points.
#[derive(Clone, Debug, Serialize)]
pub struct DistancePoint {
    /// Row of the roughness (× φ_i) axis.
    pub row: usize,
    /// θi, θo, φ in degrees.
    pub theta_i: f64,
    /// θo.
    pub theta_o: f64,
    /// φ.
    pub phi: f64,
    /// Channel.
    pub channel: usize,
    /// Model A's value.
    pub a: f64,
    /// Model B's value.
    pub b: f64,
    /// Floored relative difference.
    pub rel: f64,
}

/// The distance report (`vkbrdf compare --against`).
#[derive(Clone, Debug, Serialize)]
pub struct Distance {
    /// Model A.
    pub a: String,
    /// Model B (the reference of the relative differences).
    pub b: String,
    /// Points compared (each RGB).
    pub points: usize,
    /// Max |a − b| / max(|b|, floor), floor = REL_FLOOR · max |b| of each row.
    pub max_rel: f64,
    /// RMS of the same.
    pub rms_rel: f64,
    /// Max |a − b|.
    pub max_abs: f64,
    /// Ngan et al. 2005 cosine-weighted L2 (bbm's nganL2), averaged over the samples.
    pub ngan_l2: f64,
    /// Löw et al. 2012 log metric (bbm's lowLog), averaged over the samples.
    pub low_log: f64,
    /// Samples skipped: B unmeasured (a MERL bin with no data) or either value not finite.
    pub skipped: usize,
    /// The ten worst points.
    pub worst: Vec<DistancePoint>,
    /// The floor of the relative differences.
    pub rel_floor: f64,
}

/// The distance of `a` from `b`, both `[rows][dirs][3]` values over `grid`; a `b` value below 0
/// (a MERL bin without a measurement) is skipped.
pub fn distance(grid: &Grid, a_name: &str, b_name: &str, a: &[f64], b: &[f64]) -> Distance {
    let dirs = grid.dirs();
    let rows = grid.rows();
    let (ti, to, ph) = (
        grid.theta_i.values(),
        grid.theta_o.values(),
        grid.phi.values(),
    );
    let (no, np) = (grid.theta_o.count, grid.phi.count);
    let floors = floors(b, dirs, rows);
    let (mut max_rel, mut s2, mut max_abs, mut ngan, mut low) = (0.0f64, 0.0, 0.0f64, 0.0, 0.0);
    let (mut n, mut skipped) = (0usize, 0usize);
    let mut scored: Vec<(f64, usize)> = Vec::new();
    for (j, &floor) in floors.iter().enumerate() {
        for d in 0..dirs {
            let (it, io) = (d / (np * no), (d / np) % no);
            let ci = ti[it].to_radians().cos().max(0.0);
            let si = ti[it].to_radians().sin();
            let so = to[io].to_radians().sin();
            for c in 0..3 {
                let i = (j * dirs + d) * 3 + c;
                let (x, y) = (a[i], b[i]);
                if !x.is_finite() || !y.is_finite() || y < 0.0 {
                    skipped += 1;
                    continue;
                }
                let rel = (x - y).abs() / y.abs().max(floor);
                max_rel = max_rel.max(rel);
                max_abs = max_abs.max((x - y).abs());
                s2 += rel * rel;
                ngan += ((x - y) * ci).powi(2) * si * so;
                low += ((1.0 + x.max(0.0) * ci).ln() - (1.0 + y * ci).ln()).powi(2) * si;
                n += 1;
                scored.push((rel, i));
            }
        }
    }
    let k = scored.len().min(10);
    if k > 0 {
        scored.select_nth_unstable_by(k - 1, |p, q| q.0.total_cmp(&p.0));
    }
    let mut top = scored[..k].to_vec();
    top.sort_by(|p, q| q.0.total_cmp(&p.0));
    let worst = top
        .into_iter()
        .map(|(rel, i)| {
            let d = (i / 3) % dirs;
            DistancePoint {
                row: i / 3 / dirs,
                theta_i: ti[d / (np * no)],
                theta_o: to[(d / np) % no],
                phi: ph[d % np],
                channel: i % 3,
                a: a[i],
                b: b[i],
                rel,
            }
        })
        .collect();
    let nn = n.max(1) as f64;
    Distance {
        a: a_name.to_string(),
        b: b_name.to_string(),
        points: grid.points(),
        max_rel,
        rms_rel: (s2 / nn).sqrt(),
        max_abs,
        ngan_l2: ngan / nn,
        low_log: low / nn,
        skipped,
        worst,
        rel_floor: REL_FLOOR,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_models_are_at_distance_zero_and_a_scale_is_seen() {
        let g = Grid::parse("0:90:4", "0:90:4", "0:360:5", "0.5").unwrap();
        let b: Vec<f64> = (0..g.points() * 3).map(|i| 0.1 + (i % 7) as f64).collect();
        let d = distance(&g, "a", "b", &b, &b);
        assert_eq!((d.max_rel, d.ngan_l2, d.low_log), (0.0, 0.0, 0.0));
        let a: Vec<f64> = b.iter().map(|x| x * 1.1).collect();
        let d = distance(&g, "a", "b", &a, &b);
        assert!((d.max_rel - 0.1).abs() < 1e-12);
        assert!(d.ngan_l2 > 0.0 && d.low_log > 0.0);
        assert_eq!(d.worst.len(), 10);
    }

    #[test]
    fn unmeasured_reference_samples_are_skipped() {
        let g = Grid::parse("0:90:2", "0:90:2", "0:360:2", "0.5").unwrap();
        let mut b = vec![1.0; g.points() * 3];
        b[0] = -1.0;
        let d = distance(&g, "a", "b", &vec![1.0; g.points() * 3], &b);
        assert_eq!(d.skipped, 1);
        assert_eq!(d.max_rel, 0.0);
    }
}
