"""The Poincaré section x = kλ (MODEL.md), and helpers to read it.

The crossings themselves are found inside the compiled batch kernel, step by step, so
no trajectory is ever stored; the rule it applies (MODEL.md's) is
:func:`wallchaos.integrate.crossing.crossing`, the one definition every kernel uses.
This module holds the public :func:`section` and the helpers that read its result.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from wallchaos.integrate.crossing import BACKWARD, FORWARD
from wallchaos.integrate.rk4 import batch_section
from wallchaos.labels import label
from wallchaos.model.params import DEFAULTS, RUN_PARAMETERS

__all__ = ["section", "forward", "backward", "run_section", "FORWARD", "BACKWARD"]


def section(wall="square", *, phi, x0: float = DEFAULTS["x0"], y0: float = DEFAULTS["y0"],
            theta0: float = DEFAULTS["theta0"], v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"],
            R: float = DEFAULTS["R"], r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"],
            steps: int | None = None, t_max: float | None = None, law="linear",
            section_period: float | None = None, progress: bool = False, method: str = "rk4",
            law_params: dict | None = None, sensors=None, seed: int | None = None) -> xr.Dataset:
    """The Poincaré section of one run: every crossing of x = kλ, forward and backward.

    Takes the keywords of :func:`wallchaos.simulate` (and ``section_period``, the line
    spacing λ, default the wall's period). The trajectory is not stored, so a run of
    10^8 steps needs memory only for its crossings. ``method`` is "rk4" (MODEL.md) or
    "events" (:mod:`wallchaos.integrate.events`; the count of located switches is in the
    attributes). ``law`` may be a controller, with ``law_params``, ``sensors`` and ``seed``
    (docs/controllers.md).

    Returns
    -------
    xarray.Dataset
        On dimension ``crossing`` (an index coordinate 0, 1, ..., n−1): ``k`` (the line
        x = kλ), ``t``, ``y``, ``theta`` (wrapped to (−π, π]), ``direction`` (+1 forward,
        −1 backward), each with ``units`` and ``long_name``; the final state and all
        parameters (each with ``<name>_units``) in the attributes.
    """
    ds = batch_section(wall, phi=phi, x0=x0, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt,
                       steps=steps, t_max=t_max, law=law, section_period=section_period,
                       parallel=False, progress=progress, method=method, law_params=law_params, sensors=sensors,
                       seed=seed)
    return run_section(ds, 0)


def run_section(batch: xr.Dataset, i: int) -> xr.Dataset:
    """Run ``i`` of a :func:`~wallchaos.integrate.rk4.batch_section` result, as a section Dataset."""
    first, count = int(batch["first"][i]), int(batch["count"][i])
    out = batch[["k", "t", "y", "theta", "direction"]].isel(crossing=slice(first, first + count))
    out = out.drop_vars("run", errors="ignore").assign_coords(crossing=np.arange(count))
    out["crossing"].attrs.update(batch["crossing"].attrs)
    attrs = dict(batch.attrs)
    for name in RUN_PARAMETERS + ("steps", "x_final", "y_final", "theta_final", "switches", "unlocated_switches",
                                  "sliding_segments", "sliding_exits", "sliding_time", "stopped_at"):
        if name not in batch:
            continue
        val = batch[name].values[i]
        attrs[name] = val.item() if hasattr(val, "item") else val
    out.attrs = attrs
    return label(out)


def forward(sec: xr.Dataset) -> xr.Dataset:
    """Only the forward crossings (what the cobweb and bifurcation diagrams use)."""
    return sec.isel(crossing=np.flatnonzero(sec["direction"].values == FORWARD))


def backward(sec: xr.Dataset) -> xr.Dataset:
    """Only the backward crossings (a robot driving in −x has nothing else)."""
    return sec.isel(crossing=np.flatnonzero(sec["direction"].values == BACKWARD))
