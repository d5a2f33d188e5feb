//! Direction lists for views that are not separable grids: the Rusinkiewicz (θh, θd) slice that
//! BRDF Explorer shows, and a lit sphere.

use glam::DVec3;

use crate::error::{Error, Result};

/// cos/sin of θi, θo and of the relative azimuth φ for a pair of unit vectors in the local frame
/// (z = normal), as the 6-float record the point-list kernel reads. φ is undefined when either
/// direction is on the normal: then cos φ = 1, sin φ = 0 (the BRDF does not depend on it there).
pub fn record(wi: DVec3, wo: DVec3) -> [f64; 6] {
    let si = (wi.x * wi.x + wi.y * wi.y).sqrt();
    let so = (wo.x * wo.x + wo.y * wo.y).sqrt();
    let (cp, sp) = if si > 0.0 && so > 0.0 {
        let c = (wi.x * wo.x + wi.y * wo.y) / (si * so);
        let s = (wi.x * wo.y - wi.y * wo.x) / (si * so);
        let n = (c * c + s * s).sqrt();
        (c / n, s / n)
    } else {
        (1.0, 0.0)
    };
    [wi.z, si, wo.z, so, cp, sp]
}

/// The (ωi, ωo) pair of Rusinkiewicz coordinates (θh, θd, φd in radians, φh = 0), as in the MERL
/// reader: ωi is the difference vector rotated by θh about y; ωo its mirror about h.
pub fn rusinkiewicz(theta_h: f64, theta_d: f64, phi_d: f64) -> (DVec3, DVec3) {
    let d = DVec3::new(
        theta_d.sin() * phi_d.cos(),
        theta_d.sin() * phi_d.sin(),
        theta_d.cos(),
    );
    let (s, c) = theta_h.sin_cos();
    // Rotation about y by θh maps the half-frame z axis to h = (sin θh, 0, cos θh).
    let wi = DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
    let h = DVec3::new(s, 0.0, c);
    let wo = 2.0 * wi.dot(h) * h - wi;
    (wi, wo)
}

/// Points of a (θh, θd) slice at fixed φd: `nh` columns of θh in [0, 90°] and `nd` rows of θd in
/// [0, 90°], endpoints included, row-major (row = θd). θh uses MERL's square-root spacing when
/// `sqrt_h` (θh = 90° (k/(n-1))²), which resolves the specular peak.
pub fn rusinkiewicz_points(nh: usize, nd: usize, phi_d_deg: f64, sqrt_h: bool) -> Result<Vec<f32>> {
    if nh < 2 || nd < 2 {
        return Err(Error::invalid(
            "a Rusinkiewicz slice needs at least 2 samples per axis",
        ));
    }
    let mut out = Vec::with_capacity(nh * nd * 6);
    for j in 0..nd {
        let td = std::f64::consts::FRAC_PI_2 * j as f64 / (nd - 1) as f64;
        for i in 0..nh {
            let u = i as f64 / (nh - 1) as f64;
            let th = std::f64::consts::FRAC_PI_2 * if sqrt_h { u * u } else { u };
            let (wi, wo) = rusinkiewicz(th, td, phi_d_deg.to_radians());
            out.extend(record(wi, wo).map(|x| x as f32));
        }
    }
    Ok(out)
}

/// A lit sphere seen by an orthographic camera on +z: for each pixel on the disc, the record of
/// (light, view) in the surface's local frame, and n·l; pixels off the disc or unlit get None.
pub fn sphere_points(
    size: usize,
    light_theta_deg: f64,
    light_phi_deg: f64,
) -> Vec<Option<([f64; 6], f64)>> {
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
}
