//! Views as direction lists: slices along any two grid axes, the Rusinkiewicz (θh, θd) slice that
//! BRDF Explorer shows, and a lit sphere with its shading; each maps the evaluated values onto an
//! image.

use glam::DVec3;

use crate::{Evaluator, GpuRun, Material};

use crate::engine::albedo::{AlbedoRow, Sampling};
use crate::error::{Error, Result};
use crate::grid::{
    Grid, RECORD_WORDS, Record, RoughValue, RoughnessKind, record_deg, record_f32, rough_table,
    rough_values,
};

/// The direction record of a pair of vectors in the local frame ([`crate::grid::record`]).
pub use crate::grid::record;

pub use crate::measured::merl::rusinkiewicz;

/// The (ωi, ωo) pairs of a (θh, θd) slice at fixed φd and φh: `nh` columns of θh in [0, 90°] and
/// `nd` rows of θd in [0, 90°], endpoints included, row-major (row = θd). θh uses MERL's
/// square-root spacing when `sqrt_h` (θh = 90° (k/(n-1))²), which resolves the specular peak; φh
/// turns both directions about the normal (what an anisotropic lobe sees).
pub fn rusinkiewicz_pairs(
    nh: usize,
    nd: usize,
    phi_d_deg: f64,
    phi_h_deg: f64,
    sqrt_h: bool,
) -> Result<Vec<(DVec3, DVec3)>> {
    if nh < 2 || nd < 2 {
        return Err(Error::invalid(
            "a Rusinkiewicz slice needs at least 2 samples per axis",
        ));
    }
    let turn = glam::DQuat::from_rotation_z(phi_h_deg.to_radians());
    let mut out = Vec::with_capacity(nh * nd);
    for j in 0..nd {
        let td = std::f64::consts::FRAC_PI_2 * j as f64 / (nd - 1) as f64;
        for i in 0..nh {
            let u = i as f64 / (nh - 1) as f64;
            let th = std::f64::consts::FRAC_PI_2 * if sqrt_h { u * u } else { u };
            let (wi, wo) = rusinkiewicz(th, td, phi_d_deg.to_radians());
            out.push((turn * wi, turn * wo));
        }
    }
    Ok(out)
}

/// The records of [`rusinkiewicz_pairs`] at φh = 0.
pub fn rusinkiewicz_points(nh: usize, nd: usize, phi_d_deg: f64, sqrt_h: bool) -> Result<Vec<f32>> {
    Ok(rusinkiewicz_pairs(nh, nd, phi_d_deg, 0.0, sqrt_h)?
        .into_iter()
        .flat_map(|(wi, wo)| record_f32(&record(wi, wo)))
        .collect())
}

/// A lit sphere seen by an orthographic camera on +z: for each pixel on the disc, the record of
/// (light, view) in the surface's local frame, and n·l; pixels off the disc or unlit get None.
pub fn sphere_points(
    size: usize,
    light_theta_deg: f64,
    light_phi_deg: f64,
) -> Vec<Option<(Record, f64)>> {
    let (lt, lp) = (light_theta_deg.to_radians(), light_phi_deg.to_radians());
    let light = DVec3::new(lt.sin() * lp.cos(), lt.sin() * lp.sin(), lt.cos());
    let view = DVec3::Z;
    let mut out = Vec::with_capacity(size * size);
    for py in 0..size {
        for px in 0..size {
            let x = (px as f64 + 0.5) / size as f64 * 2.0 - 1.0;
            let y = 1.0 - (py as f64 + 0.5) / size as f64 * 2.0;
            let r2 = x * x + y * y;
            if r2 >= 1.0 {
                out.push(None);
                continue;
            }
            let n = DVec3::new(x, y, (1.0 - r2).sqrt());
            let t = n.any_orthonormal_vector();
            let b = n.cross(t);
            let to_local = |w: DVec3| DVec3::new(w.dot(t), w.dot(b), w.dot(n));
            let (l, v) = (to_local(light), to_local(view));
            if l.z <= 0.0 {
                out.push(None);
                continue;
            }
            out.push(Some((record(l, v), l.z)));
        }
    }
    out
}

/// Largest side of a slice (the pixel count is bounded by its square, 16.7 M): its direction
/// records and image layers then stay within a few hundred MB, checked before they are allocated.
pub const MAX_SLICE_SIDE: usize = 4096;

/// One of a slice's four grid axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SliceAxis {
    /// θi, degrees.
    ThetaI,
    /// θo, degrees.
    ThetaO,
    /// φ, degrees.
    Phi,
    /// Perceptual roughness r (or α on an α grid).
    Roughness,
}

impl SliceAxis {
    fn index(self) -> usize {
        self as usize
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        ["theta-i", "theta-o", "phi", "roughness"][self.index()]
    }
}

impl std::str::FromStr for SliceAxis {
    type Err = Error;
    fn from_str(s: &str) -> Result<SliceAxis> {
        match s.trim() {
            "theta-i" | "theta_i" => Ok(SliceAxis::ThetaI),
            "theta-o" | "theta_o" => Ok(SliceAxis::ThetaO),
            "phi" => Ok(SliceAxis::Phi),
            "roughness" => Ok(SliceAxis::Roughness),
            _ => Err(Error::invalid(format!(
                "unknown axis `{s}`; axes: theta-i, theta-o, phi, roughness"
            ))),
        }
    }
}

/// The fixed values of the axes a slice does not show: θi, θo, φ in degrees and roughness r.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixed(pub [f64; 4]);

impl Default for Fixed {
    /// θi = 45°, θo = 45°, φ = 180° (the mirror plane), r = 0.5.
    fn default() -> Fixed {
        Fixed([45.0, 45.0, 180.0, 0.5])
    }
}

impl Fixed {
    /// Sets one axis from `AXIS=VALUE`.
    ///
    /// ```
    /// let mut f = vkbrdf::views::Fixed::default();
    /// f.set("theta-i=60").unwrap();
    /// assert_eq!(f.0[0], 60.0);
    /// assert!(f.set("theta-i=abc").is_err() && f.set("psi=1").is_err());
    /// ```
    pub fn set(&mut self, spec: &str) -> Result<()> {
        let (k, v) = spec
            .split_once('=')
            .ok_or_else(|| Error::invalid(format!("--fix `{spec}` is not AXIS=VALUE")))?;
        let v: f64 = v
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| Error::invalid(format!("--fix {k}: `{v}` is not a number")))?;
        self.0[k.parse::<SliceAxis>()?.index()] = v;
        Ok(())
    }
}

/// A 2-D view as a list of direction pairs: its records, the roughness values they are evaluated
/// at, the image size, and how the `[roughness][points][3]` values map onto the image.
#[derive(Clone, Debug)]
pub struct SlicePlan {
    /// [`RECORD_WORDS`] floats per direction pair ([`crate::grid::record`]).
    pub points: Vec<f32>,
    /// The pairs as vectors (ω_i, ω_o), where the view fixes their azimuth (the Rusinkiewicz
    /// slice's φh): what an anisotropic model is evaluated at. None: ω_i at azimuth 0.
    pub vectors: Option<Vec<f32>>,
    /// Roughness values evaluated.
    pub rough: Vec<RoughValue>,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Which image axis the roughness runs along, if one does.
    pub rough_axis: Option<SliceAxisRole>,
    /// The EXR `axes` attribute: what x and y are.
    pub axes: String,
}

/// Whether the roughness axis is the image's x or y.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SliceAxisRole {
    /// Across.
    X,
    /// Upwards.
    Y,
}

impl SlicePlan {
    /// The Rusinkiewicz (θh across, θd up) slice of `size` × `size` at φd, φh and roughness r, as
    /// BRDF Explorer shows it.
    pub fn rusinkiewicz(size: usize, phi_d_deg: f64, phi_h_deg: f64, r: f64) -> Result<SlicePlan> {
        if !phi_d_deg.is_finite() || !phi_h_deg.is_finite() {
            return Err(Error::invalid(
                "--phi-d and --phi-h must be finite angles in degrees",
            ));
        }
        if !(2..=MAX_SLICE_SIDE).contains(&size) {
            return Err(Error::invalid(format!(
                "--size {size} must be in 2..={MAX_SLICE_SIDE}"
            )));
        }
        if !(0.0..=1.0).contains(&r) {
            return Err(Error::invalid(format!("roughness {r} is outside [0, 1]")));
        }
        let pairs = rusinkiewicz_pairs(size, size, phi_d_deg, phi_h_deg, true)?;
        Ok(SlicePlan {
            points: pairs
                .iter()
                .flat_map(|&(wi, wo)| record_f32(&record(wi, wo)))
                .collect(),
            vectors: Some(
                pairs
                    .iter()
                    .flat_map(|&(wi, wo)| crate::grid::pair_f32(wi, wo))
                    .collect(),
            ),
            rough: rough_values(&[r], false),
            width: size,
            height: size,
            rough_axis: None,
            axes: format!(
                "x = theta_h in [0, 90] deg with MERL's square-root spacing (theta_h = 90 (k/(n-1))^2); y = theta_d in [0, 90] deg, bottom row 0; phi_d = {phi_d_deg} deg; phi_h = {phi_h_deg} deg; r = {r}"
            ),
        })
    }

    /// A slice of `grid` along axes `x` and `y` (their samples come from the grid), the other axes
    /// at `fixed`. One record per (x, y) for the angle axes; roughness varies through the
    /// roughness table.
    pub fn axes(grid: &Grid, x: SliceAxis, y: SliceAxis, fixed: Fixed) -> Result<SlicePlan> {
        if x == y {
            return Err(Error::invalid("--x and --y must be different axes"));
        }
        let f = fixed.0;
        if !(0.0..=90.0).contains(&f[0])
            || !(0.0..=90.0).contains(&f[1])
            || !(0.0..=1.0).contains(&f[3])
        {
            return Err(Error::invalid(
                "--fix values out of range (theta in 0..90 degrees, roughness in 0..1)",
            ));
        }
        let axis_vals = |a: SliceAxis| -> Vec<f64> {
            match a {
                SliceAxis::ThetaI => grid.theta_i.values(),
                SliceAxis::ThetaO => grid.theta_o.values(),
                SliceAxis::Phi => grid.phi.values(),
                SliceAxis::Roughness => grid.roughness.iter().map(|r| r.r).collect(),
            }
        };
        let (xs, ys) = (axis_vals(x), axis_vals(y));
        let rough_axis = match (x, y) {
            (SliceAxis::Roughness, _) => Some(SliceAxisRole::X),
            (_, SliceAxis::Roughness) => Some(SliceAxisRole::Y),
            _ => None,
        };
        let alphas: Vec<f64> = if rough_axis.is_some() {
            grid.roughness.iter().map(|r| r.alpha).collect()
        } else if grid.roughness_kind == RoughnessKind::Alpha {
            vec![f[3]]
        } else {
            vec![f[3] * f[3]]
        };
        let (w, h) = (xs.len(), ys.len());
        if w.saturating_mul(h) > MAX_SLICE_SIDE * MAX_SLICE_SIDE {
            return Err(Error::invalid(format!(
                "a {w} x {h} slice is over the {MAX_SLICE_SIDE} x {MAX_SLICE_SIDE} pixels a slice may have"
            )));
        }
        let nx = if x == SliceAxis::Roughness { 1 } else { w };
        let ny = if y == SliceAxis::Roughness { 1 } else { h };
        let mut points = Vec::with_capacity(nx * ny * RECORD_WORDS);
        for &yv in ys.iter().take(ny) {
            for &xv in xs.iter().take(nx) {
                let mut c = f;
                if x != SliceAxis::Roughness {
                    c[x.index()] = xv;
                }
                if y != SliceAxis::Roughness {
                    c[y.index()] = yv;
                }
                points.extend(record_f32(&record_deg(c[0], c[1], c[2])));
            }
        }
        Ok(SlicePlan {
            vectors: None,
            points,
            rough: rough_values(&alphas, true),
            width: w,
            height: h,
            rough_axis,
            axes: format!(
                "x = {} ({} samples {:?}..{:?}), y = {} (bottom row = first sample), fixed theta_i={} theta_o={} phi={} r={}",
                x.name(),
                w,
                xs.first(),
                xs.last(),
                y.name(),
                f[0],
                f[1],
                f[2],
                f[3]
            ),
        })
    }

    /// Direction pairs in the plan.
    pub fn pairs(&self) -> usize {
        self.points.len() / RECORD_WORDS
    }

    /// Arranges values in the evaluation's layout (`[roughness][pairs][3]`, read through `value`)
    /// into RGB image rows. Row 0 is the top of the image: the last y sample (y grows upwards, as
    /// in a plot and in BRDF Explorer's image slice).
    pub fn image(&self, value: impl Fn(usize) -> f32) -> Vec<f32> {
        let (w, h, n) = (self.width, self.height, self.pairs());
        let mut img = vec![0f32; w * h * 3];
        for j in 0..h {
            for i in 0..w {
                let (ri, pi) = match self.rough_axis {
                    Some(SliceAxisRole::X) => (i, j),
                    Some(SliceAxisRole::Y) => (j, i),
                    None => (0, j * w + i),
                };
                let row = h - 1 - j;
                for c in 0..3 {
                    img[(row * w + i) * 3 + c] = value((ri * n + pi) * 3 + c);
                }
            }
        }
        img
    }
}

/// The sphere's direction pairs as vectors in each pixel's tangent frame (ω_i then ω_o, 6 floats
/// per pixel), for models that may be anisotropic (user files): the tangent X is the image's
/// horizontal axis projected onto the surface (a sphere brushed left to right), Y = N × X. Off-disc
/// and unlit pixels get a normal-incidence pair whose value is never shown.
pub fn sphere_vectors(size: usize, light_theta_deg: f64, light_phi_deg: f64) -> Vec<f32> {
    let (lt, lp) = (light_theta_deg.to_radians(), light_phi_deg.to_radians());
    let light = DVec3::new(lt.sin() * lp.cos(), lt.sin() * lp.sin(), lt.cos());
    let view = DVec3::Z;
    let mut out = Vec::with_capacity(size * size * 6);
    for py in 0..size {
        for px in 0..size {
            let x = (px as f64 + 0.5) / size as f64 * 2.0 - 1.0;
            let y = 1.0 - (py as f64 + 0.5) / size as f64 * 2.0;
            let r2 = x * x + y * y;
            let pair = if r2 < 1.0 {
                let n = DVec3::new(x, y, (1.0 - r2).sqrt());
                let t = (DVec3::X - n * n.x).normalize_or_zero();
                let t = if t == DVec3::ZERO {
                    n.any_orthonormal_vector()
                } else {
                    t
                };
                let b = n.cross(t);
                let to_local = |w: DVec3| DVec3::new(w.dot(t), w.dot(b), w.dot(n));
                let (l, v) = (to_local(light), to_local(view));
                (l.z > 0.0).then_some([l.x, l.y, l.z, v.x, v.y, v.z])
            } else {
                None
            };
            out.extend(
                pair.unwrap_or([0.0, 0.0, 1.0, 0.0, 0.0, 1.0])
                    .map(|c| c as f32),
            );
        }
    }
    out
}

/// The sphere's direction records ([`RECORD_WORDS`] floats per pixel; off-disc and unlit pixels
/// get a harmless normal-incidence record whose value is never shown).
pub fn sphere_records(px: &[Option<(Record, f64)>]) -> Vec<f32> {
    px.iter()
        .flat_map(|p| record_f32(&p.map_or_else(|| record_deg(0.0, 0.0, 0.0), |(rec, _)| rec)))
        .collect()
}

/// Shades a sphere from its f_r values (`[pixel][3]`): L_o = f_r E n·l with irradiance E = π, so a
/// white Lambertian facing the light has radiance 1; pixels off the disc or unlit are black.
pub fn shade_sphere(px: &[Option<(Record, f64)>], values: &[f32]) -> Vec<f32> {
    let mut img = vec![0f32; px.len() * 3];
    for (i, p) in px.iter().enumerate() {
        if let Some((_, nl)) = p {
            for c in 0..3 {
                img[i * 3 + c] = values[i * 3 + c] * std::f32::consts::PI * *nl as f32;
            }
        }
    }
    img
}

/// Evaluates a slice's pairs on the device at φ_i = `phi_i_deg` (`m` already at the output
/// wanted): a user file and an anisotropic lobe see ω_i's azimuth, so their pairs go as vectors,
/// turned about the normal; the others at the plan's records. Returns the run and the vectors it
/// used, if any (the f64 reference is taken at the same ones).
pub fn slice_run(
    ev: &Evaluator,
    m: &Material,
    plan: &SlicePlan,
    phi_i_deg: f64,
) -> Result<(GpuRun, Option<Vec<f32>>)> {
    let rt = rough_table(&plan.rough);
    let vectors = (m.is_user() || m.key().aniso).then(|| {
        let v = match &plan.vectors {
            Some(v) => v.clone(),
            None => crate::engine::records_to_vectors(&plan.points),
        };
        turned(&v, phi_i_deg)
    });
    let run = match &vectors {
        Some(v) => ev.eval_vectors(m, v, &rt)?,
        None => ev.eval_points(m, &plan.points, &rt)?,
    };
    Ok((run, vectors))
}

/// Vector pairs turned about the normal by `deg` degrees (both directions: φ_i and φ_i + φ).
fn turned(v: &[f32], deg: f64) -> Vec<f32> {
    if deg == 0.0 {
        return v.to_vec();
    }
    let (s, c) = deg.to_radians().sin_cos();
    v.chunks_exact(3)
        .flat_map(|w| {
            let (x, y) = (f64::from(w[0]), f64::from(w[1]));
            [(c * x - s * y) as f32, (s * x + c * y) as f32, w[2]]
        })
        .collect()
}

/// A lit sphere's view: light direction and roughness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereView {
    /// Light polar angle from the view axis, degrees.
    pub light_theta: f64,
    /// Light azimuth, degrees.
    pub light_phi: f64,
    /// Perceptual roughness.
    pub roughness: f64,
    /// Pixels per side, 8..=4096.
    pub size: usize,
}

impl SphereView {
    /// Checks the ranges: roughness in [0, 1], finite angles, 8..=4096 pixels.
    ///
    /// ```
    /// let v = vkbrdf::views::SphereView { light_theta: 45.0, light_phi: 0.0, roughness: 0.5, size: 64 };
    /// assert!(v.check().is_ok());
    /// assert!(vkbrdf::views::SphereView { size: 4, ..v }.check().is_err());
    /// ```
    pub fn check(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.roughness)
            || !self.light_theta.is_finite()
            || !self.light_phi.is_finite()
        {
            return Err(Error::invalid(
                "--roughness must be in [0, 1] and light angles finite",
            ));
        }
        if !(8..=4096).contains(&self.size) {
            return Err(Error::invalid("--size must be in 8..=4096"));
        }
        Ok(())
    }
}

/// The lit sphere's radiance image (`size² × 3`, row 0 on top), as `vkbrdf sphere` writes it:
/// L_o = f_r π n·l ([`shade_sphere`]). A user file or an anisotropic lobe sees each pixel's
/// tangent frame ([`sphere_vectors`]).
pub fn sphere_image(ev: &Evaluator, m: &Material, v: &SphereView) -> Result<Vec<f32>> {
    v.check()?;
    let px = sphere_points(v.size, v.light_theta, v.light_phi);
    let rt = rough_table(&rough_values(&[v.roughness], false));
    let run = if m.is_user() || m.key().aniso {
        ev.eval_vectors(m, &sphere_vectors(v.size, v.light_theta, v.light_phi), &rt)?
    } else {
        ev.eval_points(m, &sphere_records(&px), &rt)?
    };
    Ok(shade_sphere(&px, &run.values))
}

/// BRDF Explorer's polar plot: f_r in the plane of incidence at θi, φ_i.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Polar {
    /// Signed θo in degrees, −90..=90: positive on the mirror side (ω_o at φ_i + 180°), negative
    /// on the side of ω_i.
    pub theta_o: Vec<f64>,
    /// f_r per θo, RGB (`[θo][3]`).
    pub values: Vec<f32>,
}

pub use crate::grid::MAX_POLAR;

/// The direction pairs of a polar plot (ω_i then ω_o, 6 floats each), at `n` signed θo from −90°
/// to 90°, endpoints included ([`crate::grid::polar_plane`] rounded to f32).
///
/// ```
/// let (t, v) = vkbrdf::views::polar_pairs(30.0, 0.0, 181).unwrap();
/// assert_eq!((t.len(), v.len(), t[90]), (181, 181 * 6, 0.0));
/// assert!(v[6 * 120 + 3] < 0.0); // θo = 30° lies opposite ω_i: the mirror direction
/// assert!(vkbrdf::views::polar_pairs(95.0, 0.0, 181).is_err());
/// ```
pub fn polar_pairs(theta_i_deg: f64, phi_i_deg: f64, n: usize) -> Result<(Vec<f64>, Vec<f32>)> {
    let (thetas, pairs) = crate::grid::polar_plane(theta_i_deg, phi_i_deg, n)?;
    let v = pairs
        .iter()
        .flat_map(|&(wi, wo)| crate::grid::pair_f32(wi, wo))
        .collect();
    Ok((thetas, v))
}

/// Evaluates the polar plot at roughness `r` ([`polar_pairs`]).
pub fn polar(
    ev: &Evaluator,
    m: &Material,
    theta_i_deg: f64,
    phi_i_deg: f64,
    r: f64,
    n: usize,
) -> Result<Polar> {
    check_roughness(r)?;
    let (theta_o, v) = polar_pairs(theta_i_deg, phi_i_deg, n)?;
    let rt = rough_table(&rough_values(&[r], false));
    let values = ev.eval_vectors(m, &v, &rt)?.values;
    Ok(Polar { theta_o, values })
}

fn check_roughness(r: f64) -> Result<()> {
    if (0.0..=1.0).contains(&r) {
        Ok(())
    } else {
        Err(Error::invalid(format!("roughness {r} is outside [0, 1]")))
    }
}

/// The directional albedo E(μ) at `n` θ from 0 to 89° (μ = cos θ), roughness `r`: a measured file
/// with a sampler of its own by it, a user file by cosine sampling, a catalogue model by its
/// furnace with the lobe's default share; as `check` computes it, with the error bars of
/// `s.replicas` scrambles. Deterministic: the same call gives the same numbers.
pub fn albedo_curve(
    ev: &Evaluator,
    m: &Material,
    r: f64,
    n: usize,
    s: Sampling,
) -> Result<Vec<AlbedoRow>> {
    check_roughness(r)?;
    if !(2..=1024).contains(&n) {
        return Err(Error::invalid(format!(
            "an albedo curve takes 2..=1024 angles, not {n}"
        )));
    }
    s.validate()?;
    let thetas: Vec<f64> = (0..n).map(|k| 89.0 * k as f64 / (n - 1) as f64).collect();
    let rough = rough_values(&[r], false);
    if let Some(rows) = crate::analysis::physics::albedo_sampled(ev, m, &thetas, s)? {
        return Ok(rows);
    }
    if m.is_user() || m.is_measured() {
        return crate::analysis::physics::albedo_cosine(
            ev,
            m,
            &thetas,
            &rough,
            &rough_table(&rough),
            s,
        );
    }
    crate::engine::albedo::albedo_gpu(ev, m, &thetas, &rough, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn rusinkiewicz_round_trip() {
        let (wi, wo) = rusinkiewicz(0.3, 0.7, 1.1);
        let h = (wi + wo).normalize();
        assert!((h.z - 0.3f64.cos()).abs() < 1e-12);
        assert!((wi.dot(h) - 0.7f64.cos()).abs() < 1e-12);
        assert!((wi.length() - 1.0).abs() < 1e-12 && (wo.length() - 1.0).abs() < 1e-12);
    }
    #[test]
    fn record_azimuth() {
        let wi = DVec3::new(0.6, 0.0, 0.8);
        let wo = DVec3::new(-0.6, 0.0, 0.8);
        let r = record(wi, wo);
        assert!((r[4] + 1.0).abs() < 1e-12, "mirror plane is φ = 180°");
    }

    #[test]
    fn an_axis_slice_puts_the_last_y_sample_on_top() {
        let grid = Grid::parse("0:90:3", "0:90:4", "0:360:5", "0.5").unwrap();
        let p =
            SlicePlan::axes(&grid, SliceAxis::ThetaO, SliceAxis::Phi, Fixed::default()).unwrap();
        assert_eq!((p.width, p.height, p.pairs()), (4, 5, 20));
        // Value k is the index itself: the top-left pixel is the first x of the last y row.
        let img = p.image(|k| k as f32);
        assert_eq!(img[0], (4 * 4 * 3) as f32);
        let r = SlicePlan::axes(
            &grid,
            SliceAxis::Roughness,
            SliceAxis::Phi,
            Fixed::default(),
        )
        .unwrap();
        assert_eq!(
            (r.width, r.pairs(), r.rough_axis),
            (1, 5, Some(SliceAxisRole::X))
        );
        assert!(SlicePlan::axes(&grid, SliceAxis::Phi, SliceAxis::Phi, Fixed::default()).is_err());
    }

    #[test]
    fn a_sphere_is_lit_by_pi_n_dot_l() {
        let px = sphere_points(8, 0.0, 0.0);
        let vals = vec![1.0 / std::f32::consts::PI; px.len() * 3];
        let img = shade_sphere(&px, &vals);
        let lit: Vec<f32> = img.chunks(3).map(|c| c[0]).filter(|&v| v > 0.0).collect();
        assert!(lit.iter().all(|&v| v <= 1.0 + 1e-6) && lit.iter().any(|&v| v > 0.9));
        assert_eq!(sphere_records(&px).len(), px.len() * RECORD_WORDS);
    }
}
