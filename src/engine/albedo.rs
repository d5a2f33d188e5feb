//! The white-furnace integrator on the device: directional albedo E(μo) by importance sampling,
//! with scrambled replicas for its error bar (the physical checks report it), and by deterministic
//! quadrature with its f64 twin (what the multiple-scattering tables are built from).

use serde::Serialize;

use super::Evaluator;
use super::Material;
use super::plan::groups_for;
use crate::error::{Error, Result};
use crate::grid::{RoughValue, rough_table};
use crate::kernels::{ALBEDO, ALBEDO_QUAD, AlbedoPush, AlbedoQuadPush};
use crate::shader::Preamble;
use crate::vk::BufferUse;

/// Smallest α the albedo integrator evaluates (the smooth-surface threshold; see `albedo_gpu`).
pub const ALBEDO_ALPHA_MIN: f64 = 1e-5;

/// Most samples one invocation takes (llvmpipe stops loops after ~65535 iterations per invocation).
pub const SAMPLES_PER_INVOCATION: u32 = 1024;

/// One directional-albedo value.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct AlbedoRow {
    /// Perceptual roughness.
    pub roughness: f64,
    /// α.
    pub alpha: f64,
    /// θo in degrees.
    pub theta_o: f64,
    /// cos θo.
    pub mu: f64,
    /// E(μo) per channel.
    pub albedo: [f64; 3],
    /// Standard error per channel (spread of the replica means / √replicas).
    pub albedo_err: [f64; 3],
    /// ω_o's azimuth from the tangent in degrees, where a check runs over a φ_i axis (an
    /// anisotropic lobe); None: ω_o at −`tangent_rotation` from it.
    pub azimuth: Option<f64>,
}

/// Monte Carlo settings.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sampling {
    /// Samples per value (split over the replicas).
    pub samples: u32,
    /// Independent scrambles.
    pub replicas: u32,
    /// Scramble seed.
    pub seed: u32,
}

impl Sampling {
    /// Checks the counts: at least 2 replicas (the error bar's sample), and between `replicas`
    /// and 2^26 samples.
    ///
    /// ```
    /// use vkbrdf::analysis::physics::Sampling;
    /// assert!(Sampling::default().validate().is_ok());
    /// assert!(Sampling { replicas: 1, ..Sampling::default() }.validate().is_err());
    /// ```
    pub fn validate(&self) -> crate::Result<()> {
        if self.replicas < 2 || self.samples < self.replicas || self.samples > (1 << 26) {
            return Err(crate::Error::invalid(
                "replicas must be at least 2 and samples between replicas and 2^26",
            ));
        }
        Ok(())
    }
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            samples: 1 << 14,
            replicas: 16,
            seed: 0x5eed,
        }
    }
}

/// The furnace's fixed share of the lobe's sampler where no better one is known: ½ beside a
/// diffuse lobe, ⅞ alone (the cosine stays the defensive strategy), 0 without a lobe. Dyadic: the
/// furnace picks the strategy by the first Sobol' coordinate, and a split at k/2^j leaves each
/// strategy's points a scrambled (0, m, 2)-net, where a split at 0.6 does not (the cost report's
/// model-sampling axis: ½ gives 2-3× less error than 0.6 at every roughness).
pub fn default_share(key: &crate::model::VariantKey) -> f64 {
    use crate::model::{Diffuse, Specular};
    match (key.specular, key.diffuse) {
        (Specular::None, _) => 0.0,
        (_, Diffuse::None) => 0.875,
        _ => 0.5,
    }
}

/// E(μo) for each (θo, roughness) on the device, the lobe drawn with [`default_share`].
pub fn albedo_gpu(
    ev: &Evaluator,
    material: &Material,
    theta_o_deg: &[f64],
    rough: &[RoughValue],
    s: Sampling,
) -> Result<Vec<AlbedoRow>> {
    albedo_gpu_shares(ev, material, theta_o_deg, rough, s, None)
}

/// [`albedo_gpu`] with the lobe's share of the samples per node (`[rough][θo]`, each in [0, 1];
/// below 1 the cosine stays a defensive strategy), as `check`'s pilot picks them.
pub fn albedo_gpu_shares(
    ev: &Evaluator,
    material: &Material,
    theta_o_deg: &[f64],
    rough: &[RoughValue],
    s: Sampling,
    shares: Option<&[f64]>,
) -> Result<Vec<AlbedoRow>> {
    if s.replicas < 2 || s.samples < s.replicas {
        return Err(Error::invalid(
            "albedo needs at least 2 replicas and one sample per replica",
        ));
    }
    let key = material.key();
    let nodes = theta_o_deg.len() * rough.len();
    let share: Vec<f32> = match shares {
        Some(x) if x.len() != nodes => {
            return Err(Error::invalid(format!(
                "albedo shares: {} values for {nodes} nodes",
                x.len()
            )));
        }
        Some(x) if x.iter().any(|w| !(0.0..=1.0).contains(w)) => {
            return Err(Error::invalid("albedo shares must be in [0, 1]"));
        }
        Some(x) => x.iter().map(|&w| w as f32).collect(),
        None => vec![default_share(&key) as f32; nodes],
    };
    // One value at least: an empty storage buffer cannot be bound.
    let share = if share.is_empty() { vec![0.0] } else { share };
    let pipe = ev.kernel(&ALBEDO, &Preamble::for_variant(&key), &key.to_string())?;
    let lbuf = ev.lut_buffer(material)?;
    let g = ev.gpu();
    let params = material.params();
    let mus: Vec<[f32; 2]> = theta_o_deg
        .iter()
        .map(|&t| {
            let (c, s) = crate::grid::cos_sin_deg(t);
            [c as f32, s as f32]
        })
        .collect();
    // Smooth-surface threshold: below ALBEDO_ALPHA_MIN the lobe is narrower than f32 directions
    // resolve (1e-7 rad), and the sampled directions no longer follow their density.
    let rt = rough_table(&clamp_rough(rough));
    let pbuf = g.upload(bytemuck::bytes_of(&params), "params")?;
    let mbuf = g.upload(bytemuck::cast_slice(&mus), "mu table")?;
    let sbuf = g.upload(bytemuck::cast_slice(&share), "lobe shares")?;
    let rbuf = g.upload(bytemuck::cast_slice(&rt), "roughness table")?;
    let per_replica = s.samples / s.replicas;
    // Split each replica into parts of at most SAMPLES_PER_INVOCATION samples (llvmpipe's loop
    // limiter, see albedo.comp).
    let parts = per_replica.div_ceil(SAMPLES_PER_INVOCATION).max(1);
    let per = per_replica.div_ceil(parts);
    let n = mus.len() * rt.len() * s.replicas as usize * parts as usize;
    // One vec4 of partial sums per task; tasks beyond the storage-buffer range (many samples,
    // angles and roughness values) go to further dispatches, which draw the same samples.
    if n > u32::MAX as usize {
        return Err(Error::invalid(format!(
            "the albedo estimate needs {n} tasks (angles × roughness values × replicas × parts of {SAMPLES_PER_INVOCATION} samples), over 2^32: use fewer samples, angles or roughness values"
        )));
    }
    let range = (g.info().max_storage_buffer_range as usize).min(ev.chunk_bytes());
    // At least one workgroup of tasks per dispatch (a tiny test budget would otherwise mean one
    // task each), and at most 2^24 (256 MiB of partial sums), bounding each readback buffer.
    let max_tasks = (range / 16).clamp(64, 1 << 24);
    // At least one task per dispatch: an empty estimate (no angles) is an empty result, and
    // `step_by` needs a non-zero step.
    let per_dispatch = n.min(max_tasks).max(1);
    let obuf = g.buffer((per_dispatch * 16) as u64, BufferUse::Readback, "albedo")?;
    let raw: Vec<[f32; 4]> = chunked(
        g,
        &pipe,
        &[&pbuf, &mbuf, &rbuf, &obuf, &lbuf, &sbuf],
        &obuf,
        (n, per_dispatch),
        |first, count, row| AlbedoPush {
            n_mu: mus.len() as u32,
            n_rough: rt.len() as u32,
            replicas: s.replicas,
            samples: per,
            row_invocations: row,
            seed: s.seed,
            parts,
            id_offset: first,
            count,
        },
    )?;
    let replicas = replica_means(&raw, parts, f64::from(per * parts));
    Ok(rows(
        &replicas,
        s.replicas as usize,
        rough,
        theta_o_deg,
        &mus,
    ))
}

/// Each replica's mean per channel from its parts' partial sums (`norm` samples each).
fn replica_means(raw: &[[f32; 4]], parts: u32, norm: f64) -> Vec<[f64; 3]> {
    raw.chunks(parts as usize)
        .map(|c| {
            let mut m = [0.0f64; 3];
            for p in c {
                for ch in 0..3 {
                    m[ch] += f64::from(p[ch]);
                }
            }
            m.map(|x| x / norm)
        })
        .collect()
}

/// One row per (roughness, θo): the mean of the `k` replicas and its standard error (their spread
/// over √k).
fn rows(
    replicas: &[[f64; 3]],
    k: usize,
    rough: &[RoughValue],
    theta_o_deg: &[f64],
    mus: &[[f32; 2]],
) -> Vec<AlbedoRow> {
    let mut rows = Vec::new();
    for (j, rv) in rough.iter().enumerate() {
        for (i, &t) in theta_o_deg.iter().enumerate() {
            let reps = &replicas[(j * mus.len() + i) * k..(j * mus.len() + i + 1) * k];
            let mut mean = [0.0f64; 3];
            let mut err = [0.0f64; 3];
            for c in 0..3 {
                let m = reps.iter().map(|r| r[c]).sum::<f64>() / k as f64;
                let var = reps.iter().map(|r| (r[c] - m).powi(2)).sum::<f64>() / (k - 1) as f64;
                mean[c] = m;
                err[c] = (var / k as f64).sqrt();
            }
            rows.push(AlbedoRow {
                roughness: rv.r,
                alpha: rv.alpha,
                theta_o: t,
                mu: f64::from(mus[i][0]),
                albedo: mean,
                albedo_err: err,
                azimuth: None,
            });
        }
    }
    rows
}

/// Quadrature panels per axis of the albedo tables' rule (8 × 8 Gauss–Legendre points each, in
/// each of the rule's two pieces: 32768 points a node).
pub const QUAD_PANELS: usize = 16;

/// Most panels `albedo_quad.comp` takes (the DFG kernel's bound too): 2 (8 · 64)² points a node.
pub const QUAD_PANELS_MAX: usize = 64;

/// E(μ) with F = 1 of a microfacet material (its single-scattering lobe, [`super::tables::single_scatter`])
/// by deterministic quadrature on the device, at each (μ node, roughness) pair: `[rough][mu]`.
/// μ nodes are (cos θo, sin θo); α below [`ALBEDO_ALPHA_MIN`] is evaluated at it. The rule is
/// `albedo_quad.comp`'s (the DFG table's change of variables, `panels` × `panels` cells of
/// 8 × 8 Gauss–Legendre points per piece); [`albedo_quad_cpu`] is its f64 twin.
pub fn albedo_quad_gpu(
    ev: &Evaluator,
    material: &Material,
    mus: &[[f64; 2]],
    rough: &[RoughValue],
    panels: usize,
) -> Result<Vec<f64>> {
    if !(1..=QUAD_PANELS_MAX).contains(&panels) {
        return Err(Error::invalid(format!(
            "quadrature panels must be in 1..={QUAD_PANELS_MAX}"
        )));
    }
    let key = material.key();
    let pipe = ev.kernel(&ALBEDO_QUAD, &Preamble::for_variant(&key), &key.to_string())?;
    let g = ev.gpu();
    let params = material.params();
    let m32: Vec<[f32; 2]> = mus.iter().map(|m| [m[0] as f32, m[1] as f32]).collect();
    let rt = rough_table(&clamp_rough(rough));
    let n = m32.len() * rt.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let pbuf = g.upload(bytemuck::bytes_of(&params), "params")?;
    let mbuf = g.upload(bytemuck::cast_slice(&m32), "mu nodes")?;
    let rbuf = g.upload(bytemuck::cast_slice(&rt), "roughness table")?;
    // A few thousand nodes per dispatch keep each submission short (8192 points a node).
    let per_dispatch = n.min(4096);
    let obuf = g.buffer(
        (per_dispatch * 4) as u64,
        BufferUse::Readback,
        "albedo nodes",
    )?;
    let out: Vec<f32> = chunked(
        g,
        &pipe,
        &[&pbuf, &mbuf, &rbuf, &obuf],
        &obuf,
        (n, per_dispatch),
        |first, count, row| AlbedoQuadPush {
            n_mu: m32.len() as u32,
            n_rough: rt.len() as u32,
            panels: panels as u32,
            count,
            row_invocations: row,
            first,
        },
    )?;
    Ok(out.into_iter().map(f64::from).collect())
}

/// `n` tasks in dispatches of at most `per` (`sizes`), the push block of each from (first task,
/// its count, invocations per row), each dispatch's `count` results of T read back from `out`.
fn chunked<T: bytemuck::Pod, P: bytemuck::Pod>(
    g: &crate::vk::Gpu,
    pipe: &crate::vk::Pipeline,
    buffers: &[&crate::vk::Buffer],
    out: &crate::vk::Buffer,
    sizes: (usize, usize),
    push: impl Fn(u32, u32, u32) -> P,
) -> Result<Vec<T>> {
    let (n, per) = sizes;
    let bytes = std::mem::size_of::<T>();
    let mut v = Vec::with_capacity(n);
    for first in (0..n).step_by(per.max(1)) {
        let count = per.min(n - first);
        let (groups, row) = groups_for(count, g.info().max_workgroup_count_x);
        let p = push(first as u32, count as u32, row);
        g.dispatch(pipe, buffers, bytemuck::bytes_of(&p), groups)?;
        v.extend_from_slice(bytemuck::cast_slice(&out.read()?[..count * bytes]));
    }
    Ok(v)
}

/// Roughness values with α at least [`ALBEDO_ALPHA_MIN`].
fn clamp_rough(rough: &[RoughValue]) -> Vec<RoughValue> {
    rough
        .iter()
        .map(|r| RoughValue {
            alpha_eval: r.alpha_eval.max(ALBEDO_ALPHA_MIN),
            ..*r
        })
        .collect()
}

/// The f64 twin of `albedo_quad.comp`'s rule at one node, from the same f32 inputs (μ node, the
/// roughness table's row, the parameter block).
pub fn albedo_quad_cpu(material: &Material, mu: [f64; 2], rough: RoughValue, panels: usize) -> f64 {
    use crate::cpu::brdf::{Params, Rough, eval_brdf};
    use crate::cpu::dfg::{dfg_cos2_h, dfg_phi_max, dfg_rule, dfg_sin2_h};
    use crate::cpu::geometry::Geom;
    let key = material.key();
    let p = Params::<f64>::from_gpu(&material.params());
    let re = Rough::from_table_row(rough_table(&clamp_rough(&[rough]))[0]);
    let alpha = re.alpha;
    let (mu, sv) = (f64::from(mu[0] as f32), f64::from(mu[1] as f32));
    // NaN-safe, as the shader's `!(x > 0.0)`: a comparison with NaN is never Greater.
    let positive = |x: f64| x.partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater);
    let term = |t: f64, u2: f64| -> f64 {
        let pm = dfg_phi_max(mu, alpha, t);
        if !positive(pm) {
            return 0.0;
        }
        let s2 = dfg_sin2_h(alpha, t);
        let (ch, sh) = (dfg_cos2_h(alpha, t).sqrt(), s2.sqrt());
        let (sph, cph) = (pm * u2).sin_cos();
        let vh = sv * sh * cph + mu * ch;
        let (lx, ly, lz) = (
            2.0 * vh * sh * cph - sv,
            2.0 * vh * sh * sph,
            2.0 * vh * ch - mu,
        );
        if !positive(lz) || !positive(vh) {
            return 0.0;
        }
        let sl = (lx * lx + ly * ly).sqrt();
        let cos_phi = if sl > 0.0 { lx / sl } else { 1.0 };
        let g = Geom {
            n_dot_l: lz,
            n_dot_v: mu,
            sin_l: sl,
            sin_v: sv,
            cos_phi,
            n_dot_h: ch,
            n_cross_h2: s2,
            l_dot_h: vh,
            one_minus_n_dot_h: s2 / (1.0 + ch),
            r_dot_v: lz * mu - sl * sv * cos_phi,
            one_minus_r_dot_v: 0.5 * ((lx + sv).powi(2) + ly * ly + (lz - mu).powi(2)),
            s_on: sl * sv * cos_phi,
            h_x: sh * cph,
            h_y: sh * sph,
            sin_phi: if sl > 0.0 { ly / sl } else { 0.0 },
            opc: 1.0 + cos_phi,
            ds: sl - sv,
        };
        let f = eval_brdf(&key, &g, &re, &p, None).0[0];
        let density = crate::cpu::ndf::d_ggx(ch, s2, alpha) * ch / (4.0 * vh);
        f * lz / density * (2.0 * t * pm / std::f64::consts::PI)
    };
    dfg_rule(mu, alpha, panels, |t, u2| [term(t, u2)])[0]
}
