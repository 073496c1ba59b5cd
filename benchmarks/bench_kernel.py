"""Throughput of the compiled RK4 kernel, against the naive reference, in one run.

    python benchmarks/bench_kernel.py [--steps N] [--repeats K] [--json FILE]

For each wall it integrates the same set of runs (Φ = π/8 ... π, y0 = −2, the paper's
defaults otherwise) and prints RK4 steps per second:

- naive: the plain-Python reference of the tests (tests/naive.py), a few hundred steps;
- 1 core: the compiled batch kernel, serial;
- all cores: the same runs, one copy per thread, on the parallel kernel; efficiency is
  its rate over (threads x the 1-core rate).

Compilation (or loading from numba's cache) is timed separately on a first tiny call;
every timed figure is the median of ``--repeats`` repeats.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import naive  # noqa: E402

import wallchaos as wc  # noqa: E402

# name -> wall; the finer sine shows how the cost grows with the segment count.
WALLS = {name: wc.get_wall(name) for name in ["square", "triangle", "sawtooth", "sine", "flat"]}
WALLS["sine-256"] = wc.walls.sine(n=256)
PHIS = math.pi * np.arange(1, 9) / 8


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def bench(steps: int, repeats: int, naive_steps: int) -> dict:
    threads = numba.get_num_threads()
    results = {}
    for name, wall in WALLS.items():
        t = time.perf_counter()
        wc.batch_section(wall, phi=PHIS, y0=-2.0, steps=10, parallel=False)
        wc.batch_section(wall, phi=np.tile(PHIS, threads), y0=-2.0, steps=10, parallel=True)
        first_call = time.perf_counter() - t

        t1 = _median_time(lambda: wc.batch_section(wall, phi=PHIS, y0=-2.0, steps=steps, parallel=False), repeats)
        one = PHIS.size * steps / t1
        tn = _median_time(lambda: wc.batch_section(wall, phi=np.tile(PHIS, threads), y0=-2.0, steps=steps,
                                                    parallel=True), repeats)
        allc = threads * PHIS.size * steps / tn

        def run_naive():
            for phi in PHIS:
                naive.trajectory(wall, 0.0, -2.0, 0.0, naive_steps, phi=float(phi))

        tnv = _median_time(run_naive, 1)
        nv = PHIS.size * naive_steps / tnv
        results[name] = dict(first_call_s=first_call, naive=nv, one_core=one, all_cores=allc,
                             ratio_vs_naive=one / nv, efficiency=allc / (threads * one))
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=400_000, help="RK4 steps per run (8 runs per wall)")
    ap.add_argument("--repeats", type=int, default=3, help="repeats; the median is reported")
    ap.add_argument("--naive-steps", type=int, default=150, help="steps per run for the naive reference")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args(argv)

    threads = numba.get_num_threads()
    print(f"machine: {_cpu_name()}, {os.cpu_count()} logical cores, numba {numba.__version__} "
          f"({threads} threads, layer {numba.config.THREADING_LAYER}), numpy {np.__version__}, "
          f"Python {platform.python_version()}")
    print(f"workload: 8 runs per wall (Φ = kπ/8, k = 1..8, y0 = −2, R = 4, r = 3, Δt = 0.1), "
          f"{a.steps:,} steps each; median of {a.repeats}")
    res = bench(a.steps, a.repeats, a.naive_steps)
    print(f"threading layer used: {numba.threading_layer()}")
    print()
    head = f"{'wall':9s} {'first call':>10s} {'naive':>10s} {'1 core':>12s} {'all cores':>12s} {'x naive':>9s} {'efficiency':>10s}"
    print(head)
    print("-" * len(head))
    for name, r in res.items():
        print(f"{name:9s} {r['first_call_s']:9.2f}s {r['naive']:10,.0f} {r['one_core']:12,.0f} "
              f"{r['all_cores']:12,.0f} {r['ratio_vs_naive']:8.0f}x {r['efficiency']:9.0%}")
    print("(steps per second)")
    sine_cost = res["square"]["one_core"] / res["sine"]["one_core"]
    sq = WALLS["square"].n_segments
    print()
    for name in ("sine", "sine-256"):
        cost = res["square"]["one_core"] / res[name]["one_core"]
        print(f"{name}: {WALLS[name].n_segments} segments per period, costs {cost:.2f}x the square wall "
              f"({sq} segments) per step")
    if a.json:
        Path(a.json).write_text(json.dumps({"threads": threads, "steps": a.steps, "results": res,
                                            "sine_over_square": sine_cost}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
