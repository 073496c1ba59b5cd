"""Bifurcation diagrams: section values against Φ, with the measures the report reads.

MODEL.md's protocol: for each Φ of a grid (default Φ_k = kπ/N, k = 1..N) and each initial
state (0, y0, 0), y0 = −1.0, −1.5, …, −5.0, integrate for a time T (default 3000), keep
the section values (y, or θ for the triangle figure) after discarding the first 30 % as
transient. All runs go through :func:`wallchaos.sweep.run_grid`.

Direction: the diagram's values are the forward crossings by default. A robot that
drives backwards has none; its backward crossings are kept beside them (``y_back`` or
``theta_back``), every run is classified by ``motion``, and each column counts its
backward-only runs, so such runs are never silently dropped or mixed in.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.labels import VARIABLES, label
from wallchaos.model.params import (DEFAULTS, PAPER_Y0, T_MAX, TRANSIENT, ParameterError, check_finite, check_range,
                                    check_steps, parse_phi)
from wallchaos.model.walls import get_wall
from wallchaos.sweep import run_grid
from wallchaos.measures import series as measures
from wallchaos.measures.attractors import attractor_groups
from wallchaos.measures.periods import series_periods

__all__ = ["bifurcation", "phi_grid", "measure_columns", "density", "late_drift_record", "check_y0", "VALUES",
           "DIRECTIONS", "MOTION_NONE", "MOTION_FORWARD", "MOTION_BACKWARD", "MOTION_MIXED"]

VALUES = ("y", "theta")
DIRECTIONS = ("forward", "backward")

MOTION_NONE = 0       # no section crossing after the transient (circling, stuck)
MOTION_FORWARD = 1    # forward crossings only
MOTION_BACKWARD = -1  # backward crossings only: the robot drives in −x
MOTION_MIXED = 2      # both: the robot loops back over the section line


def late_drift_record(ctx) -> dict:
    """Record ``late_drift`` (built in, :data:`wallchaos.sweep.records.BUILTIN_RECORDS`): mean x
    velocity after the transient time, (x_T − kλ)/(T − t_k).

    Measured from the first crossing (either direction) at or after ``transient · T``,
    where x = kλ exactly, to the final state; NaN for a run with no crossing then. It is
    negative for a robot that drifts in −x, even one that loops and so also crosses
    forwards (the paper's backward robot turns "counter clockwise in ellipses").
    """
    n = ctx.counts.size
    out = np.full(n, np.nan)
    start = 0
    for j in range(n):
        c = int(ctx.counts[j])
        t = ctx.values[start:start + c, 0]
        k = ctx.k[start:start + c]
        start += c
        total = ctx.steps[j] * ctx.runs["dt"][j]
        i = int(np.searchsorted(t, ctx.transient * total))
        if i < c and t[i] < total:
            out[j] = (ctx.final[j, 0] - k[i] * ctx.section_period) / (total - t[i])
    return {"late_drift": ((), out)}



def phi_grid(count: int = 512, phi_min=None, phi_max=None) -> np.ndarray:
    """The Φ values of a diagram.

    Parameters
    ----------
    count : int, default 512
        Number of Φ values, ≥ 1.
    phi_min, phi_max : float or str, optional
        Range in radians (``"pi/4"`` style accepted), 0 < phi_min ≤ phi_max ≤ π. When
        both are omitted the grid is MODEL.md's Φ_k = kπ/N, k = 1..N; otherwise ``count``
        evenly spaced values from phi_min (default π/count) to phi_max (default π).

    Returns
    -------
    float array, (count,)
    """
    n = check_steps("phi_count", count)
    if phi_min is None and phi_max is None:
        return math.pi * np.arange(1, n + 1) / n
    lo = math.pi / n if phi_min is None else parse_phi(phi_min)
    hi = math.pi if phi_max is None else parse_phi(phi_max)
    lo = check_range("phi_min", lo, 0.0, math.pi, lo_open=True, hi_open=False, shown="(0, pi]")
    hi = check_range("phi_max", hi, 0.0, math.pi, lo_open=True, hi_open=False, shown="(0, pi]")
    if hi < lo:
        raise ParameterError(f"phi_max must be >= phi_min = {lo!r}, got {hi!r}")
    if n > 1 and hi == lo:
        raise ParameterError(f"phi_min and phi_max are both {lo!r}: a grid of {n} values needs phi_max > phi_min")
    return np.linspace(lo, hi, n) if n > 1 else np.array([lo])


def check_y0(y0) -> np.ndarray:
    """Distinct finite initial heights as a float array (refusing an empty list)."""
    arr = np.atleast_1d(np.asarray(y0, dtype=object)).ravel()
    if arr.size == 0:
        raise ParameterError("y0 must hold at least one initial height, got an empty list")
    out = [check_finite("y0", v) for v in arr]
    if len(set(out)) != len(out):
        raise ParameterError(f"y0 values must be distinct, got {out!r}")
    return np.array(out)


def bifurcation(wall="sawtooth", *, value: str = "y", phi=None, phi_count: int = 512, phi_min=None,
                phi_max=None, y0=PAPER_Y0, x0: float = DEFAULTS["x0"], theta0: float = DEFAULTS["theta0"],
                t_max: float = T_MAX, transient: float = TRANSIENT, direction: str = "forward",
                v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"],
                r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], law="linear", method: str = "rk4", bins: int = config.DENSITY_BINS,
                progress: bool = False) -> xr.Dataset:
    """Section values against Φ for several initial states, measured column by column.

    Parameters
    ----------
    wall : Wall or str, default "sawtooth"
    value : {"y", "theta"}, default "y"
        Which section coordinate to keep: y (length) or θ (radians, wrapped to (−π, π]).
    phi : array, optional
        Explicit Φ values (radians); otherwise :func:`phi_grid` of ``phi_count``,
        ``phi_min``, ``phi_max`` (default Φ_k = kπ/512).
    y0 : sequence of float, default the paper's −1.0, −1.5, …, −5.0
        Initial heights; every run starts at (x0, y0, θ0).
    x0, theta0 : float, default 0, 0
        Initial x and heading (radians).
    t_max : float, default 3000
        Integration time T of every run (T/Δt RK4 steps).
    transient : float, default 0.3
        Fraction of each run's section values (per direction) discarded, in [0, 1).
    direction : {"forward", "backward"}, default "forward"
        Which crossings are the diagram's values and are measured; the other direction's
        values are kept beside them.
    v, alpha, R, r, dt, law, method
        The robot and the integration method (see :func:`wallchaos.simulate`).
    bins : int, default ``config.DENSITY_BINS``
        Rows of the per-column density histogram.
    progress : bool, default False
        Show a progress bar.

    Returns
    -------
    xarray.Dataset
        Dimensions ``phi``, ``y0``, ``point`` (a run's values), ``bin``. Variables: the
        values ``y`` or ``theta`` (forward) and ``y_back`` or ``theta_back`` (backward),
        ``n_forward``/``n_backward`` (crossings over the whole run), the final state,
        and the measures of :func:`measure_columns` and :func:`density`. Attributes hold
        every parameter, ``value`` and ``direction``.
    """
    if value not in VALUES:
        raise ParameterError(f"value must be one of {', '.join(VALUES)}, got {value!r}")
    if direction not in DIRECTIONS:
        raise ParameterError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    wall = get_wall(wall)
    if phi is None:
        phis = phi_grid(phi_count, phi_min, phi_max)
    else:
        phis = np.array([parse_phi(p) for p in np.atleast_1d(np.asarray(phi, dtype=object)).ravel()])
    y0s = check_y0(y0)
    bins = check_steps("bins", bins)
    grid = run_grid(wall, axes={"phi": phis, "y0": y0s},
                    fixed=dict(x0=x0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt),
                    t_max=t_max, law=law, method=method, records=("section", "final", "late_drift"),
                    transient=transient, progress=progress)
    other = "theta" if value == "y" else "y"
    ds = grid.drop_vars([other, f"{other}_back", "t", "t_back"])
    ds.attrs.update(value=value, direction=direction, t_max=float(t_max), y0_values=y0s.tolist(),
                    x0=float(x0), theta0=float(theta0))
    ds = measure_columns(ds)
    return density(ds, bins)


def _primary(ds: xr.Dataset) -> tuple[str, str]:
    value = ds.attrs["value"]
    if ds.attrs["direction"] == "forward":
        return value, f"{value}_back"
    return f"{value}_back", value


def measure_columns(ds: xr.Dataset) -> xr.Dataset:
    """Add the per-run and per-column measures of a bifurcation dataset.

    Per run (phi, y0): ``n_kept``/``n_kept_back`` (values after the transient, each
    direction), ``motion`` (MOTION_* codes), ``period`` (0: none up to
    ``config.MAX_PERIOD``), ``n_distinct_run``, ``spread_run``, ``drift`` (mean x
    velocity (x_final − x0)/T; ``late_drift`` is the same after the transient),
    ``settling`` (:func:`~wallchaos.measures.series.settling_ratio`), ``jump_run``
    (Hausdorff distance to the same y0's values in the previous column), ``group``
    (attractor label within the column).
    Per column (phi): ``n_distinct`` (pooled over y0), ``n_bands``, ``spread``, ``jump``
    (Hausdorff distance to the previous column's values; NaN for the first),
    ``n_groups``, ``n_backward_only``, ``n_drifting_back`` (late_drift < 0),
    ``n_no_crossing``, ``n_mixed``, ``n_periodic``.
    All on the diagram's primary direction; tolerances in the attributes.
    """
    circular = ds.attrs["value"] == "theta"
    main, second = _primary(ds)
    vals = ds[main].values
    n_kept = measures.finite_count(vals)
    n_second = measures.finite_count(ds[second].values)
    n_fwd_kept = n_kept if ds.attrs["direction"] == "forward" else n_second
    n_bwd_kept = n_second if ds.attrs["direction"] == "forward" else n_kept
    motion = np.full(n_kept.shape, MOTION_NONE, np.int8)
    motion[(n_fwd_kept > 0) & (n_bwd_kept == 0)] = MOTION_FORWARD
    motion[(n_fwd_kept == 0) & (n_bwd_kept > 0)] = MOTION_BACKWARD
    motion[(n_fwd_kept > 0) & (n_bwd_kept > 0)] = MOTION_MIXED
    n_phi = vals.shape[0]
    pooled = vals.reshape(n_phi, -1)
    jump = np.full(n_phi, np.nan)
    jump_run = np.full(vals.shape[:2], np.nan)
    for i in range(1, n_phi):
        jump[i] = measures.hausdorff(pooled[i - 1], pooled[i], circular)
        for j in range(vals.shape[1]):
            jump_run[i, j] = measures.hausdorff(vals[i - 1, j], vals[i, j], circular)
    groups = np.stack([attractor_groups(vals[i], circular) for i in range(n_phi)])
    t_total = ds.attrs["steps"] * ds.attrs["dt"]
    runs_dims = ("phi", "y0")
    out = ds.assign(
        n_kept=(runs_dims, n_kept),
        n_kept_back=(runs_dims, n_bwd_kept if ds.attrs["direction"] == "forward" else n_fwd_kept),
        motion=(runs_dims, motion),
        period=(runs_dims, series_periods(vals, circular=circular)),
        n_distinct_run=(runs_dims, measures.distinct_count(vals, circular=circular)),
        spread_run=(runs_dims, measures.spread(vals)),
        drift=(runs_dims, (ds["x_final"].values - ds.attrs["x0"]) / t_total),
        settling=(runs_dims, measures.settling_ratio(vals)),
        jump_run=(runs_dims, jump_run),
        group=(runs_dims, groups),
        n_distinct=("phi", measures.distinct_count(pooled, circular=circular)),
        n_bands=("phi", measures.band_count(pooled, circular=circular)),
        spread=("phi", measures.spread(pooled)),
        jump=("phi", jump),
        n_groups=("phi", groups.max(axis=1) + 1),
        n_backward_only=("phi", (motion == MOTION_BACKWARD).sum(axis=1)),
        n_drifting_back=("phi", (ds["late_drift"].values < 0).sum(axis=1)),
        n_no_crossing=("phi", (motion == MOTION_NONE).sum(axis=1)),
        n_mixed=("phi", (motion == MOTION_MIXED).sum(axis=1)),
    )
    out["n_periodic"] = ("phi", (out["period"].values > 0).sum(axis=1))
    out["motion"].attrs.update(flag_values=[MOTION_BACKWARD, MOTION_NONE, MOTION_FORWARD, MOTION_MIXED],
                               flag_meanings="backward_only no_crossing forward_only mixed")
    out.attrs.update(distinct_tol=config.DISTINCT_TOL, max_period=config.MAX_PERIOD,
                     attractor_abs=config.ATTRACTOR_ABS, attractor_rel=config.ATTRACTOR_REL,
                     band_gap=config.BAND_GAP,
                     primary=main)
    return label(out, **_value_labels(out))


def _value_labels(ds: xr.Dataset) -> dict:
    """Units of the measures that are in the diagram's value's own units (y: length, θ: rad)."""
    value = ds.attrs.get("value", "y")
    units = VARIABLES[value][0]
    return {"spread_run": (units, f"spread of the run's {value} values"),
            "spread": (units, f"spread of the column's {value} values"),
            "jump_run": (units, f"jump of the run's {value} values"),
            "jump": (units, f"jump of the column's {value} values"),
            "bin_edge": (units, f"histogram bin edge of {value}")}


def density(ds: xr.Dataset, bins: int = config.DENSITY_BINS) -> xr.Dataset:
    """Add the per-column histogram of the primary values, for drawing millions of points.

    ``density`` (phi, bin) is each column's count per bin divided by the column's
    largest count, so a fixed point and a wide chaotic band are both visible on a
    logarithmic colour scale; ``bin_edge`` and ``phi_edge`` give the cell edges (θ on
    [−π, π], y over the values' range with a 2 % margin).
    """
    main, _ = _primary(ds)
    vals = ds[main].values
    phis = ds["phi"].values
    if ds.attrs["value"] == "theta":
        lo, hi = -math.pi, math.pi
    else:
        finite = vals[np.isfinite(vals)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
        pad = 0.02 * max(hi - lo, 1e-3)
        lo, hi = lo - pad, hi + pad
    edges = np.linspace(lo, hi, bins + 1)
    counts = np.zeros((phis.size, bins))
    for i in range(phis.size):
        col = vals[i].ravel()
        counts[i] = np.histogram(col[np.isfinite(col)], bins=edges)[0]
    peak = counts.max(axis=1, keepdims=True)
    dens = np.divide(counts, peak, out=np.zeros_like(counts), where=peak > 0)
    if phis.size > 1:
        mids = 0.5 * (phis[1:] + phis[:-1])
        phi_edges = np.concatenate([[phis[0] - (mids[0] - phis[0])], mids, [phis[-1] + (phis[-1] - mids[-1])]])
    else:
        phi_edges = np.array([phis[0] - 0.5 * math.pi / 512, phis[0] + 0.5 * math.pi / 512])
    out = ds.assign(
        density=(("phi", "bin"), dens.astype(np.float32)),
        bin_edge=("bin_edge", edges),
        phi_edge=("phi_edge", phi_edges),
    )
    out["density"].attrs["normalisation"] = "count per bin / the column's largest count"
    return label(out, **_value_labels(out))
