//! The fitting metrics of the BRDF benchmark (bsdfbenchmark/bbm `include/loss/`), per sample and
//! channel, on a sample set uniform in solid angle (so no sin θ measure factors; `compare`'s
//! versions on a (θ, φ) grid carry them): a = the model, b = the data, μi = cos θi.
//! - `low-log` (Löw et al. 2012): (ln(1 + a μi) − ln(1 + b μi))²;
//! - `ngan-l2` (Ngan et al. 2005): ((a − b) μi)², the cosine-weighted L2 (bbm's; Löw's L2 of the
//!   cosine-weighted values is the same quantity, so it has no name of its own here);
//! - `log`: (ln(1 + a) − ln(1 + b))², the standard log metric without the cosine.
//!
//! Each is the mean over the samples and the three channels.

use serde::Serialize;

/// A fitting metric.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// Löw et al. 2012's log metric of the cosine-weighted values (the default).
    LowLog,
    /// Ngan et al. 2005's cosine-weighted L2.
    NganL2,
    /// The log metric without the cosine.
    Log,
}

impl Metric {
    /// Every metric.
    pub const ALL: [Metric; 3] = [Metric::LowLog, Metric::NganL2, Metric::Log];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Metric::LowLog => "low-log",
            Metric::NganL2 => "ngan-l2",
            Metric::Log => "log",
        }
    }

    /// Its formula per sample and channel (`fit --list-metrics`).
    pub fn formula(self) -> &'static str {
        match self {
            Metric::LowLog => "(ln(1 + a cos θi) − ln(1 + b cos θi))², Löw et al. 2012",
            Metric::NganL2 => "((a − b) cos θi)², Ngan et al. 2005 (bbm's cosine-weighted L2)",
            Metric::Log => "(ln(1 + a) − ln(1 + b))²",
        }
    }

    /// The metric of values `a` against `b` (RGB per pair) at `pairs` (ω_i then ω_o); a pair where
    /// either value is not finite or the data is negative (unmeasured) is left out.
    ///
    /// ```
    /// use vkbrdf::fit::Metric;
    /// let pairs = [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0];
    /// assert_eq!(Metric::NganL2.of(&[1.0; 3], &[1.0; 3], &pairs), 0.0);
    /// assert!((Metric::NganL2.of(&[2.0; 3], &[1.0; 3], &pairs) - 1.0).abs() < 1e-12);
    /// ```
    pub fn of(self, a: &[f32], b: &[f32], pairs: &[f32]) -> f64 {
        let (mut s, mut n) = (0.0f64, 0usize);
        for (k, (x, y)) in a.chunks_exact(3).zip(b.chunks_exact(3)).enumerate() {
            let mu = f64::from(pairs[6 * k + 2]).max(0.0);
            for c in 0..3 {
                let (x, y) = (f64::from(x[c]), f64::from(y[c]));
                if !x.is_finite() || !y.is_finite() || y < 0.0 {
                    continue;
                }
                let d = match self {
                    Metric::LowLog => (x * mu).ln_1p() - (y * mu).ln_1p(),
                    Metric::NganL2 => (x - y) * mu,
                    Metric::Log => x.max(0.0).ln_1p() - y.ln_1p(),
                };
                s += d * d;
                n += 1;
            }
        }
        if n == 0 { f64::NAN } else { s / n as f64 }
    }
}

impl std::str::FromStr for Metric {
    type Err = crate::Error;
    fn from_str(s: &str) -> crate::Result<Metric> {
        Metric::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                crate::Error::invalid(format!(
                    "unknown metric `{s}`; metrics: low-log, ngan-l2, log"
                ))
            })
    }
}
