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
    models,
    open_devices,
    set_memory_budget,
)

__all__ = [
    "DeviceError",
    "DeviceMemory",
    "Evaluator",
    "__version__",
    "devices",
    "file_params",
    "models",
    "open_devices",
    "set_memory_budget",
]
