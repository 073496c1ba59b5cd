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

Other modules add records with :func:`register_record`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import xarray as xr

from wallchaos.integrate.crossing import wrap_angles
from wallchaos.integrate.rk4 import batch_runs, resolve_section_period, run_section_kernel
from wallchaos.model.laws import get_law
from wallchaos.model.params import RUN_PARAMETERS, ParameterError, parse_phi
from wallchaos.model.walls import get_wall

__all__ = ["run_grid", "register_record", "RECORDS", "Record", "grid_runs", "section_record"]

DEFAULTS = dict(phi=None, x0=0.0, y0=-2.0, theta0=0.0, v=1.0, alpha=1.0, R=4.0, r=3.0, dt=0.1)


@dataclass(frozen=True)
class Record:
    """A per-run result: ``compute(ctx) -> {name: (extra_dims, array of shape (n_runs, ...))}``.

    ``ctx`` is a :class:`RunContext` holding the chunk's runs and their raw section.
    """

    name: str
    compute: Callable
    description: str = ""


RECORDS: dict[str, Record] = {}


def register_record(name: str, compute: Callable, description: str = "") -> Record:
    """Make ``compute`` available as record ``name`` of :func:`run_grid` and sweep specs.

    Parameters
    ----------
    name : str
        The name used in ``records=`` and in a spec's ``records`` list.
    compute : callable
        ``compute(ctx: RunContext) -> {var: (extra_dims, array of shape (n_runs, ...))}``.
        Row j must depend on run j alone and the extra dimensions' lengths must not depend
        on which runs ``ctx`` holds (use ``ctx.max_points`` or constants): sweeps call it
        once per chunk, and their results must not depend on the chunking. Define it at
        module level, so that Dask workers receive it by reference (they import its module).
    description : str, default ""
        One line shown in listings.
    """
    rec = Record(name, compute, description)
    RECORDS[name] = rec
    return rec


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


def _after_transient(series: np.ndarray, transient: float) -> np.ndarray:
    drop = int(math.ceil(transient * len(series) - 1e-9))
    return series[drop:]


def section_record(ctx: RunContext) -> dict:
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
            kept = _after_transient(sel, ctx.transient)[-cap:] if cap else sel[:0]
            m = len(kept)
            out["t" + suffix][j, :m] = kept[:, 0]
            out["y" + suffix][j, :m] = kept[:, 1]
            out["theta" + suffix][j, :m] = kept[:, 2]
    res = {name: (("point",), arr) for name, arr in out.items()}
    res["n_forward"] = ((), n_fwd)
    res["n_backward"] = ((), n_bwd)
    return res


def final_record(ctx: RunContext) -> dict:
    return {"x_final": ((), ctx.final[:, 0]), "y_final": ((), ctx.final[:, 1]),
            "theta_final": ((), wrap_angles(ctx.final[:, 2]))}


register_record("section", section_record, "section values after the transient, both directions")
register_record("final", final_record, "final state of each run")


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
                 transient: float = 0.3, max_points: int, section_period=None, parallel: bool = True,
                 progress=None, geometry_R: float | None = None) -> dict:
    """Integrate flat runs and evaluate the records: ``{name: (extra_dims, array)}``.

    ``records`` holds names or :class:`Record` objects; a sweep's chunk tasks pass the
    objects, so a worker needs only to import the module that defines each record's
    function, not to have run its ``register_record``.
    """
    wall = get_wall(wall)
    lam = resolve_section_period(wall, section_period)
    k, vals, dirs, counts, final = run_section_kernel(wall, runs, steps, law, lam, parallel=parallel,
                                                      progress=progress, geometry_R=geometry_R)
    ctx = RunContext(wall, runs, steps, get_law(law), lam, transient, max_points, k, vals, dirs, counts, final)
    out = {}
    for rec in records:
        if not isinstance(rec, Record):
            if rec not in RECORDS:
                raise ParameterError(f"unknown record {rec!r}: use one of {', '.join(RECORDS)}")
            rec = RECORDS[rec]
        out.update(rec.compute(ctx))
    return out


def default_max_points(steps: int, v: float, dt: float, period: float, transient: float) -> int:
    """Room for every post-transient crossing of a robot that drives along the wall."""
    return int(math.ceil(steps * v * dt / period * (1 - transient))) + 8


def run_grid(wall="square", *, axes: dict, fixed: dict | None = None, steps=None, t_max=None, law="linear",
             records=("section", "final"), transient: float = 0.3, max_points: int | None = None,
             section_period=None, progress: bool = False, store=None, scheduler=None, workers: int | None = None,
             chunk_runs: int | None = None) -> xr.Dataset:
    """Run the outer product of ``axes`` and return the records labelled by the axes.

    Parameters
    ----------
    wall : Wall or str
    axes : dict
        Grid axes, e.g. ``{"phi": np.pi * np.arange(1, 513) / 512, "y0": [-1, -1.5, ...]}``.
        Keys among ``phi, x0, y0, theta0, v, alpha, R, r, dt``; their order is the
        dimensions' order.
    fixed : dict, optional
        Values of the other parameters (MODEL.md's defaults otherwise; ``phi`` must be an
        axis or fixed).
    steps, t_max : int or float
        Run length (one for the whole grid; 1000 steps when neither is given).
    records : tuple of str, default ("section", "final")
        What to keep of each run (see :data:`RECORDS`).
    transient : float, default 0.3
        Fraction of each run's section values discarded as transient, in [0, 1).
    max_points : int, optional
        Section values kept per run and direction (the last ones); default: room for a
        robot that drives the whole run along the wall (computed from the whole grid).
    section_period : float, optional
        Spacing λ of the section lines (default the wall's period).
    progress : bool, default False
        Show a progress bar (steps, chunks done, rate, time left) and a summary.
    store : str or Path, optional
        A folder for a resumable chunked store (see :mod:`wallchaos.sweep.store`): chunks
        already there are skipped, and a store of another grid is refused. Default: keep
        the results in memory only.
    scheduler : str or distributed.Client, optional
        Run the chunks on this Dask cluster (an address such as ``"tcp://host:8786"``).
    workers : int, optional
        Run the chunks on a local Dask cluster of this many worker processes, started and
        stopped here. Default (neither): embedded, all local cores, nothing to start.
    chunk_runs : int, optional
        Runs per chunk (default: the whole grid in memory; with a store or Dask, the rule
        of :func:`wallchaos.sweep.plan.auto_chunk_runs`). Results never depend on it.

    Returns
    -------
    xarray.Dataset
        One variable per record output, with the axes as dimensions and coordinates (and
        ``point`` for section values); parameters in the attributes. Bitwise the same for
        any executor, chunking or number of interruptions.
    """
    from wallchaos.sweep.engine import execute
    from wallchaos.sweep.spec import SweepSpec

    spec = SweepSpec(walls=(get_wall(wall),), axes=dict(axes), fixed=dict(fixed or {}), steps=steps,
                     t_max=t_max, law=law if isinstance(law, str) else get_law(law).name,
                     records=tuple(records), transient=transient, max_points=max_points,
                     section_period=section_period, chunk_runs=chunk_runs)
    return execute(spec, store=store, scheduler=scheduler, workers=workers, progress=progress)


def grid_dataset(wall, law, dims, coords, runs, out, attrs) -> xr.Dataset:
    shape = tuple(len(coords[d]) for d in dims)
    data = {}
    for name, (extra, arr) in out.items():
        data[name] = (dims + tuple(extra), arr.reshape(shape + arr.shape[1:]))
    ds = xr.Dataset(data, coords={d: coords[d] for d in dims})
    fixed = {k: float(runs[k][0]) for k in RUN_PARAMETERS if k not in dims}
    ds.attrs.update({"model": "wallchaos (MODEL.md)", "control_law": get_law(law).name, **wall.describe(),
                     **fixed, **attrs})
    return ds
