#!/usr/bin/env python3
"""Two vkbrdf setups side by side: `vkbrdf bench` runs alternating A and B, medians and ratios.

On a shared machine one figure can move by 2x within minutes, so a single A-then-B comparison says
little. This runs N pairs, swapping the order in every other pair (A B, B A, A B, ...) so that
drift falls on both sides alike, and reports per model: each side's median kernel rate and roofline
fraction, the median and range of the per-pair ratio B/A, and in how many pairs B was faster; and
the same ratio for the end to end into a reused device array (in place). It is the protocol behind
benches/NOTES.md's A/B figures.

A side is the command that starts vkbrdf. The defaults compare the system's lavapipe with Mesa 26
from `cargo xtask mesa-runtime` (fetched first if missing); two builds compare the same way:
    python3 benches/ab_compare.py --pairs 11
    python3 benches/ab_compare.py --a "/tmp/old/vkbrdf" --b "target/release/vkbrdf" --pairs 7
    python3 benches/ab_compare.py -- --model ue4 --model frostbite --runs 5
Everything after `--` goes to `vkbrdf bench` (default `--model ue4 --runs 3`). Standard library
only.
"""

import argparse
import json
import os
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile

RUNTIME = "target/mesa-runtime/run"


def bench(side, bench_args, out):
    """One `vkbrdf bench --json` run of a side; its reports by model."""
    cmd = shlex.split(side) + ["bench", "--json", out] + bench_args
    try:
        p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    except OSError as e:
        sys.exit(f"ab_compare: cannot start `{cmd[0]}`: {e.strerror}")
    if p.returncode != 0:
        last = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
        sys.exit(f"ab_compare: `{' '.join(cmd)}` failed: {last}")
    with open(out) as f:
        return {r["model"]: r for r in json.load(f)}


def summary(pairs):
    """Per-model figures of a list of (A reports, B reports) pairs."""
    out = {}
    for model in pairs[0][0]:
        a = [p[0][model] for p in pairs]
        b = [p[1][model] for p in pairs]
        ra = [r["gpu_evals_per_s"] for r in a]
        rb = [r["gpu_evals_per_s"] for r in b]
        ratio = [y / x for x, y in zip(ra, rb)]
        # End to end into a reused device array (the kernel writes in place): what a sweep sees.
        ia = [r["gpu_end_to_end_reused_evals_per_s"] for r in a]
        ib = [r["gpu_end_to_end_reused_evals_per_s"] for r in b]
        in_place = [y / x for x, y in zip(ia, ib)]
        out[model] = {
            "a_driver": a[0]["driver"],
            "b_driver": b[0]["driver"],
            "a_gpu_evals_per_s": ra,
            "b_gpu_evals_per_s": rb,
            "a_median": statistics.median(ra),
            "b_median": statistics.median(rb),
            "a_fraction_median": statistics.median(r["fraction_of_roofline"] for r in a),
            "b_fraction_median": statistics.median(r["fraction_of_roofline"] for r in b),
            "ratio_b_over_a": ratio,
            "ratio_median": statistics.median(ratio),
            "b_faster": sum(1 for q in ratio if q > 1.0),
            "a_in_place_evals_per_s": ia,
            "b_in_place_evals_per_s": ib,
            "a_in_place_median": statistics.median(ia),
            "b_in_place_median": statistics.median(ib),
            "in_place_ratio_b_over_a": in_place,
            "in_place_ratio_median": statistics.median(in_place),
            "pairs": len(pairs),
        }
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", default="target/release/vkbrdf", help="command that starts vkbrdf (A)")
    ap.add_argument("--b", default=f"{RUNTIME} target/release/vkbrdf", help="the same for B")
    ap.add_argument("--pairs", type=int, default=7, help="A/B pairs (default 7)")
    ap.add_argument("--json", default=None, help="write every run's figure and the summary here")
    ap.add_argument("bench_args", nargs="*", help="after --: arguments of `vkbrdf bench`")
    args = ap.parse_args()
    if args.pairs < 1:
        sys.exit("ab_compare: --pairs must be at least 1")
    bench_args = args.bench_args or ["--model", "ue4", "--runs", "3"]
    programs = [shlex.split(side)[0] if shlex.split(side) else "" for side in (args.a, args.b)]
    # Every other program must be there before anything is fetched or run.
    for prog in programs:
        if prog != RUNTIME and shutil.which(prog) is None:
            sys.exit(f"ab_compare: cannot start `{prog}`: not found")
    if RUNTIME in programs and not os.path.exists(RUNTIME):
        # The runtime fetches itself on first use (about 60 MB from Debian's archive).
        if subprocess.run(["cargo", "xtask", "mesa-runtime"]).returncode != 0:
            sys.exit("ab_compare: the Mesa runtime could not be fetched (`cargo xtask mesa-runtime`)")

    pairs = []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench.json")
        for i in range(args.pairs):
            order = ("a", "b") if i % 2 == 0 else ("b", "a")
            got = {s: bench(args.a if s == "a" else args.b, bench_args, out) for s in order}
            pairs.append((got["a"], got["b"]))
            line = ", ".join(
                f"{m} A {got['a'][m]['gpu_evals_per_s']:.3e} B {got['b'][m]['gpu_evals_per_s']:.3e}"
                for m in got["a"]
            )
            print(f"pair {i + 1}/{args.pairs} ({order[0].upper()} first): {line}", flush=True)
    s = summary(pairs)
    first = next(iter(s.values()))
    print(f"A: {args.a}  [{first['a_driver']}]")
    print(f"B: {args.b}  [{first['b_driver']}]")
    print(f"{'model':<20} {'A kernel/s':>11} {'B kernel/s':>11} {'B/A':>6} {'range':>11}"
          f" {'B faster':>9} {'fraction A / B':>15}")
    for m, r in s.items():
        lo, hi = min(r["ratio_b_over_a"]), max(r["ratio_b_over_a"])
        print(f"{m:<20} {r['a_median']:>11.3e} {r['b_median']:>11.3e} {r['ratio_median']:>6.2f}"
              f" {lo:>5.2f}–{hi:<5.2f} {r['b_faster']:>4}/{r['pairs']:<4}"
              f" {r['a_fraction_median']:>7.2f} / {r['b_fraction_median']:.2f}")
    print(f"{'model':<20} {'A in place':>11} {'B in place':>11} {'B/A':>6} {'range':>11}")
    for m, r in s.items():
        q = r["in_place_ratio_b_over_a"]
        print(f"{m:<20} {r['a_in_place_median']:>11.3e} {r['b_in_place_median']:>11.3e}"
              f" {r['in_place_ratio_median']:>6.2f} {min(q):>5.2f}–{max(q):<5.2f}")
    if args.json:
        tmp = args.json + ".partial"
        with open(tmp, "w") as f:
            json.dump({"a": args.a, "b": args.b, "bench_args": bench_args, "models": s}, f,
                      indent=1)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
