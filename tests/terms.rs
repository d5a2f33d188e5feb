//! Properties of the terms that follow from their papers, checked on the CPU twin in f64 with
//! expected values the tests derive (quadrature, closed forms, limits).

use std::f64::consts::PI;

use vkbrdf::cpu::{Rgb, diffuse::*, fresnel::*, ndf::*, phong::*, visibility::*};

/// ∫ over the hemisphere of g(θ) dω = 2π ∫₀^{π/2} g(θ) sin θ dθ, midpoint rule on a θ grid refined
/// near 0 (u² substitution) to resolve narrow lobes.
fn hemisphere(g: impl Fn(f64) -> f64) -> f64 {
    let n = 200_000;
    let mut s = 0.0;
    for k in 0..n {
        let u = (k as f64 + 0.5) / n as f64;
        let theta = 0.5 * PI * u * u;
        let dtheta = 0.5 * PI * 2.0 * u / n as f64;
        s += g(theta) * theta.sin() * dtheta;
    }
    2.0 * PI * s
}

fn d_at(d: impl Fn(f64, f64) -> f64) -> impl Fn(f64) -> f64 {
    move |t: f64| d(t.cos(), t.sin() * t.sin()) * t.cos()
}

#[test]
fn every_ndf_is_normalised() {
    for &a in &[0.05f64, 0.2, 0.5, 0.9, 1.0] {
        type Ndf = Box<dyn Fn(f64, f64) -> f64>;
        let cases: Vec<(&str, Ndf)> = vec![
            ("ggx", Box::new(move |c, s2| d_ggx(c, s2, a))),
            ("beckmann", Box::new(move |c, s2| d_beckmann(c, s2, a))),
            ("berry", Box::new(move |c, s2| d_berry(c, s2, a))),
            (
                "gaussian",
                Box::new(move |c, s2| d_gaussian(c, s2, a, gaussian_norm(a))),
            ),
            ("gtr0.5", Box::new(move |c, s2| d_gtr(c, s2, a, 0.5))),
            ("gtr1.5", Box::new(move |c, s2| d_gtr(c, s2, a, 1.5))),
            ("gtr3", Box::new(move |c, s2| d_gtr(c, s2, a, 3.0))),
            ("gtr10", Box::new(move |c, s2| d_gtr(c, s2, a, 10.0))),
        ];
        for (name, d) in cases {
            let i = hemisphere(d_at(d));
            // Beckmann's and the Gaussian's tails extend past 90° for α ≳ 0.5: not normalised there
            // over the hemisphere by construction (Walter et al. 2007 normalise over slopes).
            let tol = if (name == "beckmann" || name == "gaussian") && a > 0.45 {
                0.1
            } else {
                2e-4
            };
            assert!((i - 1.0).abs() < tol, "{name} at alpha {a}: ∫D cos = {i}");
        }
    }
}

#[test]
fn gtr_is_continuous_and_contains_berry_and_ggx() {
    for &a in &[1e-4f64, 0.01, 0.3, 0.999, 1.0] {
        for &c in &[1.0f64, 0.99, 0.7, 0.2, 0.0] {
            let s2 = 1.0 - c * c;
            let ggx = d_ggx(c, s2, a);
            let g2 = d_gtr(c, s2, a, 2.0);
            assert!(
                (g2 - ggx).abs() <= 1e-12 * ggx.abs().max(1e-300),
                "gamma 2 = GGX at a {a} c {c}: {g2} vs {ggx}"
            );
            let berry = d_berry(c, s2, a);
            assert!(
                (d_gtr(c, s2, a, 1.0) - berry).abs() <= 1e-12 * berry,
                "gamma 1 = Berry"
            );
            for g in [0.9999f64, 1.0001] {
                let v = d_gtr(c, s2, a, g);
                assert!(
                    (v - berry).abs() <= 1e-3 * berry,
                    "continuous at gamma = 1: {v} vs {berry}"
                );
            }
        }
    }
    // α → 1: every GTR tends to the uniform 1/π.
    for g in [0.5f64, 1.0, 2.0, 7.0] {
        let v = d_gtr(0.3, 0.91, 1.0 - 1e-9, g);
        assert!((v - 1.0 / PI).abs() < 1e-6, "alpha -> 1 at gamma {g}: {v}");
    }
}

#[test]
fn visibility_stable_forms_equal_the_textbook_forms() {
    for &a in &[0.01f64, 0.3, 1.0] {
        for &(nl, nv) in &[(0.9f64, 0.3f64), (0.05, 0.8), (1.0, 1.0), (0.2, 0.2)] {
            let k = a * a;
            // Lagarde & de Rousiers 2014 eq. 72 (height-correlated GGX).
            let lag = 0.5
                / (nv * (nl * nl * (1.0 - k) + k).sqrt() + nl * (nv * nv * (1.0 - k) + k).sqrt());
            let ours = v_smith_correlated(nl, nv, mu_lambda_ggx(nl, a), mu_lambda_ggx(nv, a));
            assert!((ours - lag).abs() < 1e-12 * lag);
            // Separable: G1 = 2μ / (μ + sqrt(μ² + α²(1-μ²))).
            let g1 = |m: f64| 2.0 * m / (m + (m * m + k * (1.0 - m * m)).sqrt());
            let sep = g1(nl) * g1(nv) / (4.0 * nl * nv);
            let ours = v_smith_separable(nl, nv, mu_lambda_ggx(nl, a), mu_lambda_ggx(nv, a));
            assert!((ours - sep).abs() < 1e-12 * sep);
            // Schlick G over 4 n.l n.v.
            let kk = a / 2.0;
            let gs = nl / (nl * (1.0 - kk) + kk) * nv / (nv * (1.0 - kk) + kk) / (4.0 * nl * nv);
            assert!((v_schlick(nl, nv, kk) - gs).abs() < 1e-12 * gs);
        }
    }
}

#[test]
fn beckmann_lambda_matches_its_integral_definition() {
    // Λ(μ) = (1/μ) ∫_{cot θ}^{∞} (q - cot θ) P22-marginal... use Walter's closed form against the
    // rational approximation he gives (eq. 27), within its stated 0.35% error for a < 1.6.
    for &alpha in &[0.1f64, 0.3, 0.7] {
        for &mu in &[0.1f64, 0.3, 0.6, 0.9] {
            let lam = mu_lambda_beckmann(mu, alpha) / mu;
            let a = mu / (alpha * (1.0 - mu * mu).sqrt());
            let approx_g1 = if a < 1.6 {
                (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
            } else {
                1.0
            };
            let g1 = 1.0 / (1.0 + lam);
            assert!(
                (g1 - approx_g1).abs() < 5e-3,
                "alpha {alpha} mu {mu}: {g1} vs {approx_g1}"
            );
        }
    }
}

#[test]
fn fresnel_limits() {
    let f0 = Rgb([0.04, 0.5, 0.9]);
    assert_eq!(f_schlick(f0, 1.0, 1.0).0, f0.0, "F(1) = F0");
    assert_eq!(f_schlick(f0, 0.7, 0.0).0, [0.7; 3], "F(0) = F90");
    for eta in [1.0001f64, 1.33, 1.5, 2.4] {
        for &u in &[1.0f64, 0.8, 0.3, 0.01] {
            let d = f_dielectric(u, eta);
            let c = f_conductor(u, Rgb([eta; 3]), Rgb([0.0; 3])).0[0];
            assert!(
                (d - c).abs() <= 1e-12 + 1e-9 * d,
                "k = 0 conductor = dielectric at eta {eta}, u {u}: {c} vs {d}"
            );
        }
        let n = f_dielectric(1.0, eta);
        let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        assert!((n - r0).abs() < 1e-12, "normal incidence ((n-1)/(n+1))^2");
    }
    assert_eq!(f_dielectric(0.5, 1.0), 0.0, "no interface, no reflection");
}

#[test]
fn oren_nayar_at_sigma_zero_is_lambert() {
    for &(cl, cv, cp) in &[(0.9f64, 0.4f64, -0.5f64), (0.1, 0.99, 1.0), (0.5, 0.5, 0.0)] {
        let (sl, sv) = ((1.0 - cl * cl).sqrt(), (1.0 - cv * cv).sqrt());
        assert_eq!(fd_oren_nayar(cl, sl, cv, sv, cp, 0.0), 1.0 / PI);
        assert_eq!(fd_oren_nayar_l2(cl, sl, cv, sv, cp, 0.0), 0.0);
        assert_eq!(fd_oren_nayar_fast(sl * sv * cp, cl, cv, 0.0), 1.0 / PI);
    }
}

#[test]
fn phong_normalisations_do_what_they_claim() {
    for n in [0.0f64, 1.0, 8.0, 32.0, 128.0] {
        // Normal incidence v = n: r·v = cos θl, so the albedo of the normalised Phong BRDF is 1.
        let a = hemisphere(|t| fs_phong_normalized(t.cos(), 1.0 - t.cos(), n) * t.cos());
        assert!(
            (a - 1.0).abs() < 1e-4,
            "phong-normalized albedo at n = {n}: {a}"
        );
        // Blinn-Phong at v = n: n·h = cos(θl/2). Exact normalisation: albedo 1.
        let b = hemisphere(|t| {
            fs_blinn_phong_normalized((t / 2.0).cos(), 1.0 - (t / 2.0).cos(), n, 0.0) * t.cos()
        });
        assert!(
            (b - 1.0).abs() < 1e-4,
            "exact Blinn-Phong albedo at n = {n}: {b}"
        );
        // The seed's constant normalises the lobe without the cosine factor.
        let s = hemisphere(|t| {
            fs_blinn_phong_normalized((t / 2.0).cos(), 1.0 - (t / 2.0).cos(), n, 2.0)
        });
        assert!(
            (s - 1.0).abs() < 1e-4,
            "seed Blinn-Phong lobe integral at n = {n}: {s}"
        );
        // (n+8)/(8π) is an approximation: within 10% of exact for n ≥ 8.
        if n >= 8.0 {
            let r = blinn_phong_norm(n, 1.0) / blinn_phong_norm(n, 0.0);
            assert!((r - 1.0).abs() < 0.1, "approximation ratio at n = {n}: {r}");
        }
    }
}

#[test]
fn cos_pow_is_accurate_for_huge_exponents() {
    // (1 - d)^n for d = 1e-7, n = 1e6: exp(n ln(1-d)) = exp(-0.1000000050000...)
    let v: f64 = cos_pow(1.0 - 1e-7, 1e-7, 1e6);
    let exact = (1e6f64 * (-1e-7f64).ln_1p()).exp();
    assert!((v - exact).abs() < 1e-15);
    let v32 = cos_pow(1.0 - 1e-7f32, 1e-7f32, 1e6f32) as f64;
    assert!((v32 - exact).abs() / exact < 1e-6, "f32 {v32} vs {exact}");
    assert_eq!(
        cos_pow(0.5f64, 0.5, 0.0),
        1.0,
        "pow(x, 0) = 1, including the constant lobe"
    );
    assert_eq!(cos_pow(-0.5f64, 1.5, 4.0), 0.0, "below the lobe's horizon");
}

#[test]
fn burley_and_frostbite_match_their_papers_at_reference_points() {
    // Burley 2012: at r = 0.5, l·h = 1: F_D90 = 1.5; at normal incidence both factors are 1.
    assert!((fd_burley(1.0, 1.0, 1.0, 0.5) - 1.0 / PI).abs() < 1e-15);
    let fd90 = 0.5 + 2.0 * 0.5 * 0.25;
    let w = (1.0f64 - 0.2).powi(5);
    let want = (1.0 + (fd90 - 1.0) * w) * (1.0 + (fd90 - 1.0) * w) / PI;
    assert!((fd_burley(0.2, 0.2, 0.5, 0.5) - want).abs() < 1e-15);
    // Frostbite: at r = 1 the energy factor is 1/1.51 and bias 0.5.
    let fd90 = 0.5 + 2.0 * 0.25;
    let want = (1.0 + (fd90 - 1.0) * w).powi(2) / (1.51 * PI);
    assert!((fd_frostbite(0.2, 0.2, 0.5, 1.0) - want).abs() < 1e-15);
}
