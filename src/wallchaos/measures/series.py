"""Measures of Poincaré-section values, the numbers the report's verdicts rest on.

Every function works on arrays of section values whose last axis runs over the
crossings of one run (or one Φ column) in time order, padded at the end with NaN, as
:func:`wallchaos.sweep.run_grid` stores them. Leading axes (Φ, y0 ...) are kept, so a
whole bifurcation diagram is measured in a few vectorised passes.

``circular=True`` treats the values as angles: θ = π and θ = −π are the same heading, so
differences are taken modulo 2π.

Periods of such series are in :mod:`~wallchaos.measures.periods` (:func:`series_periods`),
attractor groups of a column in :mod:`~wallchaos.measures.attractors`.
"""

from __future__ import annotations

import math

import numpy as np

from wallchaos import config

__all__ = ["finite_count", "distinct_count", "band_count", "spread", "settling_ratio", "hausdorff"]

TWO_PI = 2.0 * math.pi


def finite_count(values: np.ndarray) -> np.ndarray:
    """Number of (non-NaN) values along the last axis."""
    return np.count_nonzero(np.isfinite(values), axis=-1)


def distinct_count(values: np.ndarray, distinct_tol: float = config.DISTINCT_TOL,
                   circular: bool = False) -> np.ndarray:
    """Number of distinct values along the last axis: clusters whose gaps exceed ``distinct_tol``.

    Parameters
    ----------
    values : array, (..., n)
        Section values padded with NaN.
    distinct_tol : float, default ``config.DISTINCT_TOL``
        Largest gap (same units as the values) inside one cluster.
    circular : bool, default False
        Angles: the gap between the largest and the smallest value wraps through ±π.

    Returns
    -------
    int array, (...)
        0 for a run with no values, 1 for a fixed point, p for a clean period-p orbit,
        about n for an aperiodic run.
    """
    v = np.sort(np.asarray(values, dtype=np.float64), axis=-1)  # NaN sorts last
    n = finite_count(v)
    with np.errstate(invalid="ignore"):
        gaps = np.count_nonzero(np.diff(v, axis=-1) > distinct_tol, axis=-1)
    out = np.where(n > 0, gaps + 1, 0)
    if circular:
        idx = np.maximum(n - 1, 0)[..., None]
        last = np.take_along_axis(v, idx, axis=-1)[..., 0]
        wrap_gap = v[..., 0] + TWO_PI - last
        # The two ends of the sorted list are one cluster when they meet through ±π.
        out = np.where((n > 1) & (out > 1) & (wrap_gap <= distinct_tol), out - 1, out)
    return out.astype(np.int64)


def band_count(values: np.ndarray, band_gap: float = config.BAND_GAP, circular: bool = False) -> np.ndarray:
    """Number of bands along the last axis: clusters of values separated by gaps > ``band_gap``.

    The same clustering as :func:`distinct_count` with a coarse tolerance: a chaotic band
    is one band however many values it holds; period doubling of bands shows as 1, 2, 4.
    """
    return distinct_count(values, band_gap, circular)


def spread(values: np.ndarray) -> np.ndarray:
    """Largest minus smallest value along the last axis (NaN for a run with no values)."""
    v = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(v)
    hi = np.where(ok, v, -np.inf).max(axis=-1, initial=-np.inf)
    lo = np.where(ok, v, np.inf).min(axis=-1, initial=np.inf)
    n = ok.sum(axis=-1)
    return np.where(n > 0, hi - lo, np.nan)


def settling_ratio(values: np.ndarray) -> np.ndarray:
    """Spread of the second half of each run's values over the spread of the first half.

    About 1 for a run that has settled on its attractor (periodic or chaotic); well
    below 1 for one still converging (a long transient). NaN when the first half has no
    spread (a settled fixed point) or a run holds fewer than 4 values.
    """
    v = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(v)
    n = ok.sum(axis=-1)
    idx = np.arange(v.shape[-1])
    half = (n // 2)[..., None]
    first = spread(np.where(ok & (idx < half), v, np.nan))
    second = spread(np.where(ok & (idx >= half), v, np.nan))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = second / first
    return np.where((n >= 4) & (first > 0), ratio, np.nan)


def _nearest(sorted_b: np.ndarray, a: np.ndarray, circular: bool) -> np.ndarray:
    """Distance from each of ``a`` to the nearest of ``sorted_b`` (angles: in (−π, π], modulo 2π)."""
    if circular:
        sorted_b = np.sort(np.concatenate([sorted_b - TWO_PI, sorted_b, sorted_b + TWO_PI]))
    i = np.searchsorted(sorted_b, a)
    lo = sorted_b[np.clip(i - 1, 0, sorted_b.size - 1)]
    hi = sorted_b[np.clip(i, 0, sorted_b.size - 1)]
    return np.minimum(np.abs(a - lo), np.abs(a - hi))


def hausdorff(a: np.ndarray, b: np.ndarray, circular: bool = False) -> float:
    """Hausdorff distance between two finite sets of values (NaN ignored).

    The largest distance from a point of either set to the nearest point of the other:
    0 for equal sets, the size of the jump when a diagram's branch moves or breaks.
    NaN when either set is empty.
    """
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    a = np.sort(a[np.isfinite(a)])
    b = np.sort(b[np.isfinite(b)])
    if a.size == 0 or b.size == 0:
        return math.nan
    return float(max(_nearest(b, a, circular).max(), _nearest(a, b, circular).max()))
