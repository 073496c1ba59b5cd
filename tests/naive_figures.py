"""Plain-Python references for the figures' data: a bifurcation column, the cobweb
staircase, and the measures of section values, written for clarity, not speed."""

from __future__ import annotations

import math

import naive


def bifurcation_column(wall, phi, y0s, steps, transient=0.3, **kw):
    """MODEL.md's protocol for one Φ: each run's forward section y values after the transient."""
    lam = wall.period
    out = []
    for y0 in y0s:
        rows = naive.trajectory(wall, 0.0, y0, 0.0, steps, phi=phi, **kw)
        fwd = [c for c in naive.section(rows, lam) if c[4] == 1]
        drop = math.ceil(transient * len(fwd) - 1e-9)
        out.append([c[2] for c in fwd[drop:]])
    return out


def staircase(u):
    """(u0, u0) → (u0, u1) → (u1, u1) → (u1, u2) → …"""
    pts = [(u[0], u[0])]
    for a, b in zip(u, u[1:]):
        pts.append((a, b))
        pts.append((b, b))
    return pts


def angle_diff(a, b, circular):
    d = a - b
    if circular:
        d = (d + math.pi) % (2 * math.pi) - math.pi
    return abs(d)


def distinct_count(values, tol, circular=False):
    """Clusters of values whose neighbours (sorted, wrapping for angles) are within tol."""
    v = sorted(x for x in values if not math.isnan(x))
    if not v:
        return 0
    n = 1 + sum(1 for a, b in zip(v, v[1:]) if b - a > tol)
    if circular and n > 1 and v[0] + 2 * math.pi - v[-1] <= tol:
        n -= 1
    return n


def hausdorff(a, b, circular=False):
    a = [x for x in a if not math.isnan(x)]
    b = [x for x in b if not math.isnan(x)]
    if not a or not b:
        return math.nan
    d = lambda x, y: angle_diff(x, y, circular)  # noqa: E731
    return max(max(min(d(x, y) for y in b) for x in a), max(min(d(x, y) for x in a) for y in b))


def padded(rows, width):
    """Series of different lengths as one array, NaN-padded at the end, as run_grid stores them."""
    import numpy as np

    out = np.full((len(rows), width), np.nan)
    for i, vals in enumerate(rows):
        out[i, :len(vals)] = vals
    return out
