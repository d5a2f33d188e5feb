//! The scalar type the CPU twin is generic over: f32 (to mirror the GPU) or f64 (the reference).

use num_traits::{Float, FloatConst};

/// f32 or f64, with the few operations GLSL has that `num_traits` names differently.
pub trait Real: Float + FloatConst + Send + Sync + std::fmt::Debug + 'static {
    /// Converts a literal (exact for the constants used by the terms).
    fn lit(x: f64) -> Self;
    /// Converts from the f32 the GPU sees.
    fn from_f32(x: f32) -> Self;
    /// To f64 for reporting.
    fn to_f64(self) -> f64;
    /// Complementary error function.
    fn erfc(self) -> Self;
    /// Largest x for which exp(-x) is still a normal number of this type.
    const EXP_UNDERFLOW: f64;
}

impl Real for f32 {
    fn lit(x: f64) -> Self {
        x as f32
    }
    fn from_f32(x: f32) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn erfc(self) -> Self {
        libm::erfcf(self)
    }
    const EXP_UNDERFLOW: f64 = 87.0;
}

impl Real for f64 {
    fn lit(x: f64) -> Self {
        x
    }
    fn from_f32(x: f32) -> Self {
        f64::from(x)
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn erfc(self) -> Self {
        libm::erfc(self)
    }
    const EXP_UNDERFLOW: f64 = 708.0;
}

/// An RGB triple, the twin of GLSL's vec3 in the terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgb<T>(pub [T; 3]);

impl<T: Real> Rgb<T> {
    /// All three channels equal.
    pub fn splat(x: T) -> Self {
        Rgb([x; 3])
    }
    /// Channel-wise map.
    pub fn map(self, f: impl Fn(T) -> T) -> Self {
        Rgb([f(self.0[0]), f(self.0[1]), f(self.0[2])])
    }
    /// Channel-wise combination.
    pub fn zip(self, o: Self, f: impl Fn(T, T) -> T) -> Self {
        Rgb([
            f(self.0[0], o.0[0]),
            f(self.0[1], o.0[1]),
            f(self.0[2], o.0[2]),
        ])
    }
    /// Converts from the GPU's f32 triple.
    pub fn from_f32(v: [f32; 3]) -> Self {
        Rgb(v.map(T::from_f32))
    }
}

impl<T: Real> std::ops::Add for Rgb<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
}
impl<T: Real> std::ops::Mul for Rgb<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
}
impl<T: Real> std::ops::Mul<T> for Rgb<T> {
    type Output = Self;
    fn mul(self, s: T) -> Self {
        self.map(|a| a * s)
    }
}
