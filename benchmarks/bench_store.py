"""The sweep stores compared: netCDF-chunk folder, Zarr on a local disk, Zarr on S3.

    python benchmarks/bench_store.py [--repeats 3] [--phi-count 128] [--full]

The example sweep (examples/sawtooth_bifurcation.toml: 512 Φ x 9 y0 runs of 30 000 RK4
steps) is scaled down to ``--phi-count`` values of Φ (same Φ range, same run length and
padding; ``--full`` runs the example as it is), so that it finishes in a few minutes on a
shared machine. The S3 store is on moto's standalone server on 127.0.0.1 (started here):
an object store on loopback, with the real s3fs client, so the numbers show the cost of
the object-store protocol, not of a network.

Printed, all in this one run, baseline the netCDF-chunk store:

- total: median wall time of the whole sweep (embedded, automatic chunk size, a fresh
  store each repeat), the three stores alternated repeat after repeat so that they meet
  the same load; and the ratio to the netCDF-chunk store;
- per chunk: the time to write one chunk of that sweep (the same computed outputs, written
  under every chunk of a fresh store: median), and to verify it on resuming (read back and
  digest), with their ratios; and the write time as a share of the chunk's compute time.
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
import tomllib
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))   # the S3 test server helper


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--phi-count", type=int, default=128, help="values of phi (the example has 512)")
    ap.add_argument("--full", action="store_true", help="the example sweep as it is (512 phi)")
    a = ap.parse_args()

    import numba

    import wallchaos
    from wallchaos.sweep import run_sweep
    from wallchaos.sweep.engine import _task, run_chunk
    from wallchaos.sweep.location import store_class
    from wallchaos.sweep.plan import auto_chunk_runs, make_plan
    from wallchaos.sweep.spec import load_spec
    from sweep_helpers import S3Server

    spec_dict = tomllib.loads((ROOT / "examples" / "sawtooth_bifurcation.toml").read_text())
    n_phi = 512 if a.full else a.phi_count
    spec_dict["axes"]["phi"].update(stop=n_phi, over=n_phi)
    work = Path(tempfile.mkdtemp(prefix="bench_store_"))
    server = S3Server(work)
    os.environ.update(server.env)
    server.filesystem().mkdir(server.bucket)
    try:
        spec = load_spec(spec_dict)
        plan = make_plan(spec)
        print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, numba "
              f"{numba.__version__} ({numba.get_num_threads()} threads), python {platform.python_version()}, "
              f"wallchaos {wallchaos.__version__}")
        print(f"sweep: examples/sawtooth_bifurcation.toml{'' if a.full else f' scaled to {n_phi} phi'}: "
              f"{plan.total_runs} runs x {plan.n_steps} steps = {plan.total_steps:.3g} RK4 steps, "
              f"max_points {plan.max_points}")

        def location(kind):
            name = uuid.uuid4().hex[:10]
            return {"netcdf": str(work / f"{name}.store"), "zarr-local": str(work / f"{name}.zarr"),
                    "zarr-s3": server.url(f"{name}/sweep.zarr")}[kind]

        kinds = ("netcdf", "zarr-local", "zarr-s3")
        t0 = time.perf_counter()
        run_sweep({"steps": 50, "walls": ["sawtooth"], "axes": {"phi": [1.0, 2.0]}}, None, progress=False,
                  summary=False)
        print(f"warm-up (JIT cache load): {time.perf_counter() - t0:.2f} s")

        totals = {k: [] for k in kinds}
        chunks = None
        for _ in range(a.repeats):
            for k in kinds:
                loc = location(k)
                t0 = time.perf_counter()
                run_sweep(spec, loc, progress=False, summary=False)
                totals[k].append(time.perf_counter() - t0)
                chunks = store_class(loc).open(loc).manifest["chunks"]
        base = statistics.median(totals["netcdf"])
        print(f"\ntotal time of the sweep (embedded, {chunks} chunks, median of {a.repeats}):")
        for k in kinds:
            med = statistics.median(totals[k])
            print(f"  {k:10s}: {med:7.2f} s  (each: {', '.join(f'{t:.2f}' for t in totals[k])})  "
                  f"ratio to netcdf {med / base:.3f}")

        # Per chunk: one chunk's outputs, computed once, written under every chunk of a fresh store.
        chunk_runs = auto_chunk_runs(plan, 1, numba.get_num_threads())
        t0 = time.perf_counter()
        first = plan.block_chunks(chunk_runs)[0]
        out = run_chunk(_task(plan, first, None), parallel=True).out
        compute = time.perf_counter() - t0
        print(f"\nper chunk ({first.stop - first.start} runs; computing it took {compute:.2f} s):")
        per = {}
        for k in kinds:
            loc = location(k)
            cls = store_class(loc)
            st = cls.create(loc, spec, plan, chunk_runs=chunk_runs, layout=out if cls.needs_layout else None)
            same = [c for c in st.chunks(plan) if c.stop - c.start == first.stop - first.start]
            writer = st.writer()
            writes = []
            for c in same:
                t0 = time.perf_counter()
                writer.write(c, out, spec_hash=spec.hash, label=plan.walls[0].label)
                writes.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            done, _bad = st.scan(same)
            verify = (time.perf_counter() - t0) / len(done)
            per[k] = (statistics.median(writes), verify)
        for k in kinds:
            w, v = per[k]
            print(f"  {k:10s}: write {1e3 * w:7.1f} ms (ratio {w / per['netcdf'][0]:.2f}, "
                  f"{100 * w / compute:.2f} % of computing the chunk), verify on resume {1e3 * v:7.1f} ms "
                  f"(ratio {v / per['netcdf'][1]:.2f})")
        print("\n(the S3 store's times include moto's own request handling, a Python server on this machine)")
    finally:
        server.close()
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
