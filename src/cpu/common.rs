//! Twin of `shaders/brdf/common.glsl`. In f64 the helpers use the exact library functions; in f32
//! they run the same series as the shader.

use super::real::Real;

/// Twin of `sq`.
pub fn sq<T: Real>(x: T) -> T {
    x * x
}

/// Twin of `pow5`: integer power by multiplication.
pub fn pow5<T: Real>(x: T) -> T {
    let x2 = x * x;
    x2 * x2 * x
}

/// Twin of `pow5_complement`: 1 - (1-x)^5 without cancellation.
pub fn pow5_complement<T: Real>(x: T) -> T {
    x * (T::lit(5.0) + x * (T::lit(-10.0) + x * (T::lit(10.0) + x * (T::lit(-5.0) + x))))
}

/// Twin of `one_minus_cos` (2 sin²(x/2) in f64; the shader's series in f32).
pub fn one_minus_cos<T: Real>(x: T) -> T {
    if is_f64::<T>() {
        let h = (T::lit(0.5) * x).sin();
        return T::lit(2.0) * h * h;
    }
    let z = x * x;
    let mut s = T::one() / T::lit(479_001_600.0);
    for d in [3_628_800.0, 40320.0, 720.0, 24.0, 2.0] {
        s = T::one() / T::lit(d) - z * s;
    }
    z * s
}

fn is_f64<T: Real>() -> bool {
    std::mem::size_of::<T>() == 8
}

/// Twin of `log1p_over_x`: log(1+x)/x, 1 at x = 0.
pub fn log1p_over_x<T: Real>(x: T) -> T {
    if is_f64::<T>() {
        return if x == T::zero() {
            T::one()
        } else {
            x.ln_1p() / x
        };
    }
    if x.abs() < T::lit(0.25) {
        let mut s = T::one() / T::lit(13.0);
        for k in (2..=12).rev() {
            s = T::one() / T::lit(f64::from(k)) - x * s;
        }
        return T::one() - x * s;
    }
    (T::one() + x).ln() / x
}

/// Twin of `log1p_`.
pub fn log1p_<T: Real>(x: T) -> T {
    x * log1p_over_x(x)
}

/// Twin of `expm1_over_x`: (exp(x)-1)/x, 1 at x = 0.
pub fn expm1_over_x<T: Real>(x: T) -> T {
    if is_f64::<T>() {
        return if x == T::zero() {
            T::one()
        } else {
            x.exp_m1() / x
        };
    }
    if x.abs() < T::lit(0.5) {
        let mut s = T::one() + x / T::lit(11.0);
        for k in (2..=10).rev() {
            s = T::one() + x * s / T::lit(f64::from(k));
        }
        return s;
    }
    (x.exp() - T::one()) / x
}

/// Twin of `a_minus_1_over_log_a`: (a-1)/ln a, 1 at a = 1.
pub fn a_minus_1_over_log_a<T: Real>(a: T) -> T {
    let u = a - T::one();
    if u.abs() < T::lit(0.25) {
        T::one() / log1p_over_x(u)
    } else {
        u / a.ln()
    }
}

/// Twin of `atan_unit` (Cephes atanf polynomial in f32; the library atan in f64).
pub fn atan_unit<T: Real>(t: T) -> T {
    if is_f64::<T>() {
        return t.atan();
    }
    let mut t = t;
    let mut base = T::zero();
    if t > T::lit(0.414_213_562_373_095_03) {
        base = T::lit(0.25) * T::PI();
        t = (t - T::one()) / (t + T::one());
    }
    let z = t * t;
    let p = (((T::lit(8.053_744_495_38e-2) * z - T::lit(1.387_768_560_32e-1)) * z
        + T::lit(1.997_771_064_78e-1))
        * z
        - T::lit(3.333_294_915_39e-1))
        * z
        * t
        + t;
    base + p
}

/// Twin of `atan2_`.
pub fn atan2_<T: Real>(y: T, x: T) -> T {
    if is_f64::<T>() {
        return if y == T::zero() && x == T::zero() {
            T::zero()
        } else {
            y.atan2(x)
        };
    }
    let (ay, ax) = (y.abs(), x.abs());
    let steep = ay > ax;
    let (hi, lo) = if steep { (ay, ax) } else { (ax, ay) };
    let mut r = atan_unit(if ay == T::zero() && ax == T::zero() {
        T::zero()
    } else {
        lo / hi
    });
    if steep {
        r = T::lit(0.5) * T::PI() - r;
    }
    if x < T::zero() {
        r = T::PI() - r;
    }
    if y < T::zero() { -r } else { r }
}

/// Twin of `erfc_` (libm's erfc/erfcf; the shader uses a fit with < 1.2e-7 relative error).
pub fn erfc_<T: Real>(x: T) -> T {
    x.erfc()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn atan2_f32_matches_the_library_keeps_nan_and_is_0_at_the_origin() {
        for &(y, x) in &[
            (0.3f32, 0.7f32),
            (0.7, 0.3),
            (-0.2, 0.9),
            (0.5, -0.5),
            (-1e-30, -2.0),
            (4.0, 1e-20),
        ] {
            let a = atan2_(y, x);
            assert!(
                (a - y.atan2(x)).abs() <= 4.0 * f32::EPSILON * a.abs().max(1.0),
                "{y} {x}"
            );
        }
        assert_eq!(atan2_(0.0f32, 0.0), 0.0);
        for &(y, x) in &[
            (f32::NAN, 0.0f32),
            (0.0, f32::NAN),
            (f32::NAN, 1.0),
            (1.0, f32::NAN),
        ] {
            assert!(atan2_(y, x).is_nan(), "atan2_({y}, {x})");
        }
    }

    #[test]
    fn f32_series_match_f64_library() {
        for &x in &[
            -0.9f64, -0.3, -0.2499, -1e-3, -1e-8, 0.0, 1e-8, 0.1, 0.24, 0.3, 2.0,
        ] {
            let a = log1p_over_x(x as f32) as f64;
            let b = log1p_over_x(x);
            assert!(
                (a - b).abs() <= 3e-7 * b.abs(),
                "log1p_over_x({x}) {a} vs {b}"
            );
        }
        for &x in &[
            -40.0f64, -2.0, -0.49, -1e-6, 0.0, 1e-6, 0.3, 0.49, 0.51, 20.0,
        ] {
            let a = expm1_over_x(x as f32) as f64;
            let b = expm1_over_x(x);
            assert!(
                (a - b).abs() <= 5e-7 * b.abs(),
                "expm1_over_x({x}) {a} vs {b}"
            );
        }
        assert_eq!(a_minus_1_over_log_a(1.0f64), 1.0);
    }
}
