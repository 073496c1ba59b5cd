"""Basins of attraction: which attractor each initial state (y0, θ0) reaches.

For one Φ, a grid of initial states (0, y0, θ0) is run through
:func:`wallchaos.sweep.run_grid` with the ``section`` and ``regime`` records; each run's
post-transient section cloud (forward, or backward for a robot that drives backwards)
and regime make its :class:`~wallchaos.measures.attractors.Signature`, and
:func:`~wallchaos.measures.attractors.match_attractors` labels the runs by attractor
(distance and tolerance in :mod:`wallchaos.measures.attractors`). Runs that left the wall
are labelled −1.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.io import check_output, write_dataset
from wallchaos.labels import label
from wallchaos.model.params import DEFAULTS, TRANSIENT, T_MAX, ParameterError, check_positive, parse_phi
from wallchaos.sweep import run_grid
from wallchaos.model.walls import get_wall
from wallchaos.measures.attractors import grid_signatures, match_attractors
from wallchaos.measures.periods import REGIMES
from wallchaos.sweep.grid import run_length

__all__ = ["basins_of_attraction", "write_basins", "BASIN_COLUMNS"]

BASIN_COLUMNS = ["y0", "theta0", "attractor", "regime", "period"]


def basins_of_attraction(wall="square", *, phi, y0=None, theta0=None, v: float = DEFAULTS["v"],
                         alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"], r: float = DEFAULTS["r"],
                         dt: float = DEFAULTS["dt"], steps: int | None = None, t_max: float | None = T_MAX,
                         law="linear", method: str = "rk4", transient: float = TRANSIENT, attractor_tol: float = config.ATTRACTOR_TOL,
                         progress: bool = False) -> xr.Dataset:
    """The basins of attraction of one Φ over a grid of initial states (0, y0, θ0).

    Parameters
    ----------
    wall : Wall or str, default "square"
    phi : float or str
        Half field of view Φ (radians, or "49/64pi").
    y0 : array_like, default 33 values from −5 to −1
        Initial heights (below the wall).
    theta0 : array_like, default 33 values from −π/2 to π/2
        Initial headings (radians).
    v, alpha, R, r, dt, law, method, steps, t_max, transient
        As in :func:`~wallchaos.measures.regimes.regime_map` (default t_max = 3000, transient 0.3).
    attractor_tol : float, default 0.1
        Attractor matching tolerance (see :mod:`wallchaos.measures.attractors`).
    progress : bool, default False

    Returns
    -------
    xarray.Dataset
        On (``y0``, ``theta0``): ``attractor`` (label, −1 for runs that left the wall),
        ``regime``, ``period``. On ``attractor``: ``attractor_regime``, ``attractor_period``,
        ``attractor_direction``, ``attractor_fraction`` (share of the grid),
        ``attractor_y``, ``attractor_theta`` (mean section point), and on
        (``attractor``, ``point``) the representative clouds ``cloud_y``, ``cloud_theta``.
    """
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    attractor_tol = check_positive("attractor_tol", attractor_tol)
    phi = parse_phi(phi)
    y0 = np.linspace(-5.0, -1.0, 33) if y0 is None else np.atleast_1d(np.asarray(y0, dtype=np.float64))
    theta0 = (np.linspace(-math.pi / 2, math.pi / 2, 33) if theta0 is None
              else np.atleast_1d(np.asarray(theta0, dtype=np.float64)))
    ds = run_grid(wall, axes={"y0": y0, "theta0": theta0},
                  fixed=dict(phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt), steps=steps, t_max=t_max, law=law, method=method,
                  records=("section", "regime"), transient=transient, max_points=config.ATTRACTOR_POINTS,
                  progress=progress)
    sigs = grid_signatures(ds, ("y0", "theta0"))
    labels, reps = match_attractors(sigs, attractor_tol=attractor_tol)
    shape = (y0.size, theta0.size)
    n_att = len(reps)
    frac = np.array([(labels == i).mean() for i in range(n_att)])
    codes = np.array([s.regime for s in sigs])
    periods = np.array([s.period for s in sigs])
    # An attractor's regime and period: the most common among the runs that reach it.
    att_regime = np.array([np.bincount(codes[labels == i]).argmax() for i in range(n_att)], np.int8)
    att_period = np.array([np.bincount(periods[(labels == i) & (codes == att_regime[i])]).argmax()
                           for i in range(n_att)], np.int64)
    npts = config.ATTRACTOR_POINTS
    cy = np.full((n_att, npts), np.nan)
    ct = np.full((n_att, npts), np.nan)
    for i, s in enumerate(reps):
        cy[i, :s.cloud.shape[0]] = s.cloud[:, 0]
        ct[i, :s.cloud.shape[0]] = s.cloud[:, 1]
    out = xr.Dataset(
        {
            "attractor": (("y0", "theta0"), labels.reshape(shape)),
            "regime": (("y0", "theta0"), ds["regime"].transpose("y0", "theta0").values),
            "period": (("y0", "theta0"), ds["period"].transpose("y0", "theta0").values),
            "attractor_regime": ("attractor_id", att_regime),
            "attractor_period": ("attractor_id", att_period),
            "attractor_direction": ("attractor_id", np.array([s.direction for s in reps], np.int8)),
            "attractor_fraction": ("attractor_id", frac),
            "attractor_y": ("attractor_id", np.array([np.mean(s.cloud[:, 0]) for s in reps])),
            "attractor_theta": ("attractor_id", np.array([np.mean(s.cloud[:, 1]) for s in reps])),
            "cloud_y": (("attractor_id", "point"), cy),
            "cloud_theta": (("attractor_id", "point"), ct),
        },
        coords={"y0": y0, "theta0": theta0, "attractor_id": np.arange(n_att)},
        attrs={**{k: val for k, val in ds.attrs.items() if k != "records"}, "phi": phi, "attractor_tol": attractor_tol,
               "left_fraction": float((labels < 0).mean())},
    )
    out["regime"].attrs.update(flag_values=list(REGIMES),
                               flag_meanings=" ".join(n.replace(" ", "_") for n in REGIMES.values()))
    out["attractor"].attrs["description"] = "attractor label (-1: left the wall)"
    return label(out)


def write_basins(ds: xr.Dataset, path) -> None:
    """netCDF (everything) for ``.nc``; for ``.csv`` the per-state table (y0, θ0, attractor, regime, period)."""
    p = check_output(path)
    if p.suffix.lower() == ".nc":
        write_dataset(ds, p)
        return
    flat = ds[["attractor", "regime", "period"]].stack(state=("y0", "theta0")).reset_index("state")
    if flat.sizes.get("state", 0) == 0:
        raise ParameterError("the basin grid is empty")
    write_dataset(flat, p, BASIN_COLUMNS)
