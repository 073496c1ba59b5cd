"""Regime maps: regime, period and largest exponent for every Φ and initial state.

The map is computed by :func:`wallchaos.sweep.run_grid`, like every grid of the package,
with two built-in records defined here (named in :data:`wallchaos.sweep.records.BUILTIN_RECORDS`,
which loads them when a grid asks for them):

``regime``
    From the chunk's raw section (:class:`~wallchaos.sweep.grid.RunContext`): the regime
    code, period, 0–1 test K and progress of each run (:func:`~wallchaos.measures.periods.classify`
    with the defaults of ``wallchaos.config``), using the same transient rule as the
    ``section`` record (the first ``transient`` fraction of each direction's crossings).
``lyapunov``
    The two-trajectory kernel (:mod:`wallchaos.measures.lyapunov`) on the chunk's runs, with
    the same run length and transient fraction: ``lyapunov`` (flow), ``lyapunov_transverse``
    and ``lyapunov_map``.

:func:`regime_map` then gives each run one verdict: where the 0–1 test and λ⊥ disagree
(:func:`~wallchaos.measures.periods.dispute`) the run's ``regime`` is ``disputed``, and
``regime_series`` keeps what the section series alone says.

Both are module-level functions of the RunContext alone, so they run unchanged wherever
run_grid sends a chunk (an embedded loop or a Dask worker that imports this module).
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.io import check_output, write_dataset
from wallchaos.labels import label
from wallchaos.model.params import DEFAULTS, PAPER_Y0, TRANSIENT, T_MAX, ParameterError, check_positive, check_steps
from wallchaos.sweep import run_grid
from wallchaos.sweep.grid import after_transient, run_length
from wallchaos.model.walls import get_wall
from wallchaos.measures.lyapunov import default_d0, run_benettin
from wallchaos.measures.periods import REGIMES, classify, dispute

__all__ = ["regime_map", "write_regime_map", "reclassify", "regime_table", "regime_record", "lyapunov_record",
           "REGIME_COLUMNS", "DISPUTE_RULE"]

#: Blocks of Φ a regime map is cut into when it shows progress.
PROGRESS_BLOCKS = 16

#: Columns of the CSV table.
REGIME_COLUMNS = ["phi", "y0", "regime", "period", "zero_one", "progress", "n_forward", "n_backward",
                  "lyapunov", "lyapunov_transverse", "lyapunov_map", "regime_series", "switches", "sliding_segments"]


def _tails(ctx, j0: int, j1: int):
    """Post-transient forward and backward section rows (k, t, y, θ) of runs j0..j1."""
    vals = ctx.values[j0:j1]
    dirs = ctx.direction[j0:j1]
    ks = ctx.k[j0:j1]
    out = []
    for sign in (1, -1):
        sel = dirs == sign
        rows = np.column_stack([ks[sel], vals[sel]])
        out.append(after_transient(rows, ctx.transient))
    return out


def regime_record(ctx) -> dict:
    """The ``regime`` record: ``regime``, ``period``, ``zero_one``, ``progress`` per run."""
    n = ctx.counts.size
    code = np.zeros(n, np.int8)
    period = np.zeros(n, np.int64)
    k01 = np.full(n, np.nan)
    progress = np.zeros(n, np.int64)
    start = 0
    for j in range(n):
        c = int(ctx.counts[j])
        fwd, bwd = _tails(ctx, start, start + c)
        start += c
        main = fwd if len(fwd) >= len(bwd) else bwd
        progress[j] = int(main[-1, 0] - main[0, 0]) if len(main) else 0
        reg = classify(fwd[:, 2], fwd[:, 3], y_back=bwd[:, 2], theta_back=bwd[:, 3], progress=progress[j])
        code[j], period[j], k01[j] = reg.code, reg.period, reg.zero_one
    return {"regime": ((), code), "period": ((), period), "zero_one": ((), k01), "progress": ((), progress)}


def lyapunov_record(ctx) -> dict:
    """The ``lyapunov`` record: the two-trajectory exponents of every run (config defaults)."""
    res = run_benettin(ctx.wall, ctx.runs, ctx.steps, law=ctx.law, section_period=ctx.section_period,
                       transient=ctx.transient, method=ctx.method, run_keys=ctx.run_keys)
    return {"lyapunov": ((), res["flow"]), "lyapunov_transverse": ((), res["transverse"]),
            "lyapunov_map": ((), res["map"])}



#: The rule that settles a run's verdict, as the attributes and the report state it.
DISPUTE_RULE = ("a run the 0-1 test calls chaotic (K >= {k:g}) with lambda_transverse <= {z:g}, or quasi-periodic "
                "(K < {k:g}) with lambda_transverse > {z:g}, is disputed; regime_series keeps the series' verdict")


def _settle(ds: xr.Dataset) -> xr.Dataset:
    """One verdict per run: the series' regime checked against λ⊥ (when the map has it)."""
    if "lyapunov_transverse" not in ds:
        return ds
    series = ds["regime"].copy()
    ds["regime_series"] = series
    ds["regime"] = (series.dims, dispute(series.values, ds["lyapunov_transverse"].transpose(*series.dims).values))
    ds["regime_series"].attrs["description"] = "regime read from the section series alone (before the exponent)"
    ds.attrs.update(lyapunov_zero=config.LYAP_ZERO,
                    regime_rule=DISPUTE_RULE.format(k=config.ZERO_ONE_CHAOTIC, z=config.LYAP_ZERO))
    return ds


def _label(ds: xr.Dataset, period_tol, max_period) -> xr.Dataset:
    ds = _settle(ds)
    flags = dict(flag_values=list(REGIMES), flag_meanings=" ".join(n.replace(" ", "_") for n in REGIMES.values()))
    for name in ("regime", "regime_series"):
        if name in ds:
            ds[name].attrs.update(flags)
    ds["period"].attrs["description"] = "period on the section (0: none up to max_period)"
    ds["zero_one"].attrs["description"] = "K of the 0-1 test (NaN where a period was found)"
    ds["progress"].attrs["description"] = "section lines advanced over the post-transient crossings"
    for name, units in (("lyapunov", "1/time"), ("lyapunov_transverse", "1/time"), ("lyapunov_map", "1/crossing")):
        if name in ds:
            ds[name].attrs["units"] = units
    ds.attrs.update(period_tol=float(period_tol), max_period=int(max_period),
                    lyapunov_d0=default_d0(ds.attrs.get("method", "rk4")), lyapunov_renorm=config.LYAP_RENORM)
    return label(ds)


def reclassify(ds: xr.Dataset, *, period_tol: float = config.PERIOD_TOL,
               max_period: int = config.MAX_PERIOD) -> xr.Dataset:
    """Classify a regime map again with another tolerance, from its stored section values.

    Needs the ``section`` and ``regime`` records' variables (``y``, ``theta``, ``y_back``,
    ``theta_back``, ``progress``); uses the kept points (``max_points`` of them per run).
    """
    period_tol = check_positive("period_tol", period_tol)
    max_period = check_steps("max_period", max_period)
    missing = [v for v in ("y", "theta", "y_back", "theta_back", "progress") if v not in ds]
    if missing:
        raise ParameterError(f"reclassify needs the section and regime records: missing {', '.join(missing)}")
    out = ds.copy()
    grid = [d for d in ds["progress"].dims]
    flat = {v: ds[v].transpose(*grid, ...).values.reshape(-1, *ds[v].shape[len(grid):])
            for v in ("y", "theta", "y_back", "theta_back", "progress")}
    n = flat["progress"].size
    code = np.zeros(n, np.int8)
    period = np.zeros(n, np.int64)
    k01 = np.full(n, np.nan)
    for j in range(n):
        reg = classify(flat["y"][j], flat["theta"][j], y_back=flat["y_back"][j], theta_back=flat["theta_back"][j],
                       progress=int(flat["progress"][j]), period_tol=period_tol,
                       max_period=max_period)
        code[j], period[j], k01[j] = reg.code, reg.period, reg.zero_one
    shape = ds["progress"].shape
    out["regime"] = (grid, code.reshape(shape))
    out["period"] = (grid, period.reshape(shape))
    out["zero_one"] = (grid, k01.reshape(shape))
    return _label(out, period_tol, max_period)


def regime_map(wall="square", *, phi, y0=PAPER_Y0, theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"],
               alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"], r: float = DEFAULTS["r"],
               dt: float = DEFAULTS["dt"], steps: int | None = None, t_max: float | None = T_MAX, law="linear", method: str = "rk4",
               transient: float = TRANSIENT, lyapunov: bool = True, period_tol: float = config.PERIOD_TOL,
               max_period: int = config.MAX_PERIOD, max_points: int | None = None,
               progress: bool = False) -> xr.Dataset:
    """Regime, period and largest exponents for every Φ and initial state, with the section.

    Parameters
    ----------
    wall : Wall or str, default "square"
    phi : array_like
        The Φ grid (radians, or strings such as "19/64pi"); see
        :func:`~wallchaos.measures.bifurcation.phi_grid`.
    y0 : array_like, default the paper's nine states −1.0 … −5.0
        Initial heights; every run starts at (0, y0, theta0).
    theta0, v, alpha, R, r, dt, law, method
        The rest of the run (defaults 0, 1, 1, 4, 3, 0.1, "linear", "rk4"); with "events" the
        exponents are the event-located flow's too, and each run records its switches.
    steps, t_max : default t_max = 3000
        Length of every run (MODEL.md's protocol: 3000 time units).
    transient : float, default 0.3
        Fraction discarded, of each direction's crossings and of the Lyapunov run.
    lyapunov : bool, default True
        Also compute the exponents (a reference and two copies: about four times the cost).
    period_tol, max_period : default 0.05, 64
        Period detection (see :mod:`wallchaos.measures.periods`); other values than the
        defaults reclassify from the kept section points.
    max_points : int, optional
        Section points kept per run and direction (default all after the transient).
    progress : bool, default False
        Show a progress bar (over blocks of Φ, each one ``run_grid`` call).

    Returns
    -------
    xarray.Dataset
        Dimensions ``phi``, ``y0`` (and ``point``): the ``section`` record's ``y``,
        ``theta``, ``y_back``, ``theta_back``, ``n_forward``, ``n_backward``; ``regime``
        (codes in :data:`~wallchaos.measures.periods.REGIMES`), ``period``, ``zero_one``,
        ``progress``; and with ``lyapunov`` the exponents ``lyapunov``,
        ``lyapunov_transverse`` (1/time) and ``lyapunov_map`` (1/crossing), and
        ``regime_series`` (the section series' verdict alone): ``regime`` is then
        ``disputed`` where the 0–1 test and λ⊥ disagree (:data:`DISPUTE_RULE`).
    """
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    period_tol = check_positive("period_tol", period_tol)
    max_period = check_steps("max_period", max_period)
    records = ("section", "regime") + (("lyapunov",) if lyapunov else ())
    phis = np.atleast_1d(np.asarray(phi, dtype=object))
    kw = dict(fixed=dict(theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt), steps=steps, t_max=t_max, law=law, method=method,
              records=records, transient=transient, max_points=max_points)
    y0s = np.atleast_1d(np.asarray(y0, dtype=np.float64))
    if progress and phis.size > 1:
        # run_grid's bar counts the section's RK4 steps only; the exponents' kernel runs
        # inside a record, after it, for about three times as long. Blocks of Φ with one
        # bar over them show the whole work.
        from tqdm.auto import tqdm

        blocks = np.array_split(np.arange(phis.size), min(phis.size, PROGRESS_BLOCKS))
        parts = []
        for idx in tqdm(blocks, desc=f"{wall.name} regime map", unit="block"):
            parts.append(run_grid(wall, axes={"phi": phis[idx], "y0": y0s}, **kw))
        ds = xr.concat(parts, dim="phi", data_vars="minimal", coords="minimal", compat="override",
                       combine_attrs="override")
    else:
        ds = run_grid(wall, axes={"phi": phis, "y0": y0s}, **kw)
    if period_tol != config.PERIOD_TOL or max_period != config.MAX_PERIOD:
        return reclassify(ds, period_tol=period_tol, max_period=max_period)
    return _label(ds, period_tol, max_period)


def regime_table(ds: xr.Dataset) -> xr.Dataset:
    """The per-run variables of a regime map, flattened onto one ``run`` dimension."""
    names = [c for c in REGIME_COLUMNS if c in ds.data_vars]
    flat = ds[names].stack(run=("phi", "y0")).reset_index("run")
    return flat


def write_regime_map(ds: xr.Dataset, path) -> None:
    """Write a regime map: netCDF (everything) for ``.nc``, the per-run table for ``.csv``."""
    p = check_output(path)
    if p.suffix.lower() == ".nc":
        write_dataset(ds, p)
    else:
        flat = regime_table(ds)
        write_dataset(flat, p, [c for c in REGIME_COLUMNS if c in flat.variables])
