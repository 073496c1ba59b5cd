"""Throughput of the swarm engine: the cell list against brute force over all pairs, in one run.

    python benchmarks/bench_swarm.py [--sizes 100 1000 10000 100000] [--robot-steps M] [--repeats K]
                                     [--brute-max N] [--baseline SRC_DIR] [--json FILE]

Four robots per period on the square wall (ρ = 0.25, Φ = 0.75π, random placement in the
default band, seed 1), each step RK4 with four exact sensor evaluations per robot
(wall and every robot in range). For each N it prints robot-steps per second:

- cells, 1 core and all cores (``numba.set_num_threads``): the engine as used;
- brute, 1 core and all cores: the same kernel with one cell holding every robot (O(N²)),
  for N up to ``--brute-max``; the ratio cells/brute at each N;
- with ``--baseline SRC_DIR`` (the ``src`` folder of another checkout, e.g. main before a
  change): the same cell-list runs of that build, and the ratio new/baseline.

Every figure is measured in worker processes, one per build (each imports its own
``wallchaos`` and warms its kernels first), which time the same run on request; repeats
are interleaved (new, baseline, then baseline, new, ...) so a change of the machine's load
hits both alike, and each figure is the median of ``--repeats``. Rates are per second of
wall-clock time and, in brackets, per CPU-second of the worker (on a shared machine the
latter estimates what idle cores would give; with two threads it includes barrier waits).
Then: the exponent of cost against N (least squares on log CPU time per step), the peak
memory traced during a run of the largest N against the output it recorded, and the load
average with every row (the machine may be shared).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve()
SRC = HERE.parent.parent / "src"


def _setup(n, steps, every=None):
    from wallchaos.swarm import build_setup

    return build_setup("square", n=n, periods=max(1, n // 4), radius=0.25, phi=0.75 * math.pi, placement="random",
                       seed=1, steps=steps, every=every or steps)


def _serve() -> int:
    """Worker: warm the kernels, then answer ``N STEPS THREADS CELLS`` with wall and CPU seconds of one run.

    ``MEMORY N`` answers the peak traced bytes and the output's bytes of a 200-step run recorded every 10th.
    """
    import tracemalloc

    import numba

    from wallchaos.swarm import run_setup

    run_setup(_setup(8, 3))
    run_setup(_setup(8, 3), cell_list=False)
    run_setup(_setup(600, 3))  # above SWARM_PARALLEL_MIN: the parallel passes
    print("ready", numba.config.NUMBA_NUM_THREADS, flush=True)
    for line in sys.stdin:
        words = line.split()
        if words[0] == "MEMORY":
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            setup = _setup(int(words[1]), 200, every=10)
            tracemalloc.start()
            ds = run_setup(setup)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            print(peak, ds.nbytes, flush=True)
            continue
        n, steps, threads, cells = (int(w) for w in words)
        numba.set_num_threads(threads)
        setup = _setup(n, steps)
        t, c = time.perf_counter(), time.process_time()
        run_setup(setup, cell_list=bool(cells))
        print(time.perf_counter() - t, time.process_time() - c, flush=True)
    return 0


class _Worker:
    def __init__(self, src: Path):
        env = {**os.environ, "PYTHONPATH": str(src)}
        self.src = src
        self.proc = subprocess.Popen([sys.executable, str(HERE), "--serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env, cwd="/")
        words = self.proc.stdout.readline().split()
        if not words or words[0] != "ready":
            raise SystemExit(f"the worker for {src} failed to start")
        self.threads = int(words[1])

    def ask(self, line: str) -> list[float]:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return [float(w) for w in self.proc.stdout.readline().split()]

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def _load() -> float:
    return os.getloadavg()[0]


def _measure(workers: dict, n: int, steps: int, threads: int, cells: bool, repeats: int) -> dict:
    """name -> (robot-steps/s of wall clock, per CPU-second), medians of interleaved repeats."""
    times = {name: [] for name in workers}
    names = list(workers)
    for rep in range(repeats):
        for name in (names if rep % 2 == 0 else names[::-1]):
            times[name].append(workers[name].ask(f"{n} {steps} {threads} {int(cells)}"))
    return {name: (n * steps / statistics.median(w for w, _ in t), n * steps / statistics.median(c for _, c in t))
            for name, t in times.items()}


def _fmt(rate) -> str:
    return f"{rate[0]:10.3e} ({rate[1]:9.3e})" if rate is not None else " " * 22


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000, 100000])
    ap.add_argument("--robot-steps", type=float, default=2e6, help="robot-steps per timed run (cells)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--brute-max", type=int, default=10000)
    ap.add_argument("--baseline", metavar="SRC_DIR", help="also time the cell-list runs of the build in SRC_DIR")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    if a.serve:
        return _serve()
    t = time.perf_counter()
    workers = {"new": _Worker(SRC)}
    if a.baseline:
        workers["baseline"] = _Worker(Path(a.baseline).resolve())
    cores = workers["new"].threads
    print(f"new: {SRC}" + (f"   baseline: {Path(a.baseline).resolve()}" if a.baseline else ""))
    print(f"workers ready in {time.perf_counter() - t:.1f} s; threads: {cores}; load average before: "
          f"{os.getloadavg()}")
    print("robot-steps per second of wall-clock time (in brackets: per CPU-second of the worker)")
    head = f"{'N':>7} {'threads':>7} {'cells':>22} {'brute':>22} {'cells/brute':>11}"
    if a.baseline:
        head += f" {'baseline cells':>22} {'new/base cpu (wall)':>19}"
    print(head + "  load")
    rows = []
    try:
        for n in a.sizes:
            steps = max(5, int(a.robot_steps / n))
            b_steps = max(2, int(min(a.robot_steps, 3e9 / n) / n))  # brute force costs N² per step
            for threads in sorted({1, cores}):
                cells = _measure(workers, n, steps, threads, True, a.repeats)
                brute = None
                if n <= a.brute_max:
                    reps = 1 if n >= 10000 else a.repeats
                    brute = _measure({"new": workers["new"]}, n, b_steps, threads, False, reps)["new"]
                new = cells["new"]
                line = f"{n:>7} {threads:>7} {_fmt(new)} {_fmt(brute)} "
                line += f"{new[0] / brute[0]:11.1f}" if brute else " " * 11
                row = {"n": n, "threads": threads, "steps": steps, "cells": new, "brute": brute}
                if a.baseline:
                    base = cells["baseline"]
                    row.update(baseline=base, ratio=new[1] / base[1], ratio_wall=new[0] / base[0])
                    line += f" {_fmt(base)} {new[1] / base[1]:8.2f} ({new[0] / base[0]:.2f})"
                row["load"] = _load()
                print(f"{line}  {row['load']:.1f}", flush=True)
                rows.append(row)
        exponent = {}
        for threads in sorted({1, cores}):
            sel = [r for r in rows if r["threads"] == threads]
            ns = np.array([r["n"] for r in sel], float)
            cost = ns / np.array([r["cells"][1] for r in sel])  # CPU-seconds per step
            exponent[threads] = float(np.polyfit(np.log(ns), np.log(cost), 1)[0]) if len(ns) > 1 else math.nan
        print("fitted cost exponent (CPU time per step ~ N^p): "
              + ", ".join(f"p = {p:.3f} on {k} thread(s)" for k, p in exponent.items()))
        n = max(a.sizes)
        peak, out = workers["new"].ask(f"MEMORY {n}")
        print(f"memory, N = {n}, 200 steps, every 10: peak traced {peak / 1e6:.1f} MB for an output of "
              f"{out / 1e6:.1f} MB (ratio {peak / out:.2f})")
    finally:
        for w in workers.values():
            w.close()
    print(f"load average after: {os.getloadavg()}")
    if a.json:
        Path(a.json).write_text(json.dumps({"rows": rows, "exponent": exponent, "peak_bytes": peak,
                                            "output_bytes": out, "threads": cores, "load": os.getloadavg()},
                                           indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
