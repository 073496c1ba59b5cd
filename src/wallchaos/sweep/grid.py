"""Grids of runs: the axes, the per-run records, and the embedded executor.

A grid is the outer product of ``axes`` (any of the run parameters ``phi, x0, y0,
theta0, v, alpha, R, r, dt``) with the other parameters held at ``fixed`` values. Each
run is integrated once; *records* turn its raw results into fixed-shape arrays:

``section``
    The Poincaré section after the transient (the first ``transient`` fraction of each
    direction's crossings is discarded, MODEL.md's protocol): forward values ``y``,
    ``theta``, ``t`` and backward values ``y_back``, ``theta_back``, ``t_back`` on a
    ``point`` dimension padded with NaN, and the counts ``n_forward`` and ``n_backward``
    over the whole run. A robot that drives backwards therefore shows up as
    ``n_forward == 0, n_backward > 0`` rather than vanishing.
``final``
    The final state ``x_final``, ``y_final``, ``theta_final``.

Records are looked up by name in :mod:`wallchaos.sweep.records`; :func:`run_grid` itself is
in :mod:`wallchaos.sweep.api` (it drives the executors of :mod:`wallchaos.sweep.engine`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from wallchaos.integrate.crossing import wrap_angles
from wallchaos.integrate.events import N_COUNTS
from wallchaos.integrate.rk4 import batch_runs, resolve_section_period, run_section_kernel
from wallchaos.labels import SECTION_RECORD, label
from wallchaos.model.brain import get_brain
from wallchaos.model.params import DEFAULTS as MODEL_DEFAULTS
from wallchaos.model.params import RUN_PARAMETERS, T_MAX, TRANSIENT, ParameterError, parse_phi
from wallchaos.model.walls import get_wall
# RECORDS is imported from here by wallchaos.sweep.plan.
from wallchaos.sweep.records import RECORDS, get_record

__all__ = ["RunContext", "grid_runs", "compute_runs", "section_record", "final_record", "after_transient",
           "transient_drop", "run_length", "default_max_points", "grid_dataset", "DEFAULTS", "RECORDS"]

#: A grid's run parameters in their canonical order, with MODEL.md's defaults (``phi`` has none).
DEFAULTS = {"phi": None, **{k: MODEL_DEFAULTS[k] for k in RUN_PARAMETERS if k != "phi"}}


@dataclass
class RunContext:
    """What a record sees of one chunk of runs."""

    wall: object
    runs: dict          # flat parameter arrays, one entry per run
    steps: np.ndarray   # RK4 steps per run
    law: object
    section_period: float
    transient: float
    max_points: int
    k: np.ndarray       # the raw section, all runs concatenated (see run_section_kernel)
    values: np.ndarray
    direction: np.ndarray
    counts: np.ndarray
    final: np.ndarray
    method: str = "rk4"           # the integration method of the runs (records that integrate use it)
    switches: np.ndarray | None = None   # (runs, 3) located, unlocated switches, sliding segments (events)
    run_keys: np.ndarray | None = None  # the runs' indices in the grid (their noise keys), None: 0, 1, ...


def run_length(steps=None, t_max=None) -> tuple[int | None, float | None]:
    """``(steps, t_max)`` with exactly one given: ``steps`` wins over ``t_max``; neither is ``T_MAX``.

    The run-length rule of every measure (docs/vocabulary.md).
    """
    if steps is not None:
        return steps, None
    return None, T_MAX if t_max is None else t_max


def transient_drop(n: int, transient: float) -> int:
    """How many of ``n`` values (or states) the ``transient`` fraction discards: ceil(transient · n).

    The one transient rule of the package (MODEL.md's protocol); the 1e-9 keeps 0.3 · 10
    from rounding up to 4.
    """
    return int(math.ceil(transient * n - 1e-9))


def after_transient(series: np.ndarray, transient: float) -> np.ndarray:
    """``series`` without its first ``transient`` fraction (see :func:`transient_drop`)."""
    return series[transient_drop(len(series), transient):]


def section_record(ctx: RunContext) -> dict:
    """The ``section`` record (see the module)."""
    n = ctx.counts.size
    cap = ctx.max_points
    out = {name: np.full((n, cap), np.nan) for name in ("y", "theta", "t", "y_back", "theta_back", "t_back")}
    n_fwd = np.zeros(n, np.int64)
    n_bwd = np.zeros(n, np.int64)
    start = 0
    for j in range(n):
        c = int(ctx.counts[j])
        vals = ctx.values[start:start + c]
        dirs = ctx.direction[start:start + c]
        start += c
        for sign, suffix, counter in ((1, "", n_fwd), (-1, "_back", n_bwd)):
            sel = vals[dirs == sign]
            counter[j] = len(sel)
            kept = after_transient(sel, ctx.transient)[-cap:] if cap else sel[:0]
            m = len(kept)
            out["t" + suffix][j, :m] = kept[:, 0]
            out["y" + suffix][j, :m] = kept[:, 1]
            out["theta" + suffix][j, :m] = kept[:, 2]
    res = {name: (("point",), arr) for name, arr in out.items()}
    res["n_forward"] = ((), n_fwd)
    res["n_backward"] = ((), n_bwd)
    return res


def final_record(ctx: RunContext) -> dict:
    """The ``final`` record: the final state of each run."""
    return {"x_final": ((), ctx.final[:, 0]), "y_final": ((), ctx.final[:, 1]),
            "theta_final": ((), wrap_angles(ctx.final[:, 2]))}



def grid_runs(axes: dict, fixed: dict | None = None) -> tuple[dict[str, np.ndarray], tuple[str, ...], dict]:
    """Validated flat per-run parameters for the outer product of ``axes``.

    Returns ``(runs, dims, coords)``: runs in C order over ``dims`` (the axes' order).
    """
    fixed = dict(fixed or {})
    unknown = [k for k in list(axes) + list(fixed) if k not in DEFAULTS]
    if unknown:
        raise ParameterError(f"unknown grid parameter {unknown[0]!r}: use {', '.join(DEFAULTS)}")
    both = set(axes) & set(fixed)
    if both:
        raise ParameterError(f"parameter {sorted(both)[0]!r} is both an axis and fixed")
    coords = {}
    for k, vals in axes.items():
        arr = np.atleast_1d(np.asarray(vals, dtype=object))
        if arr.ndim != 1 or arr.size == 0:
            raise ParameterError(f"axis {k!r} must be a non-empty list of values")
        try:
            coords[k] = np.array([parse_phi(v) if k == "phi" else float(v) for v in arr], dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError(f"axis {k!r} must hold numbers, got {list(arr)[:4]!r}") from None
    params = dict(DEFAULTS)
    params.update(fixed)
    if params["phi"] is None and "phi" not in axes:
        raise ParameterError("phi must be given, as an axis or a fixed value")
    shape = tuple(c.size for c in coords.values())
    mesh = np.meshgrid(*[np.arange(s) for s in shape], indexing="ij") if shape else []
    kw = {}
    for k in DEFAULTS:
        if k in coords:
            kw[k] = coords[k][mesh[list(coords).index(k)].ravel()]
        else:
            kw[k] = params[k]
    runs = batch_runs(**kw)
    n = int(np.prod(shape)) if shape else 1
    runs = {k: np.broadcast_to(v, (n,)).copy() for k, v in runs.items()}
    return runs, tuple(coords), coords


def compute_runs(wall, runs: dict, steps: np.ndarray, *, law="linear", records=("section", "final"),
                 transient: float = TRANSIENT, max_points: int, section_period=None, parallel: bool = True,
                 progress=None, geometry_R: float | None = None, method: str = "rk4", run_keys=None) -> dict:
    """Integrate flat runs and evaluate the records: ``{name: (extra_dims, array)}``.

    ``records`` holds names or :class:`~wallchaos.sweep.records.Record` objects; a sweep's
    chunk tasks pass the objects, so a worker needs only to import the module that defines
    each record's function, not to have run a ``register_record``. With ``method="events"``
    every run's ``switches``, ``unlocated_switches`` and ``sliding_segments`` are added.
    """
    wall = get_wall(wall)
    lam = resolve_section_period(wall, section_period)
    brain = get_brain(law)
    sw = np.zeros((steps.size, N_COUNTS), np.int64) if method == "events" else None
    k, vals, dirs, counts, final = run_section_kernel(wall, runs, steps, brain, lam, parallel=parallel,
                                                      progress=progress, geometry_R=geometry_R, method=method,
                                                      switches=sw, run_keys=run_keys)
    ctx = RunContext(wall, runs, steps, brain, lam, transient, max_points, k, vals, dirs, counts, final,
                     method, sw, run_keys)
    out = {}
    if sw is not None:
        out.update(switches=((), sw[:, 0]), unlocated_switches=((), sw[:, 1]), sliding_segments=((), sw[:, 2]))
    for rec in records:
        out.update(get_record(rec).compute(ctx))
    return out


def default_max_points(steps: int, v: float, dt: float, period: float, transient: float) -> int:
    """Room for every post-transient crossing of a robot that drives along the wall."""
    return int(math.ceil(steps * v * dt / period * (1 - transient))) + 8


def grid_dataset(wall, law, dims, coords, runs, out, attrs) -> xr.Dataset:
    shape = tuple(len(coords[d]) for d in dims)
    data = {}
    for name, (extra, arr) in out.items():
        data[name] = (dims + tuple(extra), arr.reshape(shape + arr.shape[1:]))
    ds = xr.Dataset(data, coords={d: coords[d] for d in dims})
    fixed = {k: float(runs[k][0]) for k in RUN_PARAMETERS if k not in dims}
    ds.attrs.update({"model": "wallchaos (MODEL.md)", **get_brain(law).describe(), **wall.describe(),
                     **fixed, **attrs})
    return label(ds, **SECTION_RECORD)
