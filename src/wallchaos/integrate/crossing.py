"""MODEL.md's section crossing rule, once, for every kernel that looks for crossings.

The section is ``x = kλ``. A crossing happens between steps n and n+1 when
``floor(x_n/λ) != floor(x_{n+1}/λ)``; it is forward (+1) when x increases, with
``k = floor(x_{n+1}/λ)``, and backward (−1) otherwise, with ``k = floor(x_n/λ)``. Values
at the crossing are interpolated linearly in ``f = (kλ − x_n)/(x_{n+1} − x_n)`` (θ on
its unwrapped values, then wrapped to (−π, π]).

The step loops (the section runner, the Lyapunov kernels) carry each step's cell
``floor(x/λ)`` to the next, so the rule takes both cells rather than dividing twice.
"""

from __future__ import annotations

import math

import numpy as np

from wallchaos._numba_cache import njit

__all__ = ["section_cell", "crossing", "crossing_point", "wrap_angle", "wrap_angles", "FORWARD", "BACKWARD", "NO_CROSSING"]

FORWARD = 1
BACKWARD = -1
NO_CROSSING = 0


@njit(_nrt=False, inline="always")
def section_cell(x, lam):
    """``floor(x/λ)``: the strip k λ <= x < (k+1) λ that x lies in."""
    return math.floor(x / lam)


@njit(_nrt=False, inline="always")
def crossing(x0, x1, c0, c1, lam):
    """The crossing between x0 (in cell c0) and x1 (in cell c1): ``(k, direction, f)``.

    ``direction`` is FORWARD, BACKWARD or NO_CROSSING (then k is c0 and f is 0).
    """
    if c1 == c0:
        return c0, NO_CROSSING, 0.0
    if x1 > x0:
        k = c1
        d = FORWARD
    else:
        k = c0
        d = BACKWARD
    return k, d, (k * lam - x0) / (x1 - x0)


@njit(_nrt=False, inline="always")
def crossing_point(x, y, th, x1, y1, th1, c0, c1, n, dt, lam):
    """MODEL.md's crossing of step n → n+1 with its interpolated point: (k, direction, t, y, θ).

    t, y and the unwrapped θ are interpolated linearly in the fraction f of
    :func:`crossing`, then θ is wrapped; direction is NO_CROSSING (and the rest 0) when the
    step crosses no line.
    """
    k, d, f = crossing(x, x1, c0, c1, lam)
    if d == NO_CROSSING:
        return k, d, 0.0, 0.0, 0.0
    t0 = n * dt
    t1 = (n + 1) * dt
    return k, d, t0 + f * (t1 - t0), y + f * (y1 - y), wrap_angle(th + f * (th1 - th))


@njit(_nrt=False)
def wrap_angle(theta):
    """θ wrapped to (−π, π] (Python's float %, which numba and numpy reproduce exactly)."""
    w = theta % (2.0 * math.pi)
    if w > math.pi:
        w -= 2.0 * math.pi
    return w


def wrap_angles(theta: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle` of every element (numpy), bit for bit the same."""
    w = np.mod(theta, 2 * np.pi)
    return np.where(w > np.pi, w - 2 * np.pi, w)
