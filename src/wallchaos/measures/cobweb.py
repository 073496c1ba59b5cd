"""Cobweb (Verhulst) diagrams of one run's section values.

From the forward section values u_0, u_1, … of one run (u = y, or log(y + c) with the
paper's shift c = 2.65 for the sawtooth), the return map u_{n+1} against u_n, the
diagonal, and the staircase (u_n, u_n) → (u_n, u_{n+1}) → (u_{n+1}, u_{n+1}).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from wallchaos.model.params import DEFAULTS, ParameterError, check_finite, check_range
from wallchaos.integrate.section import BACKWARD, FORWARD, section
from wallchaos.labels import VARIABLES, label
from wallchaos.measures.bifurcation import DIRECTIONS, VALUES
from wallchaos.sweep.grid import run_length, transient_drop

__all__ = ["cobweb", "cobweb_from_section", "PAPER_LOG_SHIFT"]

#: The shift c of the paper's sawtooth cobweb, log(y + 2.65).
PAPER_LOG_SHIFT = 2.65


def cobweb_from_section(sec: xr.Dataset, *, value: str = "y", log_shift=None, transient: float = 0.0,
                        direction: str = "forward") -> xr.Dataset:
    """The cobweb of a section Dataset (from :func:`wallchaos.integrate.section`).

    Parameters
    ----------
    sec : xarray.Dataset
        One run's section (``k, t, y, theta, direction`` on ``crossing``).
    value : {"y", "theta"}, default "y"
    log_shift : float, optional
        When given, plot u = log(value + log_shift) instead of the value. Every kept value
        must then satisfy value + log_shift > 0; otherwise a ParameterError names the
        shift and the first offending value (no point is dropped).
    transient : float, default 0
        Fraction of the values discarded first, in [0, 1).
    direction : {"forward", "backward"}, default "forward"
        Which crossings form the sequence (a robot driving in −x has only backward ones).

    Returns
    -------
    xarray.Dataset
        ``u`` (dimension ``n``: the transformed values in order), ``u_next`` (dimension
        ``step``: pairs (u_n, u_{n+1}) as ``u_prev``/``u_next``), the staircase vertices
        ``stair_x``/``stair_y`` (dimension ``stair``), the raw values ``raw`` and their
        crossing index ``k``; the run's parameters, ``value``, ``log_shift`` (NaN when
        none), ``n_forward`` and ``n_backward`` in the attributes.
    """
    if value not in VALUES:
        raise ParameterError(f"value must be one of {', '.join(VALUES)}, got {value!r}")
    if direction not in DIRECTIONS:
        raise ParameterError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    dirs = sec["direction"].values
    n_fwd, n_bwd = int((dirs == FORWARD).sum()), int((dirs == BACKWARD).sum())
    want = FORWARD if direction == "forward" else BACKWARD
    sel = np.flatnonzero(dirs == want)
    drop = transient_drop(sel.size, transient)
    sel = sel[drop:]
    if sel.size < 2:
        raise ParameterError(
            f"a cobweb needs at least 2 {direction} section values after the transient, but this run has "
            f"{sel.size} ({n_fwd} forward and {n_bwd} backward crossings in all)"
            + ("; try direction='backward'" if direction == "forward" and n_bwd >= 2 else "")
        )
    raw = sec[value].values[sel]
    k = sec["k"].values[sel]
    if log_shift is None:
        u = raw.copy()
        shift = math.nan
    else:
        shift = check_finite("log_shift", log_shift)
        shifted = raw + shift
        bad = np.flatnonzero(~(shifted > 0))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(
                f"log_shift c = {shift:g}: log({value} + c) needs {value} + c > 0 for every section value, but "
                f"{value} = {raw[i]:.6g} ({value} + c = {shifted[i]:.3g}) at crossing k = {int(k[i])}, "
                f"and {bad.size} of {raw.size} values are ≤ −c; give a shift above {-raw.min():.6g}"
            )
        u = np.log(shifted)
    # (u0, u0) → (u0, u1) → (u1, u1) → (u1, u2) → …: x repeats each u, y lags by one.
    twice = np.repeat(u, 2)
    stair_x, stair_y = twice[:-1], twice[1:]
    ds = xr.Dataset(
        {
            "u": ("n", u),
            "raw": ("n", raw),
            "k": ("n", k),
            "u_prev": ("step", u[:-1]),
            "u_next": ("step", u[1:]),
            "stair_x": ("stair", stair_x),
            "stair_y": ("stair", stair_y),
        },
        attrs={**sec.attrs, "value": value, "log_shift": shift,
               "direction": direction, "transient": transient, "n_forward": n_fwd, "n_backward": n_bwd},
    )
    raw_units = VARIABLES[value][0]
    # u is the value itself, or the log of (value + c): a pure number.
    u_units, u_name = (raw_units, value) if log_shift is None else ("1", f"log({value} + {shift:g})")
    return label(ds, u=(u_units, f"u = {u_name}"), raw=(raw_units, f"{value} at the section crossing"),
                 u_prev=(u_units, f"u_n = {u_name}"), u_next=(u_units, f"u_(n+1) = {u_name}"),
                 stair_x=(u_units, "staircase vertex u_n"), stair_y=(u_units, "staircase vertex u_(n+1)"))


def cobweb(wall="sawtooth", *, phi, value: str = "y", log_shift=None, x0: float = DEFAULTS["x0"],
           y0: float = DEFAULTS["y0"], theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"],
           alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"], r: float = DEFAULTS["r"],
           dt: float = DEFAULTS["dt"], steps=None, t_max=None, law="linear", method: str = "rk4", transient: float = 0.0,
           direction: str = "forward") -> xr.Dataset:
    """Integrate one run and return its cobweb (see :func:`cobweb_from_section`).

    Takes the keywords of :func:`wallchaos.simulate` (run length ``t_max = T_MAX`` when
    neither ``steps`` nor ``t_max`` is given) and those of :func:`cobweb_from_section`.
    """
    if log_shift is not None:
        check_finite("log_shift", log_shift)
    steps, t_max = run_length(steps, t_max)
    sec = section(wall, phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt,
                  steps=steps, t_max=t_max, law=law, method=method)
    return cobweb_from_section(sec, value=value, log_shift=log_shift, transient=transient, direction=direction)
