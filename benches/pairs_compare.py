#!/usr/bin/env python3
"""Direction pairs numpy to numpy: vkbrdf's `ev.eval_points` against Mitsuba 3's `bsdf.eval`.

The same N random f32 hemisphere pairs, GGX conductor (Mitsuba's `roughconductor`, vkbrdf's
`diffuse=none,d=ggx,g=smith-separable,f=conductor` with gold's eta and k), α 0.3, warm, in
alternating rounds, each run after a 0.1 s pause; prints the medians and the largest relative difference of the values
(Mitsuba's include cos θo). The anisotropic row is vkbrdf's anisotropy 0.5 on the same pairs.
`--measured FILE` compares an RGL-EPFL `.bsdf` instead: vkbrdf's reconstruction of the file against
Mitsuba 3's `measured` plugin on the same pairs (#32's "RGL ≥ 2× Mitsuba" figure).
Mitsuba is not a vkbrdf dependency: install it beside the wheel; Dr.Jit's LLVM backend needs a
libLLVM newer than Debian 12's (DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so with
Debian's libllvm19).
    python3 benches/pairs_compare.py [--pairs 4000000] [--rounds 5] [--measured FILE.bsdf]
"""

import argparse
import statistics
import time

import numpy as np
import vkbrdf

MODEL = "diffuse=none,d=ggx,g=smith-separable,f=conductor"
PARAMS = {"eta": [0.183, 0.421, 1.373], "k": [3.424, 2.346, 1.770]}


def hemisphere(rng, n):
    u = rng.random((n, 2))
    z = u[:, 0]
    r = np.sqrt(1 - z * z)
    p = 2 * np.pi * u[:, 1]
    return np.stack([r * np.cos(p), r * np.sin(p), z], 1).astype(np.float32)


# Dr.Jit's worker threads spin for a while after a job: a run started at once after Mitsuba's
# shares the cores with them (vkbrdf's χ² test took 1.8x its time so), so every timed run, either
# tool's, starts after this pause.
SETTLE_S = 0.1


def timed(f):
    time.sleep(SETTLE_S)
    t = time.perf_counter()
    v = f()
    return time.perf_counter() - t, v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=4_000_000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--measured", default=None, help="an RGL-EPFL .bsdf file instead of the GGX conductor")
    a = ap.parse_args()
    rng = np.random.default_rng(1)
    wi, wo = hemisphere(rng, a.pairs), hemisphere(rng, a.pairs)
    ev = vkbrdf.Evaluator()
    if a.measured:
        runs = {"vkbrdf eval_points": lambda: ev.eval_points(a.measured, wi, wo)}
    else:
        runs = {
            "vkbrdf eval_points": lambda: ev.eval_points(MODEL, wi, wo, alpha=[0.3], params=PARAMS),
            "vkbrdf eval_points, anisotropy 0.5": lambda: ev.eval_points(
                MODEL, wi, wo, alpha=[0.3], params={**PARAMS, "anisotropy": 0.5}
            ),
        }
    try:
        import drjit as dr
        import mitsuba as mi

        mi.set_variant("llvm_ad_rgb")
        if a.measured:
            bsdf = mi.load_dict({"type": "measured", "filename": a.measured})
        else:
            bsdf = mi.load_dict({
                "type": "roughconductor", "distribution": "ggx", "alpha": 0.3,
                "eta": {"type": "rgb", "value": PARAMS["eta"]},
                "k": {"type": "rgb", "value": PARAMS["k"]},
            })

        def mitsuba():
            si = dr.zeros(mi.SurfaceInteraction3f)
            si.wi = mi.Vector3f(wi.T)
            return np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(wo.T)))

        runs["Mitsuba 3 bsdf.eval (llvm_ad_rgb)"] = mitsuba
    except Exception as e:  # Mitsuba is optional
        print(f"(no Mitsuba: {e})")
    values = {k: f() for k, f in runs.items()}  # warm-up: compile, first touch
    times = {k: [] for k in runs}
    names = list(runs)
    for r in range(a.rounds):
        for j in range(len(names)):
            k = names[(r + j) % len(names)]
            t, values[k] = timed(runs[k])
            times[k].append(t)
    print(f"{a.pairs} pairs, {a.rounds} alternating rounds, device {ev.device['name']}")
    for k, t in times.items():
        m = statistics.median(t)
        print(f"{k:40s} median {m:.4f} s  best {min(t):.4f} s  {a.pairs / m:.3e} pairs/s")
    mk = "Mitsuba 3 bsdf.eval (llvm_ad_rgb)"
    if mk in values:
        ours = values["vkbrdf eval_points"] * wo[:, 2:3]
        theirs = values[mk].T if values[mk].shape[0] == 3 else values[mk]
        if a.measured:
            # Mitsuba keeps an out-of-gamut spectrum's negative RGB, which vkbrdf (as powitacq)
            # clips; values under 1e-4 of the largest are judged absolutely (docs/measured.md).
            theirs = np.maximum(theirs, 0.0)
            ok = theirs > 1e-4 * theirs.max()
            rel = np.abs(ours[ok] - theirs[ok]) / theirs[ok]
            print(f"relative difference p99 {np.quantile(rel, 0.99):.2e}, largest {rel.max():.2e}")
        else:
            ok = theirs > 1e-6
            print("largest relative difference", np.max(np.abs(ours[ok] - theirs[ok]) / theirs[ok]))


if __name__ == "__main__":
    main()
