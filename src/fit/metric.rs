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
        self.prepare(b, pairs).of(a)
    }

    /// The data's side of the metric, computed once for a fit's many evaluations
    /// ([`Prepared::residuals`]).
    pub fn prepare(self, data: &[f32], pairs: &[f32]) -> Prepared {
        let mut mu = Vec::with_capacity(data.len() / 3);
        let t = data
            .chunks_exact(3)
            .enumerate()
            .flat_map(|(k, y)| {
                let m = f64::from(pairs[6 * k + 2]).max(0.0);
                mu.push(m);
                y.iter().map(move |&y| {
                    let y = f64::from(y);
                    if !y.is_finite() || y < 0.0 {
                        f64::NAN
                    } else {
                        self.transform(y, m)
                    }
                })
            })
            .collect();
        Prepared {
            metric: self,
            mu,
            t,
        }
    }

    /// The value each metric compares: ln(1 + v μ), v μ or ln(1 + v). ln(1 + x) is taken as
    /// ln(fl(1 + x)): its absolute error stays at an ulp of the sum, which is all a difference of
    /// two needs, at a third of ln_1p's cost.
    fn transform(self, v: f64, mu: f64) -> f64 {
        match self {
            Metric::LowLog => (1.0 + v * mu).ln(),
            Metric::NganL2 => v * mu,
            Metric::Log => (1.0 + v.max(0.0)).ln(),
        }
    }
}

/// A metric with the data's side computed ([`Metric::prepare`]).
#[derive(Clone, Debug)]
pub struct Prepared {
    metric: Metric,
    /// cos θi per pair.
    mu: Vec<f64>,
    /// The data's transformed value per pair and channel, NaN where it is left out.
    t: Vec<f64>,
}

impl Prepared {
    /// The residuals whose sum of squares is [`Metric::of`] of `a` against the data: one per pair
    /// and channel, each divided by √n, 0 where a value is left out; returns the sum of squares.
    ///
    /// ```
    /// use vkbrdf::fit::Metric;
    /// let pairs = [0.0f32, 0.6, 0.8, 0.0, 0.0, 1.0];
    /// let (a, b) = ([0.3f32, 0.5, 0.7], [0.2f32, 0.5, 0.9]);
    /// let mut r = [0.0; 3];
    /// let s = Metric::LowLog.prepare(&b, &pairs).residuals(&a, &mut r);
    /// assert!((s - Metric::LowLog.of(&a, &b, &pairs)).abs() < 1e-15);
    /// assert!((r.iter().map(|x| x * x).sum::<f64>() - s).abs() < 1e-15);
    /// ```
    pub fn residuals(&self, a: &[f32], out: &mut [f64]) -> f64 {
        let (mut s, mut n) = (0.0f64, 0usize);
        for (o, d) in out.iter_mut().zip(self.diffs(a)) {
            *o = d.unwrap_or(0.0);
            if let Some(d) = d {
                s += d * d;
                n += 1;
            }
        }
        let k = 1.0 / (n.max(1) as f64).sqrt();
        out.iter_mut().for_each(|x| *x *= k);
        if n == 0 { f64::NAN } else { s / n as f64 }
    }

    /// [`Metric::of`] of `a` against the data.
    pub fn of(&self, a: &[f32]) -> f64 {
        let (mut s, mut n) = (0.0f64, 0usize);
        for d in self.diffs(a).flatten() {
            s += d * d;
            n += 1;
        }
        if n == 0 { f64::NAN } else { s / n as f64 }
    }

    /// Each value's difference from the data's, `None` where it is left out: the data not
    /// finite or negative (unmeasured), or the model's value not finite.
    fn diffs<'a>(&'a self, a: &'a [f32]) -> impl Iterator<Item = Option<f64>> + 'a {
        a.iter().zip(&self.t).enumerate().map(|(i, (&x, &t))| {
            let x = f64::from(x);
            (!t.is_nan() && x.is_finite()).then(|| self.metric.transform(x, self.mu[i / 3]) - t)
        })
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
