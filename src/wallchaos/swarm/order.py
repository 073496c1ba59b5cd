"""Order parameters of a swarm over time: platoons, what robots see, heading, overlaps.

From a swarm run (:func:`wallchaos.swarm`, dimensions (t, robot)), per recorded time:

``clusters``, ``largest_cluster``
    Platoons: robots i and j are linked when one lies within the other's sensing range,
    ``|c_i − c_j| <= max(R_i + ρ_j, R_j + ρ_i)`` (nearest image on a ring), whatever their
    headings; a platoon is a connected component of that graph (union–find over the
    pairs a sweep along x finds, each pair decided by the exact distance test).
``spacing_cv``
    The coefficient of variation of the gaps between consecutive robots along the wall
    (x on the ring; 0 evenly spaced, about 1 for independent uniform positions).
``robot_readings``
    The fraction of robots whose reading came from another robot rather than the wall.
``polarisation``, ``heading``
    |⟨e^{iθ}⟩| over the robots (1 all aligned, ~0 disordered) and its argument.
``backwards``
    The fraction of robots moving backwards along the wall (cos θ < 0).
``overlapping``, ``overlap_pairs``
    Robots whose disc overlaps another's, and the number of overlapping pairs.

``cluster_size`` (dimension ``size``) counts the platoons of each size over the recorded
times after the transient.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from numba import prange

from wallchaos._numba_cache import njit
from wallchaos.labels import label
from wallchaos.model.params import TRANSIENT, ParameterError, check_range

__all__ = ["order_parameters", "clusters", "ORDER_PARAMETERS"]

#: The per-time variables of :func:`order_parameters`.
ORDER_PARAMETERS = ("clusters", "largest_cluster", "spacing_cv", "robot_readings", "polarisation", "heading",
                    "backwards", "overlapping", "overlap_pairs")


@njit(_nrt=False, inline="always")
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit
def _cluster_labels(x, y, R, rho, L, cut, order, key, parent):
    """Union–find labels (a root per robot) of the sensing-range graph; returns the number of platoons.

    ``order`` and ``key`` are scratch of length n; ``cut`` >= max R + max ρ bounds the x
    gap of a linked pair. Candidates come from a sweep along x (cyclic on a ring: L > 0);
    each is decided by the exact test on the nearest-image distance, so the graph is the
    all-pairs one.
    """
    n = x.shape[0]
    for i in range(n):
        parent[i] = i
        key[i] = x[i] - L * math.floor(x[i] / L) if L > 0.0 else x[i]
    srt = np.argsort(key)
    for a in range(n):
        order[a] = srt[a]
    reach = cut * (1.0 + 1e-9) + 1e-12
    for a in range(n):
        i = order[a]
        for step in range(1, n):
            b = a + step
            if b >= n:
                if L <= 0.0:
                    break
                b -= n
            j = order[b]
            gap = key[j] - key[i]
            if gap < 0.0:
                gap += L
            if gap > reach:
                break
            wx = x[j] - x[i]
            if L > 0.0:
                wx -= L * math.floor(wx / L + 0.5)
            wy = y[j] - y[i]
            lim = max(R[i] + rho[j], R[j] + rho[i])
            if wx * wx + wy * wy <= lim * lim:
                ri = _find(parent, i)
                rj = _find(parent, j)
                if ri != rj:
                    parent[max(ri, rj)] = min(ri, rj)
    count = 0
    for i in range(n):
        parent[i] = _find(parent, i)
        if parent[i] == i:
            count += 1
    return count


@njit(parallel=True)
def _frames(x, y, R, rho, L, cut, labels, counts, largest):
    """Platoon labels, counts and largest sizes of every frame (rows of x, y)."""
    T, n = x.shape
    for f in prange(T):
        order = np.empty(n, np.int64)
        key = np.empty(n)
        size = np.zeros(n, np.int64)
        counts[f] = _cluster_labels(x[f], y[f], R, rho, L, cut, order, key, labels[f])
        big = 0
        for i in range(n):
            r = labels[f, i]
            size[r] += 1
            big = max(big, size[r])
        largest[f] = big


def clusters(x, y, R, rho, L: float = 0.0):
    """Platoons of one frame: ``(count, labels)``, a robot's label being its platoon's lowest index.

    x, y, R, rho are arrays of the n robots; L the ring length (0: no ring).
    """
    x, y, R, rho = (np.ascontiguousarray(np.broadcast_to(np.asarray(a, np.float64), np.shape(x)))
                    for a in (x, y, R, rho))
    if x.ndim != 1 or x.size < 1:
        raise ParameterError(f"x must be a non-empty 1-D array of positions, got shape {x.shape}")
    labels = np.empty((1, x.size), np.int64)
    counts = np.empty(1, np.int64)
    largest = np.empty(1, np.int64)
    _frames(x[None, :], y[None, :], R, rho, float(L), float(R.max() + rho.max()), labels, counts, largest)
    return int(counts[0]), labels[0]


def _spacing_cv(x: np.ndarray, L: float) -> np.ndarray:
    """Coefficient of variation of consecutive gaps along x, per row (cyclic on a ring)."""
    n = x.shape[1]
    if n < 2:
        return np.full(x.shape[0], np.nan)
    key = np.sort(x - L * np.floor(x / L) if L > 0 else x, axis=1)
    gaps = np.diff(key, axis=1)
    if L > 0:
        gaps = np.concatenate([gaps, (key[:, :1] + L) - key[:, -1:]], axis=1)
    mean = gaps.mean(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return gaps.std(axis=1) / mean


def order_parameters(ds: xr.Dataset, *, transient: float = TRANSIENT) -> xr.Dataset:
    """The order parameters of a swarm run over time (see the module), and their means.

    ``transient`` (fraction of the recorded times, in [0, 1)) is left out of the means
    (attributes ``mean_<name>``) and of ``cluster_size``; the time series is whole.
    """
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    need = [v for v in ("x", "y", "theta", "seen", "overlaps", "R", "radius") if v not in ds]
    if need or "robot" not in ds.dims:
        raise ParameterError(f"order_parameters needs a swarm run (variables over (t, robot)): missing {need}")
    L = float(ds.attrs.get("ring_length", 0.0))
    x = np.ascontiguousarray(ds["x"].transpose("t", "robot").values, dtype=np.float64)
    y = np.ascontiguousarray(ds["y"].transpose("t", "robot").values, dtype=np.float64)
    th = ds["theta"].transpose("t", "robot").values
    R = np.ascontiguousarray(ds["R"].values, np.float64)
    rho = np.ascontiguousarray(ds["radius"].values, np.float64)
    T, n = x.shape
    labels = np.empty((T, n), np.int64)
    counts = np.empty(T, np.int64)
    largest = np.empty(T, np.int64)
    _frames(x, y, R, rho, L, float(R.max() + rho.max()), labels, counts, largest)
    z = np.exp(1j * th).mean(axis=1)
    ov = ds["overlaps"].transpose("t", "robot").values
    data = {"clusters": counts, "largest_cluster": largest, "spacing_cv": _spacing_cv(x, L),
            "robot_readings": (ds["seen"].transpose("t", "robot").values >= 0).mean(axis=1),
            "polarisation": np.abs(z), "heading": np.angle(z), "backwards": (np.cos(th) < 0).mean(axis=1),
            "overlapping": (ov > 0).mean(axis=1), "overlap_pairs": ov.sum(axis=1) // 2}
    skip = int(math.ceil(transient * T - 1e-9))
    sizes = np.zeros(n + 1, np.int64)
    for f in range(skip, T):
        sizes += np.bincount(np.bincount(labels[f], minlength=n), minlength=n + 1)[:n + 1]
    sizes[0] = 0
    out = xr.Dataset({k: ("t", np.asarray(v)) for k, v in data.items()}, coords={"t": ds["t"].values})
    out["cluster_size"] = ("size", sizes)
    out = out.assign_coords(size=np.arange(n + 1))
    out.attrs.update(n_robots=n, ring_length=L, transient=transient)
    for k in ORDER_PARAMETERS:
        tail = out[k].values[skip:].astype(np.float64)
        tail = tail[np.isfinite(tail)]  # spacing of a lone robot is NaN
        out.attrs[f"mean_{k}"] = float(tail.mean()) if tail.size else math.nan
    units = {"clusters": "1", "largest_cluster": "robots", "spacing_cv": "1", "robot_readings": "1",
             "polarisation": "1", "heading": "rad", "backwards": "1", "overlapping": "1", "overlap_pairs": "1",
             "cluster_size": "platoons"}
    for k, u in units.items():
        out[k].attrs["units"] = u
    return label(out)
