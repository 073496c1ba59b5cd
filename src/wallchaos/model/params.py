"""Validated model parameters.

Every public entry point converts its keywords through the checks here, so a bad value
is refused with one kind of message everywhere: the parameter's name, its value and the
allowed range.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, fields

import numpy as np

__all__ = [
    "DEFAULTS",
    "T_MAX",
    "TRANSIENT",
    "PAPER_Y0",
    "ParameterError",
    "RobotParams",
    "parse_phi",
    "format_phi",
    "check_positive",
    "check_finite",
    "check_steps",
]


#: MODEL.md's defaults of the robot's parameters and of a run's initial state; the one place
#: they are written (every signature and the sweep spec take them from here).
DEFAULTS = {"v": 1.0, "alpha": 1.0, "R": 4.0, "r": 3.0, "dt": 0.1, "x0": 0.0, "y0": -2.0, "theta0": 0.0}

#: Default run length T (MODEL.md's bifurcation protocol: 3000, i.e. 30,000 steps at Δt = 0.1),
#: used wherever a run length may be left out.
T_MAX = 3000.0

#: Fraction of each run's section values discarded as transient (MODEL.md: the first 30 %).
TRANSIENT = 0.3

#: The paper's nine initial heights y0 = −1.0, −1.5, …, −5.0 (MODEL.md's bifurcation protocol).
PAPER_Y0 = tuple(-1.0 - 0.5 * i for i in range(9))


class ParameterError(ValueError):
    """An invalid parameter or input file: the message names it, its value and what is allowed."""


def _fmt(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return repr(value) if isinstance(value, str) else str(value)


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float, refusing non-numbers, NaN and infinities."""
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a finite number, got {_fmt(value)}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite number, got {_fmt(value)}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be a finite number, got {_fmt(value)}")
    return x


def check_positive(name: str, value) -> float:
    """A finite float > 0."""
    x = check_finite(name, value)
    if not x > 0:
        raise ParameterError(f"{name} must be > 0, got {_fmt(value)}")
    return x


def check_range(name: str, value, lo: float, hi: float, *, lo_open: bool, hi_open: bool,
                shown: str | None = None) -> float:
    """A finite float in the interval given by ``lo``, ``hi`` and their openness."""
    x = check_finite(name, value)
    ok_lo = x > lo if lo_open else x >= lo
    ok_hi = x < hi if hi_open else x <= hi
    if not (ok_lo and ok_hi):
        interval = shown or f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise ParameterError(f"{name} must be in {interval}, got {_fmt(value)}")
    return x


def check_steps(name: str, value) -> int:
    """A positive integer (a float such as 30000.0 is accepted only when it is whole)."""
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a positive integer, got {_fmt(value)}")
    if isinstance(value, (int, np.integer)):
        n = int(value)
    else:
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} must be a positive integer, got {_fmt(value)}") from None
        if not math.isfinite(x) or x != int(x):
            raise ParameterError(f"{name} must be a positive integer, got {_fmt(value)}")
        n = int(x)
    if n < 1:
        raise ParameterError(f"{name} must be a positive integer, got {_fmt(value)}")
    return n


_PHI_RE = re.compile(
    r"""^\s*
    (?:(?P<num>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*)?     # leading number
    (?:/\s*(?P<den>\d+\.?\d*|\.\d+)\s*)?                          # /den before pi
    (?P<pi>\*?\s*(?:pi|π))?                                       # the pi
    (?:\s*/\s*(?P<den2>\d+\.?\d*|\.\d+))?                         # /den after pi
    \s*$""",
    re.VERBOSE | re.IGNORECASE,
)


def parse_phi(text) -> float:
    """Read Φ in radians (``0.93``) or as a multiple of π (``19/64pi``, ``0.25pi``, ``pi/4``).

    Numbers pass through unchanged; strings are parsed. The result is *not* range checked:
    :class:`RobotParams` does that, so the message names the value the user typed.
    """
    if isinstance(text, (int, float, np.integer, np.floating)) and not isinstance(text, bool):
        return float(text)
    s = str(text)
    m = _PHI_RE.match(s)
    if not m or (m["num"] is None and m["pi"] is None):
        raise ParameterError(
            f"phi must be a number of radians or a multiple of pi such as '19/64pi', "
            f"'0.25pi' or 'pi/4', got {s!r}"
        )
    if m["pi"] is None and m["den2"] is not None:
        raise ParameterError(f"phi must be a number of radians or a multiple of pi, got {s!r}")
    value = float(m["num"]) if m["num"] is not None else 1.0
    for den in (m["den"], m["den2"]):
        if den is not None:
            d = float(den)
            if d == 0:
                raise ParameterError(f"phi has a zero denominator: {s!r}")
            value /= d
    if m["pi"] is not None:
        value *= math.pi
    return value


def format_phi(phi: float, max_den: int = 1024) -> str:
    """Φ as the paper writes it: ``19/64π`` when it is such a fraction, else radians."""
    x = phi / math.pi
    for den in (1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024):
        if den > max_den:
            break
        num = round(x * den)
        if num and abs(num / den - x) < 1e-12:
            if den == 1:
                return "π" if num == 1 else f"{num}π"
            return f"{num}/{den}π"
    return f"{phi:.6g}"


@dataclass(frozen=True)
class RobotParams:
    """The robot of MODEL.md. Frozen; every field is checked when it is built.

    Parameters
    ----------
    phi : float or str
        Half field of view Φ in radians, 0 < Φ ≤ π (strings such as ``"19/64pi"`` accepted).
    v : float, default 1
        Forward speed, > 0.
    alpha : float, default 1
        Turn gain α, > 0 (rad per unit time per unit of distance error).
    R : float, default 4
        Sensor range, > 0.
    r : float, default 3
        Set-point distance, 0 ≤ r ≤ R.
    dt : float, default 0.1
        RK4 step Δt, > 0.
    """

    phi: float
    v: float = 1.0
    alpha: float = 1.0
    R: float = 4.0
    r: float = 3.0
    dt: float = 0.1

    def __post_init__(self):
        phi = parse_phi(self.phi)
        object.__setattr__(
            self, "phi",
            check_range("phi", phi, 0.0, math.pi, lo_open=True, hi_open=False, shown="(0, pi]"),
        )
        for name in ("v", "alpha", "R", "dt"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        r = check_finite("r", self.r)
        if not 0.0 <= r <= self.R:
            raise ParameterError(f"r must be in [0, R] = [0, {self.R:g}], got {_fmt(self.r)}")
        object.__setattr__(self, "r", r)

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))
