#!/usr/bin/env python3
"""vkbrdf against Mitsuba 3 on the same machine and grid: values and throughput.

The model is Mitsuba's `roughconductor` (GGX, separable Smith masking, exact conductor Fresnel with
gold's RGB eta and k), which is vkbrdf's `diffuse=none,d=ggx,g=smith-separable,f=conductor` with the
same eta and k. Mitsuba's `BSDF.eval` returns f_r * cos(theta_o); vkbrdf's values are multiplied by
cos(theta_o) before they are compared. Mitsuba runs its LLVM (CPU JIT, vectorised, all cores)
variant, one kernel launch per roughness value over every direction pair; vkbrdf's figures come
from `vkbrdf bench --json` on the same grid, run by this script beside Mitsuba's.

Usage (Mitsuba is not a vkbrdf dependency; install it in a virtual environment). Dr.Jit 1.5's LLVM
backend needs a libLLVM newer than Debian 12's LLVM 15 (which fails with "Cannot select:
fmaximum"), so run Python under the Mesa runtime (`cargo xtask mesa-runtime`), whose LLVM 19 it then
uses; `--runner target/mesa-runtime/run` runs vkbrdf there too (otherwise vkbrdf, a child process,
runs on the system's lavapipe):
    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install mitsuba numpy
    target/mesa-runtime/run /tmp/mi/bin/python benches/mitsuba_compare.py [--runner target/mesa-runtime/run]
"""

import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

EVAL_MODEL = "diffuse=none,d=ggx,g=smith-separable,f=conductor"
ETA = [0.183, 0.421, 1.373]
K = [3.424, 2.346, 1.770]


def axis(spec):
    """START:END:COUNT with both endpoints, or a list a,b,c, as vkbrdf parses it."""
    if ":" not in spec:
        return np.array([float(x) for x in spec.split(",")])
    a, b, n = spec.split(":")
    a, b, n = float(a), float(b), int(n)
    return np.array([a]) if n == 1 else np.linspace(a, b, n)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vkbrdf", default="target/release/vkbrdf")
    ap.add_argument("--runner", default=None, help="program to start vkbrdf with")
    ap.add_argument("--theta-i", default="0:90:90")
    ap.add_argument("--theta-o", default="0:90:90")
    ap.add_argument("--phi", default="0:360:180")
    ap.add_argument("--roughness", default="0.05:1:16")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", default=None, help="write the figures here")
    args = ap.parse_args()

    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        here = os.path.dirname(os.path.abspath(__file__))
        runtime = os.path.join(here, "..", "target", "mesa-runtime", "root", "usr", "lib",
                               "x86_64-linux-gnu", "libLLVM.so.19.1")
        found = [runtime] if os.path.exists(runtime) else sorted(
            glob.glob("/usr/lib/x86_64-linux-gnu/libLLVM-1[0-9].so.1"))
        if found:
            os.environ["DRJIT_LIBLLVM_PATH"] = os.path.normpath(found[-1])
    import drjit as dr
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")

    ti = np.radians(axis(args.theta_i))
    to = np.radians(axis(args.theta_o))
    ph = np.radians(axis(args.phi))
    rough = axis(args.roughness)
    # vkbrdf's order: [roughness][theta_i][theta_o][phi] (phi fastest); wi in the xz-plane.
    TI, TO, PH = np.meshgrid(ti, to, ph, indexing="ij")
    wi = np.stack([np.sin(TI), np.zeros_like(TI), np.cos(TI)], -1).reshape(-1, 3)
    wo = np.stack([np.sin(TO) * np.cos(PH), np.sin(TO) * np.sin(PH), np.cos(TO)], -1).reshape(-1, 3)
    dirs = wi.shape[0]
    points = dirs * len(rough)

    bsdf = mi.load_dict(
        {
            "type": "roughconductor",
            "distribution": "ggx",
            "alpha": 0.5,
            "eta": {"type": "rgb", "value": ETA},
            "k": {"type": "rgb", "value": K},
        }
    )
    params = mi.traverse(bsdf)
    si = dr.zeros(mi.SurfaceInteraction3f, dirs)
    si.wi = mi.Vector3f(wi[:, 0], wi[:, 1], wi[:, 2])
    wo_m = mi.Vector3f(wo[:, 0], wo[:, 1], wo[:, 2])
    ctx = mi.BSDFContext()

    def mitsuba_pass(keep):
        out = []
        t0 = time.perf_counter()
        for r in rough:
            # Opaque: one compiled kernel serves every roughness value.
            params["alpha.value"] = dr.opaque(mi.Float, float(r * r))
            params.update()
            v = bsdf.eval(ctx, si, wo_m)
            dr.eval(v)
            dr.sync_thread()
            if keep:
                out.append(np.array(v).T if np.array(v).shape[0] == 3 else np.array(v))
        return time.perf_counter() - t0, out

    mitsuba_pass(False)  # warm-up: JIT compilation
    times = [mitsuba_pass(False)[0] for _ in range(args.runs)]
    _, values = mitsuba_pass(True)
    mi_rate = points / statistics.median(times)

    prefix = [args.runner] if args.runner else []
    grid = ["--theta-i", args.theta_i, "--theta-o", args.theta_o, "--phi", args.phi,
            "--roughness", args.roughness]
    with tempfile.TemporaryDirectory() as tmp:
        npy = os.path.join(tmp, "v.npy")
        subprocess.run(prefix + [args.vkbrdf, "eval", "--model", EVAL_MODEL, "--set",
                                 "eta=" + ",".join(map(str, ETA)), "--set",
                                 "k=" + ",".join(map(str, K))] + grid + ["--out", npy],
                       check=True, stdout=subprocess.DEVNULL)
        ours = np.load(npy).reshape(len(rough), dirs, 3)
        bj = os.path.join(tmp, "b.json")
        subprocess.run(prefix + [args.vkbrdf, "bench", "--model", EVAL_MODEL, "--runs",
                                 str(args.runs), "--json", bj] + grid,
                       check=True, stdout=subprocess.DEVNULL)
        with open(bj) as f:
            bench = json.load(f)
    b = bench[0] if isinstance(bench, list) else bench
    cos_o = wo[:, 2].astype(np.float64)
    ref = np.stack(values).reshape(len(rough), dirs, 3).astype(np.float64)
    mine = ours.astype(np.float64) * cos_o[None, :, None]
    # Exactly at the horizon (theta = 90 degrees) vkbrdf returns 0 by convention (its cosines are
    # exactly 0 there), while Mitsuba sees cos(pi/2) = 6e-17 > 0 and returns the grazing limit: a
    # set of measure zero, left out of the comparison and counted.
    horizon = (np.isclose(TI, np.pi / 2) | np.isclose(TO, np.pi / 2)).reshape(-1)
    scale = np.maximum(np.abs(ref), 1e-3 * np.abs(ref).max())
    rel = (np.abs(mine - ref) / scale)[:, ~horizon, :]
    report = {
        "points": points,
        "mitsuba_version": mi.__version__,
        "mitsuba_variant": "llvm_ad_rgb",
        "mitsuba_evals_per_s": mi_rate,
        "vkbrdf_device": b["device"],
        "vkbrdf_driver": b.get("driver"),
        "vkbrdf_gpu_kernel_evals_per_s": b["gpu_evals_per_s"],
        "vkbrdf_gpu_end_to_end_evals_per_s": b["gpu_end_to_end_evals_per_s"],
        "vkbrdf_gpu_end_to_end_reused_evals_per_s": b.get("gpu_end_to_end_reused_evals_per_s"),
        "vkbrdf_cpu_f32_evals_per_s": b["cpu_f32_evals_per_s"],
        "horizon_points_left_out": int(horizon.sum()) * len(rough),
        "max_rel_diff": float(rel.max()),
        "p99_rel_diff": float(np.quantile(rel, 0.99)),
    }
    print(f"grid {points} points ({len(rough)} roughness values); Mitsuba {mi.__version__} llvm_ad_rgb, "
          f"vkbrdf on {b['device']}")
    print(f"Mitsuba roughconductor eval   {mi_rate:.3e}/s (median of {args.runs})")
    print(f"vkbrdf GPU kernel             {b['gpu_evals_per_s']:.3e}/s")
    print(f"vkbrdf GPU end to end         {b['gpu_end_to_end_evals_per_s']:.3e}/s")
    if "gpu_end_to_end_reused_evals_per_s" in b:
        print(f"  into a reused array         {b['gpu_end_to_end_reused_evals_per_s']:.3e}/s")
    print(f"vkbrdf CPU f32 twin           {b['cpu_f32_evals_per_s']:.3e}/s")
    print(f"values: max relative difference {rel.max():.2e}, 99th percentile "
          f"{np.quantile(rel, 0.99):.2e} (relative to max(|mitsuba|, 1e-3 of its maximum); "
          f"{int(horizon.sum()) * len(rough)} points exactly at the horizon left out)")
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f, indent=2)
        os.replace(tmp, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
