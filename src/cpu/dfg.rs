//! Twin of `shaders/brdf/dfg.glsl`: the split-sum DFG integrand (Karis 2013, Filament's
//! multiple-scattering form) of GGX with height-correlated Smith, and its quadrature rule.

use super::real::Real;
use super::visibility::{mu_lambda_ggx, v_smith_correlated};

/// Twin of `dfg_sin2_h`: sin²θh at NDF CDF value u = 1 − t², α² u / (t² + α² u).
pub fn dfg_sin2_h<T: Real>(alpha: T, t: T) -> T {
    let a2 = alpha * alpha;
    let u = T::one() - t * t;
    a2 * u / (t * t + a2 * u)
}

/// Twin of `dfg_cos2_h`: cos²θh = t² / (t² + α² (1 − t²)).
pub fn dfg_cos2_h<T: Real>(alpha: T, t: T) -> T {
    let a2 = alpha * alpha;
    t * t / (t * t + a2 * (T::one() - t * t))
}

/// Twin of `dfg_edge`: c*(t), ±1e30 where the azimuth does not matter.
pub fn dfg_edge<T: Real>(n_dot_v: T, alpha: T, t: T) -> T {
    let (zero, one) = (T::zero(), T::one());
    let a2 = alpha * alpha;
    let u = one - t * t;
    let den = t * t + a2 * u;
    let ch = t / den.sqrt();
    let sh = (a2 * u / den).sqrt();
    let sv = (one - n_dot_v * n_dot_v).max(zero).sqrt();
    let num = n_dot_v * (a2 * u - t * t) / den;
    let q = T::lit(2.0) * ch * sv * sh;
    if q > zero {
        num / q
    } else if num < zero {
        T::lit(-1e30)
    } else {
        T::lit(1e30)
    }
}

/// Twin of `dfg_split`: the t where c*(t) = c, by bisection (40 halvings).
pub fn dfg_split<T: Real>(n_dot_v: T, alpha: T, c: T) -> T {
    let (mut lo, mut hi) = (T::zero(), T::one());
    for _ in 0..40 {
        let mid = T::lit(0.5) * (lo + hi);
        if dfg_edge(n_dot_v, alpha, mid) > c {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    T::lit(0.5) * (lo + hi)
}

/// Twin of `dfg_phi_max`: the azimuth of h beyond which l falls below the horizon.
pub fn dfg_phi_max<T: Real>(n_dot_v: T, alpha: T, t: T) -> T {
    let c = dfg_edge(n_dot_v, alpha, t);
    if c <= -T::one() {
        T::PI()
    } else if c >= T::one() {
        T::zero()
    } else {
        c.acos()
    }
}

/// Twin of `dfg_integrand`: (Fc Gv, Gv) at (t, u2) times 2t φmax / π, u = 1 − t², φh = φmax u2.
pub fn dfg_integrand<T: Real>(n_dot_v: T, alpha: T, t: T, u2: T) -> [T; 2] {
    let zero = T::zero();
    let one = T::one();
    let pm = dfg_phi_max(n_dot_v, alpha, t);
    // NaN-safe: a comparison with NaN is never Greater.
    let positive = |x: T| x.partial_cmp(&zero) == Some(std::cmp::Ordering::Greater);
    if !positive(pm) {
        return [zero, zero];
    }
    let s2 = dfg_sin2_h(alpha, t);
    let ch = dfg_cos2_h(alpha, t).sqrt();
    let sh = s2.sqrt();
    let ph = pm * u2;
    let sv = (one - n_dot_v * n_dot_v).max(zero).sqrt();
    let v_dot_h = sv * sh * ph.cos() + n_dot_v * ch;
    let n_dot_l = T::lit(2.0) * v_dot_h * ch - n_dot_v;
    if !positive(n_dot_l) || !positive(v_dot_h) {
        return [zero, zero];
    }
    let ml = mu_lambda_ggx(n_dot_l, alpha);
    let mv = mu_lambda_ggx(n_dot_v, alpha);
    // Gv = G2 (v·h) / ((n·h)(n·v)) with G2 = 4 (n·l)(n·v) V.
    let vis = v_smith_correlated(n_dot_l, n_dot_v, ml, mv);
    let gv = T::lit(4.0) * n_dot_l * vis * v_dot_h / ch * (T::lit(2.0) * t * pm / T::PI());
    let c = one - v_dot_h;
    let c2 = c * c;
    [c2 * c2 * c * gv, gv]
}

/// Gauss–Legendre nodes and weights on [0, 1], 8 points (`dfg.comp`'s).
pub const GL8: [(f64, f64); 8] = [
    (0.019_855_071_751_231_912, 0.050_614_268_145_188_344),
    (0.101_666_761_293_186_64, 0.111_190_517_226_687_17),
    (0.237_233_795_041_835_5, 0.156_853_322_938_943_52),
    (0.408_282_678_752_175_1, 0.181_341_891_689_180_88),
    (0.591_717_321_247_824_8, 0.181_341_891_689_180_88),
    (0.762_766_204_958_164_5, 0.156_853_322_938_943_52),
    (0.898_333_238_706_813_4, 0.111_190_517_226_687_17),
    (0.980_144_928_248_768_1, 0.050_614_268_145_188_344),
];

/// The quadrature rule of `dfg.comp` in T: t split where c* = ±1 ([0, t₁] holds nothing); on
/// [t₁, t₂], where φmax goes from 0 to π like a square root at both ends, t = t₁ + (t₂ − t₁)
/// (3s² − 2s³) so the integrand is smooth in s; [t₂, 1] as it is. Each in `panels` panels of 8
/// Gauss–Legendre points, × `panels` × 8 in u2.
pub fn dfg_node<T: Real>(n_dot_v: T, alpha: T, panels: usize) -> [T; 2] {
    dfg_rule(n_dot_v, alpha, panels, |t, u2| {
        dfg_integrand(n_dot_v, alpha, t, u2)
    })
}

/// [`dfg_node`]'s rule over any integrand f(t, u2) of K components (the albedo quadrature's
/// twin, `engine::albedo::albedo_quad_cpu`, runs it with the model's own f).
pub fn dfg_rule<T: Real, const K: usize>(
    n_dot_v: T,
    alpha: T,
    panels: usize,
    f: impl Fn(T, T) -> [T; K],
) -> [T; K] {
    let one = T::one();
    let t1 = dfg_split(n_dot_v, alpha, one);
    let t2 = dfg_split(n_dot_v, alpha, -one);
    let mut sum = [T::zero(); K];
    let hp = one / T::lit(panels as f64);
    for piece in 0..2 {
        for p1 in 0..panels {
            for &(x1, w1) in &GL8 {
                let s = (T::lit(p1 as f64) + T::lit(x1)) * hp;
                let (t, dt) = dfg_map(t1, t2, piece, s);
                for p2 in 0..panels {
                    for &(x2, w2) in &GL8 {
                        let u2 = (T::lit(p2 as f64) + T::lit(x2)) * hp;
                        let v = f(t, u2);
                        let w = T::lit(w1 * w2) * hp * hp * dt;
                        for (acc, x) in sum.iter_mut().zip(v) {
                            *acc = *acc + w * x;
                        }
                    }
                }
            }
        }
    }
    sum
}

/// t and dt/ds at s ∈ [0, 1] of piece 0 ([t₁, t₂] by smoothstep) or 1 ([t₂, 1], linear).
pub fn dfg_map<T: Real>(t1: T, t2: T, piece: usize, s: T) -> (T, T) {
    if piece == 0 {
        let d = t2 - t1;
        let three = T::lit(3.0);
        (
            t1 + d * s * s * (three - T::lit(2.0) * s),
            d * T::lit(6.0) * s * (T::one() - s),
        )
    } else {
        let d = T::one() - t2;
        (t2 + d * s, d)
    }
}
