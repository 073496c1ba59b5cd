"""The two-trajectory method's renormalisation: measure a copy's separation from its reference, pull it back.

Shared by the Lyapunov kernels (:mod:`wallchaos.measures.lyapunov`) and the controlled
runs' λ⊥ (:mod:`wallchaos.control.kernel`), so both measure a separation the same way,
operation for operation. Every function works on the first ``m`` slots of state rows
(``N_STATE``, the robot's, by default; a controller's memory when the caller says so) and
writes the separation into a scratch row ``sep``.
"""

from __future__ import annotations

import math

from wallchaos import config
from wallchaos._numba_cache import njit
from wallchaos.model.params import check_range
from wallchaos.model.rows import N_STATE

__all__ = ["pull_back", "renormalise", "renormalise_transverse", "remove_along", "default_d0", "resolve_d0"]


def default_d0(method: str) -> float:
    """The separation a two-trajectory exponent starts from when none is given: LYAP_D0
    (1e-8) with the fixed step, LYAP_EVENTS_D0 (1e-4) with located switches (see config:
    from smaller ones the event steps' non-smooth errors kick the copies apart at Δt ≳ 0.01)."""
    return config.LYAP_EVENTS_D0 if method == "events" else config.LYAP_D0


def resolve_d0(d0, method: str) -> float:
    """d0 checked against (0, 1), or the method's default (:func:`default_d0`) when None."""
    if d0 is None:
        return default_d0(method)
    return check_range("d0", d0, 0.0, 1.0, lo_open=True, hi_open=True)


@njit(_nrt=False, inline="always")
def pull_back(ref, copy, sep, d0, u, m=N_STATE):
    """log(d/d0) of the separation ``sep``, and the copy pulled back to ref + d0·sep/d.

    Returns ``(log, collapsed, f)`` with f = d0/d the factor applied (a caller scales
    the copy's other closed-loop state by it). A vanished (or non-finite) separation
    re-seeds the copy at ref + d0·u: its logarithm counts as 0, ``collapsed`` is 1 and f is 0.
    """
    d2 = 0.0
    for i in range(m):
        d2 += sep[i] * sep[i]
    d = math.sqrt(d2)
    if d > 0.0 and d < math.inf:
        f = d0 / d
        for i in range(m):
            copy[i] = ref[i] + sep[i] * f
        return math.log(d / d0), 0, f
    for i in range(m):
        copy[i] = ref[i] + d0 * u[i]
    return 0.0, 1, 0.0


@njit(_nrt=False, inline="always")
def remove_along(sep, fl, m=N_STATE):
    """Remove from ``sep`` its component along the flow vector ``fl`` (first ``m`` slots).

    A time shift along the orbit is (nearly) neutral; what is left is the transverse
    separation.
    """
    num = sep[0] * fl[0]
    den = fl[0] * fl[0]
    for i in range(1, m):
        num += sep[i] * fl[i]
        den += fl[i] * fl[i]
    c = num / den
    for i in range(m):
        sep[i] = sep[i] - c * fl[i]


@njit(_nrt=False, inline="always")
def renormalise(ref, copy, sep, d0, u, m=N_STATE):
    """:func:`pull_back` of the copy's whole separation copy − ref."""
    for i in range(m):
        sep[i] = copy[i] - ref[i]
    return pull_back(ref, copy, sep, d0, u, m)


@njit(_nrt=False, inline="always")
def renormalise_transverse(ref, copy, sep, fl, d0, u, m=N_STATE):
    """:func:`pull_back` of the copy's separation with its component along ``fl`` (the flow at ref) removed."""
    for i in range(m):
        sep[i] = copy[i] - ref[i]
    remove_along(sep, fl, m)
    return pull_back(ref, copy, sep, d0, u, m)
