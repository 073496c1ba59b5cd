"""Period detection and regime classification of a run from its Poincaré section series.

A run is classified from the section points left after the transient, using their
direction (MODEL.md: forward +1, backward −1) and the section lines they lie on:

``left``
    No crossing after the transient, or no progress along the wall (all of them within
    one line of each other: the robot circles in place, away from the wall).
``backward``
    More backward than forward crossings: the robot drives in −x (the paper's sawtooth at
    Φ = 15π/16). Its period is read from the backward series.
``fixed point``
    Period 1 on the forward section: the same (y, θ) at every line, within ``period_tol``.
``periodic``
    Period k, 2 ≤ k ≤ ``max_period``: the smallest k with |P_{n+k} − P_n| ≤ period_tol in y and in
    θ (wrapped) for every post-transient point, given at least 2k points.
``quasi-periodic``
    No period up to ``max_period`` and a 0–1 test K below 0.5.
``chaotic``
    No period and K ≥ 0.5.
``undetermined``
    Too few points (fewer than ``min_points``) to tell.
``disputed``
    The 0–1 test and the transverse Lyapunov exponent λ⊥ disagree (:func:`dispute`):
    K ≥ 0.5 with λ⊥ ≤ ``config.LYAP_ZERO`` (a jittering series of a stable orbit), or
    K < 0.5 with λ⊥ > ``config.LYAP_ZERO``. Only given λ⊥; both values are kept
    beside the code, so nothing is decided by one of the two alone.

The tolerance matters in this model: a periodic orbit of the flow, integrated with a
fixed step, crosses the section at a slightly different step phase each time, which
jitters its section points by up to a few 1e-2 (more near switches of the sensed point);
the default ``period_tol`` = 0.05 reads such an orbit as periodic. With ``period_tol`` ~ 1e-9 the
classification is that of the discrete RK4 map itself, whose orbits often lock onto long
exact periods (15, 22, …) that are artefacts of the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wallchaos import config
from wallchaos.model.params import ParameterError, check_positive, check_steps
from wallchaos.measures.zero_one import MIN_LENGTH, zero_one_test

__all__ = ["detect_period", "series_periods", "classify", "Regime", "REGIMES", "regime_label",
           "dispute", "LEFT", "BACKWARD", "FIXED_POINT", "PERIODIC", "QUASI_PERIODIC", "CHAOTIC",
           "UNDETERMINED", "DISPUTED"]

LEFT = 0
BACKWARD = 1
FIXED_POINT = 2
PERIODIC = 3
QUASI_PERIODIC = 4
CHAOTIC = 5
UNDETERMINED = 6
DISPUTED = 7
#: Regime codes (as stored in tables) and their names.
REGIMES = {LEFT: "left", BACKWARD: "backward", FIXED_POINT: "fixed point", PERIODIC: "periodic",
           QUASI_PERIODIC: "quasi-periodic", CHAOTIC: "chaotic", UNDETERMINED: "undetermined",
           DISPUTED: "disputed"}


def regime_label(code: int, period: int) -> str:
    """A regime as tables and legends print it: "period 4" for a periodic run, else its name."""
    return f"period {int(period)}" if int(code) == PERIODIC else REGIMES[int(code)]


def _points(points, angular) -> tuple[np.ndarray, np.ndarray]:
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("points must be numbers") from None
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2:
        raise ParameterError(f"points must be a series (N,) or (N, d), got shape {p.shape}")
    p = p[np.isfinite(p).all(axis=1)]
    ang = np.zeros(p.shape[1], bool)
    if angular is not None:
        idx = np.atleast_1d(np.asarray(angular, dtype=np.int64))
        if idx.size and (idx.min() < 0 or idx.max() >= p.shape[1]):
            raise ParameterError(f"angular columns {list(idx)} out of range for {p.shape[1]} columns")
        ang[idx] = True
    return p, ang


def _least_periods(v: np.ndarray, angular: np.ndarray, period_tol: float, max_period: int) -> np.ndarray:
    """The one period rule, for series ``v`` of shape (..., n, d) (NaN rows only at the end).

    The least p ≤ ``max_period`` with |v[m + p] − v[m]| ≤ ``period_tol`` in every
    coordinate (``angular`` ones wrapped to (−π, π]) for every m, claimed only when the
    series shows it at least twice over (n ≥ 2p); 0 when there is none. Pairs reaching into
    the NaN padding neither pass nor fail.
    """
    n = np.isfinite(v).all(axis=-1).sum(axis=-1)
    out = np.zeros(v.shape[:-2], np.int64)
    for p in range(1, max_period + 1):
        if 2 * p > v.shape[-2]:
            break
        d = v[..., p:, :] - v[..., :-p, :]
        if angular.any():
            d[..., angular] = np.mod(d[..., angular] + math.pi, 2 * math.pi) - math.pi
        d = np.abs(d)
        with np.errstate(invalid="ignore"):
            worst = np.where(np.isfinite(d), d, -1.0).max(axis=(-2, -1))
        ok = (out == 0) & (n >= 2 * p) & (worst <= period_tol)
        out[ok] = p
    return out


def detect_period(points, *, period_tol: float = config.PERIOD_TOL, max_period: int = config.MAX_PERIOD,
                  angular=None) -> int:
    """The period of one series of section points, or 0 when it has none up to ``max_period``.

    Parameters
    ----------
    points : array_like, (N,) or (N, d)
        The series after its transient (rows with NaN, such as padding, are dropped).
    period_tol : float, default ``config.PERIOD_TOL`` = 0.05
        Two points are the same when every coordinate differs by at most this (absolute,
        in the coordinates' own units; angles wrapped first).
    max_period : int, default ``config.MAX_PERIOD`` = 64
        Longest period looked for. A period k needs at least 2k points.
    angular : int or sequence of int, optional
        Columns holding angles (differences wrapped to (−π, π]), e.g. 1 for (y, θ).

    Returns
    -------
    int
        The smallest k with |P_{n+k} − P_n| ≤ period_tol for every n, 0 if there is none.
    """
    period_tol = check_positive("period_tol", period_tol)
    max_period = check_steps("max_period", max_period)
    p, ang = _points(points, angular)
    return int(_least_periods(p, ang, period_tol, max_period))


def series_periods(values, *, period_tol: float = config.DISTINCT_TOL, max_period: int = config.MAX_PERIOD,
                   circular: bool = False) -> np.ndarray:
    """The period of every series of values along the last axis (leading axes kept), 0 for none.

    The rule of :func:`detect_period` on one coordinate at a time, vectorised over a whole
    bifurcation diagram (runs padded at the end with NaN, as :func:`wallchaos.sweep.run_grid`
    stores them). Its default tolerance is the tight ``config.DISTINCT_TOL`` (1e-8): a
    diagram's period counts the values an orbit *repeats*, where the regime classification
    (0.05) forgives the fixed step's jitter.

    Parameters
    ----------
    values : array, (..., n)
    period_tol, max_period : see :func:`detect_period`
    circular : bool, default False
        The values are angles (differences wrapped).

    Returns
    -------
    int array, (...)
    """
    v = np.asarray(values, dtype=np.float64)[..., None]
    return _least_periods(v, np.array([bool(circular)]), period_tol, max_period)


@dataclass(frozen=True)
class Regime:
    """The regime of one run: ``code`` (see :data:`REGIMES`), ``name``, ``period`` (0 when
    none), ``zero_one`` (K of the 0–1 test, NaN when not computed), the post-transient
    crossing counts and progress (section lines advanced) it was read from, and
    ``lyapunov`` (the λ⊥ it was checked against, NaN when none was given)."""

    code: int
    name: str
    period: int
    zero_one: float
    n_forward: int
    n_backward: int
    progress: int | None
    lyapunov: float = math.nan


def classify(y, theta=None, *, y_back=None, theta_back=None, progress: int | None = None,
             period_tol: float = config.PERIOD_TOL, max_period: int = config.MAX_PERIOD,
             min_points: int = config.MIN_SECTION_POINTS, chaotic_k: float = config.ZERO_ONE_CHAOTIC,
             lyapunov: float | None = None, lyapunov_zero: float = config.LYAP_ZERO) -> Regime:
    """Classify a run from its post-transient section series (see the module for the classes).

    Parameters
    ----------
    y, theta : array_like
        Forward section values after the transient (NaN padding allowed). ``theta`` may be
        omitted for a plain 1-D series (the logistic map, say).
    y_back, theta_back : array_like, optional
        Backward section values after the transient.
    progress : int, optional
        Section lines advanced over the kept crossings (``k_last − k_first``); below 2 in
        absolute value the run has left the wall. Not checked when omitted.
    period_tol, max_period : see :func:`detect_period` (defaults 0.05, 64).
    min_points : int, default 16
        Fewest points to classify at all (``undetermined`` below).
    chaotic_k : float, default 0.5
        K of the 0–1 test at or above which a series without period is chaotic.
    lyapunov : float, optional
        The run's transverse exponent λ⊥ (1/time). Given, a verdict of the 0–1 test that
        its sign contradicts becomes ``disputed`` (:func:`dispute`).
    lyapunov_zero : float, default ``config.LYAP_ZERO`` = 5e-3
        λ⊥ above this reads as chaotic.
    """
    if y_back is not None and (theta is None) != (theta_back is None):
        raise ParameterError("give theta and theta_back together (or neither)")
    fwd = _series_points(y, theta)
    bwd = _series_points(y_back, theta_back) if y_back is not None else np.zeros((0, fwd.shape[1]))
    n_f, n_b = fwd.shape[0], bwd.shape[0]
    main, code_if = (fwd, None) if n_f >= n_b else (bwd, BACKWARD)
    angular = 1 if main.shape[1] > 1 else None
    if n_f + n_b == 0 or (progress is not None and abs(int(progress)) < 2):
        return Regime(LEFT, REGIMES[LEFT], 0, math.nan, n_f, n_b, progress)
    if main.shape[0] < min_points:
        code = code_if if code_if is not None else UNDETERMINED
        return Regime(code, REGIMES[code], 0, math.nan, n_f, n_b, progress)
    period = detect_period(main, period_tol=period_tol, max_period=max_period, angular=angular)
    k = zero_one_test(main[:, 0]) if period == 0 and main.shape[0] >= MIN_LENGTH else math.nan
    if code_if is not None:
        code = code_if
    elif period == 1:
        code = FIXED_POINT
    elif period > 1:
        code = PERIODIC
    elif math.isnan(k):
        code = UNDETERMINED
    else:
        code = CHAOTIC if k >= chaotic_k else QUASI_PERIODIC
    lam = math.nan if lyapunov is None else float(lyapunov)
    code = int(dispute(code, lam, lyapunov_zero=lyapunov_zero))
    return Regime(code, REGIMES[code], period, k, n_f, n_b, progress, lam)


def dispute(code, lyapunov, *, lyapunov_zero: float = config.LYAP_ZERO):
    """Regime codes with every verdict of the 0–1 test that λ⊥ contradicts made ``disputed``.

    The one rule that makes a run's verdict agree with its exponent: ``chaotic`` (0–1 test
    K ≥ 0.5) with λ⊥ ≤ ``lyapunov_zero``, and ``quasi-periodic`` (K < 0.5) with
    λ⊥ > ``lyapunov_zero``, become :data:`DISPUTED`; every other code, and every run whose
    λ⊥ is NaN (not computed), is returned unchanged. Periodic verdicts are not the 0–1
    test's and stay. Works elementwise on arrays (same shape as ``code``).
    """
    c = np.asarray(code)
    lam = np.asarray(lyapunov, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        chaos_by_exp = lam > lyapunov_zero
        regular_by_exp = lam <= lyapunov_zero   # False for NaN
    bad = ((c == CHAOTIC) & regular_by_exp) | ((c == QUASI_PERIODIC) & chaos_by_exp)
    out = np.where(bad, DISPUTED, c).astype(c.dtype if c.dtype.kind in "iu" else np.int64)
    return out if out.ndim else out[()]


def _series_points(y, theta) -> np.ndarray:
    yy = np.atleast_1d(np.asarray(y, dtype=np.float64))
    if theta is None:
        p = yy[:, None]
    else:
        tt = np.atleast_1d(np.asarray(theta, dtype=np.float64))
        if tt.shape != yy.shape:
            raise ParameterError(f"y and theta must have the same shape, got {yy.shape} and {tt.shape}")
        p = np.column_stack([yy, tt])
    return p[np.isfinite(p).all(axis=1)]
