"""``wallchaos sweep``: run a TOML sweep spec into a resumable store."""

from __future__ import annotations

import argparse

from wallchaos.cli._common import add_command

DESCRIPTION = """\
Run the grid of runs a TOML spec describes (walls × parameter axes; docs/sweeps.md) and
write the results into a chunked, compressed store folder, readable with
wallchaos.sweep.open_store or xarray. The spec is checked whole before anything starts.
Run the same command again after an interruption (even kill -9): finished chunks are
kept and only the rest is computed. A store made from another spec is refused.

Executors: embedded (default: all local cores, nothing to start), --scheduler ADDRESS
(an existing Dask cluster, e.g. one started by dask-jobqueue on SLURM or PBS), or
--workers N (a local Dask cluster of N processes). Results are bitwise identical on all.
"""


def _positive_int(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return n


def register(sub) -> None:
    p = add_command(sub, "sweep", "run a TOML sweep spec into a resumable store", DESCRIPTION)
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep spec (docs/sweeps.md)")
    p.add_argument("--out", required=True, metavar="STORE", help="store folder (created, or resumed)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of an existing Dask scheduler (tcp://host:8786); default: embedded")
    g.add_argument("--workers", type=_positive_int, metavar="N", default=None,
                   help="start a local Dask cluster of N worker processes for this sweep")
    p.add_argument("--chunk-runs", type=_positive_int, metavar="N", default=None,
                   help="runs per chunk (default: the spec's chunk_runs, the store's, or the automatic rule)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True,
                   help="show a progress bar (chunks done, rate, time left) and the summary")
    p.set_defaults(func=_sweep)


def _sweep(a) -> int:
    from wallchaos.sweep import run_sweep

    run_sweep(a.spec, a.out, scheduler=a.scheduler, workers=a.workers, chunk_runs=a.chunk_runs,
              progress=a.progress, summary=True)
    return 0
