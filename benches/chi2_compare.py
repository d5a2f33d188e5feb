"""χ² side by side: vkbrdf's `ev.chi2` (GGX VNDF, θi 30°, α 0.5, res 101: 101² cells) against
Mitsuba 3's `mitsuba.chi2.ChiSquareTest` (`roughconductor` GGX α 0.5 sampled by its visible
normals, θi 30°, res 101 on its `SphericalDomain`: 50 × 101 cells, each integrated by a fixed
4 × 4 rule), warm, in alternating rounds (each run after a 0.1 s pause), medians per sample
count. vkbrdf's integrals go to a hundredth of each cell's sampling noise unless `--exact` keeps
the certified 1e-7 path.

    python3 benches/chi2_compare.py [ROUNDS] [--exact] [--res N] [--batch]

`--res N` sets vkbrdf's resolution (N² cells; default 101). The issue compares at an equal cell
count: `--res 71` (5,041 cells) against Mitsuba's 5,050. `--batch` runs the 64-test batch instead:
GGX and Beckmann, visible and full NDF, × θi {10, 40, 70, 85}° × α {0.05, 0.2, 0.5, 1}, 10⁶
samples each, in one `ev.chi2` call against Mitsuba running the same 64 tests (`roughconductor`,
`sample_visible` true/false) in a loop.
    (Mitsuba's LLVM variant: DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so)
"""

import math
import statistics
import sys
import time

import mitsuba as mi
import vkbrdf

mi.set_variant("llvm_ad_rgb")
from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain  # noqa: E402

COUNTS = [1_000_000, 10_000_000, 100_000_000]
# Dr.Jit's worker threads spin for a while after a job: a run started at once after Mitsuba's
# shares the cores with them (vkbrdf's 10⁶-sample test took 1.8x its time so), so every timed
# run, either tool's, starts after this pause.
SETTLE_S = 0.1


BATCH_THETA = [10.0, 40.0, 70.0, 85.0]
BATCH_ALPHA = [0.05, 0.2, 0.5, 1.0]
BATCH_SAMPLERS = [("ggx-vndf", "ggx", True), ("ggx-ndf", "ggx", False),
                  ("beckmann-vndf", "beckmann", True), ("beckmann-ndf", "beckmann", False)]


def mitsuba_batch():
    """The 64 tests in a loop, as a Mitsuba user runs them: (seconds, passed)."""
    time.sleep(SETTLE_S)
    t0 = time.perf_counter()
    passed = 0
    for _, dist, visible in BATCH_SAMPLERS:
        for theta in BATCH_THETA:
            t = math.radians(theta)
            wi = [math.sin(t), 0.0, math.cos(t)]
            for alpha in BATCH_ALPHA:
                sample, pdf = BSDFAdapter("roughconductor", {
                    "type": "roughconductor", "alpha": alpha, "distribution": dist,
                    "sample_visible": visible}, wi=wi)
                c = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3,
                                  sample_count=1_000_000, res=101)
                passed += bool(c.run(quiet=True))
    return time.perf_counter() - t0, passed


def batch(rounds, res, exact):
    ev = vkbrdf.Evaluator()
    names = [s for s, _, _ in BATCH_SAMPLERS]

    def ours():
        time.sleep(SETTLE_S)
        t0 = time.perf_counter()
        r = ev.chi2(names, theta_i=BATCH_THETA, alpha=BATCH_ALPHA, samples=1_000_000, res=res,
                    exact_integrals=exact)
        rows = r["rows"]
        return (time.perf_counter() - t0, sum(x["pass"] for x in rows),
                sum(x["gpu_s"] for x in rows), sum(x["integrals_s"] for x in rows))

    ours()
    mitsuba_batch()
    v, m = [], []
    for _ in range(rounds):
        v.append(ours())
        m.append(mitsuba_batch())
    vt = statistics.median(x[0] for x in v)
    mt = statistics.median(x[0] for x in m)
    print(f"device: {ev.device['name']}; {rounds} alternating rounds, medians; 64 tests of 10⁶ "
          f"samples; vkbrdf res {res} ({res * res} cells) in one call, Mitsuba res 101 "
          f"(5050 cells) in a loop")
    print("| | Mitsuba 3 | vkbrdf | vkbrdf / Mitsuba speed |")
    print("|---|---|---|---|")
    print(f"| 64 tests | {mt:.3f} s ({m[-1][1]} pass) | {vt:.3f} s ({v[-1][1]} pass) | "
          f"{mt / vt:.2f}× |")
    print(f"| per test | {1e3 * mt / 64:.1f} ms | {1e3 * vt / 64:.1f} ms "
          f"(sampling {1e3 * statistics.median(x[2] for x in v) / 64:.1f} ms, integrals "
          f"{1e3 * statistics.median(x[3] for x in v) / 64:.1f} ms, overlapped) | |")


def main():
    rounds = int(next((a for a in sys.argv[1:] if a.isdigit()), "3"))
    exact = "--exact" in sys.argv
    res = int(sys.argv[sys.argv.index("--res") + 1]) if "--res" in sys.argv else 101
    if "--batch" in sys.argv:
        batch(rounds, res, exact)
        return
    t = math.radians(30.0)
    wi = [math.sin(t), 0.0, math.cos(t)]
    sample, pdf = BSDFAdapter("roughconductor", {"type": "roughconductor", "alpha": 0.5,
                                                 "distribution": "ggx"}, wi=wi)
    ev = vkbrdf.Evaluator()
    times = {(k, n): [] for k in ("vkbrdf", "mitsuba") for n in COUNTS}
    verdicts = {}
    # Warm both (compilation, JIT).
    ev.chi2("ggx-vndf", theta_i=[30.0], alpha=[0.5], samples=COUNTS[0], res=res,
            exact_integrals=exact)
    ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=COUNTS[0],
                  res=101).run(quiet=True)
    for _ in range(rounds):
        for n in COUNTS:
            time.sleep(SETTLE_S)
            t0 = time.perf_counter()
            r = ev.chi2("ggx-vndf", theta_i=[30.0], alpha=[0.5], samples=n, res=res,
                        exact_integrals=exact)
            times[("vkbrdf", n)].append(time.perf_counter() - t0)
            verdicts[("vkbrdf", n)] = r["pass"]
            time.sleep(SETTLE_S)
            t0 = time.perf_counter()
            c = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=n,
                              res=101)
            ok = c.run(quiet=True)
            times[("mitsuba", n)].append(time.perf_counter() - t0)
            verdicts[("mitsuba", n)] = bool(ok)
    print(f"device: {ev.device['name']}; "
          f"{rounds} alternating rounds, medians; vkbrdf res {res} ({res * res} cells), "
          f"Mitsuba res 101 (5050 cells); vkbrdf integrals: "
          f"{'exact (1e-7)' if exact else 'to the sampling noise'}")
    print("| samples | Mitsuba 3 | vkbrdf | vkbrdf / Mitsuba speed |")
    print("|---|---|---|---|")
    for n in COUNTS:
        m = statistics.median(times[("mitsuba", n)])
        v = statistics.median(times[("vkbrdf", n)])
        print(f"| {n:.0e} | {m:.3f} s ({'pass' if verdicts[('mitsuba', n)] else 'FAIL'}) | "
              f"{v:.3f} s ({'pass' if verdicts[('vkbrdf', n)] else 'FAIL'}) | {m / v:.2f}× |")


if __name__ == "__main__":
    main()
