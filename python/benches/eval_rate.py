"""`ev.eval` from Python against the Rust library's own end-to-end rate, on one warm device.

    python python/benches/eval_rate.py [--runs 7] [--json out.json]

The library's figures come from `ev.bench` (the same process, device and grid): kernel rate,
end to end into a fresh array (`Evaluator::eval`) and into a reused device array
(`Evaluator::eval_in_place`). Python's: a one-off `ev.eval`; a sweep that drops each result (the
kept device arrays, written in place); a sweep that keeps every result (the library's copy into a
fresh array, moved into NumPy). Fixed overhead: the same on a 4 x 4 x 4 grid. Medians.
"""

import argparse
import json
import statistics
import time

import vkbrdf

BENCH = dict(theta_i="0:90:90", theta_o="0:90:90", phi="0:360:180", roughness="0.05:1:16")
TINY = dict(theta_i="0:90:4", theta_o="0:90:4", phi="0:360:4", roughness=0.5)


def timed(f, runs):
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--model", default="ue4")
    ap.add_argument("--json")
    a = ap.parse_args()
    ev = vkbrdf.Evaluator()
    lib = ev.bench(a.model, runs=a.runs, **BENCH)
    n = lib["points"]
    ev.eval(a.model, **BENCH)  # warm: the pipeline is compiled
    one_off = timed(lambda: ev.eval(a.model, theta_i="0:90:89", theta_o="0:90:90",
                                    phi="0:360:180", roughness="0.05:1:16"), 1)
    f = None

    def sweep():
        nonlocal f
        f = ev.eval(a.model, **BENCH)

    sweep()
    sweep()
    swept = timed(sweep, a.runs)
    f = None
    kept = []
    keeping = timed(lambda: kept.append(ev.eval(a.model, **BENCH)), a.runs)
    del kept
    tiny_lib = ev.bench(a.model, runs=max(a.runs, 21), **TINY)
    tiny_lib_s = statistics.median(tiny_lib["samples"]["gpu_end_to_end_s"])
    tiny_py_s = timed(lambda: ev.eval(a.model, **TINY), 201)
    rows = {
        "device": lib["device"],
        "driver": lib["driver"],
        "points": n,
        "library_kernel_per_s": lib["gpu_evals_per_s"],
        "library_end_to_end_per_s": lib["gpu_end_to_end_evals_per_s"],
        "library_in_place_per_s": lib["gpu_end_to_end_reused_evals_per_s"],
        "python_one_off_per_s": (n - 180 * 90 * 16) / one_off,
        "python_sweep_per_s": n / swept,
        "python_keeping_per_s": n / keeping,
        "tiny_library_ms": tiny_lib_s * 1e3,
        "tiny_python_ms": tiny_py_s * 1e3,
    }
    base = rows["library_end_to_end_per_s"]
    print(f"{rows['device']} ({rows['driver']}), {a.model}, {n} points, medians of {a.runs}")
    for k in ("library_kernel_per_s", "library_end_to_end_per_s", "library_in_place_per_s",
              "python_one_off_per_s", "python_sweep_per_s", "python_keeping_per_s"):
        print(f"  {k:<28} {rows[k]:.3e}/s  {rows[k] / base:5.2f}x library end to end")
    print(f"  4x4x4 grid: library {rows['tiny_library_ms']:.3f} ms, python {rows['tiny_python_ms']:.3f} ms"
          f" (overhead {rows['tiny_python_ms'] - rows['tiny_library_ms']:+.3f} ms)")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    ev.close()


if __name__ == "__main__":
    main()
