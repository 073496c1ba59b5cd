"""Where the event-located method's time goes: counts per grid step, not seconds.

    python benchmarks/profile_events.py [--walls square,triangle,sawtooth] [--dts 0.1,0.025] [--t-max T]

Runs ``batch_section(..., method="events")`` with numba switched off (``NUMBA_DISABLE_JIT=1``,
set here before wallchaos is imported) and counts, per Φ = π/8 ... π (y0 = −2), the calls
that cost: trial sub-steps per grid step (pieces: ``_trial``, ``_trial_slide`` and the
exact-sensor escapes), exact-sensor calls per step (the fixed step makes four), root-finder
calls per step and evaluations of the sub-step map per root-finder call (mean and max),
and the located and unlocated switches. The counts are those of the compiled code (the
same Python runs either way); the pure-Python run takes about a minute per 3000 steps.
"""

from __future__ import annotations

import argparse
import collections
import math
import os

os.environ["NUMBA_DISABLE_JIT"] = "1"

import numpy as np  # noqa: E402

import wallchaos as wc  # noqa: E402
import wallchaos.integrate.events as ev  # noqa: E402

_COUNT = collections.Counter()
_EVALS = []
_PIECES = []


def _counted(name):
    f = getattr(ev, name)

    def g(*a):
        _COUNT[name] += 1
        return f(*a)
    setattr(ev, name, g)


def _instrument() -> None:
    for name in ("_sense", "_trial", "_trial_slide", "_plain", "_piece_fn"):
        _counted(name)
    locate = ev._locate2  # every root finding goes through it (_locate too)

    def counted_locate(*a):
        n0 = _COUNT["_piece_fn"]
        r = locate(*a)
        _EVALS.append(_COUNT["_piece_fn"] - n0)
        return r
    ev._locate2 = counted_locate
    step = ev.event_step

    def counted_step(*a):
        n0 = _COUNT["_trial"] + _COUNT["_trial_slide"] + _COUNT["_plain"]
        r = step(*a)
        _PIECES.append(_COUNT["_trial"] + _COUNT["_trial_slide"] + _COUNT["_plain"] - n0)
        return r
    ev.event_step = counted_step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walls", default="square,triangle,sawtooth")
    ap.add_argument("--dts", default="0.1,0.025")
    ap.add_argument("--t-max", type=float, default=100.0)
    a = ap.parse_args()
    _instrument()
    print(f"per grid step, T = {a.t_max:g}, y0 = -2 (the fixed step: 1 piece, 4 sensor calls, no root finding)")
    print(f"{'wall':>9} {'dt':>6} {'phi/pi':>6} {'pieces':>7} {'max':>4} {'sensor':>7} {'roots':>6} "
          f"{'evals/root':>10} {'max':>4} {'located':>8} {'unlocated':>9}")
    for wall in a.walls.split(","):
        for dt in (float(d) for d in a.dts.split(",")):
            for phi in math.pi * np.arange(1, 9) / 8:
                _COUNT.clear()
                _EVALS.clear()
                _PIECES.clear()
                b = wc.batch_section(wall, phi=[phi], dt=dt, t_max=a.t_max, method="events", parallel=False)
                n = len(_PIECES)
                ev_mean = np.mean(_EVALS) if _EVALS else 0.0
                ev_max = max(_EVALS) if _EVALS else 0
                print(f"{wall:>9} {dt:>6g} {phi / math.pi:>6.3f} {np.mean(_PIECES):>7.2f} {max(_PIECES):>4d} "
                      f"{_COUNT['_sense'] / n:>7.2f} {len(_EVALS) / n:>6.2f} {ev_mean:>10.1f} {ev_max:>4d} "
                      f"{int(b['switches'].values[0]):>8d} {int(b['unlocated_switches'].values[0]):>9d}", flush=True)


if __name__ == "__main__":
    main()
