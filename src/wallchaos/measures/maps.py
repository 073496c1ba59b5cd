"""Reference maps with known answers, to check the section-series tools on.

The logistic map x ↦ r x (1 − x) has exponent ln 2 at r = 4, a stable period 2 for
3 < r < 1 + √6 and period 4 up to r ≈ 3.5441, period doubling points r_1 = 3,
r_2 = 1 + √6 ≈ 3.449490, r_3 ≈ 3.544090, r_4 ≈ 3.564407, and Feigenbaum's ratios.
"""

from __future__ import annotations

import numpy as np

from wallchaos.model.params import ParameterError, check_range, check_steps

__all__ = ["logistic", "logistic_series", "LOGISTIC_DOUBLINGS"]

#: The first period-doubling points of the logistic map (r at which period 2^n is born).
LOGISTIC_DOUBLINGS = (3.0, 3.449489742783178, 3.544090359551922, 3.564407266095661, 3.568759419544783)


def logistic(r: float):
    """The logistic map x ↦ r x (1 − x) for one r in (0, 4], as a function of a 1-point array."""
    r = check_range("r", r, 0.0, 4.0, lo_open=True, hi_open=False)

    def f(u):
        x = np.asarray(u, dtype=np.float64)
        return r * x * (1.0 - x)

    return f


def logistic_series(r, n: int, *, x0: float = 0.3, n_transient: int = 1000) -> np.ndarray:
    """Orbits of the logistic map: ``n`` values after ``n_transient`` iterates, for every r.

    ``r`` may be an array (one orbit per value, returned as rows, all iterated at once).
    """
    rr = np.atleast_1d(np.asarray(r, dtype=np.float64))
    if not ((rr > 0) & (rr <= 4)).all():
        raise ParameterError(f"r must be in (0, 4], got {rr[~((rr > 0) & (rr <= 4))][0]!r}")
    n = check_steps("n", n)
    x0 = check_range("x0", x0, 0.0, 1.0, lo_open=True, hi_open=True)
    if isinstance(n_transient, bool) or int(n_transient) != n_transient or n_transient < 0:
        raise ParameterError(f"n_transient must be a whole number of iterates >= 0, got {n_transient!r}")
    x = np.full(rr.shape, x0)
    for _ in range(int(n_transient)):
        x = rr * x * (1.0 - x)
    out = np.empty(rr.shape + (n,))
    for i in range(n):
        x = rr * x * (1.0 - x)
        out[..., i] = x
    return out[0] if np.ndim(r) == 0 else out
