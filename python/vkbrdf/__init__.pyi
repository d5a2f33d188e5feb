"""vkbrdf: evaluate and check BRDFs on a Vulkan device, from NumPy."""

from os import PathLike
from types import TracebackType
from typing import Any, Callable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: An angle axis in degrees: "START:END:COUNT", one number, or an evenly spaced 1-D array.
Axis = Union[str, float, Sequence[float], npt.NDArray[np.floating[Any]]]
#: Roughness or alpha values: a number, a list or array, or "START:END:COUNT".
Values = Union[str, float, Sequence[float], npt.NDArray[np.floating[Any]]]
#: Parameter values: a number, a bool, an RGB triple, or a list.
Params = Mapping[str, Union[float, bool, Sequence[float]]]
#: A user file's float parameter on the roughness axis: (name, values).
Sweep = Tuple[str, Values]

class DeviceError(RuntimeError):
    """A Vulkan failure: no loader or device, a lost device, a timeout, a refused allocation."""

class DeviceMemory:
    """Device memory an array returned by `Evaluator.eval` views (the array's `base`)."""

class Evaluator:
    """A Vulkan evaluator: one device, its compiled pipelines and albedo tables.

    Use it as a context manager or call `close()`; the device is released once no array returned
    by `eval` still views its memory. Every call releases the GIL while the device works, and
    Ctrl-C stops a long call before its next dispatch with `KeyboardInterrupt`.
    """

    def __init__(
        self,
        device: Union[int, str, None] = None,
        backend: str = "gpu",
        chunk_bytes: Optional[int] = None,
        cache_dir: Union[str, PathLike[str], None] = None,
        validation: bool = False,
    ) -> None:
        """Open a device: an index, a name substring, or None (a GPU if present, else a CPU
        device such as lavapipe). `backend` is the default of `eval` and `eval_points`: "gpu",
        "gpu-f64", "cpu" or "cpu-f64". `chunk_bytes` caps one dispatch's output; `cache_dir`
        keeps compiled shaders between sessions; `validation` turns on the Khronos layer."""
    def __enter__(self) -> "Evaluator": ...
    def __exit__(
        self,
        exc_type: Optional[type],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> bool: ...
    def close(self) -> None:
        """Release the device (after the last array viewing its memory is gone). Idempotent."""
    @property
    def closed(self) -> bool:
        """Whether `close()` was called."""
    @property
    def device(self) -> dict[str, Any]:
        """The open device: name, kind, driver, limits."""
    def devices(self) -> list[dict[str, Any]]:
        """Every Vulkan 1.2 device of this machine (the indices `device=` takes)."""
    def eval(
        self,
        model: str = "ue4",
        theta_i: Optional[Axis] = None,
        theta_o: Optional[Axis] = None,
        phi: Optional[Axis] = None,
        roughness: Optional[Values] = None,
        alpha: Optional[Values] = None,
        *,
        phi_i: Optional[Axis] = None,
        params: Optional[Params] = None,
        sweep: Optional[Sweep] = None,
        term: Optional[str] = None,
        midpoints: bool = False,
        backend: Optional[str] = None,
    ) -> npt.NDArray[Any]:
        """A model over a grid: float32 `[roughness, theta_i, theta_o, phi, 3]` (with `phi_i`,
        `[roughness, phi_i, theta_i, theta_o, phi, 3]`); float64 from "cpu-f64" and "gpu-f64".

        Defaults are the CLI's: theta 0:90:91, phi 0:360:180 (180 is the mirror plane),
        roughness 0.05:1:16 (perceptual, alpha = r^2). `model` is a preset ("ue4"), terms
        ("d=ggx,g=smith-correlated,f=schlick") or a .brdf/.glsl path; `term` evaluates one term
        ("d", "g", "f", "diffuse", "specular", "pdf"). On the GPU a sweep of one grid size
        writes into device memory the array views, without a copy."""
    def eval_points(
        self,
        model: str,
        wi: npt.ArrayLike,
        wo: npt.ArrayLike,
        roughness: Optional[Values] = None,
        alpha: Optional[Values] = None,
        *,
        params: Optional[Params] = None,
        sweep: Optional[Sweep] = None,
        term: Optional[str] = None,
        backend: Optional[str] = None,
    ) -> npt.NDArray[Any]:
        """A model at direction pairs: `wi`, `wo` are (N, 3) in the local frame (z the normal, x
        the tangent), normalised if not unit. Returns `[roughness, N, 3]`, or `[N, 3]` with one
        roughness value."""
    def parity(
        self,
        model: str = "ue4",
        theta_i: Optional[Axis] = None,
        theta_o: Optional[Axis] = None,
        phi: Optional[Axis] = None,
        roughness: Optional[Values] = None,
        alpha: Optional[Values] = None,
        *,
        phi_i: Optional[Axis] = None,
        params: Optional[Params] = None,
        sweep: Optional[Sweep] = None,
        term: Optional[str] = None,
        tolerance: Optional[float] = None,
        midpoints: bool = False,
    ) -> dict[str, Any]:
        """GPU f32 against the f64 reference over a grid: `max_rel_err`, `tolerance`, `pass`,
        ULP percentiles and the worst points."""
    def check(
        self,
        model: str = "ue4",
        theta_i: Optional[Axis] = None,
        theta_o: Optional[Axis] = None,
        phi: Optional[Axis] = None,
        roughness: Optional[Values] = None,
        alpha: Optional[Values] = None,
        *,
        params: Optional[Params] = None,
        sweep: Optional[Sweep] = None,
        samples: int = 16384,
        replicas: int = 16,
        seed: int = 0x5EED,
        midpoints: bool = False,
    ) -> dict[str, Any]:
        """Positivity census, reciprocity and the white furnace: directional albedo E(mu) per
        roughness with its error bar (`albedo` rows: `roughness`, `alpha`, `theta_o`, `mu`,
        `albedo` and `albedo_err` per channel) and `pass`."""
    def fit(
        self,
        data: str,
        model: str = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick",
        *,
        params: Optional[Params] = None,
        data_params: Optional[Params] = None,
        data_roughness: float = 0.5,
        free: Optional[Sequence[str]] = None,
        metric: str = "low-log",
        samples: Union[int, str] = 8192,
        theta_max: float = 90.0,
        starts: int = 32,
        iterations: int = 400,
        optimiser: str = "lm",
    ) -> dict[str, Any]:
        """Fits `model`'s parameters to `data` (a measured file, or a model) on the device, as
        `vkbrdf fit`: `params` (roughness included), `error`, `errors` under every metric,
        `command`, `notes`, `evaluations`, `dispatches`, `seconds`. `optimiser`: "lm"
        (Levenberg-Marquardt, batched) or "nelder-mead"; `samples`: a count, or "bins" (MERL's
        own bins, each counted once)."""
    def stress(
        self,
        models: Optional[Sequence[str]] = None,
        *,
        params: Optional[Params] = None,
    ) -> dict[str, Any]:
        """The stability suite: hard directions and parameter extremes against the f64
        reference; default every model of the suite with its limit cases."""
    def cost(
        self,
        model: Optional[str] = None,
        theta_i: Optional[Axis] = None,
        theta_o: Optional[Axis] = None,
        phi: Optional[Axis] = None,
        roughness: Optional[Values] = None,
        alpha: Optional[Values] = None,
        *,
        params: Optional[Params] = None,
        quick: bool = True,
    ) -> list[dict[str, Any]]:
        """What accuracy costs in time: each approximation's error against f64 and its GPU time
        (the `vkbrdf cost` rows); `model` (a user file) gives that file's precision rows."""
    def bench(
        self,
        model: str = "ue4",
        theta_i: Optional[Axis] = None,
        theta_o: Optional[Axis] = None,
        phi: Optional[Axis] = None,
        roughness: Optional[Values] = None,
        alpha: Optional[Values] = None,
        *,
        params: Optional[Params] = None,
        sweep: Optional[Sweep] = None,
        runs: int = 3,
    ) -> dict[str, Any]:
        """Throughput on the device beside the CPU twin, counted flops and the fraction of the
        roofline measured in the same run (medians of `runs`; per-run figures in `samples`)."""
    def chi2(
        self,
        sampler: Union[str, Sequence[str]],
        theta_i: Sequence[float] = (15.0, 30.0, 80.0),
        alpha: Sequence[float] = (0.125, 0.5),
        *,
        alpha_y: Optional[Sequence[float]] = None,
        gamma: Optional[float] = None,
        weight: Optional[float] = None,
        wi: Optional[Tuple[float, float, float]] = None,
        samples: int = 1_000_000,
        res: int = 101,
        seed: int = 7,
        significance: float = 0.01,
        exact_integrals: bool = False,
    ) -> dict[str, Any]:
        """Pearson's chi-square of a sampler's GPU samples against its density for every
        omega_i x alpha, Sidak-corrected: `{"device", "seconds", "pass", "rows"}`. omega_i is each
        theta_i in the x-z plane, or `wi`; `alpha_y` pairs with `alpha` for "ggx-vndf-aniso" and
        "beckmann-ndf-aniso"; `gamma` is "gtr"'s (default 2), `weight` "mix"'s (default 0.5).
        Each cell's integral is computed to a hundredth of its sampling noise at `samples`, or to
        1e-7 with `exact_integrals`. Several samplers, theta_i and alpha run as one batch (the
        host integrates while the device samples); each row has its `gpu_s` and `integrals_s`."""

def devices() -> list[dict[str, Any]]:
    """Every Vulkan 1.2 device of this machine: index, name, kind, driver, limits."""

def models() -> dict[str, Any]:
    """The catalogue: term families with citations and parameters, parameter ranges, presets,
    one-term outputs and samplers."""

def file_params(path: Union[str, PathLike[str]]) -> dict[str, Any]:
    """A user file's parameters (name, kind, range, default) and its parity tolerance."""

def fit_samples(
    samples: int = 8192, theta_max: float = 90.0, seed: int = 1
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """The sample set `fit` uses: ω_i and ω_o, each (samples, 3) float32, uniform in solid angle
    below `theta_max` degrees."""

def fit_many(
    data: Sequence[str],
    models: Sequence[str],
    map: Callable[..., Any] = ...,
    **kwargs: Any,
) -> list[dict[str, Any]]:
    """Every model fitted to every material, one task per pair through `map` (the built-in map, an
    executor's, or a Dask ``Client``'s), each worker with its own Evaluator."""

def open_devices() -> int:
    """How many Vulkan devices this process holds open."""

def set_memory_budget(nbytes: Optional[int] = None) -> int:
    """Sets the memory budget every size is checked against before it is allocated (None: half of
    physical memory); a size over it raises MemoryError. Returns the budget in force."""
