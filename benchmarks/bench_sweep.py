"""The same sweep embedded and on a 2-worker local Dask cluster, and the cost of a chunk.

    python benchmarks/bench_sweep.py [--repeats 3] [--quick]

Both executors write the same chunked store (a fresh folder each repeat) with the same
chunk size; the cluster (2 single-threaded worker processes on 127.0.0.1) is started and
warmed up first, and its start-up is reported separately. The two are run alternately,
repeat after repeat, so that both see the same load on a shared machine. Printed: the
median wall time of each and their ratio (the aim: the cluster within 15 % of the
embedded run on a 2-core machine), the same for CPU seconds (summed over this process
and the workers; on a busy machine this is the steadier comparison), the results'
bitwise equality, and the fixed cost of one chunk: the extra time of the same sweep cut
into many more chunks, divided by the extra chunks.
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


def _cpu(client) -> float:
    """CPU seconds used so far by this process and, with a client, by its workers."""
    total = time.process_time()
    if client is not None:
        total += sum(client.run(time.process_time).values())
    return total


def measure(fn, client=None) -> tuple[float, float, object]:
    """(wall seconds, CPU seconds of every process involved, result) of one call."""
    c0, t0 = _cpu(client), time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, _cpu(client) - c0, out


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

    steps = runs * t_max * 10
    try:
        rows = {"embedded": [], "cluster": []}
        for _ in range(a.repeats):        # alternated, so that both meet the same load
            rows["embedded"].append(measure(lambda: sweep(big)))
            rows["cluster"].append(measure(lambda: sweep(big, scheduler=client), client))
        ds_emb, ds_das = rows["embedded"][-1][2], rows["cluster"][-1][2]
        same = all(ds_emb[k].values.tobytes() == ds_das[k].values.tobytes() for k in ds_emb.variables)
        med = {k: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v)) for k, v in rows.items()}
        for k, v in rows.items():
            print(f"{k:8s}: wall {med[k][0]:7.2f} s, CPU {med[k][1]:7.2f} s  "
                  f"(wall of each run: {', '.join(f'{r[0]:.2f}' for r in v)}); {steps / med[k][0]:.3g} steps/s")
        pair = [c[0] / e[0] for e, c in zip(rows["embedded"], rows["cluster"])]
        print(f"ratio cluster / embedded: wall {med['cluster'][0] / med['embedded'][0]:.3f} (median of the "
              f"alternated pairs {statistics.median(pair):.3f}), CPU {med['cluster'][1] / med['embedded'][1]:.3f}"
              f"   (aim: <= 1.15)   bitwise identical: {same}")
        t_mem = measure(lambda: run_sweep(spec(n_phi, n_y0, t_max, big), None, progress=False, summary=False))[0]
        print(f"embedded in memory, no store: wall {t_mem:.2f} s (once)")

        n_small = -(-runs // small)
        for name, kw, cl in (("embedded", {}, None), ("cluster", {"scheduler": client}, client)):
            tb = statistics.median(measure(lambda: sweep(big, **kw), cl)[0] for _ in range(a.repeats))
            ts = statistics.median(measure(lambda: sweep(small, **kw), cl)[0] for _ in range(a.repeats))
            per = (ts - tb) / (n_small - n_chunks)
            default = 2e7 / (steps / med[name][0] / 2)   # seconds of one default chunk per thread
            print(f"per-chunk overhead, {name:8s}: {1e3 * per:6.1f} ms  ({n_chunks} chunks: {tb:.2f} s, "
                  f"{n_small} chunks of {small} runs: {ts:.2f} s), i.e. {100 * per / default:.2f} % of a "
                  f"default chunk (2e7 steps a thread, {default:.1f} s here)")
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
