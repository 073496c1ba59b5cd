"""The root finder's switching function (switching_pole_free) against switching itself."""

from __future__ import annotations

import math

import numpy as np

import wallchaos as wc
from wallchaos.integrate.rk4 import run_rows
from wallchaos.model.params import RobotParams
from wallchaos.model.sensor import EDGE_LEFT, EDGE_RIGHT, INTERIOR, NONE, VERTEX
from wallchaos.model.switching import switching, switching_pole_free


def _rows(wall_name, phi):
    wall = wc.get_wall(wall_name)
    p = RobotParams(phi=phi, dt=0.1)
    return run_rows(p, "linear"), tuple(wall.geometry(p.R))


def _features(geo):
    """Every feature of copies −1 … 1: each segment's interior and both ray crossings, its
    start vertex, and nothing in range."""
    seg = geo[0]
    shift = geo[7][6]
    out = [(NONE, -1, 0, math.nan, math.nan)]
    for m in (-1, 0, 1):
        for i in range(seg.shape[0]):
            out += [(INTERIOR, i, m, 0.0, 0.0), (EDGE_LEFT, i, m, 0.0, 0.0), (EDGE_RIGHT, i, m, 0.0, 0.0),
                    (VERTEX, i, m, seg[i, 0] + m * shift, seg[i, 1])]
    return out


def test_same_sign_as_switching_everywhere_and_equal_without_ray_crossings():
    """Each term of the min/max is scaled by a positive factor, so the sign is the same at
    every state (where both are clear of rounding); without a ray crossing in the pair the
    two are the same numbers. Random states near the walls, every pair of features."""
    rng = np.random.default_rng(5)
    compared = equal = 0
    for wall_name in ("square", "triangle", "sawtooth", "sine"):
        for _ in range(6):
            phi = rng.uniform(0.05, 0.95) * math.pi
            prm, geo = _rows(wall_name, phi)
            feats = _features(geo)
            for _ in range(20):
                x, y, th = rng.uniform(0, 20), rng.uniform(-3.5, -0.5), rng.uniform(-math.pi, math.pi)
                for a in feats:
                    for b in feats[::3]:
                        g = switching(*a, *b, x, y, th, prm, geo)
                        h = switching_pole_free(*a, *b, x, y, th, prm, geo)
                        if EDGE_LEFT not in (a[0], b[0]) and EDGE_RIGHT not in (a[0], b[0]):
                            assert h == g or (math.isnan(h) and math.isnan(g))
                            equal += 1
                        elif math.isfinite(g) and abs(g) > 1e-9:
                            assert (h > 0.0) == (g > 0.0), (wall_name, phi, a, b, x, y, th, g, h)
                            compared += 1
    assert compared > 10000 and equal > 10000


def test_no_pole_where_the_ray_turns_parallel_to_the_segment():
    """The square's corner at Φ = π/8 (a state of a run): the vertex (15, −1) on the left
    edge ray while the bottom segment is collinear with it. Turning the heading by 1e-9 rad
    either way, the change "ray crossing → nothing in range" has a switching function that
    jumps by O(1) across the pole (the ray parallel to the line); the pole-free one stays
    within the state's offsets from the line (~1e-9) and keeps the sign."""
    prm, geo = _rows("square", math.pi / 8)
    x, y, th0 = 13.814338840881764, -1.0000000002218912, -0.39269908151157873
    edge = (EDGE_LEFT, 3, 1, 0.0, 0.0)
    none = (NONE, -1, 0, math.nan, math.nan)
    g = [switching(*edge, *none, x, y, th0 + d, prm, geo) for d in np.linspace(-1e-9, 1e-9, 41)]
    h = [switching_pole_free(*edge, *none, x, y, th0 + d, prm, geo) for d in np.linspace(-1e-9, 1e-9, 41)]
    assert max(abs(v) for v in g if math.isfinite(v)) > 0.1
    assert max(abs(v) for v in h) < 1e-7
    assert all((a > 0.0) == (b > 0.0) for a, b in zip(g, h) if abs(a) > 1e-12)
