//! The optimisers of a fit and how their points reach the device: batches of points, several
//! optimisers' steps gathered into one dispatch, Levenberg-Marquardt on the compressed problem,
//! Nelder-Mead, and the start set's spread.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::{Free, at, metric};
use crate::engine::Evaluator;
use crate::error::{Error, Result};
use crate::model::Model;

#[derive(Clone, Copy)]
pub(super) struct Problem<'a> {
    pub(super) ev: &'a Evaluator,
    pub(super) model: &'a Model,
    pub(super) free: &'a [Free],
    pub(super) pairs: &'a [f32],
    /// The metric with the data's side computed.
    pub(super) prep: &'a metric::Prepared,
    pub(super) evals: &'a AtomicUsize,
    pub(super) dispatches: &'a AtomicUsize,
    /// BRDF values computed (points × their pairs).
    pub(super) computed: &'a AtomicUsize,
    /// The first error other than a candidate the model refuses (the device's): the run stops
    /// with it (the optimisers themselves would panic on an `Err` or go on without it).
    pub(super) failed: &'a std::sync::Mutex<Option<Error>>,
    /// Where the best point seen by any evaluation and its metric are kept (none for the probes,
    /// whose metric is on a share of the samples: each run's own best ranks them).
    pub(super) best: Option<&'a std::sync::Mutex<Option<Best>>>,
    /// Where the points go when several optimisers run at once: one dispatch for all of them.
    pub(super) batch: Option<&'a Batcher<'a>>,
}

/// Points from several optimisers, each on its own thread, gathered into one dispatch: a
/// submission waits until every optimiser still running has submitted (or finished), then the
/// last one in evaluates them all. An optimiser's values do not depend on what shares its
/// dispatch (each row is its own), so the runs are what they would be one by one.
pub(super) struct Batcher<'a> {
    p: Problem<'a>,
    state: std::sync::Mutex<BatchState>,
    ready: std::sync::Condvar,
}

/// A point of the unit box and its metric.
pub(super) type Best = (Vec<f64>, f64);

/// Each point's values (RGB per pair), `None` where the model refuses the point.
type PointValues = Vec<Option<Vec<f32>>>;

/// Each point's residuals and metric, `None` where the model refuses the point.
type PointResiduals = Vec<Option<(Vec<f64>, f64)>>;

#[derive(Default)]
struct BatchState {
    /// Optimisers still running.
    active: usize,
    /// Submissions waiting: (ticket, points).
    pending: Vec<(usize, Vec<Vec<f64>>)>,
    /// Answers by ticket.
    done: BTreeMap<usize, std::result::Result<PointValues, String>>,
    next: usize,
}

impl<'a> Batcher<'a> {
    fn new(p: Problem<'a>, active: usize) -> Batcher<'a> {
        Batcher {
            p,
            state: std::sync::Mutex::new(BatchState {
                active,
                ..BatchState::default()
            }),
            ready: std::sync::Condvar::new(),
        }
    }

    /// Evaluates every waiting submission in one dispatch (the lock is held: the others wait).
    fn flush(&self, st: &mut BatchState) {
        let pending = std::mem::take(&mut st.pending);
        if pending.is_empty() {
            return;
        }
        let all: Vec<Vec<f64>> = pending.iter().flat_map(|(_, xs)| xs.clone()).collect();
        let got = self.p.dispatch_values(&all);
        let mut at = 0;
        for (ticket, xs) in pending {
            let answer = match &got {
                Ok(v) => Ok(v[at..at + xs.len()].to_vec()),
                Err(e) => Err(e.to_string()),
            };
            at += xs.len();
            st.done.insert(ticket, answer);
        }
        self.ready.notify_all();
    }

    fn submit(&self, xs: &[Vec<f64>]) -> Result<PointValues> {
        let poisoned = || Error::invalid("a fit's batch was poisoned");
        let mut st = self.state.lock().map_err(|_| poisoned())?;
        let ticket = st.next;
        st.next += 1;
        st.pending.push((ticket, xs.to_vec()));
        if st.pending.len() >= st.active {
            self.flush(&mut st);
        }
        loop {
            if let Some(a) = st.done.remove(&ticket) {
                return a.map_err(Error::invalid);
            }
            st = self.ready.wait(st).map_err(|_| poisoned())?;
        }
    }

    /// An optimiser is done: the others no longer wait for it.
    fn leave(&self) {
        if let Ok(mut st) = self.state.lock() {
            st.active = st.active.saturating_sub(1);
            if st.active > 0 && st.pending.len() >= st.active {
                self.flush(&mut st);
            }
        }
    }
}

impl Problem<'_> {
    /// The model's values at each point of the unit box in one batch (one dispatch per variant
    /// among them); `None` for a point the model refuses.
    pub(super) fn values(&self, xs: &[Vec<f64>]) -> Result<PointValues> {
        match self.batch {
            Some(b) => b.submit(xs),
            None => self.dispatch_values(xs),
        }
    }

    /// [`Problem::values`] in a dispatch of its own.
    fn dispatch_values(&self, xs: &[Vec<f64>]) -> Result<PointValues> {
        let mut mats = Vec::new();
        let mut rows = Vec::new();
        let mut at_row = Vec::with_capacity(xs.len());
        for x in xs {
            match at(self.model, self.free, x) {
                Ok(c) => {
                    at_row.push(Some(mats.len()));
                    // A user file's kernel reads the row's r (its sweep) and φ_i index (0), which
                    // the catalogue's row carries too.
                    rows.push(
                        crate::grid::rough_table(&crate::grid::rough_values(&[c.roughness], false))
                            [0],
                    );
                    mats.push(self.ev.prepare(&c.model)?);
                }
                Err(_) => at_row.push(None),
            }
        }
        let per = self.pairs.len() / 2;
        let run = if mats.is_empty() {
            None
        } else {
            self.evals.fetch_add(mats.len(), Ordering::Relaxed);
            self.computed
                .fetch_add(mats.len() * self.pairs.len() / 6, Ordering::Relaxed);
            let run = self.ev.eval_batch(&mats, self.pairs, &rows)?;
            self.dispatches
                .fetch_add(run.chunks.max(1), Ordering::Relaxed);
            Some(run.values)
        };
        Ok(at_row
            .into_iter()
            .map(|r| {
                r.zip(run.as_ref())
                    .map(|(j, v)| v[j * per..(j + 1) * per].to_vec())
            })
            .collect())
    }

    /// The residuals ([`metric::Prepared::residuals`]) and the metric at each point, in
    /// parallel; `None` where the model refuses the point.
    fn residuals(&self, xs: &[Vec<f64>]) -> Result<PointResiduals> {
        use rayon::prelude::*;
        let vals = self.values(xs)?;
        Ok(vals
            .par_iter()
            .map(|v| {
                v.as_ref().map(|v| {
                    let mut r = vec![0.0; v.len()];
                    let c = self.prep.residuals(v, &mut r);
                    (r, if c.is_nan() { f64::INFINITY } else { c })
                })
            })
            .collect())
    }

    /// The metric at each point (+∞ where the model refuses it), each kept as the best if it is.
    pub(super) fn costs(&self, xs: &[Vec<f64>]) -> Result<Vec<f64>> {
        let costs: Vec<f64> = self
            .residuals(xs)?
            .into_iter()
            .map(|r| r.map_or(f64::INFINITY, |r| r.1))
            .collect();
        for (x, &c) in xs.iter().zip(&costs) {
            self.keep(x, c);
        }
        Ok(costs)
    }

    fn keep(&self, x: &[f64], c: f64) {
        if let Some(Ok(mut b)) = self.best.map(|b| b.lock())
            && c.is_finite()
            && b.as_ref().is_none_or(|b| c < b.1)
        {
            *b = Some((x.iter().map(|v| v.clamp(0.0, 1.0)).collect(), c));
        }
    }

    fn fail(&self, e: Error) {
        if let Ok(mut f) = self.failed.lock() {
            f.get_or_insert(e);
        }
    }

    fn take_failure(&self) -> Result<()> {
        match self.failed.lock().ok().and_then(|mut f| f.take()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl argmin::core::CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        match self.costs(std::slice::from_ref(x)) {
            Ok(c) => Ok(c[0]),
            Err(e) => {
                let msg = e.to_string();
                self.fail(e);
                Err(argmin::core::Error::msg(msg))
            }
        }
    }
}

/// Nelder-Mead from `x0` with an initial simplex of `step` along each axis.
pub(super) fn nelder_mead(
    p: &Problem<'_>,
    x0: &[f64],
    step: f64,
    iters: u64,
) -> Result<(Vec<f64>, f64)> {
    use argmin::core::{Executor, State};
    use argmin::solver::neldermead::NelderMead;
    let mut simplex = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut v = x0.to_vec();
        v[i] = if v[i] + step <= 1.0 {
            v[i] + step
        } else {
            v[i] - step
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-12)
        .map_err(|e| Error::invalid(e.to_string()))?;
    let res = Executor::new(*p, solver)
        .configure(|s| s.max_iters(iters))
        .run();
    p.take_failure()?;
    let res = res.map_err(|e| Error::invalid(format!("the optimiser stopped: {e}")))?;
    let st = res.state();
    let best = st
        .get_best_param()
        .cloned()
        .ok_or_else(|| Error::invalid("the optimiser returned no point"))?;
    Ok((
        best.iter().map(|x| x.clamp(0.0, 1.0)).collect(),
        st.get_best_cost(),
    ))
}

/// Forward-difference step in the transformed coordinate y (x = (1 + sin y) / 2): the values are
/// f32, so a step much smaller loses the derivative to rounding, one much larger to curvature.
const LM_STEP: f64 = 1e-3;

/// Levenberg-Marquardt stops when a step changes the metric, or the point, by less than this
/// relative: the values are f32 (a relative rounding of 6e-8), so closer than that is noise.
pub const LM_FTOL: f64 = 1e-7;

/// The unit box's coordinate of y.
fn unit_of(y: f64) -> f64 {
    0.5 * (1.0 + y.sin())
}

/// Levenberg-Marquardt's view of a fit: at each point y it evaluates the residuals r at y and at
/// y + h e_k for each coordinate k in one batch, and hands the crate the problem compressed to
/// n + 1 rows: with J = (r_k − r)/h, G = JᵀJ = RᵀR (Cholesky) and c = R⁻ᵀ Jᵀ r, the residuals
/// (c, √(‖r‖² − ‖c‖²)) and the Jacobian (R; 0) give the same ‖r‖², the same Jᵀr and JᵀJ, so the
/// same steps, at the cost of an n × n factorisation instead of a QR of m = 3 × samples rows.
struct Lm<'a> {
    p: &'a Problem<'a>,
    y: nalgebra::DVector<f64>,
    /// Compressed residuals and Jacobian at y (None: the model refused y, or the device failed).
    at: Option<(nalgebra::DVector<f64>, nalgebra::DMatrix<f64>)>,
    /// The best point this run has seen, and its metric.
    best: Option<Best>,
}

impl Lm<'_> {
    fn evaluate(&mut self) {
        let n = self.y.len();
        let x0: Vec<f64> = self.y.iter().map(|&y| unit_of(y)).collect();
        let mut xs = vec![x0.clone()];
        for k in 0..n {
            let mut x = x0.clone();
            x[k] = unit_of(self.y[k] + LM_STEP);
            xs.push(x);
        }
        self.at = match self.p.residuals(&xs) {
            Err(e) => {
                self.p.fail(e);
                None
            }
            Ok(res) => res[0].as_ref().and_then(|(r0, c0)| {
                self.p.keep(&x0, *c0);
                if self.best.as_ref().is_none_or(|b| *c0 < b.1) && c0.is_finite() {
                    self.best = Some((x0.clone(), *c0));
                }
                // Differences (r_k − r)/h; a neighbour the model refuses leaves its column zero.
                let cols: Vec<Vec<f64>> = res[1..]
                    .iter()
                    .map(|rk| match rk {
                        Some((rk, _)) => {
                            rk.iter().zip(r0).map(|(a, b)| (a - b) / LM_STEP).collect()
                        }
                        None => vec![0.0; r0.len()],
                    })
                    .collect();
                compress(r0, &cols)
            }),
        };
    }
}

/// The n + 1 residuals and (n + 1) × n Jacobian equivalent to `r` with Jacobian columns `cols`
/// (see [`Lm`]). G gets a ridge of 1e-12 of its largest diagonal where it is singular (a column
/// of zeros at a face of the box): then ‖c‖² ≤ ‖r‖² still, and the rest stays real.
fn compress(
    r: &[f64],
    cols: &[Vec<f64>],
) -> Option<(nalgebra::DVector<f64>, nalgebra::DMatrix<f64>)> {
    let n = cols.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut g = nalgebra::DMatrix::zeros(n, n);
    for a in 0..n {
        for b in 0..=a {
            let v = dot(&cols[a], &cols[b]);
            g[(a, b)] = v;
            g[(b, a)] = v;
        }
    }
    let jr = nalgebra::DVector::from_iterator(n, cols.iter().map(|c| dot(c, r)));
    let rr = dot(r, r);
    let top = (0..n)
        .map(|k| g[(k, k)])
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let chol = nalgebra::Cholesky::new(g.clone()).or_else(|| {
        nalgebra::Cholesky::new(g + nalgebra::DMatrix::identity(n, n) * (1e-12 * top))
    })?;
    let rt = chol.l(); // G = L Lᵀ, R = Lᵀ
    let c = rt.solve_lower_triangular(&jr)?;
    let rest = (rr - c.norm_squared()).max(0.0).sqrt();
    let mut res = nalgebra::DVector::zeros(n + 1);
    res.rows_mut(0, n).copy_from(&c);
    res[n] = rest;
    let mut jac = nalgebra::DMatrix::zeros(n + 1, n);
    jac.view_mut((0, 0), (n, n)).copy_from(&rt.transpose());
    Some((res, jac))
}

impl levenberg_marquardt::LeastSquaresProblem<f64, nalgebra::Dyn, nalgebra::Dyn> for Lm<'_> {
    type ResidualStorage = nalgebra::storage::Owned<f64, nalgebra::Dyn>;
    type JacobianStorage = nalgebra::storage::Owned<f64, nalgebra::Dyn, nalgebra::Dyn>;
    type ParameterStorage = nalgebra::storage::Owned<f64, nalgebra::Dyn>;

    fn set_params(&mut self, y: &nalgebra::DVector<f64>) {
        self.y.copy_from(y);
        self.evaluate();
    }

    fn params(&self) -> nalgebra::DVector<f64> {
        self.y.clone()
    }

    fn residuals(&self) -> Option<nalgebra::DVector<f64>> {
        self.at.as_ref().map(|a| a.0.clone())
    }

    fn jacobian(&self) -> Option<nalgebra::DMatrix<f64>> {
        self.at.as_ref().map(|a| a.1.clone())
    }
}

/// Levenberg-Marquardt from `x0` (a point of the unit box) for at most `evals` evaluations (in
/// whole units of n + 1, the crate's patience). Returns the best point it saw (also offered to
/// the problem's best).
fn levenberg_marquardt(p: &Problem<'_>, x0: &[f64], evals: u64) -> Result<Option<(Vec<f64>, f64)>> {
    let y0: Vec<f64> = x0
        .iter()
        .map(|&x| (2.0 * x.clamp(0.0, 1.0) - 1.0).asin())
        .collect();
    let mut lm = Lm {
        p,
        y: nalgebra::DVector::from_vec(y0),
        at: None,
        best: None,
    };
    lm.evaluate();
    p.take_failure()?;
    let n = x0.len() as u64;
    let patience = (evals / (n + 1)).max(1) as usize;
    let (lm, _) = levenberg_marquardt::LevenbergMarquardt::new()
        .with_patience(patience)
        .with_ftol(LM_FTOL)
        .with_xtol(LM_FTOL)
        .minimize(lm);
    p.take_failure()?;
    Ok(lm.best)
}

/// Short Levenberg-Marquardt runs from every start at once, each on its own thread, their points
/// evaluated together ([`Batcher`]): one dispatch per step for all of them. Returns each run's
/// best point.
pub(super) fn probe_all(
    p: &Problem<'_>,
    starts: &[&[f64]],
    evals: u64,
) -> Result<Vec<(Vec<f64>, f64)>> {
    let b = Batcher::new(*p, starts.len());
    let q = Problem {
        batch: Some(&b),
        ..*p
    };
    let found = std::thread::scope(|sc| {
        let runs: Vec<_> = starts
            .iter()
            .map(|x0| {
                let (q, b) = (&q, &b);
                sc.spawn(move || {
                    // Leaves the batch however the run ends (a panic included), so no other
                    // run waits for it.
                    struct Leave<'b, 'a>(&'b Batcher<'a>);
                    impl Drop for Leave<'_, '_> {
                        fn drop(&mut self) {
                            self.0.leave();
                        }
                    }
                    let _leave = Leave(b);
                    levenberg_marquardt(q, x0, evals)
                })
            })
            .collect();
        runs.into_iter()
            .map(|h| {
                h.join()
                    .map_err(|_| Error::invalid("a fit's optimiser thread panicked"))?
            })
            .collect::<Result<Vec<_>>>()
    })?;
    p.take_failure()?;
    Ok(found.into_iter().flatten().collect())
}

/// The starts among screened points: the best by cost, then the best of those at least
/// [`START_SPREAD`] (RMS over the unit box's coordinates) from every start taken, until `k` are
/// taken or none is that far, the rest by cost alone. The best points of a screen crowd into one
/// basin; starts spread over the box are what find the others (the critical distance of
/// Rinnooy Kan & Timmer's multi-level single linkage, fixed here).
pub(super) fn diverse_starts(xs: &[Vec<f64>], costs: &[f64], k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    let dist = |a: &[f64], b: &[f64]| {
        (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len().max(1) as f64)
            .sqrt()
    };
    let mut taken: Vec<usize> = Vec::new();
    for &i in &order {
        if taken.len() == k {
            break;
        }
        if taken.iter().all(|&j| dist(&xs[i], &xs[j]) >= START_SPREAD) {
            taken.push(i);
        }
    }
    for &i in &order {
        if taken.len() == k {
            break;
        }
        if !taken.contains(&i) {
            taken.push(i);
        }
    }
    taken
}

/// How far apart (the start set's spread) two starts are kept, in RMS unit-box coordinates.
pub const START_SPREAD: f64 = 0.25;

/// Probed starts polished to convergence on the whole sample set, together: the probes' subset
/// can rank the right basin a little behind another.
pub const POLISHED: usize = 4;

/// The share of the sample set the screen and the probes of Levenberg-Marquardt's starts use
/// (its first pairs, at least [`PROBE_MIN`], at most [`PROBE_MAX`]): ranking starts needs far fewer samples than the
/// polish, and each probe step then costs an eighth.
pub const PROBE_SHARE: usize = 8;

/// The fewest pairs a probe uses (all of a smaller set).
pub const PROBE_MIN: usize = 512;

/// The most pairs a probe uses: ranking needs no more, and a screen of many points stays small.
pub const PROBE_MAX: usize = 16384;

/// Pairs of a probe for a sample set of `n`.
pub(super) fn probe_samples(n: usize) -> usize {
    (n / PROBE_SHARE).clamp(PROBE_MIN, PROBE_MAX).min(n)
}

/// Evaluations of each start's short Levenberg-Marquardt run before the best of them is run to
/// convergence: a few steps put a start near the bottom of its basin, which is what ranks them.
pub const PROBE_EVALS: u64 = 8;
