//! `import vkbrdf`: the library's evaluator and checks for Python, arrays in and out as NumPy.
//!
//! Every call goes through the same library functions the CLI calls (`vkbrdf::io::brdf` for
//! models, `vkbrdf::grid::GridSpec` for axes, `vkbrdf::analysis` for the checks), so a request gives
//! the CLI's values. Device work runs on a worker thread with the GIL released while the calling
//! thread waits, checking for signals: Ctrl-C sets the evaluator's cancel flag, the run stops
//! before its next dispatch, and the caller gets `KeyboardInterrupt`.

use std::borrow::Cow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use numpy::ndarray::{ArrayViewMutD, IxDyn};
use numpy::{
    AllowTypeChange, PyArray, PyArray1, PyArray2, PyArrayLike2, PyArrayMethods, PyReadonlyArray2,
};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use vkbrdf::analysis::chi2::{Chi2Options, Sampler, test_params};
use vkbrdf::analysis::physics::Sampling;
use vkbrdf::engine::DeviceArray;
use vkbrdf::grid::GridSpec;
use vkbrdf::vk::DeviceSelector;
use vkbrdf::{Backend, EvalOptions, Grid, Material, Model};

pyo3::create_exception!(
    vkbrdf,
    DeviceError,
    PyRuntimeError,
    "A Vulkan failure: no loader or device, a lost device, a timeout, an allocation the device refused."
);

/// The library's error as a Python exception: bad input is `ValueError`, an interrupt
/// `KeyboardInterrupt`, anything of the device `DeviceError`; the message is the library's line.
fn py_err(e: vkbrdf::Error) -> PyErr {
    use vkbrdf::Error as E;
    match e {
        E::Invalid(_) | E::Io { .. } | E::Shader { .. } | E::DeviceNotFound { .. } => {
            PyValueError::new_err(e.to_string())
        }
        E::Cancelled => PyKeyboardInterrupt::new_err(e.to_string()),
        E::OverBudget(_) => pyo3::exceptions::PyMemoryError::new_err(e.to_string()),
        _ => DeviceError::new_err(e.to_string()),
    }
}

fn invalid(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A serialisable report as plain Python dicts, lists and floats.
fn to_py<'py, T: serde::Serialize + ?Sized>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, v)?)
}

/// A χ² run as `{"device", "seconds", "pass", "rows"}`.
fn chi2_result<'py>(
    py: Python<'py>,
    inner: &Inner,
    t0: Instant,
    rows: &[vkbrdf::analysis::chi2::Chi2Row],
) -> PyResult<Bound<'py, PyAny>> {
    let out = serde_json::json!({
        "device": inner.ev.device().name,
        "seconds": t0.elapsed().as_secs_f64(),
        "pass": rows.iter().all(|r| r.pass),
        "rows": rows,
    });
    to_py(py, &out)
}

/// An open device and the flag that cancels its runs.
struct Inner {
    ev: vkbrdf::Evaluator,
    cancel: Arc<AtomicBool>,
    /// The tests' gate (`_test_gate=True`), else None.
    gate: Option<Arc<Gate>>,
}

/// A test-only gate inside a run: once armed, the run's first progress report (after its first
/// dispatch) marks the run started and waits until the gate is opened or the run is cancelled, so
/// a test can act while a run is provably in flight, with no clock in the order of events. A gate
/// left closed for [`GATE_WAIT`] cancels the run (the test then fails, never hangs).
#[derive(Default)]
struct Gate {
    /// (armed, started, open).
    state: std::sync::Mutex<(bool, bool, bool)>,
    changed: std::sync::Condvar,
}

/// How long a run waits at a closed gate before it cancels itself.
const GATE_WAIT: Duration = Duration::from_secs(60);

impl Gate {
    /// The progress hook: at the first report of an armed run, wait for the gate.
    fn at_progress(&self, cancel: &AtomicBool) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        if !st.0 || st.1 {
            return;
        }
        st.1 = true;
        self.changed.notify_all();
        let t0 = Instant::now();
        while !st.2 && !cancel.load(Ordering::Acquire) {
            if t0.elapsed() > GATE_WAIT {
                cancel.store(true, Ordering::Release);
                break;
            }
            // The cancel flag is set without a notification: look again every 10 ms.
            st = match self.changed.wait_timeout(st, Duration::from_millis(10)) {
                Ok((g, _)) => g,
                Err(_) => return,
            };
        }
        st.0 = false;
    }
}

/// Runs `f` on a worker thread with the GIL released; the caller's thread waits and checks for
/// signals every 50 ms. On a signal's exception (KeyboardInterrupt) the cancel flag stops the run
/// before its next dispatch, and that exception is raised once the worker has stopped.
fn interruptible<T: Send>(
    py: Python<'_>,
    inner: &Inner,
    f: impl FnOnce(&vkbrdf::Evaluator) -> vkbrdf::Result<T> + Send,
) -> PyResult<T> {
    inner.cancel.store(false, Ordering::Release);
    let ev = &inner.ev;
    let cancel = &inner.cancel;
    py.detach(|| {
        let (tx, rx) = channel();
        std::thread::scope(|s| {
            s.spawn(move || {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(ev)));
                let _ = tx.send(r);
            });
            let mut interrupted: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(r) => {
                        return match (interrupted, r) {
                            (Some(e), _) => Err(e),
                            (None, Ok(v)) => v.map_err(py_err),
                            (None, Err(_)) => Err(PyRuntimeError::new_err(
                                "vkbrdf: the evaluation panicked (a bug: please report it)",
                            )),
                        };
                    }
                    Err(RecvTimeoutError::Timeout) if interrupted.is_none() => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            cancel.store(true, Ordering::Release);
                            interrupted = Some(e);
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(PyRuntimeError::new_err(
                            "vkbrdf: the worker ended without a result",
                        ));
                    }
                }
            }
        })
    })
}

/// A number as the library's parsers read it back exactly (shortest round-trip form).
fn num(x: f64) -> String {
    format!("{x}")
}

/// What a Python axis or value argument holds.
enum Given {
    /// A string, passed to the library's parser as it is.
    Text(String),
    /// One number.
    One(f64),
    /// A sequence or 1-D array of numbers.
    Many(Vec<f64>),
}

/// `v` as text, one number or numbers; `what` names the forms in the error.
fn given(name: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<Given> {
    if let Ok(s) = v.extract::<String>() {
        return Ok(Given::Text(s));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Given::One(x));
    }
    let vals: Vec<f64> = v
        .extract()
        .map_err(|_| invalid(format!("{name}: give {what}")))?;
    if vals.is_empty() {
        return Err(invalid(format!("{name}: the array is empty")));
    }
    Ok(Given::Many(vals))
}

/// The range an evenly spaced list is (`START:END:COUNT`), or `None`.
fn as_range(vals: &[f64]) -> Option<String> {
    let (a, b, n) = (vals[0], vals[vals.len() - 1], vals.len());
    if n == 1 {
        return Some(num(a));
    }
    let step = (b - a) / (n - 1) as f64;
    let tol = 1e-9 * (b - a).abs().max(1.0);
    vals.iter()
        .enumerate()
        .all(|(k, x)| (x - (a + step * k as f64)).abs() <= tol)
        .then(|| format!("{}:{}:{n}", num(a), num(b)))
}

const AXIS_FORMS: &str = "\"START:END:COUNT\", a number, or a 1-D array of degrees";

/// An angle axis as the grid's `START:END:COUNT`: a string as given, a number as a one-value
/// axis, an evenly spaced array (np.linspace) as its range.
fn axis_text(name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    match given(name, v, AXIS_FORMS)? {
        Given::Text(s) => Ok(s),
        Given::One(x) => Ok(num(x)),
        Given::Many(vals) => as_range(&vals).ok_or_else(|| {
            invalid(format!(
                "{name}: the values are not evenly spaced; this call takes START:END:COUNT or np.linspace (eval takes any angles; eval_points any directions)"
            ))
        }),
    }
}

/// The values of an angle array that is not evenly spaced (`None` for anything else).
fn irregular(v: Option<&Bound<'_, PyAny>>) -> Option<Vec<f64>> {
    match given("", v?, AXIS_FORMS).ok()? {
        Given::Many(vals) if as_range(&vals).is_none() => Some(vals),
        _ => None,
    }
}

/// Most direction records one evaluation over listed angles may hold.
const MAX_LISTED_DIRECTIONS: usize = 1 << 26;

/// An angle axis's values in degrees: a list as given (range-checked), else the parsed axis.
fn axis_values(
    name: &str,
    v: Option<&Bound<'_, PyAny>>,
    default: &str,
    midpoints: bool,
    max: f64,
) -> PyResult<Vec<f64>> {
    if let Some(list) = irregular(v) {
        if let Some(bad) = list.iter().find(|x| !(0.0..=max).contains(*x)) {
            return Err(invalid(format!(
                "{name}: {bad} is outside [0, {max}] degrees"
            )));
        }
        return Ok(list);
    }
    let text = v
        .map(|v| axis_text(name, v))
        .transpose()?
        .unwrap_or_else(|| default.to_string());
    let flag = name.replace('_', "-");
    Ok(
        vkbrdf::grid::Axis::parse(&flag, &text, midpoints, (0.0, max))
            .map_err(py_err)?
            .values(),
    )
}

/// Roughness or α values: a string (list or `START:END:COUNT`), a number, or an array.
fn values_text(name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(
        match given(name, v, "a number, a list or array, or \"START:END:COUNT\"")? {
            Given::Text(s) => s,
            Given::One(x) => num(x),
            Given::Many(vals) => vals.iter().map(|x| num(*x)).collect::<Vec<_>>().join(","),
        },
    )
}

/// `params={"metallic": 1, "albedo": (0.8, 0.6, 0.4)}` as the library's `NAME=V[,V,V]` settings.
fn settings(params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let Some(d) = params else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for (k, v) in d.iter() {
        let name: String = k
            .extract()
            .map_err(|_| invalid("params: the keys are parameter names (str)"))?;
        let text = if let Ok(b) = v.extract::<bool>() {
            if b { "1".into() } else { "0".into() }
        } else {
            values_text(&format!("params[{name:?}]"), &v)?
        };
        out.push(format!("{name}={text}"));
    }
    Ok(out)
}

/// What one call asks for: the model and its grid, built as the CLI builds them.
struct Request {
    model: Model,
    grid: Grid,
}

/// The grid's axes as Python gives them; `None` takes `defaults`.
#[derive(Clone, Copy)]
struct Axes<'a, 'py> {
    theta_i: Option<&'a Bound<'py, PyAny>>,
    theta_o: Option<&'a Bound<'py, PyAny>>,
    phi: Option<&'a Bound<'py, PyAny>>,
    roughness: Option<&'a Bound<'py, PyAny>>,
    alpha: Option<&'a Bound<'py, PyAny>>,
    phi_i: Option<&'a Bound<'py, PyAny>>,
    midpoints: bool,
}

/// A command's default axes (the CLI's defaults).
struct Defaults {
    theta_i: &'static str,
    theta_o: &'static str,
    phi: &'static str,
    roughness: &'static str,
}

/// `eval`, `parity`, `check`: 91 × 91 × 180 × 16.
const EVAL_GRID: Defaults = Defaults {
    theta_i: "0:90:91",
    theta_o: "0:90:91",
    phi: "0:360:180",
    roughness: "0.05:1:16",
};

/// `bench`: 90 × 90 × 180 × 16.
const BENCH_GRID: Defaults = Defaults {
    theta_i: "0:90:90",
    theta_o: "0:90:90",
    phi: "0:360:180",
    roughness: "0.05:1:16",
};

/// `cost`: 31 × 31 × 61 × 8.
const COST_GRID: Defaults = Defaults {
    theta_i: "0:90:31",
    theta_o: "0:90:31",
    phi: "0:360:61",
    roughness: "0.05:1:8",
};

impl<'a, 'py> Axes<'a, 'py> {
    /// The three angle axes and roughness of a grid call, no φ_i, endpoint axes.
    fn angles(
        theta_i: Option<&'a Bound<'py, PyAny>>,
        theta_o: Option<&'a Bound<'py, PyAny>>,
        phi: Option<&'a Bound<'py, PyAny>>,
        roughness: Option<&'a Bound<'py, PyAny>>,
        alpha: Option<&'a Bound<'py, PyAny>>,
    ) -> Self {
        Axes {
            theta_i,
            theta_o,
            phi,
            roughness,
            alpha,
            phi_i: None,
            midpoints: false,
        }
    }

    /// The request of a grid call: `model` with `params` (and `sweep`) over these axes.
    fn request(
        &self,
        model: &str,
        params: Option<&Bound<'_, PyDict>>,
        sweep: Option<(String, Bound<'_, PyAny>)>,
        d: &Defaults,
        allow_phi_i: bool,
        term: Option<&str>,
    ) -> PyResult<Request> {
        request(
            model,
            params,
            sweep,
            self.grid(d, allow_phi_i)?,
            term,
            self.rough_given(),
        )
    }

    /// Whether the call gave roughness or alpha.
    fn rough_given(&self) -> bool {
        self.roughness.is_some() || self.alpha.is_some()
    }

    fn grid(&self, d: &Defaults, allow_phi_i: bool) -> PyResult<Grid> {
        let text = |name: &str, v: Option<&Bound<'_, PyAny>>, def: &str| -> PyResult<String> {
            v.map(|v| axis_text(name, v))
                .transpose()
                .map(|s| s.unwrap_or_else(|| def.to_string()))
        };
        if self.roughness.is_some() && self.alpha.is_some() {
            return Err(invalid("give roughness or alpha, not both"));
        }
        let spec = GridSpec {
            theta_i: text("theta_i", self.theta_i, d.theta_i)?,
            theta_o: text("theta_o", self.theta_o, d.theta_o)?,
            phi: text("phi", self.phi, d.phi)?,
            midpoints: self.midpoints,
            roughness: self
                .roughness
                .map(|v| values_text("roughness", v))
                .transpose()?
                .unwrap_or_else(|| d.roughness.to_string()),
            alpha: self.alpha.map(|v| values_text("alpha", v)).transpose()?,
        };
        let g = spec.build().map_err(py_err)?;
        match self.phi_i {
            None => Ok(g),
            Some(_) if !allow_phi_i => Err(invalid(
                "phi_i is taken by eval and parity; this check evaluates at phi_i = 0",
            )),
            Some(v) => {
                let s = axis_text("phi_i", v)?;
                let ax = vkbrdf::grid::Axis::parse("phi-i", &s, self.midpoints, (0.0, 360.0))
                    .map_err(py_err)?;
                g.with_phi_i(ax).map_err(py_err)
            }
        }
    }
}

/// The model and grid of a request; `sweep` is a user file's (name, values) on the roughness axis.
fn request(
    model: &str,
    params: Option<&Bound<'_, PyDict>>,
    sweep: Option<(String, Bound<'_, PyAny>)>,
    grid: Grid,
    term: Option<&str>,
    rough_given: bool,
) -> PyResult<Request> {
    let set = settings(params)?;
    let sweep = sweep
        .map(|(name, v)| -> PyResult<(String, Vec<f64>)> {
            let text = values_text("sweep", &v)?;
            let vals = vkbrdf::grid::parse_sweep(&name, &text).map_err(py_err)?;
            Ok((name, vals))
        })
        .transpose()?;
    let m = vkbrdf::io::brdf::load_model(model, &set, sweep.as_ref().map(|(n, _)| n.as_str()))
        .map_err(py_err)?;
    let output = term
        .map(vkbrdf::model::terms::parse_term)
        .transpose()
        .map_err(py_err)?
        .unwrap_or(vkbrdf::model::terms::Output::Brdf);
    let grid = vkbrdf::io::brdf::fit_roughness(&m, output, grid, rough_given).map_err(py_err)?;
    let grid = vkbrdf::io::brdf::fit_grid(
        &m,
        grid,
        sweep.as_ref().map(|(n, v)| (n.as_str(), v.as_slice())),
    )
    .map_err(py_err)?;
    Ok(Request { model: m, grid })
}

/// Device memory a NumPy array views: the array's base object, so the memory (and the device it
/// belongs to) lives as long as the array does.
#[pyclass(module = "vkbrdf", frozen)]
struct DeviceMemory {
    arr: std::sync::Mutex<DeviceArray>,
}

impl DeviceMemory {
    /// Values held (0 when the lock is poisoned: never reused).
    fn len(&self) -> usize {
        self.arr.lock().map(|a| a.len()).unwrap_or(0)
    }
}

/// `values` as a NumPy array of `shape`, moved, not copied.
fn array_of<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, values)
        .reshape(IxDyn(shape))?
        .into_any())
}

/// An (N, 3) array of directions: float32 as it is, anything else as float64.
enum Dirs<'py> {
    F32(PyReadonlyArray2<'py, f32>),
    F64(PyArrayLike2<'py, f64, AllowTypeChange>),
}

impl<'py> Dirs<'py> {
    fn of(a: &Bound<'py, PyAny>) -> PyResult<Dirs<'py>> {
        if let Ok(x) = a.extract::<PyReadonlyArray2<'py, f32>>() {
            return Ok(Dirs::F32(x));
        }
        Ok(Dirs::F64(a.extract()?))
    }

    fn shape(&self) -> Vec<usize> {
        match self {
            Dirs::F32(x) => x.as_array().shape().to_vec(),
            Dirs::F64(x) => x.as_array().shape().to_vec(),
        }
    }

    /// The values in C order, copied only where the array is not contiguous.
    fn f32(&self) -> Option<Cow<'_, [f32]>> {
        match self {
            Dirs::F32(x) => Some(match x.as_slice() {
                Ok(v) => Cow::Borrowed(v),
                Err(_) => Cow::Owned(x.as_array().iter().copied().collect()),
            }),
            Dirs::F64(_) => None,
        }
    }

    fn f64(&self) -> Cow<'_, [f64]> {
        match self {
            Dirs::F32(x) => Cow::Owned(x.as_array().iter().map(|&v| v.into()).collect()),
            Dirs::F64(x) => match x.as_slice() {
                Ok(v) => Cow::Borrowed(v),
                Err(_) => Cow::Owned(x.as_array().iter().copied().collect()),
            },
        }
    }
}

/// The values of two direction arrays, float32 where both are (read where they lie when
/// contiguous), float64 otherwise.
enum Src<'s> {
    F32(Cow<'s, [f32]>, Cow<'s, [f32]>),
    F64(Cow<'s, [f64]>, Cow<'s, [f64]>),
}

impl Src<'_> {
    /// The pairs, checked and made unit length into f32 vectors.
    fn vectors(&self) -> vkbrdf::Result<vkbrdf::io::DirectionPairs> {
        match self {
            Src::F32(x, y) => vkbrdf::io::direction_pairs_split(x, y),
            Src::F64(x, y) => vkbrdf::io::direction_pairs_split(x, y),
        }
    }

    /// The values on the device: the pairs checked as they are copied there.
    fn eval_gpu(
        &self,
        ev: &vkbrdf::Evaluator,
        m: &Material,
        rough: &[[f32; 4]],
    ) -> vkbrdf::Result<Vec<f32>> {
        use vkbrdf::grid::PairArrays;
        Ok(match self {
            Src::F32(x, y) => ev.eval_pairs(m, &PairArrays::split(x, y)?, rough)?,
            Src::F64(x, y) => ev.eval_pairs(m, &PairArrays::split(x, y)?, rough)?,
        }
        .0
        .values)
    }

    /// The values on the device, written in place into `out` ([`vkbrdf::Evaluator::pairs_array`]).
    fn eval_gpu_in_place(
        &self,
        ev: &vkbrdf::Evaluator,
        m: &Material,
        rough: &[[f32; 4]],
        out: &mut DeviceArray,
    ) -> vkbrdf::Result<()> {
        use vkbrdf::grid::PairArrays;
        match self {
            Src::F32(x, y) => ev.eval_pairs_in_place(m, &PairArrays::split(x, y)?, rough, out)?,
            Src::F64(x, y) => ev.eval_pairs_in_place(m, &PairArrays::split(x, y)?, rough, out)?,
        };
        Ok(())
    }
}

/// A GPU evaluation's values: in a reused device array, a new one, or a host array.
enum Out {
    Reused,
    Device(DeviceArray),
    F32(Vec<f32>),
    F64(Vec<f64>),
}

/// `wi`, `wo` as (N, 3) arrays of one shape, within the memory budget.
fn direction_arrays<'py>(
    wi: &Bound<'py, PyAny>,
    wo: &Bound<'py, PyAny>,
) -> PyResult<(Dirs<'py>, Dirs<'py>, usize)> {
    let (a, b) = (Dirs::of(wi)?, Dirs::of(wo)?);
    let (sa, sb) = (a.shape(), b.shape());
    if sa != sb || sa[1] != 3 || sa[0] == 0 {
        return Err(invalid(format!(
            "wi and wo are (N, 3) arrays of one shape; got {sa:?} and {sb:?}"
        )));
    }
    // Checked before any copy: a broadcast view of 10⁹ rows costs nothing until copied.
    vkbrdf::grid::within_budget(&format!("{} direction pairs", sa[0]), sa[0] as u128 * 128)
        .map_err(py_err)?;
    Ok((a, b, sa[0]))
}

/// A NumPy array of `shape` over `owner`'s device memory, `owner` its base.
fn array_over_device<'py>(
    owner: Bound<'py, DeviceMemory>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut guard = owner
        .get()
        .arr
        .lock()
        .map_err(|_| PyRuntimeError::new_err("device memory lock poisoned"))?;
    let view = ArrayViewMutD::from_shape(IxDyn(shape), guard.values_mut())
        .map_err(|e| PyRuntimeError::new_err(format!("device array shape: {e}")))?;
    // SAFETY: the array's base is `owner`, which owns the mapped device memory `view` points into;
    // the mapping never moves or unmaps while the buffer lives, and the buffer lives until the
    // owner is collected, which NumPy defers until no array views it. The evaluator writes the
    // memory again only when no array views it (`PyEvaluator::plan`).
    let out = unsafe { PyArray::borrow_from_array(&view, owner.clone().into_any()) };
    drop(guard);
    Ok(out.into_any())
}

/// Where a GPU evaluation's values go.
enum Plan {
    /// Into a kept device array no NumPy array views any more, in place.
    Reuse(Py<DeviceMemory>),
    /// Into a new device array, in place, kept for the next evaluation of this size.
    Fresh,
    /// The library's evaluation into a fresh host array, moved into NumPy.
    Copy,
}

/// Device arrays an evaluator keeps for a sweep of one size: two, so that `f = ev.eval(...)` in a
/// loop finds one free while the previous result is still bound to `f`.
const KEPT_ARRAYS: usize = 2;

#[derive(Default)]
struct Kept {
    arrays: Vec<Py<DeviceMemory>>,
    last_len: usize,
}

/// A Vulkan evaluator: one device, its compiled pipelines and albedo tables.
///
/// Use it as a context manager (`with vkbrdf.Evaluator() as ev:`) or call `close()`; either
/// releases the device once no array returned by `eval` still views its memory.
#[pyclass(module = "vkbrdf", name = "Evaluator")]
struct PyEvaluator {
    inner: Option<Arc<Inner>>,
    backend: Backend,
    kept: std::sync::Mutex<Kept>,
}

impl PyEvaluator {
    /// The tests' gate, if this evaluator was made with one.
    fn gate(&self) -> PyResult<Arc<Gate>> {
        self.inner()?
            .gate
            .clone()
            .ok_or_else(|| invalid("this evaluator has no test gate (_test_gate=True)"))
    }

    fn inner(&self) -> PyResult<Arc<Inner>> {
        self.inner
            .clone()
            .ok_or_else(|| invalid("this Evaluator is closed"))
    }

    /// Where a GPU evaluation of `len` values goes: a kept device array no array views (refcount
    /// 1: only this list holds it), else a new one when this size repeats (a sweep), else the copy.
    fn plan(&self, py: Python<'_>, len: usize) -> Plan {
        let Ok(mut k) = self.kept.lock() else {
            return Plan::Copy;
        };
        let repeat = k.last_len == len;
        k.last_len = len;
        k.arrays.retain(|a| a.get().len() == len);
        // SAFETY: each pointer is a live object this list holds a reference to, read with the GIL.
        let free = k
            .arrays
            .iter()
            .find(|a| unsafe { pyo3::ffi::Py_REFCNT(a.as_ptr()) } == 1);
        if let Some(free) = free {
            return Plan::Reuse(free.clone_ref(py));
        }
        if repeat && k.arrays.len() < KEPT_ARRAYS {
            Plan::Fresh
        } else {
            Plan::Copy
        }
    }

    /// `eval` over angle arrays that are not evenly spaced: every (θi, θo, φ) combination as a
    /// direction record, in the grid's order, so the result has the grid's shape.
    #[allow(clippy::too_many_arguments)]
    fn eval_listed<'py>(
        &self,
        py: Python<'py>,
        inner: &Inner,
        backend: Backend,
        model: &str,
        axes: Axes<'_, 'py>,
        params: Option<&Bound<'py, PyDict>>,
        sweep: Option<(String, Bound<'py, PyAny>)>,
        term: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if axes.phi_i.is_some() {
            return Err(invalid(
                "phi_i takes evenly spaced theta_i, theta_o and phi (or use eval_points)",
            ));
        }
        let d = &EVAL_GRID;
        let ti = axis_values("theta_i", axes.theta_i, d.theta_i, axes.midpoints, 90.0)?;
        let to = axis_values("theta_o", axes.theta_o, d.theta_o, axes.midpoints, 90.0)?;
        let ph = axis_values("phi", axes.phi, d.phi, axes.midpoints, 360.0)?;
        let n = ti.len() * to.len() * ph.len();
        if n > MAX_LISTED_DIRECTIONS {
            return Err(invalid(format!(
                "{n} directions are over the {MAX_LISTED_DIRECTIONS} listed angles may give; use evenly spaced axes"
            )));
        }
        let roughness_only = Axes {
            theta_i: None,
            theta_o: None,
            phi: None,
            ..axes
        };
        let given = roughness_only.rough_given();
        let r = request(
            model,
            params,
            sweep,
            roughness_only.grid(d, false)?,
            term,
            given,
        )?;
        let rough = r.grid.tables().rough;
        let mut records = Vec::with_capacity(n * vkbrdf::grid::RECORD_WORDS);
        for &a in &ti {
            for &b in &to {
                for &c in &ph {
                    records.extend(vkbrdf::grid::record_f32(&vkbrdf::grid::record_deg(a, b, c)));
                }
            }
        }
        let shape = vec![rough.len(), ti.len(), to.len(), ph.len(), 3];
        let recs = &records;
        let out = interruptible(py, inner, |ev| {
            let m = prepared(ev, &r.model, term)?;
            let layout = vkbrdf::engine::Layout::Points(n);
            let wide: Vec<f64> = match backend {
                Backend::Cpu | Backend::CpuF64 => recs.iter().map(|&x| f64::from(x)).collect(),
                _ => Vec::new(),
            };
            Ok(match backend {
                Backend::Gpu => Out::F32(ev.eval_points(&m, recs, &rough)?.values),
                Backend::GpuF64 => {
                    let v = vkbrdf::engine::records_to_vectors(recs);
                    Out::F64(ev.eval_f64_vectors(&m, &v, &rough)?.values)
                }
                Backend::Cpu => {
                    Out::F32(vkbrdf::engine::try_eval_cpu_at(&m, &wide, layout, &rough)?)
                }
                Backend::CpuF64 => {
                    Out::F64(vkbrdf::engine::try_eval_cpu_at(&m, &wide, layout, &rough)?)
                }
            })
        })?;
        self.finish(py, out, None, &shape)
    }

    /// Keeps a new device array for the next evaluations of its size.
    fn keep(&self, mem: Py<DeviceMemory>) {
        if let Ok(mut k) = self.kept.lock() {
            k.arrays.push(mem);
        }
    }

    /// A GPU evaluation's values as a NumPy array of `shape`: over the reused or new device
    /// array (kept for the next evaluation of this size), or moved from the host array.
    fn finish<'py>(
        &self,
        py: Python<'py>,
        out: Out,
        reuse: Option<Py<DeviceMemory>>,
        shape: &[usize],
    ) -> PyResult<Bound<'py, PyAny>> {
        match out {
            Out::Reused => {
                let mem = reuse.ok_or_else(|| PyRuntimeError::new_err("reused memory missing"))?;
                array_over_device(mem.into_bound(py), shape)
            }
            Out::Device(arr) => {
                let mem = Bound::new(
                    py,
                    DeviceMemory {
                        arr: std::sync::Mutex::new(arr),
                    },
                )?;
                self.keep(mem.clone().unbind());
                array_over_device(mem, shape)
            }
            Out::F32(v) => array_of(py, v, shape),
            Out::F64(v) => array_of(py, v, shape),
        }
    }

    /// The device array a plan names, locked for the evaluation to write.
    fn with_reused<R>(
        reuse: &Option<Py<DeviceMemory>>,
        f: impl FnOnce(&mut DeviceArray) -> vkbrdf::Result<R>,
    ) -> vkbrdf::Result<R> {
        let mem = reuse
            .as_ref()
            .map(|m| m.get())
            .ok_or_else(|| vkbrdf::Error::invalid("device memory to reuse is missing"))?;
        let mut arr = mem
            .arr
            .lock()
            .map_err(|_| vkbrdf::Error::invalid("device memory lock poisoned"))?;
        f(&mut arr)
    }

    fn backend(&self, b: Option<&str>) -> PyResult<Backend> {
        b.map(|s| s.parse::<Backend>().map_err(py_err))
            .transpose()
            .map(|b| b.unwrap_or(self.backend))
    }
}

/// `model` resolved on `ev`, with one term's output instead of the whole BRDF when `term` names
/// one (`"d"`, `"pdf"`, …).
fn prepared(ev: &vkbrdf::Evaluator, model: &Model, term: Option<&str>) -> vkbrdf::Result<Material> {
    let m = ev.prepare(model)?;
    match term {
        None => Ok(m),
        Some(t) => m.with_output(vkbrdf::model::terms::parse_term(t)?),
    }
}

#[pymethods]
impl PyEvaluator {
    /// Opens a device: `device` is an index, a name substring, or None (a GPU if present, else a
    /// CPU device such as lavapipe); `backend` is the default of `eval` and `eval_points`: "gpu",
    /// "gpu-f64", "cpu" or "cpu-f64". `chunk_bytes` caps one dispatch's output (smaller chunks
    /// stop sooner on Ctrl-C); `cache_dir` keeps compiled shaders between sessions.
    #[new]
    #[pyo3(signature = (device=None, backend="gpu", chunk_bytes=None, cache_dir=None, validation=false, _test_gate=false))]
    fn new(
        py: Python<'_>,
        device: Option<&Bound<'_, PyAny>>,
        backend: &str,
        chunk_bytes: Option<usize>,
        cache_dir: Option<std::path::PathBuf>,
        validation: bool,
        _test_gate: bool,
    ) -> PyResult<Self> {
        let selector = match device {
            None => DeviceSelector::Auto,
            Some(d) => {
                let s = if let Ok(i) = d.extract::<usize>() {
                    i.to_string()
                } else {
                    d.extract::<String>()
                        .map_err(|_| invalid("device: an index, a name substring, or None"))?
                };
                s.parse::<DeviceSelector>().map_err(py_err)?
            }
        };
        let backend = backend.parse::<Backend>().map_err(py_err)?;
        let cancel = Arc::new(AtomicBool::new(false));
        let gate = _test_gate.then(|| Arc::new(Gate::default()));
        let on_progress: Option<vkbrdf::engine::ProgressFn> = gate.as_ref().map(|g| {
            let (g, c) = (g.clone(), cancel.clone());
            Arc::new(move |_: u64, _: u64| g.at_progress(&c)) as vkbrdf::engine::ProgressFn
        });
        let opts = EvalOptions {
            device: selector,
            validation,
            chunk_bytes,
            cache_dir,
            cancel: Some(cancel.clone()),
            on_progress,
            ..EvalOptions::default()
        };
        let ev = py
            .detach(|| vkbrdf::Evaluator::new(&opts))
            .map_err(py_err)?;
        Ok(PyEvaluator {
            inner: Some(Arc::new(Inner { ev, cancel, gate })),
            backend,
            kept: std::sync::Mutex::new(Kept::default()),
        })
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// Tests only (`_test_gate=True`): the next run stops after its first dispatch until
    /// `_test_open_gate()` or an interrupt.
    fn _test_arm_gate(&self) -> PyResult<()> {
        let g = self.gate()?;
        let mut st = g.state.lock().map_err(|_| invalid("gate poisoned"))?;
        *st = (true, false, false);
        Ok(())
    }

    /// Tests only: waits (the GIL released) until an armed run reaches its gate; False after
    /// `timeout` seconds.
    fn _test_wait_started(&self, py: Python<'_>, timeout: f64) -> PyResult<bool> {
        let g = self.gate()?;
        py.detach(|| {
            let st = g.state.lock().map_err(|_| invalid("gate poisoned"))?;
            let (st, _) = g
                .changed
                .wait_timeout_while(st, Duration::from_secs_f64(timeout.max(0.0)), |s| !s.1)
                .map_err(|_| invalid("gate poisoned"))?;
            Ok(st.1)
        })
    }

    /// Tests only: lets a run waiting at its gate go on.
    fn _test_open_gate(&self) -> PyResult<()> {
        let g = self.gate()?;
        let mut st = g.state.lock().map_err(|_| invalid("gate poisoned"))?;
        st.2 = true;
        g.changed.notify_all();
        Ok(())
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&mut self, _args: &Bound<'_, pyo3::types::PyTuple>) -> bool {
        self.close();
        false
    }

    /// Releases the device (after the last array viewing its memory is gone). Idempotent.
    fn close(&mut self) {
        self.inner = None;
        if let Ok(mut k) = self.kept.lock() {
            k.arrays.clear();
        }
    }

    /// Whether `close()` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.inner.is_none()
    }

    /// The open device: name, kind, driver, limits.
    #[getter]
    fn device<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.inner()?.ev.device())
    }

    /// Every Vulkan 1.2 device of this machine (the indices `device=` takes).
    fn devices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        devices(py)
    }

    fn __repr__(&self) -> String {
        match &self.inner {
            Some(i) => format!(
                "vkbrdf.Evaluator(device={:?}, backend={:?})",
                i.ev.device().name,
                self.backend.to_string()
            ),
            None => "vkbrdf.Evaluator(closed)".into(),
        }
    }

    /// A model over a grid: float32 `[roughness, theta_i, theta_o, phi, 3]` (with `phi_i`,
    /// `[roughness, phi_i, theta_i, theta_o, phi, 3]`); float64 from the f64 backends.
    ///
    /// Axes in degrees take "START:END:COUNT", a number, or an evenly spaced array;
    /// `roughness` (perceptual, α = r²) or `alpha` a list, array or range. `model` is a preset,
    /// terms ("d=ggx,g=smith-correlated,f=schlick") or a .brdf/.glsl path; `params` sets its
    /// parameters; `sweep=("name", values)` puts a user file's parameter on the roughness axis;
    /// `term` evaluates one term ("d", "g", "f", "diffuse", "specular", "pdf").
    #[pyo3(signature = (model="ue4", theta_i=None, theta_o=None, phi=None, roughness=None, alpha=None, *, phi_i=None, params=None, sweep=None, term=None, midpoints=false, backend=None))]
    #[allow(clippy::too_many_arguments)]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        theta_i: Option<&Bound<'py, PyAny>>,
        theta_o: Option<&Bound<'py, PyAny>>,
        phi: Option<&Bound<'py, PyAny>>,
        roughness: Option<&Bound<'py, PyAny>>,
        alpha: Option<&Bound<'py, PyAny>>,
        phi_i: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
        sweep: Option<(String, Bound<'py, PyAny>)>,
        term: Option<&str>,
        midpoints: bool,
        backend: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let backend = self.backend(backend)?;
        let axes = Axes {
            phi_i,
            midpoints,
            ..Axes::angles(theta_i, theta_o, phi, roughness, alpha)
        };
        if [theta_i, theta_o, phi]
            .iter()
            .any(|v| irregular(*v).is_some())
        {
            return self.eval_listed(py, &inner, backend, model, axes, params, sweep, term);
        }
        let r = axes.request(model, params, sweep, &EVAL_GRID, true, term)?;
        let shape: Vec<usize> = r.grid.shape().iter().map(|&n| n as usize).collect();
        let plan = match backend {
            Backend::Gpu => self.plan(py, r.grid.points() * 3),
            _ => Plan::Copy,
        };
        let reuse = match &plan {
            Plan::Reuse(mem) => Some(mem.clone_ref(py)),
            _ => None,
        };
        let out = interruptible(py, &inner, |ev| {
            let m = prepared(ev, &r.model, term)?;
            let g = &r.grid;
            Ok(match (backend, &plan) {
                (Backend::Gpu, Plan::Reuse(_)) => {
                    Self::with_reused(&reuse, |arr| ev.eval_in_place(&m, g, arr))?;
                    Out::Reused
                }
                (Backend::Gpu, Plan::Fresh) => match ev.device_array(g) {
                    Ok(mut arr) => {
                        ev.eval_in_place(&m, g, &mut arr)?;
                        Out::Device(arr)
                    }
                    // Memory the device cannot map for the whole grid: its chunked copy.
                    Err(vkbrdf::Error::Alloc { .. }) => Out::F32(ev.eval(&m, g)?.values),
                    Err(e) => return Err(e),
                },
                (Backend::Gpu, Plan::Copy) => Out::F32(ev.eval(&m, g)?.values),
                (Backend::GpuF64, _) => Out::F64(ev.eval_f64(&m, g)?.values),
                (Backend::Cpu, _) => {
                    Out::F32(vkbrdf::try_eval_cpu(&m, g, &vkbrdf::rounded_dirs(g))?)
                }
                (Backend::CpuF64, _) => {
                    Out::F64(vkbrdf::try_eval_cpu(&m, g, &vkbrdf::rounded_dirs(g))?)
                }
            })
        })?;
        self.finish(py, out, reuse, &shape)
    }

    /// A model at direction pairs: `wi`, `wo` are (N, 3) arrays in the local frame (z the normal,
    /// x the tangent; normalised if not unit). Returns `[roughness, N, 3]`, or `[N, 3]` with one
    /// roughness value (float64 from the f64 backends).
    #[pyo3(signature = (model, wi, wo, roughness=None, alpha=None, *, params=None, sweep=None, term=None, backend=None))]
    #[allow(clippy::too_many_arguments)]
    fn eval_points<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        roughness: Option<&Bound<'py, PyAny>>,
        alpha: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
        sweep: Option<(String, Bound<'py, PyAny>)>,
        term: Option<&str>,
        backend: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let backend = self.backend(backend)?;
        let (a, b, n) = direction_arrays(wi, wo)?;
        let src = match (a.f32(), b.f32()) {
            (Some(x), Some(y)) => Src::F32(x, y),
            _ => Src::F64(a.f64(), b.f64()),
        };
        let axes = Axes::angles(None, None, None, roughness, alpha);
        let r = axes.request(model, params, sweep, &EVAL_GRID, false, term)?;
        let rough = r.grid.tables().rough;
        let shape: Vec<usize> = if rough.len() == 1 {
            vec![n, 3]
        } else {
            vec![rough.len(), n, 3]
        };
        // On the device the values are written in place into a device array when this size
        // repeats (a loop over pairs of one count), as `eval` does for grids.
        let plan = match backend {
            Backend::Gpu => self.plan(py, n * rough.len() * 3),
            _ => Plan::Copy,
        };
        let reuse = match &plan {
            Plan::Reuse(mem) => Some(mem.clone_ref(py)),
            _ => None,
        };
        let src = &src;
        let out = interruptible(py, &inner, |ev| {
            let m = prepared(ev, &r.model, term)?;
            match (backend, &plan) {
                (Backend::Gpu, Plan::Reuse(_)) => {
                    Self::with_reused(&reuse, |arr| src.eval_gpu_in_place(ev, &m, &rough, arr))?;
                    return Ok(Out::Reused);
                }
                (Backend::Gpu, Plan::Fresh) => {
                    return match ev.pairs_array(n, rough.len()) {
                        Ok(mut arr) => {
                            src.eval_gpu_in_place(ev, &m, &rough, &mut arr)?;
                            Ok(Out::Device(arr))
                        }
                        // Memory the device cannot map for all the values: the chunked copy.
                        Err(vkbrdf::Error::Alloc { .. }) => {
                            Ok(Out::F32(src.eval_gpu(ev, &m, &rough)?))
                        }
                        Err(e) => Err(e),
                    };
                }
                (Backend::Gpu, Plan::Copy) => return Ok(Out::F32(src.eval_gpu(ev, &m, &rough)?)),
                _ => {}
            }
            let pairs = src.vectors()?;
            let v = &pairs.vectors;
            Ok(match backend {
                Backend::GpuF64 => Out::F64(ev.eval_f64_vectors(&m, v, &rough)?.values),
                Backend::CpuF64 => Out::F64(vkbrdf::engine::try_eval_cpu_vectors(&m, v, &rough)?),
                _ => Out::F32(vkbrdf::engine::try_eval_cpu_vectors(&m, v, &rough)?),
            })
        })?;
        self.finish(py, out, reuse, &shape)
    }

    /// GPU f32 against the f64 reference (the CPU twin, or a user file's f64 build) over a grid:
    /// the report as a dict (`max_rel_err`, `tolerance`, `pass`, ULP percentiles, worst points).
    #[pyo3(signature = (model="ue4", theta_i=None, theta_o=None, phi=None, roughness=None, alpha=None, *, phi_i=None, params=None, sweep=None, term=None, tolerance=None, midpoints=false))]
    #[allow(clippy::too_many_arguments)]
    fn parity<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        theta_i: Option<&Bound<'py, PyAny>>,
        theta_o: Option<&Bound<'py, PyAny>>,
        phi: Option<&Bound<'py, PyAny>>,
        roughness: Option<&Bound<'py, PyAny>>,
        alpha: Option<&Bound<'py, PyAny>>,
        phi_i: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
        sweep: Option<(String, Bound<'py, PyAny>)>,
        term: Option<&str>,
        tolerance: Option<f64>,
        midpoints: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let axes = Axes {
            phi_i,
            midpoints,
            ..Axes::angles(theta_i, theta_o, phi, roughness, alpha)
        };
        let r = axes.request(model, params, sweep, &EVAL_GRID, true, term)?;
        let rep = interruptible(py, &inner, |ev| {
            let m = prepared(ev, &r.model, term)?;
            let mut rep = vkbrdf::analysis::parity::run(ev, &m, &r.grid)?;
            if let Some(t) = tolerance {
                rep.tolerance = t;
                rep.pass = rep.pass_at(t);
            }
            Ok(rep)
        })?;
        to_py(py, &rep)
    }

    /// Fits `model`'s parameters to `data` (a measured file, or any model with `data_params`
    /// and `data_roughness`) on the device, as `vkbrdf fit` does: a dict with the fitted
    /// `params` (roughness included), `error`, `errors` under every metric, `command`, `notes`.
    /// `samples`: a count of pairs uniform in solid angle, or "bins" (MERL's own bins).
    #[pyo3(signature = (data, model="diffuse=lambert,d=ggx,g=smith-correlated,f=schlick", *, params=None, data_params=None, data_roughness=0.5, free=None, metric="low-log", samples=None, theta_max=90.0, starts=32, iterations=400, optimiser="lm"))]
    #[allow(clippy::too_many_arguments)]
    fn fit<'py>(
        &self,
        py: Python<'py>,
        data: &str,
        model: &str,
        params: Option<&Bound<'py, PyDict>>,
        data_params: Option<&Bound<'py, PyDict>>,
        data_roughness: f64,
        free: Option<Vec<String>>,
        metric: &str,
        samples: Option<&Bound<'py, PyAny>>,
        theta_max: f64,
        starts: usize,
        iterations: u64,
        optimiser: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let (set, samples) = match samples {
            None => (vkbrdf::fit::SampleSet::Uniform, 8192),
            Some(v) => match (v.extract::<usize>(), v.extract::<String>()) {
                (Ok(n), _) => (vkbrdf::fit::SampleSet::Uniform, n),
                (_, Ok(s)) if s == "bins" => (vkbrdf::fit::SampleSet::MerlBins, 1),
                _ => return Err(invalid("samples is a count of pairs or \"bins\"")),
            },
        };
        let ok = (1..=1 << 22).contains(&samples)
            && theta_max > 0.0
            && theta_max <= 90.0
            && (1..=256).contains(&starts)
            && (1..=100_000).contains(&iterations)
            && (0.0..=1.0).contains(&data_roughness);
        if !ok {
            return Err(invalid(
                "samples in 1..=4194304, theta_max in (0, 90], starts in 1..=256, iterations in 1..=100000, data_roughness in [0, 1]",
            ));
        }
        let opts = vkbrdf::fit::FitOptions {
            metric: metric.parse().map_err(py_err)?,
            samples,
            theta_max,
            starts,
            iterations,
            seed: 1,
            optimiser: optimiser.parse().map_err(py_err)?,
            sample_set: set,
        };
        let d =
            vkbrdf::io::brdf::load_model(data, &settings(data_params)?, None).map_err(py_err)?;
        let m = vkbrdf::io::brdf::load_model(model, &settings(params)?, None).map_err(py_err)?;
        let (fr, notes) = vkbrdf::fit::free_set(&m, free.as_deref()).map_err(py_err)?;
        let r = interruptible(py, &inner, |ev| {
            let pairs = set.pairs(opts.samples, opts.theta_max, opts.seed);
            let values = vkbrdf::fit::data_values(ev, &d, data_roughness, &pairs)?;
            let data = vkbrdf::fit::Data {
                name: &d.name,
                values: &values,
                pairs: &pairs,
            };
            vkbrdf::fit::fit(ev, data, &m, (&fr, notes.clone()), &opts)
        })?;
        to_py(py, &r)
    }

    /// The physical checks on the device: positivity census, reciprocity, and the white furnace
    /// (directional albedo E(μ) with its error bar from `replicas` scrambles of `samples`).
    #[pyo3(signature = (model="ue4", theta_i=None, theta_o=None, phi=None, roughness=None, alpha=None, *, params=None, sweep=None, samples=16384, replicas=16, seed=0x5eed, midpoints=false))]
    #[allow(clippy::too_many_arguments)]
    fn check<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        theta_i: Option<&Bound<'py, PyAny>>,
        theta_o: Option<&Bound<'py, PyAny>>,
        phi: Option<&Bound<'py, PyAny>>,
        roughness: Option<&Bound<'py, PyAny>>,
        alpha: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
        sweep: Option<(String, Bound<'py, PyAny>)>,
        samples: u32,
        replicas: u32,
        seed: u32,
        midpoints: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let s = Sampling {
            samples,
            replicas,
            seed,
        };
        s.validate().map_err(py_err)?;
        let axes = Axes {
            midpoints,
            ..Axes::angles(theta_i, theta_o, phi, roughness, alpha)
        };
        let r = axes.request(model, params, sweep, &EVAL_GRID, false, None)?;
        let rep = interruptible(py, &inner, |ev| {
            vkbrdf::analysis::physics::check(ev, &ev.prepare(&r.model)?, &r.grid, s)
        })?;
        to_py(py, &rep)
    }

    /// The stability suite: hard directions and parameter extremes on the device against the f64
    /// reference, with the properties each must keep. `models` is a list of model specs (default:
    /// every model of the suite, with the limit cases).
    #[pyo3(signature = (models=None, *, params=None))]
    fn stress<'py>(
        &self,
        py: Python<'py>,
        models: Option<Vec<String>>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let set = settings(params)?;
        let (list, all) = match models {
            None => (vkbrdf::analysis::stress::all_models(), true),
            Some(specs) => (
                specs
                    .iter()
                    .map(|s| vkbrdf::io::brdf::load_model(s, &set, None))
                    .collect::<vkbrdf::Result<Vec<_>>>()
                    .map_err(py_err)?,
                false,
            ),
        };
        let rep = interruptible(py, &inner, |ev| {
            vkbrdf::analysis::stress::run(ev, &list, all)
        })?;
        to_py(py, &rep)
    }

    /// What accuracy costs in time: every approximation axis's error against f64 and its GPU
    /// time, as a list of rows (the `vkbrdf cost` table). `model` (a user file) gives that file's
    /// precision rows instead of the catalogue's.
    #[pyo3(signature = (model=None, theta_i=None, theta_o=None, phi=None, roughness=None, alpha=None, *, params=None, quick=true))]
    #[allow(clippy::too_many_arguments)]
    fn cost<'py>(
        &self,
        py: Python<'py>,
        model: Option<&str>,
        theta_i: Option<&Bound<'py, PyAny>>,
        theta_o: Option<&Bound<'py, PyAny>>,
        phi: Option<&Bound<'py, PyAny>>,
        roughness: Option<&Bound<'py, PyAny>>,
        alpha: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
        quick: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let axes = Axes::angles(theta_i, theta_o, phi, roughness, alpha);
        let g = axes.grid(&COST_GRID, false)?;
        let file = match model {
            None => None,
            Some(spec) => {
                let m =
                    vkbrdf::io::brdf::load_model(spec, &settings(params)?, None).map_err(py_err)?;
                if !m.is_user() {
                    return Err(invalid(
                        "cost(model=...) takes a user file; the catalogue's report covers every preset and term (call cost() without a model)",
                    ));
                }
                Some(m)
            }
        };
        let rows = interruptible(py, &inner, |ev| match &file {
            None => vkbrdf::analysis::cost::report(ev, &g, quick),
            Some(m) => vkbrdf::analysis::cost::file_rows(
                ev,
                &ev.prepare(m)?,
                &g.clone().with_sweep(&[0.0])?,
                if quick { 3 } else { 5 },
            ),
        })?;
        to_py(py, &rows)
    }

    /// Throughput of one model on the device beside the CPU twin, with its counted flops and the
    /// fraction of the roofline measured in the same run (medians of `runs`).
    #[pyo3(signature = (model="ue4", theta_i=None, theta_o=None, phi=None, roughness=None, alpha=None, *, params=None, sweep=None, runs=3))]
    #[allow(clippy::too_many_arguments)]
    fn bench<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        theta_i: Option<&Bound<'py, PyAny>>,
        theta_o: Option<&Bound<'py, PyAny>>,
        phi: Option<&Bound<'py, PyAny>>,
        roughness: Option<&Bound<'py, PyAny>>,
        alpha: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
        sweep: Option<(String, Bound<'py, PyAny>)>,
        runs: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        if !(1..=100).contains(&runs) {
            return Err(invalid("runs must be in 1..=100"));
        }
        let axes = Axes::angles(theta_i, theta_o, phi, roughness, alpha);
        let r = axes.request(model, params, sweep, &BENCH_GRID, false, None)?;
        let rep = interruptible(py, &inner, |ev| {
            let roof = vkbrdf::analysis::bench::roofline(ev)?;
            vkbrdf::analysis::bench::bench(ev, &ev.prepare(&r.model)?, &r.grid, runs, roof)
        })?;
        to_py(py, &rep)
    }

    /// Pearson's χ² of a sampler's GPU samples against its density, for every ω_i × α, Šidák-
    /// corrected over the run at `significance`. ω_i is each `theta_i` in the x-z plane, or `wi`
    /// (x, y, z in the tangent frame); `alpha_y` pairs with `alpha` for "ggx-vndf-aniso" and
    /// "beckmann-ndf-aniso", `gamma` is "gtr"'s γ (default 2), `weight` "mix"'s (default 0.5).
    /// The tests run as one batch (`run_batch`: the host integrates while the device samples).
    /// Returns `{"device", "seconds", "pass", "rows"}`; each row has `gpu_s` and `integrals_s`.
    #[pyo3(signature = (sampler, theta_i=vec![15.0, 30.0, 80.0], alpha=vec![0.125, 0.5], *, alpha_y=None, gamma=None, weight=None, wi=None, samples=1_000_000, res=101, seed=7, significance=0.01, exact_integrals=false))]
    #[allow(clippy::too_many_arguments)]
    fn chi2<'py>(
        &self,
        py: Python<'py>,
        sampler: &Bound<'py, PyAny>,
        theta_i: Vec<f64>,
        alpha: Vec<f64>,
        alpha_y: Option<Vec<f64>>,
        gamma: Option<f64>,
        weight: Option<f64>,
        wi: Option<[f64; 3]>,
        samples: u64,
        res: usize,
        seed: u32,
        significance: f64,
        exact_integrals: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        let names: Vec<String> = match sampler.extract::<String>() {
            Ok(s) => vec![s],
            Err(_) => sampler
                .extract()
                .map_err(|_| invalid("sampler: a name or a list of names"))?,
        };
        let samplers = names
            .iter()
            .map(|s| s.parse::<Sampler>())
            .collect::<vkbrdf::Result<Vec<_>>>()
            .map_err(py_err)?;
        if !(significance > 0.0 && significance < 1.0) {
            return Err(invalid("significance must be in (0, 1)"));
        }
        vkbrdf::analysis::chi2::check_second_params(
            &samplers,
            &[
                ("alpha_y", "alpha_y", alpha_y.is_some()),
                ("gamma", "gamma", gamma.is_some()),
                ("weight", "weight", weight.is_some()),
            ],
        )
        .map_err(py_err)?;
        let pairs: Vec<(Sampler, Vec<[f64; 2]>)> = samplers
            .iter()
            .map(|&s| {
                Ok((
                    s,
                    test_params(s, &alpha, alpha_y.as_deref(), gamma, weight)?,
                ))
            })
            .collect::<vkbrdf::Result<_>>()
            .map_err(py_err)?;
        let dirs: Vec<[f64; 3]> = match wi {
            Some(w) => vec![w],
            None => theta_i
                .iter()
                .map(|&t| vkbrdf::analysis::chi2::incident(t))
                .collect::<vkbrdf::Result<_>>()
                .map_err(py_err)?,
        };
        let o = Chi2Options {
            samples,
            res,
            seed,
            significance,
            tests: dirs.len() * pairs.iter().map(|(_, p)| p.len()).sum::<usize>(),
            keep_cells: false,
            exact_integrals,
        };
        let t0 = Instant::now();
        let batch: Vec<vkbrdf::analysis::chi2::Chi2Test> = pairs
            .iter()
            .flat_map(|(s, ps)| {
                dirs.iter().flat_map(move |&wi| {
                    ps.iter()
                        .map(move |&params| vkbrdf::analysis::chi2::Chi2Test {
                            sampler: *s,
                            wi,
                            params,
                        })
                })
            })
            .collect();
        let rows = interruptible(py, &inner, |ev| {
            vkbrdf::analysis::chi2::run_batch(ev, &batch, &o)
        })?;
        chi2_result(py, &inner, t0, &rows)
    }

    /// Pearson's χ² of a catalogue model's whole-model sampler (its specular lobe's sampler with
    /// probability E_s/(E_s + E_rest), the lobes' albedos at ω_i, the cosine otherwise) for every
    /// roughness × θi, Šidák-corrected over the run. Each row's `model_sampler` holds the lobe,
    /// the weight and both albedos. Returns `{"device", "seconds", "pass", "rows"}`.
    #[pyo3(signature = (model="ue4", theta_i=vec![15.0, 30.0, 80.0], roughness=vec![0.35, 0.7], *, params=None, samples=1_000_000, res=101, seed=7, significance=0.01, exact_integrals=false))]
    #[allow(clippy::too_many_arguments)]
    fn chi2_model<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        theta_i: Vec<f64>,
        roughness: Vec<f64>,
        params: Option<&Bound<'py, PyDict>>,
        samples: u64,
        res: usize,
        seed: u32,
        significance: f64,
        exact_integrals: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.inner()?;
        if !(significance > 0.0 && significance < 1.0) {
            return Err(invalid("significance must be in (0, 1)"));
        }
        if roughness.iter().any(|&r| !(r > 0.0 && r <= 1.0)) {
            return Err(invalid("roughness values must be in (0, 1]"));
        }
        let m = vkbrdf::io::brdf::load_model(model, &settings(params)?, None).map_err(py_err)?;
        let material = vkbrdf::Material::new(&m).map_err(py_err)?;
        let rough = vkbrdf::grid::rough_values(&roughness, false);
        let o = Chi2Options {
            samples,
            res,
            seed,
            significance,
            tests: theta_i.len() * rough.len(),
            keep_cells: false,
            exact_integrals,
        };
        let t0 = Instant::now();
        let rows = interruptible(py, &inner, |ev| {
            let mut rows = Vec::new();
            for rv in &rough {
                for &t in &theta_i {
                    rows.push(vkbrdf::analysis::chi2::run_model(
                        ev, &material, *rv, t, &o, None,
                    )?);
                }
            }
            Ok(rows)
        })?;
        chi2_result(py, &inner, t0, &rows)
    }
}

/// An (n, 3) float32 array of directions.
type Vectors<'py> = Bound<'py, PyArray2<f32>>;

/// The sample set `fit` uses: `samples` direction pairs uniform in solid angle below
/// `theta_max` degrees (4-D R2 points shifted by `seed`), as two float32 arrays of shape
/// (samples, 3), ω_i and ω_o: what another optimiser needs to fit on the same samples.
#[pyfunction]
#[pyo3(signature = (samples=8192, theta_max=90.0, seed=1))]
fn fit_samples<'py>(
    py: Python<'py>,
    samples: usize,
    theta_max: f64,
    seed: u32,
) -> PyResult<(Vectors<'py>, Vectors<'py>)> {
    if !((1..=1 << 22).contains(&samples) && theta_max > 0.0 && theta_max <= 90.0) {
        return Err(invalid("samples in 1..=4194304, theta_max in (0, 90]"));
    }
    let p = vkbrdf::fit::sample_pairs(samples, theta_max, seed);
    let half =
        |o: usize| -> Vec<Vec<f32>> { p.chunks_exact(6).map(|c| c[o..o + 3].to_vec()).collect() };
    let wi = PyArray2::from_vec2(py, &half(0)).map_err(|e| invalid(e.to_string()))?;
    let wo = PyArray2::from_vec2(py, &half(3)).map_err(|e| invalid(e.to_string()))?;
    Ok((wi, wo))
}

/// Every Vulkan 1.2 device of this machine: index, name, kind, driver, limits.
#[pyfunction]
fn devices(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let list = py.detach(vkbrdf::vk::list_devices).map_err(py_err)?;
    to_py(py, &list)
}

/// The catalogue: every term family with its citation and parameters, the parameters with their
/// ranges, the presets, the one-term outputs and the samplers.
#[pyfunction]
fn models(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    to_py(py, &vkbrdf::analysis::catalogue())
}

/// A user file's parameters (name, kind, range, default) and the helpers its loading renamed.
#[pyfunction]
fn file_params<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let m = vkbrdf::io::brdf::read(&path).map_err(py_err)?;
    let u = m
        .user
        .as_ref()
        .ok_or_else(|| invalid(format!("{}: not a user file", path.display())))?;
    let out =
        serde_json::json!({"file": u.path, "params": u.brdf.params, "tolerance": m.tolerance()});
    to_py(py, &out)
}

/// How many Vulkan devices this process holds open (a closed Evaluator's device is released once
/// no array views its memory).
#[pyfunction]
fn open_devices() -> usize {
    vkbrdf::vk::open_devices()
}

/// Sets the memory budget in bytes that every size is checked against before it is allocated
/// (`None`: half of physical memory); returns the budget in force.
#[pyfunction]
#[pyo3(signature = (nbytes=None))]
fn set_memory_budget(nbytes: Option<u64>) -> u64 {
    vkbrdf::grid::set_memory_budget(nbytes.filter(|&b| b > 0));
    vkbrdf::grid::memory_budget()
}

#[pymodule]
fn _vkbrdf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(set_memory_budget, m)?)?;
    m.add_class::<PyEvaluator>()?;
    m.add_class::<DeviceMemory>()?;
    m.add_function(wrap_pyfunction!(devices, m)?)?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(file_params, m)?)?;
    m.add_function(wrap_pyfunction!(fit_samples, m)?)?;
    m.add_function(wrap_pyfunction!(open_devices, m)?)?;
    m.add("DeviceError", m.py().get_type::<DeviceError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
