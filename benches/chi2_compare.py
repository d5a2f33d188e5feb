"""χ² side by side: vkbrdf's `ev.chi2` (GGX VNDF, θi 30°, α 0.5, res 101: 101² cells) against
Mitsuba 3's `mitsuba.chi2.ChiSquareTest` (`roughconductor` GGX α 0.5 sampled by its visible
normals, θi 30°, res 101 on its `SphericalDomain`: 50 × 101 cells, each integrated by a fixed
4 × 4 rule), warm, in alternating rounds, medians per sample count. vkbrdf's integrals go to a
hundredth of each cell's sampling noise unless `--exact` keeps the certified 1e-7 path.

    python3 benches/chi2_compare.py [ROUNDS] [--exact] [--res N]

`--res N` sets vkbrdf's resolution (N² cells; default 101). The issue compares at an equal cell
count: `--res 71` (5,041 cells) against Mitsuba's 5,050.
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


def main():
    rounds = int(next((a for a in sys.argv[1:] if a.isdigit()), "3"))
    exact = "--exact" in sys.argv
    res = int(sys.argv[sys.argv.index("--res") + 1]) if "--res" in sys.argv else 101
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
            t0 = time.perf_counter()
            r = ev.chi2("ggx-vndf", theta_i=[30.0], alpha=[0.5], samples=n, res=res,
                        exact_integrals=exact)
            times[("vkbrdf", n)].append(time.perf_counter() - t0)
            verdicts[("vkbrdf", n)] = r["pass"]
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
