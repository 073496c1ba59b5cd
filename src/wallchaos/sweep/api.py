"""The grid entry point: :func:`run_grid` turns keywords into a sweep spec and runs it.

It sits above :mod:`~wallchaos.sweep.spec` and :mod:`~wallchaos.sweep.engine` (which use
:mod:`~wallchaos.sweep.grid` for the runs and records), so no module of the sweep imports
another back.
"""

from __future__ import annotations

import xarray as xr

from wallchaos.model.brain import Brain
from wallchaos.model.controllers import Controller
from wallchaos.model.laws import get_law
from wallchaos.model.params import ParameterError
from wallchaos.model.params import TRANSIENT
from wallchaos.model.walls import get_wall
from wallchaos.sweep.engine import execute
from wallchaos.sweep.spec import SweepSpec

__all__ = ["run_grid"]


def run_grid(wall="square", *, axes: dict, fixed: dict | None = None, steps=None, t_max=None, law="linear",
             method: str = "rk4",
             records=("section", "final"), transient: float = TRANSIENT, max_points: int | None = None,
             section_period=None, progress: bool = False, store=None, scheduler=None, workers: int | None = None,
             chunk_runs: int | None = None, law_params: dict | None = None, sensors=None,
             seed: int | None = None) -> xr.Dataset:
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
        Run length (one for the whole grid; neither given: t_max = T_MAX, 3000).
    method : {"rk4", "events"}, default "rk4"
        Integration method of every run (docs/flow.md); "events" adds each run's
        ``switches``, ``unlocated_switches`` and ``sliding_segments``, and the records
        that integrate (``lyapunov``) use it too.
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
    law, law_params, sensors, seed
        As in :func:`wallchaos.simulate`; a Controller is passed by its source (so Dask
        workers can load it), and each run's noise key is its index in the grid.

    Returns
    -------
    xarray.Dataset
        One variable per record output, with the axes as dimensions and coordinates (and
        ``point`` for section values); parameters in the attributes. Bitwise the same for
        any executor, chunking or number of interruptions.
    """
    spec = SweepSpec(walls=(get_wall(wall),), axes=dict(axes), fixed=dict(fixed or {}), steps=steps,
                     t_max=t_max, law=_law_text(law), law_params=dict(law_params or _brain_field(law, "law_params")),
                     sensors=sensors if sensors is not None else _brain_field(law, "sensors"),
                     seed=seed if seed is not None else _brain_field(law, "seed"), method=method,
                     records=tuple(records), transient=transient, max_points=max_points,
                     section_period=section_period, chunk_runs=chunk_runs)
    return execute(spec, store=store, scheduler=scheduler, workers=workers, progress=progress)


def _brain_field(law, name):
    """A :class:`Brain` given as ``law`` brings its parameters, sensors and seed."""
    if not isinstance(law, Brain) or not law.controlled:
        return {} if name == "law_params" else None
    return {"law_params": dict(law.law_params), "sensors": law.sensors, "seed": law.seed}[name]


def _law_text(law) -> str:
    """A sweep names its law by text: a built-in or library name, or a controller's source."""
    if isinstance(law, Brain):
        law = law.controller if law.controlled else law.law
    if isinstance(law, str):
        return law
    if isinstance(law, Controller):
        if not law.source:
            raise ParameterError(f"controller {law.name!r} has no source: define it at module level of a file "
                                 "or module so that a sweep (and its workers) can load it")
        return law.source
    return get_law(law).name
