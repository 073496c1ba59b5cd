"""Control laws ω(s): the built-in laws, their numbers in the kernels, and the one check.

A law reaches the compiled integrators as a number in each run's parameter row (see
:mod:`wallchaos.model.rows`), and :func:`omega_kernel` turns the reading into ω with one
explicit branch per law. There is no default branch: a number that is not a built-in
law gives ω = NaN, which poisons the run visibly instead of quietly running another law
(the Python side never builds such a row: :func:`get_law` refuses anything that is not
one of :data:`LAWS`). Laws are numbered rather than passed as compiled functions because
numba cannot cache kernels that take a function argument: every process would recompile.

Adding a law: a number below, a branch in :func:`omega_kernel`, an entry in :data:`LAWS`
(and its naive twin in ``tests/model/test_laws.py``). A law with memory (an integral
term, a filter) adds its states to :data:`wallchaos.model.rows.STATE` and their
derivatives to :func:`wallchaos.model.dynamics.rhs_kernel`; its gains go in
:data:`wallchaos.model.rows.PARAMS`. Nothing in ``integrate`` changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wallchaos._numba_cache import njit
from wallchaos.model.params import ParameterError

__all__ = ["ControlLaw", "LAWS", "get_law", "omega_kernel", "LINEAR", "BANG_BANG", "SATURATED"]

LINEAR = 0
BANG_BANG = 1
SATURATED = 2


@njit(inline="always")
def omega_kernel(law, e, alpha):
    """Turn rate ω for the distance error e = s − r under law number ``law`` (NaN if none)."""
    if law == LINEAR:
        return alpha * e
    elif law == BANG_BANG:
        if e > 0.0:
            return alpha
        elif e < 0.0:
            return -alpha
        return 0.0
    elif law == SATURATED:
        return alpha * math.tanh(e)
    return math.nan


@dataclass(frozen=True)
class ControlLaw:
    """A control law ω(s): its name, its number in the kernels and its formula."""

    name: str
    number: int
    formula: str


LAWS: dict[str, ControlLaw] = {
    "linear": ControlLaw("linear", LINEAR, "ω = α (s − r)  (MODEL.md's law)"),
    "bang_bang": ControlLaw("bang_bang", BANG_BANG, "ω = α sign(s − r): full turn either way"),
    "saturated": ControlLaw("saturated", SATURATED, "ω = α tanh(s − r): linear near r, bounded far from it"),
}


def get_law(law) -> ControlLaw:
    """The built-in law named ``law`` (or ``law`` itself when it is one); anything else is refused.

    A :class:`ControlLaw` built by hand is accepted only when it equals a built-in law:
    the kernels know only the built-in numbers, and a law labelled "mine" must never run
    as whatever law its number happens to select.
    """
    if isinstance(law, ControlLaw):
        if LAWS.get(law.name) == law:
            return law
        raise ParameterError(
            f"law {law!r} is not a built-in control law: use one of {', '.join(LAWS)} "
            "(a new law needs its own branch in wallchaos.model.laws.omega_kernel)")
    if not isinstance(law, str) or law not in LAWS:
        raise ParameterError(f"unknown control law {law!r}: use one of {', '.join(LAWS)}")
    return LAWS[law]
