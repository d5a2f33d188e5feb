"""vkbrdf: evaluate and check BRDFs on a Vulkan device, from NumPy.

    import vkbrdf
    with vkbrdf.Evaluator() as ev:
        f = ev.eval("ue4", theta_i="0:90:91", theta_o="0:90:91", phi="0:360:180", roughness=[0.5])
        f.shape  # (1, 91, 91, 180, 3), float32

The module is the Rust library itself (no second implementation): the same models, grids,
kernels and checks as the `vkbrdf` command line, which gives the same values for the same request.
"""

from ._vkbrdf import (
    DeviceError,
    DeviceMemory,
    Evaluator,
    __version__,
    devices,
    file_params,
    fit_samples,
    models,
    open_devices,
    set_memory_budget,
)



def _fit_one(task):
    """One fit in this process, on its own evaluator: what `fit_many`'s `map` calls."""
    data, model, kwargs = task
    with Evaluator() as ev:
        return ev.fit(data, model, **kwargs)


def fit_many(data, models, map=map, **kwargs):
    """Fits every model in `models` to every material in `data` (lists of specs: measured files,
    presets, terms), one task per (material, model) pair through `map`: the built-in `map` runs
    them here one after another; an executor's `map` spreads them (`concurrent.futures`'
    `ProcessPoolExecutor(mp_context=multiprocessing.get_context("spawn")).map` — spawned, since a
    child forked from a process holding a Vulkan device inherits its driver's locks — or a Dask
    distributed ``Client``'s ``lambda f, xs: client.gather(client.map(f, xs))``), each worker
    opening its own `Evaluator`. `kwargs` go to
    `Evaluator.fit`. Returns the fits in (material, model) order."""
    tasks = [(d, m, kwargs) for d in data for m in models]
    return list(map(_fit_one, tasks))


__all__ = [
    "DeviceError",
    "DeviceMemory",
    "Evaluator",
    "__version__",
    "devices",
    "file_params",
    "fit_many",
    "fit_samples",
    "models",
    "open_devices",
    "set_memory_budget",
]
