"""Throughput of the swarm engine: the cell list against brute force over all pairs, in one run.

    python benchmarks/bench_swarm.py [--sizes 100 1000 10000 100000] [--robot-steps M] [--repeats K]
                                     [--brute-max N] [--json FILE]

Four robots per period on the square wall (ρ = 0.25, Φ = 0.75π, random placement in the
default band, seed 1), each step RK4 with four exact sensor evaluations per robot
(wall and every robot in range). For each N it prints robot-steps per second:

- cells, 1 core and all cores (``numba.set_num_threads``): the engine as used;
- brute, 1 core and all cores: the same kernel with one cell holding every robot (O(N²)),
  for N up to ``--brute-max``; the ratios cells/brute at each N;

then the exponent of cost against N fitted over the sizes (least squares on log time per
step), the peak memory traced during the largest run against the output it recorded, and
the load average (the machine may be shared). Compilation is done first on a tiny run;
each figure is the median of ``--repeats`` repeats.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src"))

from wallchaos.swarm import build_setup, run_setup  # noqa: E402


def _setup(n, steps, every=None):
    return build_setup("square", n=n, periods=max(1, n // 4), radius=0.25, phi=0.75 * math.pi, placement="random",
                       seed=1, steps=steps, every=every or steps)


def _rate(n, steps, repeats, *, threads, cell_list=True):
    """(robot-steps per second of wall-clock time, per second of this process's CPU time), medians."""
    numba.set_num_threads(threads)
    setup = _setup(n, steps)
    wall, cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        run_setup(setup, cell_list=cell_list)
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return n * steps / statistics.median(wall), n * steps / statistics.median(cpu)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000, 100000])
    ap.add_argument("--robot-steps", type=float, default=2e6, help="robot-steps per timed run (cells)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--brute-max", type=int, default=10000)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    cores = numba.config.NUMBA_NUM_THREADS
    t = time.perf_counter()
    run_setup(_setup(8, 3))
    run_setup(_setup(8, 3), cell_list=False)
    print(f"compile/load: {time.perf_counter() - t:.1f} s; threads available: {cores}; "
          f"load average before: {os.getloadavg()}")
    rows = []
    print("robot-steps per second of wall-clock time (in brackets: per CPU-second of this process, which on a\n"
          "shared machine estimates what an idle core would give; with two threads it includes barrier waiting)")
    print(f"{'N':>8} {'cells 1 core':>22} {'cells all cores':>22} {'brute 1 core':>22} {'brute all cores':>22} "
          f"{'cells/brute 1, all':>17}")
    for n in a.sizes:
        steps = max(5, int(a.robot_steps / n))
        one = _rate(n, steps, a.repeats, threads=1)
        both = _rate(n, steps, a.repeats, threads=cores)
        brute1 = brute = (math.nan, math.nan)
        if n <= a.brute_max:
            b_steps = max(2, int(min(a.robot_steps, 3e9 / n) / n))  # brute force costs N² per step
            reps = 1 if n >= 10000 else a.repeats
            brute1 = _rate(n, b_steps, reps, threads=1, cell_list=False)
            brute = _rate(n, b_steps, reps, threads=cores, cell_list=False)
        ratio = f"{one[0] / brute1[0]:8.1f} {both[0] / brute[0]:8.1f}" if n <= a.brute_max else " " * 17
        cells = " ".join(f"{w:10.3e} ({c:9.3e})" for w, c in (one, both, brute1, brute))
        print(f"{n:>8} {cells} {ratio}  load {os.getloadavg()[0]:.1f}", flush=True)
        rows.append({"n": n, "steps": steps, "cells_1core": one, "cells_all": both, "brute_1core": brute1,
                     "brute_all": brute, "load": os.getloadavg()})
    ns = np.array([r["n"] for r in rows], float)
    exponent = {}
    for key in ("cells_1core", "cells_all"):
        cost = ns / np.array([r[key][1] for r in rows])  # CPU-seconds per step
        exponent[key] = float(np.polyfit(np.log(ns), np.log(cost), 1)[0]) if len(ns) > 1 else math.nan
    print(f"fitted cost exponent (CPU time per step ~ N^p): p = {exponent['cells_1core']:.3f} on 1 core, "
          f"{exponent['cells_all']:.3f} on all cores")
    # Memory: a run of the largest N recording every 10th state, traced (numpy reports to tracemalloc).
    n = max(a.sizes)
    numba.set_num_threads(cores)
    setup = _setup(n, 200, every=10)
    tracemalloc.start()
    ds = run_setup(setup)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out = ds.nbytes
    print(f"memory, N = {n}, 200 steps, every 10: peak traced {peak / 1e6:.1f} MB for an output of {out / 1e6:.1f} MB "
          f"(ratio {peak / out:.2f})")
    print(f"load average after: {os.getloadavg()}")
    if a.json:
        Path(a.json).write_text(json.dumps({"rows": rows, "exponent": exponent, "peak_bytes": peak,
                                            "output_bytes": out, "threads": cores,
                                            "load": os.getloadavg()}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
