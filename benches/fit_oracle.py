"""`vkbrdf fit` against another optimiser on the same samples: scipy's least_squares (trust-region
reflective, bounded, its own finite-difference Jacobian) from a dense scrambled-Sobol multistart in
the same free parameters' box, each model value from `Evaluator.eval_points` and the metric written
here in numpy from its published formula (Löw et al. 2012's log metric of the cosine-weighted
values). Prints, and with --md writes, the table of docs/fitting.md: each material × model, the
fitted error of `fit` (default options), the oracle's best, their ratio, and both times.

    python benches/fit_oracle.py --rgl ../shared/data/rgl --starts 32 --md /tmp/oracle.md

The issue's bar: `fit`'s error within 1 % of the oracle's best (ratio ≤ 1.01).
"""

import argparse
import json
import os
import sys
import time

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

import vkbrdf

MODELS = [
    "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick",
    "diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick",
    "ue4",
    "diffuse=ashikhmin-shirley,specular=ashikhmin-shirley",
]


def low_log(a, b, mu):
    """Per-value residuals of Löw's log metric: mean of their squares is the metric."""
    keep = np.isfinite(a) & np.isfinite(b) & (b >= 0)
    r = np.where(keep, np.log1p(a * mu) - np.log1p(np.where(keep, b, 0) * mu), 0.0)
    return r.ravel() / np.sqrt(max(keep.sum(), 1))


def box_value(f, t):
    """Free parameter `f` (fit's JSON `free` entry) at unit-box coordinates t."""
    t = np.clip(t, 0.0, 1.0)
    if f["log"]:
        return np.exp(np.log(f["lo"]) + t * (np.log(f["hi"]) - np.log(f["lo"])))
    return f["lo"] + t * (f["hi"] - f["lo"])


def oracle(ev, model, fixed, free, wi, wo, data, starts, seed):
    """The best low-log of least_squares from `starts` Sobol points of the unit box."""
    mu = wi[:, 2:3].astype(np.float64)
    dims = sum(f["channels"] for f in free)
    calls = [0]

    def values(x):
        params = dict(fixed)
        rough = 0.5
        k = 0
        for f in free:
            v = [float(box_value(f, x[k + c])) for c in range(f["channels"])]
            k += f["channels"]
            if f["name"] == "roughness":
                rough = v[0]
            else:
                params[f["name"]] = v if len(v) > 1 else v[0]
        calls[0] += 1
        out = ev.eval_points(model, wi, wo, roughness=[rough], params=params)
        return np.asarray(out, dtype=np.float64).reshape(-1, 3)

    def fun(x):
        return low_log(values(x), data, mu)

    pts = qmc.Sobol(dims, scramble=True, seed=seed).random(starts)
    best = np.inf
    for p in pts:
        x0 = 0.05 + 0.9 * p
        # The values are float32: a step of 1e-3 of the box keeps the differences above rounding.
        r = least_squares(
            fun, x0, bounds=(0.0, 1.0), method="trf", x_scale="jac", diff_step=1e-3, max_nfev=200
        )
        best = min(best, float(np.sum(r.fun**2)))
    return best, calls[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rgl", default=os.environ.get("VKBRDF_RGL_DIR", "../shared/data/rgl"))
    ap.add_argument("--files", nargs="*", help="only these file names")
    ap.add_argument("--models", nargs="*", default=MODELS)
    ap.add_argument("--starts", type=int, default=32, help="the oracle's starts")
    ap.add_argument("--theta-max", type=float, default=80.0)
    ap.add_argument("--samples", type=int, default=8192)
    ap.add_argument("--md", help="write the table here")
    ap.add_argument("--json", help="write the rows here")
    a = ap.parse_args()
    files = sorted(f for f in os.listdir(a.rgl) if f.endswith(".bsdf"))
    if a.files:
        files = [f for f in files if f in a.files]
    wi, wo = vkbrdf.fit_samples(a.samples, a.theta_max, 1)
    rows = []
    with vkbrdf.Evaluator() as ev:
        device = ev.device["name"] if isinstance(ev.device, dict) else str(ev.device)
        for fname in files:
            path = os.path.join(a.rgl, fname)
            data = np.asarray(ev.eval_points(path, wi, wo), dtype=np.float64).reshape(-1, 3)
            for model in a.models:
                # Metallic fixed at 0 where the model has it (the comparison).
                probe = ev.fit(path, model, theta_max=a.theta_max, samples=a.samples, starts=1, iterations=1)
                names = [f["name"] for f in probe["free"] if f["name"] != "metallic"]
                reads_metallic = any(f["name"] == "metallic" for f in probe["free"]) or "metallic" in " ".join(probe["notes"])
                fixed = {"metallic": 0.0} if reads_metallic else {}
                t0 = time.perf_counter()
                r = ev.fit(path, model, params=fixed, free=names, theta_max=a.theta_max, samples=a.samples)
                t_fit = time.perf_counter() - t0
                t0 = time.perf_counter()
                best, calls = oracle(ev, model, fixed, r["free"], wi, wo, data, a.starts, 0)
                t_oracle = time.perf_counter() - t0
                row = {
                    "material": fname,
                    "model": model,
                    "fit": r["error"],
                    "oracle": best,
                    "ratio": r["error"] / best,
                    "fit_s": r["seconds"],
                    "fit_wall_s": t_fit,
                    "oracle_s": t_oracle,
                    "oracle_evaluations": calls,
                    "fit_evaluations": r["evaluations"],
                    "fit_dispatches": r["dispatches"],
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
    lines = [
        f"| material | model | fit low-log | scipy best of {a.starts} | ratio | fit s | scipy s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['material']} | {r['model']} | {r['fit']:.4e} | {r['oracle']:.4e} | "
            f"{r['ratio']:.4f} | {r['fit_s']:.2f} | {r['oracle_s']:.0f} |"
        )
    worst = max(r["ratio"] for r in rows)
    lines.append("")
    lines.append(f"worst ratio {worst:.4f} over {len(rows)} fits on {device}")
    text = "\n".join(lines)
    print(text)
    if a.md:
        with open(a.md, "w") as f:
            f.write(text + "\n")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0 if worst <= 1.01 else 1


if __name__ == "__main__":
    sys.exit(main())
