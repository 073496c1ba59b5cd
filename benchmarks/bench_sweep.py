"""The same sweep embedded and on a 2-worker local Dask cluster, and the cost of a chunk.

    python benchmarks/bench_sweep.py [--repeats 3] [--quick]

Both executors write the same chunked store (a fresh folder each repeat) with the same
chunk size; the cluster (2 single-threaded worker processes on 127.0.0.1) is started and
warmed up first, and its start-up is reported separately. Printed: the median wall time
of each, their ratio (the aim: the cluster within 15 % of the embedded run on a 2-core
machine), the results' bitwise equality, and the fixed cost of one chunk, measured as
the extra time of the same sweep cut into many more chunks, divided by the extra chunks.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def spec(n_phi: int, n_y0: int, t_max: float, chunk_runs: int) -> dict:
    return {"t_max": t_max, "chunk_runs": chunk_runs, "records": ["section", "final"],
            "walls": [{"type": "sawtooth"}],
            "axes": {"phi": {"start": 1, "stop": n_phi, "step": 1, "times": "pi", "over": n_phi},
                     "y0": list(np.linspace(-1.0, -5.0, n_y0))}}


def timed(fn, repeats: int) -> tuple[float, list, object]:
    times, last = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        last = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, last


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="a smaller sweep (for trying the script)")
    a = ap.parse_args()

    import numba
    from distributed import Client, LocalCluster

    import wallchaos
    from wallchaos.sweep import run_sweep

    n_phi, n_y0, t_max, n_chunks = (24, 4, 1500, 8) if a.quick else (96, 8, 6000, 16)
    runs = n_phi * n_y0
    big = runs // n_chunks
    small = max(1, big // 8)
    work = tempfile.mkdtemp(prefix="bench_sweep_")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"numba {numba.__version__} ({numba.get_num_threads()} threads), python {platform.python_version()}, "
          f"wallchaos {wallchaos.__version__}")
    print(f"sweep: sawtooth, {n_phi} phi x {n_y0} y0 = {runs} runs of {int(t_max * 10)} RK4 steps "
          f"({runs * t_max * 10:.3g} steps), {n_chunks} chunks of {big} runs, store on {work}")

    def sweep(chunk_runs, **kw):
        store = Path(tempfile.mkdtemp(dir=work)) / "s"
        ds = run_sweep(spec(n_phi, n_y0, t_max, chunk_runs), store, progress=False, summary=False, **kw)
        shutil.rmtree(store.parent)
        return ds

    # Warm-up: the kernels' compilation (cached on disk after the first ever run).
    t0 = time.perf_counter()
    run_sweep(spec(4, 2, 50, 2), None, progress=False, summary=False)
    print(f"warm-up (JIT cache load) embedded: {time.perf_counter() - t0:.2f} s")

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           scheduler_port=0, dashboard_address=None,
                           scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
    client = Client(cluster)
    started = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_sweep(spec(4, 2, 50, 2), None, scheduler=client, progress=False, summary=False)
    print(f"cluster start: {started:.2f} s, warm-up of its workers: {time.perf_counter() - t0:.2f} s "
          "(neither counted below)")

    try:
        t_emb, all_emb, ds_emb = timed(lambda: sweep(big), a.repeats)
        t_das, all_das, ds_das = timed(lambda: sweep(big, scheduler=client), a.repeats)
        t_mem, _, _ = timed(lambda: run_sweep(spec(n_phi, n_y0, t_max, big), None, progress=False, summary=False),
                            a.repeats)
        same = all(ds_emb[k].values.tobytes() == ds_das[k].values.tobytes() for k in ds_emb.variables)
        print(f"embedded, store : {t_emb:7.2f} s  (runs: {', '.join(f'{t:.2f}' for t in all_emb)})")
        print(f"2-worker cluster: {t_das:7.2f} s  (runs: {', '.join(f'{t:.2f}' for t in all_das)})")
        print(f"embedded, memory: {t_mem:7.2f} s  (no store: the store's cost is the difference)")
        print(f"ratio cluster / embedded: {t_das / t_emb:.3f}  (aim: <= 1.15)   bitwise identical: {same}")
        steps = runs * t_max * 10
        print(f"throughput: embedded {steps / t_emb:.3g} steps/s, cluster {steps / t_das:.3g} steps/s")

        n_small = -(-runs // small)
        t_emb_s, _, _ = timed(lambda: sweep(small), a.repeats)
        t_das_s, _, _ = timed(lambda: sweep(small, scheduler=client), a.repeats)
        for name, tb, ts in (("embedded", t_emb, t_emb_s), ("cluster", t_das, t_das_s)):
            per = (ts - tb) / (n_small - n_chunks)
            print(f"per-chunk overhead, {name:8s}: {1e3 * per:6.1f} ms  ({n_chunks} chunks: {tb:.2f} s, "
                  f"{n_small} chunks of {small} runs: {ts:.2f} s); at the default chunk size "
                  f"(~{2e7:.0e} steps/thread, ~{2e7 / (steps / t_das / 2):.1f} s) that is "
                  f"{100 * per / (2e7 / (steps / t_das / 2)):.2f} %")
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
