"""Validated model parameters.

Every public entry point converts its keywords through the checks here, so a bad value
is refused with one kind of message everywhere: the parameter's name, its value and the
allowed range.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "DEFAULTS",
    "WALL_DEFAULTS",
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
    "check_range",
    "check_run_values",
    "check_set_point",
    "RUN_PARAMETERS",
    "RANGES",
]


#: MODEL.md's defaults of the robot's parameters and of a run's initial state; the one place
#: they are written (every signature and the sweep spec take them from here).
DEFAULTS = {"v": 1.0, "alpha": 1.0, "R": 4.0, "r": 3.0, "dt": 0.1, "x0": 0.0, "y0": -2.0, "theta0": 0.0}

#: MODEL.md's defaults of the built-in walls: amplitude A, wavelength λ, segments of the sine wall.
WALL_DEFAULTS = {"amplitude": 1.0, "wavelength": 10.0, "n": 64}

#: Default run length T (MODEL.md's bifurcation protocol: 3000, i.e. 30,000 steps at Δt = 0.1),
#: used wherever a run length may be left out.
T_MAX = 3000.0

#: Fraction of each run's section values discarded as transient (MODEL.md: the first 30 %).
TRANSIENT = 0.3

#: The paper's nine initial heights y0 = −1.0, −1.5, …, −5.0 (MODEL.md's bifurcation protocol).
PAPER_Y0 = tuple(-1.0 - 0.5 * i for i in range(9))


#: The run parameters of every entry point, in MODEL.md's order (robot, start, step).
RUN_PARAMETERS = ("phi", "x0", "y0", "theta0", "v", "alpha", "R", "r", "dt")

#: MODEL.md's range of each run parameter: (lower bound, lower bound open, upper bound, as
#: written in messages). x0, y0, θ0 may be any finite number; r is also bounded by R (see
#: :func:`check_set_point`).
RANGES = {
    "phi": (0.0, True, math.pi, "in (0, pi]"),
    "v": (0.0, True, math.inf, "> 0"),
    "alpha": (0.0, True, math.inf, "> 0"),
    "R": (0.0, True, math.inf, "> 0"),
    "r": (0.0, False, math.inf, "in [0, R]"),
    "dt": (0.0, True, math.inf, "> 0"),
    "x0": (-math.inf, False, math.inf, "a finite number"),
    "y0": (-math.inf, False, math.inf, "a finite number"),
    "theta0": (-math.inf, False, math.inf, "a finite number"),
}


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


def _number_text(value) -> str:
    v = value.item() if isinstance(value, (np.generic, np.ndarray)) else value
    return _fmt(float(v)) if isinstance(v, (float, int)) and not isinstance(v, bool) else _fmt(v)


def check_run_values(name: str, values) -> np.ndarray:
    """Every value of run parameter ``name`` (a number or an array) in MODEL.md's range.

    The one check of the run parameters: :class:`RobotParams`, the batch runners and the
    sweep specs all call it, so a bad value is refused with the same message everywhere
    (``"v must be > 0, got -1.0"``, naming the first bad value). Returns the values as a
    float64 array.
    """
    lo, lo_open, hi, shown = RANGES[name]
    arr = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(arr)
    if not finite.all():
        raise ParameterError(f"{name} must be a finite number, got {_number_text(arr[~finite].flat[0])}")
    bad = ((arr <= lo) if lo_open else (arr < lo)) | (arr > hi)
    if bad.any():
        raise ParameterError(f"{name} must be {shown}, got {_number_text(arr[bad].flat[0])}")
    return arr


def check_set_point(r, R, *, R_from: str | None = None) -> None:
    """r finite and 0 <= r <= R for every pair of (broadcast) values; ``R_from`` says where R was set."""
    rr, RR = np.broadcast_arrays(np.asarray(r, dtype=np.float64), np.asarray(R, dtype=np.float64))
    if not np.isfinite(rr).all():
        raise ParameterError(f"r must be a finite number, got {_number_text(rr[~np.isfinite(rr)].flat[0])}")
    bad = (rr < 0.0) | (rr > RR)
    if bad.any():
        i = np.flatnonzero(bad.ravel())[0]
        where = f" (R from {R_from})" if R_from else ""
        raise ParameterError(f"r must be in [0, R] = [0, {float(RR.flat[i]):g}], got {_number_text(rr.flat[i])}{where}")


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
    v: float = DEFAULTS["v"]
    alpha: float = DEFAULTS["alpha"]
    R: float = DEFAULTS["R"]
    r: float = DEFAULTS["r"]
    dt: float = DEFAULTS["dt"]

    def __post_init__(self):
        object.__setattr__(self, "phi", parse_phi(self.phi))
        for name in ("phi", "v", "alpha", "R", "r", "dt"):
            x = check_finite(name, getattr(self, name))
            object.__setattr__(self, name, x if name == "r" else float(check_run_values(name, x)))
        check_set_point(self.r, self.R)  # r's range depends on R

    def as_dict(self) -> dict:
        return asdict(self)
