//! Per-term probes: each GLSL term evaluated alone over its natural inputs and compared with its
//! Rust twin (the registration table vello keeps between GPU entry points and CPU functions).

use serde::Serialize;

use crate::kernels::{PROBE, ProbePush};
use crate::shader::Preamble;

use crate::analysis::parity::ulp_distance;
use crate::cpu::{Rgb, common, diffuse, fresnel, ndf, phong, sample, visibility, ward};
use crate::engine::{Evaluator, groups_for};
use crate::error::Result;
use crate::vk::BufferUse;

/// One probed term: its id in `probe.comp`, family and the inputs it is probed over.
#[derive(Clone, Copy, Debug)]
pub struct ProbeTerm {
    /// Switch case in probe.comp.
    pub id: u32,
    /// Name of the GLSL function (and of its Rust twin).
    pub name: &'static str,
    /// Family file (`shaders/brdf/<family>.glsl`).
    pub family: &'static str,
    /// Documented tolerance on the floored relative error.
    pub tolerance: f64,
}

/// Every probed term.
pub const TERMS: &[ProbeTerm] = &[
    ProbeTerm {
        id: 0,
        name: "d_gaussian",
        family: "ndf",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 1,
        name: "d_beckmann",
        family: "ndf",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 2,
        name: "d_berry",
        family: "ndf",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 3,
        name: "d_ggx",
        family: "ndf",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 4,
        name: "d_gtr",
        family: "ndf",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 5,
        name: "v_cook_torrance",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 6,
        name: "v_smith_separable(ggx)",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 7,
        name: "v_smith_separable(beckmann)",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 8,
        name: "v_schlick",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 9,
        name: "v_smith_correlated(ggx)",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 10,
        name: "v_smith_correlated(beckmann)",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 11,
        name: "v_smith_ggx_correlated_fast",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 12,
        name: "f_schlick",
        family: "fresnel",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 13,
        name: "f_dielectric",
        family: "fresnel",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 14,
        name: "f_conductor",
        family: "fresnel",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 15,
        name: "fd_lambert",
        family: "diffuse",
        tolerance: 1e-6,
    },
    ProbeTerm {
        id: 16,
        name: "fd_burley",
        family: "diffuse",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 17,
        name: "fd_frostbite",
        family: "diffuse",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 18,
        name: "fd_oren_nayar",
        family: "diffuse",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 19,
        name: "fd_oren_nayar_l2",
        family: "diffuse",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 20,
        name: "fd_oren_nayar_fast",
        family: "diffuse",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 21,
        name: "fs_phong",
        family: "phong",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 22,
        name: "fs_phong_normalized",
        family: "phong",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 23,
        name: "fs_blinn_phong",
        family: "phong",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 24,
        name: "fs_blinn_phong_normalized",
        family: "phong",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 25,
        name: "pdf_cosine",
        family: "sample",
        tolerance: 1e-6,
    },
    ProbeTerm {
        id: 26,
        name: "pdf_ggx_ndf",
        family: "sample",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 27,
        name: "pdf_beckmann_ndf",
        family: "sample",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 28,
        name: "pdf_ggx_vndf",
        family: "sample",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 29,
        name: "pdf_beckmann_vndf",
        family: "sample",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 30,
        name: "pdf_ggx_bounded",
        family: "sample",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 31,
        name: "d_ggx_aniso",
        family: "ndf",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 32,
        name: "alpha_projected",
        family: "visibility",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 33,
        name: "d_beckmann_aniso",
        family: "ndf",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 34,
        name: "fs_ward",
        family: "ward",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 35,
        name: "fs_ward_bounded",
        family: "ward",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 36,
        name: "fs_ashikhmin_shirley",
        family: "phong",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 37,
        name: "fd_ashikhmin_shirley",
        family: "diffuse",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 38,
        name: "pdf_phong",
        family: "sample",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 39,
        name: "pdf_blinn_phong",
        family: "sample",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 40,
        name: "pdf_berry_ndf",
        family: "sample",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 41,
        name: "pdf_gtr_ndf",
        family: "sample",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 42,
        name: "pdf_beckmann_ndf_aniso",
        family: "sample",
        tolerance: 3e-5,
    },
    ProbeTerm {
        id: 43,
        name: "pdf_gaussian_ndf",
        family: "sample",
        tolerance: 1e-5,
    },
    ProbeTerm {
        id: 44,
        name: "floor_index",
        family: "cell",
        tolerance: 0.0,
    },
];

const ALPHAS: &[f64] = &[1e-4, 1e-3, 0.01, 0.05, 0.1, 0.25, 0.5, 0.75, 1.0];

fn angles(n: usize) -> Vec<(f64, f64)> {
    // cos, sin of θ in (0°, 90°], including 90° exactly, denser near both ends.
    (0..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            let deg = 90.0 * (0.5 - 0.5 * (std::f64::consts::PI * t).cos());
            crate::grid::cos_sin_deg(deg.clamp(1e-3, 90.0 - 1e-4))
        })
        .collect()
}

/// Inputs for a term: groups of 8-float argument records (each group shares a relative floor).
pub fn inputs(t: &ProbeTerm) -> Vec<Vec<[f64; 8]>> {
    let th = angles(48);
    let mut groups = Vec::new();
    // The anisotropic terms take their own inputs (tangent-frame half vectors, azimuths).
    // (Ward's and Ashikhmin-Shirley's lobes and the anisotropic density too; the Phong-family
    // densities take the Phong lobes' inputs.)
    let family = match t.id {
        31..=36 | 42 => "aniso",
        38 | 39 => "phong",
        _ => t.family,
    };
    match family {
        "cell" => {
            // Integers, their f32 neighbours and midpoints from below 0 to past the last cell.
            for &n in &[1u32, 2, 71, 90, 180, 4096] {
                let mut grp = Vec::new();
                for k in -2..=(n as i32 + 2) {
                    let x = k as f32;
                    for y in [x, x.next_up(), x.next_down(), x + 0.5] {
                        grp.push([f64::from(y), f64::from(n), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
                    }
                }
                groups.push(grp);
            }
        }
        "ndf" => {
            let gammas: &[f64] = if t.id == 4 {
                &[0.5, 1.0, 1.5, 2.0, 3.0, 10.0]
            } else {
                &[2.0]
            };
            for &g in gammas {
                for &a in ALPHAS {
                    // θh from 0 outwards on a scale of α (the peak) and then to 90°.
                    let mut grp = Vec::new();
                    for k in 0..=200 {
                        let deg = if k <= 100 {
                            (a.atan().to_degrees() * 4.0).min(90.0) * f64::from(k) / 100.0
                        } else {
                            90.0 * f64::from(k - 100) / 100.0
                        };
                        let (c, s) = crate::grid::cos_sin_deg(deg);
                        let (c, s2) = (c as f32 as f64, (s * s) as f32 as f64);
                        let w = if t.id == 0 { ndf::gaussian_norm(a) } else { g };
                        grp.push([c, s2, a, w, 0.0, 0.0, 0.0, 0.0]);
                    }
                    groups.push(grp);
                }
            }
        }
        "visibility" => {
            for &a in ALPHAS {
                let mut grp = Vec::new();
                for &(cl, _) in &th {
                    for &(cv, _) in th.iter().step_by(4) {
                        // A half vector in the plane of l and v, mirror configuration.
                        let nh = ((cl + cv)
                            / (2.0
                                + 2.0
                                    * (cl * cv - (1.0 - cl * cl).sqrt() * (1.0 - cv * cv).sqrt())
                                        .max(-1.0 + 1e-9))
                            .sqrt())
                        .min(1.0);
                        let vh = (0.5
                            * (1.0 + cl * cv - (1.0 - cl * cl).sqrt() * (1.0 - cv * cv).sqrt()))
                        .max(1e-6)
                        .sqrt();
                        let third = match t.id {
                            5 => nh,
                            8 => a / 2.0,
                            _ => a,
                        };
                        grp.push([cl, cv, third, vh, 0.0, 0.0, 0.0, 0.0]);
                    }
                }
                groups.push(grp);
            }
        }
        "fresnel" => {
            let mut grp = Vec::new();
            let us: Vec<f64> = (0..=200).map(|k| f64::from(k) / 200.0).collect();
            match t.id {
                12 => {
                    for &u in &us {
                        for f90 in [0.0, 0.5, 1.0] {
                            grp.push([u, f90, 0.0, 0.0, 0.04, 0.5, 0.95, 0.0]);
                        }
                    }
                }
                13 => {
                    for &u in &us {
                        for eta in [1.0001, 1.33, 1.5, 2.4, 0.67] {
                            grp.push([u, eta, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
                        }
                    }
                }
                _ => {
                    for &u in &us {
                        grp.push([u, 0.183, 0.421, 1.373, 3.424, 2.346, 1.770, 0.0]);
                        grp.push([u, 2.7, 2.9, 2.5, 3.8, 3.6, 3.4, 0.0]);
                        grp.push([u, 1.5, 1.5, 1.5, 0.0, 0.0, 0.0, 0.0]);
                    }
                }
            }
            groups.push(grp);
        }
        "diffuse" => {
            for &r in &[0.0, 0.1, 0.3, 0.5, 1.0] {
                let mut grp = Vec::new();
                for &(cl, sl) in th.iter().step_by(2) {
                    for &(cv, sv) in th.iter().step_by(3) {
                        for phi in [0.0f64, 45.0, 90.0, 135.0, 180.0] {
                            let (cp, _) = crate::grid::cos_sin_deg(phi);
                            let lh = (0.5 * (1.0 + sl * sv * cp + cl * cv)).sqrt();
                            let rec = match t.id {
                                18 | 19 => [cl, sl, cv, sv, cp, r, 0.0, 0.0],
                                20 => [sl * sv * cp, cl, cv, r, 0.0, 0.0, 0.0, 0.0],
                                _ => [cl, cv, lh, r, 0.0, 0.0, 0.0, 0.0],
                            };
                            grp.push(rec);
                        }
                    }
                }
                groups.push(grp);
            }
        }
        "aniso" => {
            // Half vectors (or, for the projected roughness, azimuths) from the peak outwards in
            // four azimuths, for axis pairs from strongly anisotropic to isotropic.
            let r = |x: f64| f64::from(x as f32);
            for &(ax, ay) in &[
                (1e-3f64, 0.1f64),
                (0.05, 0.5),
                (0.3, 0.3),
                (1.0, 0.01),
                (0.2, 0.05),
            ] {
                let mut grp = Vec::new();
                for k in 0..=80 {
                    let th = (ax.max(ay) * 4.0).min(1.5) * f64::from(k) / 80.0;
                    for &ph in &[0.0f64, 0.7, std::f64::consts::FRAC_PI_2, 2.5] {
                        let (c, s) = (ph.cos(), ph.sin());
                        let h = [r(th.sin() * c), r(th.sin() * s), r(th.cos())];
                        let (hx2, hy2) = (h[0] * h[0], h[1] * h[1]);
                        let n = |a: f64| phong::blinn_exponent_from_alpha(a);
                        grp.push(match t.id {
                            32 => [r(c), r(s), ax, ay, 0.0, 0.0, 0.0, 0.0],
                            // n·l, n·v, n·h, t2, α_x, α_y, l·h.
                            34 | 35 => {
                                let t2 = hx2 / (ax * ax) + hy2 / (ay * ay);
                                [0.6, 0.8, h[2], t2, ax, ay, 0.9, 0.0]
                            }
                            // n·l, n·v, n·h, l·h, |n×h|², e_num, n_u, n_v.
                            36 => {
                                let (nu, nv) = (r(n(ax)), r(n(ay)));
                                [0.6, 0.8, h[2], 0.9, hx2 + hy2, nu * hx2 + nv * hy2, nu, nv]
                            }
                            _ => [h[0], h[1], h[2], ax, ay, 0.0, 0.0, 0.0],
                        });
                    }
                }
                groups.push(grp);
            }
        }
        "sample" => {
            // The densities at a view direction v and a half vector h from the peak outwards, with
            // the reflected direction's cosine: [n·l, n·h, |n×h|², v·h, α, n·v].
            for &a in &[1e-3f64, 0.05, 0.125, 0.5, 1.0] {
                for &tv in &[0.1f64, 15.0, 30.0, 60.0, 80.0, 89.0] {
                    let mut grp = Vec::new();
                    let (cv, sv) = crate::grid::cos_sin_deg(tv);
                    for k in 0..=60 {
                        let th = (a.max(1e-3) * 4.0).min(1.5) * f64::from(k) / 60.0;
                        for &ph in &[0.0f64, 2.0, 3.1] {
                            let (ch, sh) = (th.cos(), th.sin());
                            let h = [sh * ph.cos(), sh * ph.sin(), ch];
                            let vh = sv * h[0] + cv * h[2];
                            let nl = 2.0 * vh * h[2] - cv;
                            let k = if t.id == 41 {
                                [0.5, 1.5, 3.0][grp.len() % 3] // γ of GTR
                            } else {
                                sample::bounded_vndf_k(cv, sv, a)
                            };
                            grp.push([nl, ch, sh * sh, vh, a, cv, sv, k]);
                        }
                    }
                    groups.push(grp);
                }
            }
        }
        _ => {
            for &n in &[0.0, 1.0, 8.0, 32.0, 256.0, 1e4, 1e6] {
                let mut grp = Vec::new();
                for k in 0..=400 {
                    // d = 1 - cos on a log scale from 1e-9 to 2.
                    let d = if k == 0 {
                        0.0
                    } else {
                        1e-9 * (2e9f64).powf(f64::from(k) / 400.0)
                    };
                    // x and d both exact to f32 (as the geometry provides them): pick d, then
                    // take x = 1 - d in f32 where that is exact, else pick x and derive d.
                    let d32 = d as f32;
                    let x32 = 1.0f32 - d32;
                    let (x, dd) = if f64::from(x32) == 1.0 - f64::from(d32) {
                        (f64::from(x32), f64::from(d32))
                    } else {
                        let x = f64::from((1.0 - d) as f32);
                        (x, f64::from((1.0 - x) as f32))
                    };
                    grp.push([x, dd, n, (k % 3) as f64, 0.0, 0.0, 0.0, 0.0]);
                }
                groups.push(grp);
            }
        }
    }
    // Round every input to f32 once: both sides evaluate at the same values.
    for g in &mut groups {
        for rec in g.iter_mut() {
            for x in rec.iter_mut() {
                *x = f64::from(*x as f32);
            }
        }
    }
    groups
}

/// The CPU twin of a probed term at one record (f64).
pub fn cpu_term(id: u32, a: &[f64; 8]) -> [f64; 3] {
    let s = |x: f64| [x, 0.0, 0.0];
    match id {
        0 => s(ndf::d_gaussian(a[0], a[1], a[2], a[3])),
        1 => s(ndf::d_beckmann(a[0], a[1], a[2])),
        2 => s(ndf::d_berry(a[0], a[1], a[2])),
        3 => s(ndf::d_ggx(a[0], a[1], a[2])),
        25 => s(sample::pdf_cosine(a[0])),
        26 => s(sample::pdf_ggx_ndf(a[0], a[1], a[2], a[3], a[4])),
        27 => s(sample::pdf_beckmann_ndf(a[0], a[1], a[2], a[3], a[4])),
        28 => s(sample::pdf_ggx_vndf(a[5], a[1], a[2], a[4])),
        29 => s(sample::pdf_beckmann_vndf(a[5], a[1], a[2], a[4])),
        30 => s(sample::pdf_ggx_bounded(a[5], a[6], a[1], a[2], a[4], a[7])),
        31 => s(ndf::d_ggx_aniso(a[0], a[1], a[2], a[3], a[4])),
        32 => s(visibility::alpha_projected(a[0], a[1], a[2], a[3])),
        33 => s(ndf::d_beckmann_aniso(a[0], a[1], a[2], a[3], a[4])),
        34 => s(ward::fs_ward(a[0], a[1], a[2], a[3], a[4], a[5])),
        35 => s(ward::fs_ward_bounded(a[2], a[6], a[3], a[4], a[5])),
        36 => s(phong::fs_ashikhmin_shirley(
            a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7],
        )),
        37 => s(diffuse::fd_ashikhmin_shirley(a[0], a[1])),
        38 => s(sample::pdf_phong(1.0, a[0], a[1], a[2])),
        39 => s(sample::pdf_blinn_phong(1.0, a[0], a[1], 0.7, a[2])),
        40 => s(sample::pdf_berry_ndf(a[0], a[1], a[2], a[3], a[4])),
        41 => s(sample::pdf_gtr_ndf(a[0], a[1], a[2], a[3], a[4], a[7])),
        43 => s(sample::pdf_gaussian_ndf(a[0], a[1], a[2], a[3], a[4])),
        44 => s(f64::from(crate::cpu::cell::floor_index(
            a[0] as f32,
            a[1] as u32,
        ))),
        42 => s(sample::pdf_beckmann_ndf_aniso(
            1.0,
            [a[0], a[1], a[2]],
            0.8,
            [a[3], a[4]],
        )),
        4 => s(ndf::d_gtr(a[0], a[1], a[2], a[3])),
        5 => s(visibility::v_cook_torrance(a[0], a[1], a[2], a[3])),
        6 => s(visibility::v_smith_separable(
            a[0],
            a[1],
            visibility::mu_lambda_ggx(a[0], a[2]),
            visibility::mu_lambda_ggx(a[1], a[2]),
        )),
        7 => s(visibility::v_smith_separable(
            a[0],
            a[1],
            visibility::mu_lambda_beckmann(a[0], a[2]),
            visibility::mu_lambda_beckmann(a[1], a[2]),
        )),
        8 => s(visibility::v_schlick(a[0], a[1], a[2])),
        9 => s(visibility::v_smith_correlated(
            a[0],
            a[1],
            visibility::mu_lambda_ggx(a[0], a[2]),
            visibility::mu_lambda_ggx(a[1], a[2]),
        )),
        10 => s(visibility::v_smith_correlated(
            a[0],
            a[1],
            visibility::mu_lambda_beckmann(a[0], a[2]),
            visibility::mu_lambda_beckmann(a[1], a[2]),
        )),
        11 => s(visibility::v_smith_ggx_correlated_fast(a[0], a[1], a[2])),
        12 => fresnel::f_schlick(Rgb([a[4], a[5], a[6]]), a[1], a[0]).0,
        13 => s(fresnel::f_dielectric(a[0], a[1])),
        14 => fresnel::f_conductor(a[0], Rgb([a[1], a[2], a[3]]), Rgb([a[4], a[5], a[6]])).0,
        15 => s(diffuse::fd_lambert()),
        16 => s(diffuse::fd_burley(a[0], a[1], a[2], a[3])),
        17 => s(diffuse::fd_frostbite(a[0], a[1], a[2], a[3])),
        18 => s(diffuse::fd_oren_nayar(a[0], a[1], a[2], a[3], a[4], a[5])),
        19 => s(diffuse::fd_oren_nayar_l2(
            a[0], a[1], a[2], a[3], a[4], a[5],
        )),
        20 => s(diffuse::fd_oren_nayar_fast(a[0], a[1], a[2], a[3])),
        21 => s(phong::fs_phong(a[0], a[1], a[2])),
        22 => s(phong::fs_phong_normalized(a[0], a[1], a[2])),
        23 => s(phong::fs_blinn_phong(a[0], a[1], a[2])),
        24 => s(phong::fs_blinn_phong_normalized(a[0], a[1], a[2], a[3])),
        _ => s(common::sq(-1.0)),
    }
}

/// A term's probe result.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeReport {
    /// GLSL function (and Rust twin) name.
    pub term: &'static str,
    /// Family.
    pub family: &'static str,
    /// Inputs probed.
    pub samples: usize,
    /// Max floored relative error (floor 1e-6 of each group's max).
    pub max_rel_err: f64,
    /// 99th percentile ULP distance.
    pub ulp_p99: u64,
    /// Documented tolerance.
    pub tolerance: f64,
    /// Non-finite or negative values on the GPU.
    pub bad_values: usize,
    /// Within tolerance and clean.
    pub pass: bool,
}

/// One dispatch of a kernel with the probe interface (`ProbePush`; arguments in, results out):
/// `count` records of `args`, `out_len` results of type T, function `id`.
pub(crate) fn probe_dispatch<T: bytemuck::Pod>(
    ev: &Evaluator,
    spec: &crate::kernels::KernelSpec,
    id: u32,
    args: &[u8],
    count: usize,
    out_len: usize,
) -> Result<Vec<T>> {
    let out_bytes = out_len * std::mem::size_of::<T>();
    let pipe = ev.kernel(spec, &Preamble::new(), spec.entry)?;
    let g = ev.gpu();
    let abuf = g.upload(args, "probe arguments")?;
    let rbuf = g.buffer(out_bytes as u64, BufferUse::Readback, "probe results")?;
    let (groups, row) = groups_for(count, g.info().max_workgroup_count_x);
    let push = ProbePush {
        count: count as u32,
        row_invocations: row,
        term: id,
    };
    g.dispatch(&pipe, &[&abuf, &rbuf], bytemuck::bytes_of(&push), groups)?;
    Ok(bytemuck::cast_slice(&rbuf.read()?[..out_bytes]).to_vec())
}

/// Evaluates one probed term on the device at f32-rounded argument records.
pub(crate) fn eval_term(ev: &Evaluator, id: u32, records: &[[f64; 8]]) -> Result<Vec<[f32; 3]>> {
    let args: Vec<f32> = records.iter().flat_map(|r| r.map(|x| x as f32)).collect();
    let out: Vec<f32> = probe_dispatch(
        ev,
        &PROBE,
        id,
        bytemuck::cast_slice(&args),
        records.len(),
        records.len() * 4,
    )?;
    Ok((0..records.len())
        .map(|i| [out[i * 4], out[i * 4 + 1], out[i * 4 + 2]])
        .collect())
}

/// Runs every term's probe on the device.
pub fn run(ev: &Evaluator) -> Result<Vec<ProbeReport>> {
    let mut reports = Vec::new();
    for t in TERMS {
        let groups = inputs(t);
        let flat: Vec<[f64; 8]> = groups.iter().flatten().copied().collect();
        let out = eval_term(ev, t.id, &flat)?;
        let mut max_rel: f64 = 0.0;
        let mut ulps = Vec::new();
        let mut bad = 0;
        let mut i = 0;
        for grp in &groups {
            let refs: Vec<[f64; 3]> = grp.iter().map(|a| cpu_term(t.id, a)).collect();
            let peak = refs.iter().flatten().fold(0.0f64, |m, &x| m.max(x.abs()));
            let floor = (1e-6 * peak).max(f64::MIN_POSITIVE);
            for r in &refs {
                for c in 0..3 {
                    let gv = out[i][c];
                    if !gv.is_finite() || gv < 0.0 {
                        bad += 1;
                        continue;
                    }
                    let e = (f64::from(gv) - r[c]).abs() / r[c].abs().max(floor);
                    max_rel = max_rel.max(e);
                    ulps.push(ulp_distance(gv, r[c] as f32));
                }
                i += 1;
            }
        }
        ulps.sort_unstable();
        let p99 = super::stats::quantile(&ulps, 0.99);
        reports.push(ProbeReport {
            term: t.name,
            family: t.family,
            samples: flat.len(),
            max_rel_err: max_rel,
            ulp_p99: p99,
            tolerance: t.tolerance,
            bad_values: bad,
            pass: bad == 0 && max_rel <= t.tolerance,
        });
    }
    Ok(reports)
}
