//! RGL-EPFL measured BRDFs (Dupuy & Jakob 2018, "An Adaptive Parameterization for Efficient
//! Material Acquisition and Rendering", SIGGRAPH Asia): the reconstruction of the authors'
//! `powitacq` reader and Mitsuba 3's `measured` plugin. ω_o is looked up in the VNDF-warped
//! domain: the half vector's (θm, φm − φi) maps to u = (√(2θm/π), (φm − φi + π)/2π), the VNDF's
//! marginal-conditional warp (bilinear, interpolated in θi) is inverted at u, and the RGB table is
//! read bilinearly at the warped point. With the `jacobian` flag the value is multiplied by
//! D(u)/(4 σ(ω_i)). Negative RGB (out-of-gamut spectra) is clipped to 0. Both references return
//! f_r cos θo; this returns f_r, the same value over cos θo. The twin here and
//! `shaders/measured/rgl.glsl` read the same f32 table and do the same steps.

// Loops mirror the shader.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;
use std::path::Path;

use super::tensor::{Dtype, TensorFile};
use crate::error::{Error, Result};
use crate::model::measured::Tabulated;

/// Header words (binding 0) of the RGL kernel: see [`Rgl::header`].
pub const HEADER_WORDS: usize = 22;

/// powitacq's `OneMinusEpsilon`: the largest f32 below 1, where a sample's coordinates are clamped.
const ONE_MINUS_EPSILON: f64 = 0.999_999_940_395_355_2;

/// A parsed and checked RGL file with the tables the kernel reads.
#[derive(Clone, Debug)]
pub struct Rgl {
    /// The file's description field.
    pub description: String,
    /// θi nodes (radians).
    pub theta_i: Vec<f32>,
    /// VNDF resolution (columns = θm, rows = φm).
    pub vndf_size: [usize; 2],
    /// NDF table resolution.
    pub ndf_size: [usize; 2],
    /// σ table resolution.
    pub sigma_size: [usize; 2],
    /// RGB table resolution.
    pub rgb_size: [usize; 2],
    /// Whether D/(4σ) multiplies the RGB table.
    pub jacobian: bool,
    /// Entries of `valid` that are set, of its length (read and reported, not applied: neither
    /// reference applies it).
    pub valid: (usize, usize),
    /// The format version field, when present.
    pub version: Option<[u32; 2]>,
    /// Luminance warp resolution (its sampler: columns, rows).
    pub lum_size: [usize; 2],
    /// Offsets of each table in `data`: θi, VNDF data, conditional CDF, marginal CDF, NDF, σ, RGB,
    /// then the luminance warp's data, conditional and marginal CDFs.
    pub offsets: [usize; 10],
    /// Every table, one f32 array.
    pub data: Vec<f32>,
}

fn rank2(tf: &TensorFile, name: &str) -> std::result::Result<([usize; 2], Vec<f32>), String> {
    let f = tf.field(name, Dtype::Float32, 2)?;
    if f.shape[0] < 2 || f.shape[1] < 2 {
        return Err(format!(
            "field `{name}` is {:?}: each extent at least 2",
            f.shape
        ));
    }
    Ok(([f.shape[1], f.shape[0]], finite(name, f.f32s())?))
}

fn finite(name: &str, v: Vec<f32>) -> std::result::Result<Vec<f32>, String> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(format!("field `{name}` has {} at element {i}", v[i])),
        None => Ok(v),
    }
}

/// The marginal-conditional warp tables of one 2-D slice (`w` columns, `h` rows), as powitacq's
/// `Marginal2D` builds them: trapezoid sums in f64 rounded to f32, then the slice normalised by the
/// f32 reciprocal of its total. Returns (data, conditional CDF, marginal CDF).
fn warp_slice(d: &[f32], w: usize, h: usize) -> Option<(Vec<f32>, Vec<f32>, Vec<f32>)> {
    let mut cond = vec![0f32; w * h];
    for y in 0..h {
        let mut sum = 0f64;
        let i = y * w;
        for x in 0..w - 1 {
            sum += 0.5 * (f64::from(d[i + x]) + f64::from(d[i + x + 1]));
            cond[i + x + 1] = sum as f32;
        }
    }
    let mut marg = vec![0f32; h];
    let mut sum = 0f64;
    for y in 0..h - 1 {
        sum += 0.5 * (f64::from(cond[(y + 1) * w - 1]) + f64::from(cond[(y + 2) * w - 1]));
        marg[y + 1] = sum as f32;
    }
    let total = marg[h - 1];
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let norm = 1.0f32 / total;
    Some((
        d.iter().map(|&v| v * norm).collect(),
        cond.iter().map(|&v| v * norm).collect(),
        marg.iter().map(|&v| v * norm).collect(),
    ))
}

/// The warp tables of `n` θi slices of `size` (columns, rows) each ([`warp_slice`]), concatenated.
#[allow(clippy::type_complexity)]
fn warp_tables(
    name: &str,
    v: &[f32],
    n: usize,
    [w, h]: [usize; 2],
) -> std::result::Result<(Vec<f32>, Vec<f32>, Vec<f32>), String> {
    let (mut d, mut c, mut m) = (Vec::new(), Vec::new(), Vec::new());
    for s in 0..n {
        let (ds, cs, ms) = warp_slice(&v[s * w * h..(s + 1) * w * h], w, h)
            .ok_or_else(|| format!("the {name} at θi node {s} has no positive mass"))?;
        d.extend(ds);
        c.extend(cs);
        m.extend(ms);
    }
    Ok((d, c, m))
}

impl Rgl {
    /// Reads and checks an RGL `.bsdf` file.
    pub fn read(path: &Path) -> Result<Rgl> {
        let tf = TensorFile::read(path)?;
        Rgl::from_tensor(&tf).map_err(|m| Error::io(path, format!("not an RGL BRDF: {m}")))
    }

    /// The tables of a parsed tensor file, every field's dtype and shape checked.
    pub fn from_tensor(tf: &TensorFile) -> std::result::Result<Rgl, String> {
        let desc = tf.field("description", Dtype::UInt8, 1)?;
        let description = String::from_utf8_lossy(&desc.bytes)
            .trim_end_matches('\0')
            .trim()
            .to_string();
        let phi_i = tf.field("phi_i", Dtype::Float32, 1)?;
        if phi_i.shape[0] != 1 {
            return Err(format!(
                "phi_i has {} values: an anisotropic measurement, which is not read yet (isotropic files have 1)",
                phi_i.shape[0]
            ));
        }
        let theta_i = finite("theta_i", tf.field("theta_i", Dtype::Float32, 1)?.f32s())?;
        let n = theta_i.len();
        if n < 2 {
            return Err(format!("theta_i has {n} values, at least 2"));
        }
        if theta_i.windows(2).any(|w| w[1] <= w[0])
            || theta_i[0] < 0.0
            || f64::from(theta_i[n - 1]) > std::f64::consts::FRAC_PI_2 + 1e-5
        {
            return Err(format!(
                "theta_i {theta_i:?} is not increasing within [0, π/2] radians"
            ));
        }
        let (ndf_size, ndf) = rank2(tf, "ndf")?;
        let (sigma_size, sigma) = rank2(tf, "sigma")?;
        let vndf = tf.field("vndf", Dtype::Float32, 4)?;
        let vs = &vndf.shape;
        if vs[0] != 1 || vs[1] != n || vs[2] < 2 || vs[3] < 2 {
            return Err(format!(
                "field `vndf` is {vs:?}, expected [1, {n}, rows ≥ 2, columns ≥ 2] (phi_i, theta_i, …)"
            ));
        }
        let vndf_size = [vs[3], vs[2]];
        let vndf_v = finite("vndf", vndf.f32s())?;
        let lum = tf.field("luminance", Dtype::Float32, 4)?;
        let ls = &lum.shape;
        if ls[0] != 1 || ls[1] != n || ls[2] != ls[3] || ls[2] < 2 {
            return Err(format!(
                "field `luminance` is {ls:?}, expected [1, {n}, R, R] with R ≥ 2"
            ));
        }
        let rgb = tf.field("rgb", Dtype::Float32, 5)?;
        let rs = &rgb.shape;
        if rs[0] != 1 || rs[1] != n || rs[2] != 3 || rs[3] != ls[2] || rs[4] != ls[3] {
            return Err(format!(
                "field `rgb` is {rs:?}, expected [1, {n}, 3, {}, {}] (as luminance)",
                ls[2], ls[3]
            ));
        }
        let rgb_size = [rs[4], rs[3]];
        let rgb_v = finite("rgb", rgb.f32s())?;
        let jac = tf.field("jacobian", Dtype::UInt8, 1)?;
        if jac.shape[0] != 1 {
            return Err(format!("field `jacobian` is {:?}, expected [1]", jac.shape));
        }
        let valid = match tf.fields.get("valid") {
            Some(f) if f.dtype == Dtype::UInt8 => {
                (f.bytes.iter().filter(|&&b| b != 0).count(), f.bytes.len())
            }
            Some(f) => return Err(format!("field `valid` is {}, expected UInt8", f.dtype)),
            None => (0, 0),
        };
        let version = match tf.fields.get("version") {
            Some(f) if f.dtype == Dtype::UInt32 && f.shape == [2] => Some([
                u32::from_le_bytes(f.bytes[0..4].try_into().unwrap()),
                u32::from_le_bytes(f.bytes[4..8].try_into().unwrap()),
            ]),
            Some(f) => {
                return Err(format!(
                    "field `version` is {} {:?}, expected UInt32 [2]",
                    f.dtype, f.shape
                ));
            }
            None => None,
        };
        let (vd, vc, vm) = warp_tables("VNDF", &vndf_v, n, vndf_size)?;
        let lum_size = [ls[3], ls[2]];
        let (ld, lc, lm) =
            warp_tables("luminance", &finite("luminance", lum.f32s())?, n, lum_size)?;
        let mut data = Vec::new();
        let mut offsets = [0usize; 10];
        for (k, part) in [&theta_i, &vd, &vc, &vm, &ndf, &sigma, &rgb_v, &ld, &lc, &lm]
            .into_iter()
            .enumerate()
        {
            offsets[k] = data.len();
            data.extend_from_slice(part);
        }
        if data.len() >= 1 << 24 {
            return Err(format!(
                "{} table words are over the 2^24 the kernel's header addresses",
                data.len()
            ));
        }
        Ok(Rgl {
            description,
            theta_i,
            vndf_size,
            ndf_size,
            sigma_size,
            rgb_size,
            jacobian: jac.bytes[0] != 0,
            lum_size,
            valid,
            version,
            offsets,
            data,
        })
    }

    fn d(&self, i: usize) -> f64 {
        f64::from(self.data[i])
    }

    /// θi's interval and the weight of its upper node (powitacq's `find_interval`: the last node
    /// at or below θi, within [0, n − 2]).
    fn param(&self, theta_i: f64) -> (usize, f64) {
        let n = self.theta_i.len();
        let o = self.offsets[0];
        let mut i = 0;
        for k in 1..n - 1 {
            if self.d(o + k) <= theta_i {
                i = k;
            }
        }
        let (p0, p1) = (self.d(o + i), self.d(o + i + 1));
        (i, ((theta_i - p0) / (p1 - p0)).clamp(0.0, 1.0))
    }

    /// Element `j` of a table of θi slices `stride` apart, interpolated in θi.
    fn lerp(&self, base: usize, stride: usize, p: (usize, f64), j: usize) -> f64 {
        self.d(base + p.0 * stride + j) * (1.0 - p.1) + self.d(base + (p.0 + 1) * stride + j) * p.1
    }

    /// The bilinear interpolant at `pos` ∈ [0, 1]² (Marginal2D::eval; its normalisation cancels
    /// for the tables built without one).
    fn eval2(
        &self,
        base: usize,
        stride: usize,
        p: (usize, f64),
        size: [usize; 2],
        pos: [f64; 2],
    ) -> f64 {
        let [w, h] = size;
        let x = pos[0] * (w - 1) as f64;
        let y = pos[1] * (h - 1) as f64;
        let ox = (x.max(0.0) as usize).min(w - 2);
        let oy = (y.max(0.0) as usize).min(h - 2);
        let (bx, by) = (x - ox as f64, y - oy as f64);
        let (ax, ay) = (1.0 - bx, 1.0 - by);
        let i = ox + oy * w;
        let v = |j| self.lerp(base, stride, p, j);
        ay * (ax * v(i) + bx * v(i + 1)) + by * (ax * v(i + w) + bx * v(i + w + 1))
    }

    /// The VNDF's warp tables.
    fn vndf(&self) -> Warp {
        Warp {
            o: [self.offsets[1], self.offsets[2], self.offsets[3]],
            size: self.vndf_size,
        }
    }

    /// The luminance's warp tables.
    fn lum(&self) -> Warp {
        Warp {
            o: [self.offsets[7], self.offsets[8], self.offsets[9]],
            size: self.lum_size,
        }
    }

    /// The inverse of a marginal-conditional warp at `u` and the density there (Marginal2D::invert).
    fn invert(&self, wp: Warp, u: [f64; 2], p: (usize, f64)) -> ([f64; 2], f64) {
        let [w, h] = wp.size;
        let size = w * h;
        let [od, oc, om] = wp.o;
        let mut s = [u[0] * (w - 1) as f64, u[1] * (h - 1) as f64];
        let px = (s[0].max(0.0) as usize).min(w - 2);
        let py = (s[1].max(0.0) as usize).min(h - 2);
        s[0] -= px as f64;
        s[1] -= py as f64;
        let off = px + py * w;
        let data = |j| self.lerp(od, size, p, j);
        let cond = |j| self.lerp(oc, size, p, j);
        let (v00, v10, v01, v11) = (data(off), data(off + 1), data(off + w), data(off + w + 1));
        let c0 = (1.0 - s[1]) * v00 + s[1] * v01;
        let c1 = (1.0 - s[1]) * v10 + s[1] * v11;
        let pdf = (1.0 - s[0]) * c0 + s[0] * c1;
        s[0] *= c0 + 0.5 * s[0] * (c1 - c0);
        s[0] += (1.0 - s[1]) * cond(off) + s[1] * cond(off + w);
        let row = py * w;
        let (r0, r1) = (cond(row + w - 1), cond(row + 2 * w - 1));
        let total = (1.0 - s[1]) * r0 + s[1] * r1;
        // A row the VNDF never reaches has no mass to divide by (0/0).
        s[0] = if total > 0.0 { s[0] / total } else { 0.0 };
        s[1] *= r0 + 0.5 * s[1] * (r1 - r0);
        s[1] += self.lerp(om, h, p, py);
        (s, pdf * ((w - 1) * (h - 1)) as f64)
    }

    /// A warp's normalised density at `pos` (Marginal2D::eval of a normalised table).
    fn warp_eval(&self, wp: Warp, p: (usize, f64), pos: [f64; 2]) -> f64 {
        let [w, h] = wp.size;
        self.eval2(wp.o[0], w * h, p, wp.size, pos) * ((w - 1) * (h - 1)) as f64
    }

    /// A uniform point `u` of the unit square warped to a warp's density, and the density there
    /// (Marginal2D::sample: the row by the marginal CDF, then the column by the row's conditional,
    /// each inverted within its linear patch).
    fn warp_sample(&self, wp: Warp, p: (usize, f64), u: [f64; 2]) -> ([f64; 2], f64) {
        let [w, h] = wp.size;
        let size = w * h;
        let [od, oc, om] = wp.o;
        let mut s = u.map(|x| x.clamp(1.0 - ONE_MINUS_EPSILON, ONE_MINUS_EPSILON));
        let marg = |j| self.lerp(om, h, p, j);
        let cond = |j| self.lerp(oc, size, p, j);
        let data = |j| self.lerp(od, size, p, j);
        let row = find_interval(h, |i| marg(i) < s[1]);
        s[1] -= marg(row);
        let off = row * w;
        let (r0, r1) = (cond(off + w - 1), cond(off + 2 * w - 1));
        s[1] = linear_patch(r0, r1, s[1]);
        s[0] *= (1.0 - s[1]) * r0 + s[1] * r1;
        let fetch = |i| (1.0 - s[1]) * cond(off + i) + s[1] * cond(off + w + i);
        let col = find_interval(w, |i| fetch(i) < s[0]);
        s[0] -= fetch(col);
        let o = off + col;
        let c0 = (1.0 - s[1]) * data(o) + s[1] * data(o + w);
        let c1 = (1.0 - s[1]) * data(o + 1) + s[1] * data(o + w + 1);
        s[0] = linear_patch(c0, c1, s[0]);
        (
            [
                (col as f64 + s[0]) / (w - 1) as f64,
                (row as f64 + s[1]) / (h - 1) as f64,
            ],
            ((1.0 - s[0]) * c0 + s[0] * c1) * ((w - 1) * (h - 1)) as f64,
        )
    }

    /// The polar and azimuthal angles of ω_i, its θi interval, and its u coordinates.
    fn incident(&self, wi: [f64; 3]) -> (f64, f64, (usize, f64)) {
        let si = wi[0].hypot(wi[1]);
        let theta_i = si.atan2(wi[2]);
        let phi_i = if si > 0.0 { wi[1].atan2(wi[0]) } else { 0.0 };
        (theta_i, phi_i, self.param(theta_i))
    }

    /// The density of [`Rgl::sample`] at ω_o given ω_i (solid angle; powitacq's `BRDF::pdf`): the
    /// VNDF's density at the inverted half vector times the luminance's at the warped point, over
    /// the Jacobian 2π² u sin θm · 4 (ω_i·m) of the map to ω_o (at least 1e-6: the θm = 0 corner).
    pub fn pdf(&self, wi: [f64; 3], wo: [f64; 3]) -> f64 {
        if wi[2] <= 0.0 || wo[2] <= 0.0 {
            return 0.0;
        }
        let (_, phi_i, p) = self.incident(wi);
        let (m, sm, u_m) = half_vector(wi, wo, phi_i);
        let (s, vndf_pdf) = self.invert(self.vndf(), u_m, p);
        let lum = self.warp_eval(self.lum(), p, s);
        let dot = wi[0] * m[0] + wi[1] * m[1] + wi[2] * m[2];
        let jac = (2.0 * PI * PI * u_m[0] * sm).max(1e-6) * 4.0 * dot;
        vndf_pdf * lum / jac
    }

    /// ω_o drawn for ω_i from the unit square's `u` (powitacq's `BRDF::sample`): the luminance's
    /// warp, then the VNDF's, give the half vector; ω_o is ω_i reflected about it. `None` below the
    /// horizon (the sampler's lost mass). Returns ω_o and its density ([`Rgl::pdf`]'s value).
    pub fn sample(&self, wi: [f64; 3], u: [f64; 2]) -> Option<([f64; 3], f64)> {
        if wi[2] <= 0.0 {
            return None;
        }
        let (_, phi_i, p) = self.incident(wi);
        let (s, lum_pdf) = self.warp_sample(self.lum(), p, [u[1], u[0]]);
        let (u_m, ndf_pdf) = self.warp_sample(self.vndf(), p, s);
        let phi_m = (2.0 * u_m[1] - 1.0) * PI + phi_i;
        let theta_m = u_m[0] * u_m[0] * std::f64::consts::FRAC_PI_2;
        let (sp, cp) = phi_m.sin_cos();
        let (st, ct) = theta_m.sin_cos();
        let m = [cp * st, sp * st, ct];
        let d = wi[0] * m[0] + wi[1] * m[1] + wi[2] * m[2];
        let wo = [
            2.0 * d * m[0] - wi[0],
            2.0 * d * m[1] - wi[1],
            2.0 * d * m[2] - wi[2],
        ];
        if wo[2] <= 0.0 {
            return None;
        }
        let jac = (2.0 * PI * PI * u_m[0] * st).max(1e-6) * 4.0 * d;
        Some((wo, ndf_pdf * lum_pdf / jac))
    }
}

/// A marginal-conditional warp's tables in [`Rgl::data`]: offsets of its data, conditional and
/// marginal CDFs, and its size (columns, rows).
#[derive(Clone, Copy)]
struct Warp {
    o: [usize; 3],
    size: [usize; 2],
}

/// powitacq's `find_interval`: the index i in [0, n − 2] with `pred(i)` and not `pred(i + 1)`
/// (0 if no index holds, n − 2 if all do), by bisection.
fn find_interval(n: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut first, mut size) = (1isize, n as isize - 2);
    while size > 0 {
        let half = size >> 1;
        let middle = first + half;
        if pred(middle as usize) {
            first = middle + 1;
            size -= half + 1;
        } else {
            size = half;
        }
    }
    (first - 1).clamp(0, n as isize - 2) as usize
}

/// The position within a linear patch from `a` to `b` whose integral from 0 is `x` (the root of
/// a x' + (b − a) x'²/2 = x); a patch within 1e-4 of flat is taken as flat. The discriminant is
/// kept at least 0 (rounding makes it −ε where the root is at the patch's end: a NaN otherwise).
fn linear_patch(a: f64, b: f64, x: f64) -> f64 {
    if (a - b).abs() < 1e-4 * (a + b) {
        2.0 * x / (a + b)
    } else {
        (a - (a * a - 2.0 * x * (a - b)).max(0.0).sqrt()) / (a - b)
    }
}

/// The half vector m of (ω_i, ω_o), |m.xy|, and its warped coordinates u_m = (√(2θm/π),
/// (φm − φi + π)/2π mod 1) for ω_i at azimuth `phi_i`.
fn half_vector(wi: [f64; 3], wo: [f64; 3], phi_i: f64) -> ([f64; 3], f64, [f64; 2]) {
    let m = [wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]];
    let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    let m = m.map(|c| c / len);
    let sm = m[0].hypot(m[1]);
    let theta_m = sm.atan2(m[2]);
    let phi_m = if sm > 0.0 { m[1].atan2(m[0]) } else { 0.0 };
    let mut u_m = [theta2u(theta_m), phi2u(phi_m - phi_i)];
    u_m[1] -= u_m[1].floor();
    (m, sm, u_m)
}

/// √(2θ/π): θ to the warped domain's first coordinate.
fn theta2u(t: f64) -> f64 {
    (t * (2.0 / PI)).sqrt()
}

/// (φ + π)/2π.
fn phi2u(p: f64) -> f64 {
    (p + PI) * (0.5 / PI)
}

impl Tabulated for Rgl {
    fn format(&self) -> &'static str {
        "rgl"
    }

    fn define(&self) -> &'static str {
        "MEASURED_RGL"
    }

    /// One f32 ulp of the warped position moves a value beside a peak 10⁶ times higher by 3e-4.
    fn wants_f64(&self) -> bool {
        true
    }

    fn sample_pdf(&self, wi: [f64; 3], wo: [f64; 3]) -> Option<f64> {
        Some(self.pdf(wi, wo))
    }

    fn sample(&self, wi: [f64; 3], u: [f64; 2]) -> Option<([f64; 3], f64)> {
        Rgl::sample(self, wi, u)
    }

    fn theta_nodes(&self) -> Vec<f64> {
        self.theta_i.iter().map(|&t| f64::from(t)).collect()
    }

    /// The θi nodes; the VNDF's 4 corners, 2 conditional and 2 row totals and 1 marginal
    /// entry, and the RGB's 4 corners × 3 channels, each at 2 θi nodes; 4 NDF and 4 σ corners.
    fn gathered_bytes(&self) -> u32 {
        4 * (self.theta_i.len() as u32 + 2 * (4 + 2 + 2 + 1) + 2 * 4 * 3 + 4 + 4)
    }

    /// n θi, VNDF (w, h), NDF (w, h), σ (w, h), RGB (w, h), the jacobian flag, the seven
    /// offsets of θi … RGB, then the luminance warp's (w, h) and its three offsets.
    fn header(&self) -> Vec<f32> {
        let mut h = vec![self.theta_i.len() as f32];
        for s in [
            self.vndf_size,
            self.ndf_size,
            self.sigma_size,
            self.rgb_size,
        ] {
            h.extend([s[0] as f32, s[1] as f32]);
        }
        h.push(if self.jacobian { 1.0 } else { 0.0 });
        h.extend(self.offsets[..7].iter().map(|&o| o as f32));
        h.extend([self.lum_size[0] as f32, self.lum_size[1] as f32]);
        h.extend(self.offsets[7..].iter().map(|&o| o as f32));
        debug_assert_eq!(h.len(), HEADER_WORDS);
        h
    }

    fn data(&self) -> &[f32] {
        &self.data
    }

    fn eval(&self, wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        if wi[2] <= 0.0 || wo[2] <= 0.0 {
            return [0.0; 3];
        }
        let (theta_i, phi_i, p) = self.incident(wi);
        let (_, _, u_m) = half_vector(wi, wo, phi_i);
        let u_wi = [theta2u(theta_i), phi2u(phi_i)];
        let (s, _) = self.invert(self.vndf(), u_m, p);
        let [rw, rh] = self.rgb_size;
        let plane = rw * rh;
        let mut fr = [0.0; 3];
        for c in 0..3 {
            fr[c] = self
                .eval2(self.offsets[6] + c * plane, 3 * plane, p, self.rgb_size, s)
                .max(0.0);
        }
        let scale = if self.jacobian {
            let d = self.eval2(self.offsets[4], 0, (0, 0.0), self.ndf_size, u_m);
            let sg = self.eval2(self.offsets[5], 0, (0, 0.0), self.sigma_size, u_wi);
            d / (4.0 * sg)
        } else {
            1.0
        };
        fr.map(|v| v * (scale / wo[2]))
    }

    fn describe(&self) -> Vec<(String, String)> {
        let [w, h] = self.vndf_size;
        let [rw, rh] = self.rgb_size;
        vec![
            (
                "format".into(),
                "RGL-EPFL tensor_file (Dupuy & Jakob 2018), isotropic, RGB".into(),
            ),
            ("description".into(), self.description.clone()),
            (
                "theta_i".into(),
                format!(
                    "{} nodes, {:.2}°..{:.2}°",
                    self.theta_i.len(),
                    f64::from(self.theta_i[0]).to_degrees(),
                    f64::from(self.theta_i[self.theta_i.len() - 1]).to_degrees()
                ),
            ),
            (
                "vndf".into(),
                format!("{w} × {h} per θi node (warped domain)"),
            ),
            ("rgb".into(), format!("3 × {rw} × {rh} per θi node")),
            ("jacobian".into(), self.jacobian.to_string()),
            (
                "valid".into(),
                format!(
                    "{} of {} set (reported, not applied)",
                    self.valid.0, self.valid.1
                ),
            ),
            ("channels".into(), "3 (R, G, B)".into()),
            (
                "device memory".into(),
                format!("{} bytes", (self.data.len() + HEADER_WORDS) * 4),
            ),
        ]
    }
}
