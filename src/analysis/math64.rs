//! The accuracy of `shaders/math64.glsl`, the double-precision functions GLSL lacks, measured on
//! the device against Rust's `f64` functions (the platform libm, itself within 1 ulp): random
//! arguments over the whole domain (uniform bit patterns, so every exponent is hit, plus uniform
//! draws over each function's interesting range) and the edges (±0, subnormals, ±1, huge, NaN,
//! ±Inf, the overflow and underflow thresholds).

use serde::Serialize;

use crate::analysis::stats::SplitMix64;
use crate::engine::Evaluator;
use crate::error::Result;
use crate::kernels::MATH64;

/// One function of the library: its switch case in `math64.comp` and its Rust reference.
#[derive(Clone, Copy)]
pub struct Function {
    /// Case in `math64.comp`.
    pub id: u32,
    /// GLSL name (the f64 build calls `vkb_NAME`).
    pub name: &'static str,
    /// Rust's value at (x, y).
    pub reference: fn(f64, f64) -> f64,
    /// The range uniform draws cover.
    pub range: (f64, f64),
    /// Whether y is an argument.
    pub binary: bool,
}

/// Every function measured.
pub const FUNCTIONS: &[Function] = &[
    f1(0, "exp", |x, _| x.exp(), (-746.0, 710.0)),
    f1(1, "log", |x, _| x.ln(), (0.0, 4.0)),
    f1(2, "exp2", |x, _| x.exp2(), (-1076.0, 1025.0)),
    f1(3, "log2", |x, _| x.log2(), (0.0, 4.0)),
    Function {
        id: 4,
        name: "pow",
        reference: f64::powf,
        range: (0.0, 4.0),
        binary: true,
    },
    f1(5, "sin", |x, _| x.sin(), (-10.0, 10.0)),
    f1(6, "cos", |x, _| x.cos(), (-10.0, 10.0)),
    f1(7, "tan", |x, _| x.tan(), (-10.0, 10.0)),
    f1(8, "asin", |x, _| x.asin(), (-1.0, 1.0)),
    f1(9, "acos", |x, _| x.acos(), (-1.0, 1.0)),
    f1(10, "atan", |x, _| x.atan(), (-4.0, 4.0)),
    Function {
        id: 11,
        name: "atan(y, x)",
        reference: |x, y| y.atan2(x),
        range: (-4.0, 4.0),
        binary: true,
    },
    f1(12, "sinh", |x, _| x.sinh(), (-3.0, 3.0)),
    f1(13, "cosh", |x, _| x.cosh(), (-3.0, 3.0)),
    f1(14, "tanh", |x, _| x.tanh(), (-3.0, 3.0)),
    f1(15, "sqrt", |x, _| x.sqrt(), (0.0, 4.0)),
    f1(16, "inversesqrt", |x, _| 1.0 / x.sqrt(), (0.0, 4.0)),
    f1(17, "log1p", |x, _| x.ln_1p(), (-1.0, 1.0)),
    f1(18, "expm1", |x, _| x.exp_m1(), (-2.0, 2.0)),
    f1(19, "erfc", |x, _| libm::erfc(x), (-3.0, 27.0)),
];

const fn f1(
    id: u32,
    name: &'static str,
    reference: fn(f64, f64) -> f64,
    range: (f64, f64),
) -> Function {
    Function {
        id,
        name,
        reference,
        range,
        binary: false,
    }
}

/// One function's measured accuracy.
#[derive(Clone, Debug, Serialize)]
pub struct UlpRow {
    /// The function.
    pub name: &'static str,
    /// Arguments measured.
    pub samples: usize,
    /// Largest distance in ulp between the device's result and Rust's, over finite results.
    pub max_ulp: u64,
    /// Mean distance in ulp.
    pub mean_ulp: f64,
    /// The arguments (x, y) of the largest distance.
    pub worst_at: (f64, f64),
    /// The device's and Rust's values there.
    pub worst: (f64, f64),
    /// Arguments where one side is NaN or infinite and the other is not (or differs).
    pub special_mismatches: usize,
    /// The first such argument and the two values.
    pub first_special: Option<((f64, f64), (f64, f64))>,
}

/// Total order on doubles, ±0 together: the distance of two values in ulp.
pub fn ulp_distance64(a: f64, b: f64) -> u64 {
    let o = |x: f64| {
        let b = x.to_bits();
        if b >> 63 == 1 {
            -((b & !(1u64 << 63)) as i128)
        } else {
            b as i128
        }
    };
    (o(a) - o(b)).unsigned_abs().min(u64::MAX as u128) as u64
}

/// The edge arguments every function is measured at.
pub fn edges() -> Vec<f64> {
    let mut v = vec![
        0.0,
        f64::from_bits(1),
        f64::from_bits(0x000f_ffff_ffff_ffff),
        f64::MIN_POSITIVE,
        1e-300,
        1e-20,
        1.4901161193847656e-8,
        0.5,
        1.0 - f64::EPSILON / 2.0,
        1.0,
        1.0 + f64::EPSILON,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::PI,
        2.0,
        10.0,
        22.0,
        709.782712893384,
        709.79,
        745.1332191019411,
        1024.0,
        1075.0,
        524288.0,
        1e22,
        1e300,
        f64::MAX,
        f64::INFINITY,
        f64::NAN,
    ];
    let neg: Vec<f64> = v.iter().map(|x| -x).collect();
    v.extend(neg);
    // Multiples of pi/2 near and far (the trigonometric reduction's hardest arguments).
    for k in [1.0, 2.0, 3.0, 1e5, 6381956970095103.0 * 2f64.powi(797)] {
        v.push(k * std::f64::consts::FRAC_PI_2);
    }
    v
}

/// The arguments (x, y) measured for `f`: `n` random ones plus the edges (for a binary function,
/// every pair of edges too).
pub fn arguments(f: &Function, n: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = SplitMix64(seed ^ (u64::from(f.id) << 32));
    let e = edges();
    let mut args: Vec<(f64, f64)> = if f.binary {
        e.iter()
            .flat_map(|&x| e.iter().map(move |&y| (x, y)))
            .collect()
    } else {
        e.iter().map(|&x| (x, 1.0)).collect()
    };
    let (lo, hi) = f.range;
    for k in 0..n {
        let draw = |rng: &mut SplitMix64, k: usize| match k % 4 {
            0 | 1 => lo + (hi - lo) * rng.unit(),
            2 => rng.any(),
            // Magnitudes log-uniform over the whole exponent range, either sign.
            _ => {
                let m = 2f64.powf(-1074.0 + 2098.0 * rng.unit());
                if rng.next() & 1 == 0 { m } else { -m }
            }
        };
        let x = draw(&mut rng, k);
        let y = if f.binary {
            if f.name == "pow" && k % 8 < 4 {
                // Exponents that keep x^y finite, and integers (negative bases).
                if k % 2 == 0 {
                    (rng.unit() - 0.5) * 2.0 * 700.0 / x.abs().ln().abs().max(1e-300)
                } else {
                    ((rng.unit() - 0.5) * 200.0).round()
                }
            } else {
                draw(&mut rng, k / 4)
            }
        } else {
            1.0
        };
        args.push((x, y));
    }
    args
}

/// Measures every function (or the one called `only`) over `n` random arguments each plus the
/// edges, on the device.
pub fn measure(ev: &Evaluator, n: usize, seed: u64, only: Option<&str>) -> Result<Vec<UlpRow>> {
    let mut rows = Vec::new();
    for f in FUNCTIONS
        .iter()
        .filter(|f| only.is_none_or(|o| o == f.name))
    {
        let args = arguments(f, n, seed);
        let flat: Vec<f64> = args.iter().flat_map(|&(x, y)| [x, y]).collect();
        let got: Vec<f64> = crate::analysis::probe::probe_dispatch(
            ev,
            &MATH64,
            f.id,
            bytemuck::cast_slice(&flat),
            args.len(),
            args.len(),
        )?;
        rows.push(compare(f, &args, &got));
    }
    Ok(rows)
}

fn compare(f: &Function, args: &[(f64, f64)], got: &[f64]) -> UlpRow {
    let mut row = UlpRow {
        name: f.name,
        samples: args.len(),
        max_ulp: 0,
        mean_ulp: 0.0,
        worst_at: (0.0, 0.0),
        worst: (0.0, 0.0),
        special_mismatches: 0,
        first_special: None,
    };
    let mut sum = 0.0;
    let mut finite = 0usize;
    for (&(x, y), &g) in args.iter().zip(got) {
        let want = (f.reference)(x, y);
        if want.is_finite() && g.is_finite() {
            let d = ulp_distance64(g, want);
            sum += d as f64;
            finite += 1;
            if d > row.max_ulp {
                row.max_ulp = d;
                row.worst_at = (x, y);
                row.worst = (g, want);
            }
        } else if !(g.is_nan() && want.is_nan() || g == want) {
            row.special_mismatches += 1;
            row.first_special.get_or_insert(((x, y), (g, want)));
        }
    }
    row.mean_ulp = sum / finite.max(1) as f64;
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulp_distance_counts_representable_steps() {
        assert_eq!(ulp_distance64(1.0, 1.0 + f64::EPSILON), 1);
        assert_eq!(ulp_distance64(0.0, -0.0), 0);
        assert_eq!(ulp_distance64(f64::from_bits(1), -f64::from_bits(1)), 2);
    }

    #[test]
    fn references_are_the_functions_named() {
        for f in FUNCTIONS {
            let (x, y) = (0.3f64, 0.7f64);
            let want = match f.name {
                "pow" => x.powf(y),
                "atan(y, x)" => y.atan2(x),
                "exp" => x.exp(),
                "log" => x.ln(),
                "exp2" => x.exp2(),
                "log2" => x.log2(),
                "sin" => x.sin(),
                "cos" => x.cos(),
                "tan" => x.tan(),
                "asin" => x.asin(),
                "acos" => x.acos(),
                "atan" => x.atan(),
                "sinh" => x.sinh(),
                "cosh" => x.cosh(),
                "tanh" => x.tanh(),
                "sqrt" => x.sqrt(),
                "log1p" => x.ln_1p(),
                "expm1" => x.exp_m1(),
                "erfc" => libm::erfc(x),
                _ => 1.0 / x.sqrt(),
            };
            assert_eq!((f.reference)(x, y), want, "{}", f.name);
        }
    }
}
