"""How fast the explorer answers, against the bare computation of the same work, in one run.

    python benchmarks/bench_explore.py [--wall sawtooth] [--repeats 3] [--json FILE]

Starts the explorer in this process (:class:`wallchaos.explore.BackgroundServer`; its
numba warm-up is timed separately) and measures over HTTP on 127.0.0.1:

- the current run (``/api/run``, the page's first picture: trajectory, section, cobweb,
  Lyapunov exponent and regime of a T = 3000 run) -- the aim is under 1 s;
- the streamed 512 × 9 bifurcation diagram (``/api/diagram``) of the whole Φ range and of
  a zoom (0.70π–0.85π): the time to the first columns (aim: under 1 s) and to the last
  (aim: under 10 s);
- baseline, in the same run and interleaved with it: ``wallchaos.batch_section`` of the
  same 4608 runs in one call, i.e. the diagram's work without streaming; the ratio
  stream / baseline is what cutting it into 16-column chunks and sending them costs.

Every figure is the median of ``--repeats`` repeats. The page's own timings in a real
Chromium (first picture after the page opened, the diagram of a zoom) are printed by the
end-to-end tests: ``pytest -s tests/explore/test_e2e.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
import urllib.parse
import urllib.request
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernel import _cpu_name  # noqa: E402  (the kernel benchmark's machine description)

import wallchaos as wc  # noqa: E402
from wallchaos import config  # noqa: E402
from wallchaos.explore import BackgroundServer, parse_diagram  # noqa: E402
from wallchaos.model.params import PAPER_Y0  # noqa: E402


def _run(url: str, query: dict) -> float:
    t = time.perf_counter()
    with urllib.request.urlopen(url + "api/run?" + urllib.parse.urlencode(query), timeout=120) as r:
        json.load(r)
    return time.perf_counter() - t


def _diagram(url: str, query: dict) -> tuple[float, float]:
    """Seconds to the first columns and to the end of the stream."""
    t = time.perf_counter()
    first = None
    with urllib.request.urlopen(url + "api/diagram?" + urllib.parse.urlencode(query), timeout=600) as r:
        for line in r:
            msg = json.loads(line)
            if msg["type"] == "columns" and first is None:
                first = time.perf_counter() - t
            last = msg
    assert last["type"] == "done", last
    return first, time.perf_counter() - t


def _baseline(query: dict) -> float:
    spec = parse_diagram(query)
    p = spec.run.params
    t = time.perf_counter()
    wc.batch_section(spec.run.wall, phi=np.asarray(spec.phis), y0=list(PAPER_Y0), outer=True, steps=spec.steps,
                     v=p.v, alpha=p.alpha, R=p.R, r=p.r, dt=p.dt)
    return time.perf_counter() - t


def bench(wall: str, repeats: int) -> dict:
    server = BackgroundServer()
    t = time.perf_counter()
    with server as url:
        start = time.perf_counter() - t
        views = {"whole range": {"wall": wall, "client": "bench"},
                 "zoom 0.70π–0.85π": {"wall": wall, "phi_min": "0.70pi", "phi_max": "0.85pi", "client": "bench"}}
        run_q = {"wall": wall, "phi": "19/64pi", "client": "bench"}
        runs, first, total, base = [], {k: [] for k in views}, {k: [] for k in views}, {k: [] for k in views}
        for _ in range(repeats):
            # Interleaved: on a shared machine the load drifts, and stream and baseline should share it.
            runs.append(_run(url, run_q))
            for name, q in views.items():
                f, d = _diagram(url, q)
                first[name].append(f)
                total[name].append(d)
                base[name].append(_baseline(q))
    med = statistics.median
    out = {
        "machine": {"cpu": _cpu_name(), "cores": os.cpu_count(), "threads": numba.get_num_threads(),
                    "load_average": os.getloadavg()},
        "wall": wall, "repeats": repeats, "start_seconds": start, "warm_up_seconds": server.warm_seconds,
        "run_seconds": med(runs), "diagram_steps": round(config.EXPLORE_DIAGRAM_T_MAX / 0.1),
        "views": {name: {"first_columns_seconds": med(first[name]), "complete_seconds": med(total[name]),
                         "baseline_seconds": med(base[name]), "ratio": med(total[name]) / med(base[name])}
                  for name in views},
    }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wall", default="sawtooth")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    a = ap.parse_args(argv)
    res = bench(a.wall, a.repeats)
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2))
    m = res["machine"]
    print(f"{m['cpu']}, {m['cores']} cores, {m['threads']} numba threads, load average "
          f"{' '.join(f'{x:.1f}' for x in m['load_average'])} at the end")
    print(f"server start {res['start_seconds']:.1f} s (numba warm-up {res['warm_up_seconds']:.1f} s)")
    print(f"current run, {res['wall']}, Φ = 19/64π, T = 3000: {res['run_seconds'] * 1000:.0f} ms (aim < 1 s)")
    print(f"\n512 × 9 diagram, T = {config.EXPLORE_DIAGRAM_T_MAX:g} per run ({res['diagram_steps']} steps), "
          f"median of {res['repeats']}:")
    print("| view | first columns | complete | baseline (one batch_section) | stream / baseline |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, v in res["views"].items():
        print(f"| {name} | {v['first_columns_seconds']:.2f} s | {v['complete_seconds']:.2f} s | "
              f"{v['baseline_seconds']:.2f} s | {v['ratio']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
