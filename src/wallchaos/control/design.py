"""Control gains from a fixed point's linearisation: OGY's, and discrete delayed feedback's.

Near z*, one iterate with the parameter changed by δ is z_{n+1} − z* ≈ A (z_n − z*) + w δ
(A = DP(z*), w = ∂P/∂p). Both laws feed back δ = g·(something) and are judged by the
multipliers of the closed loop's linearisation.

OGY (Ott, Grebogi & Yorke 1990), for a saddle with multipliers λ_u (|λ_u| > 1) and λ_s
(|λ_s| < 1), left eigenvector f_u of λ_u: δ = −λ_u (f_u·dz)/(f_u·w) puts the next point on
the stable direction, so the closed loop A + w gᵀ has multipliers {0, λ_s}. When z* is not
a real saddle (both unstable, or complex multipliers), g is the deadbeat pole placement
(both closed-loop multipliers 0, Ackermann's formula) instead. f_u·w = 0 (or [w, Aw]
singular) means the parameter cannot move the point off the unstable direction: not
controllable, which the design reports.

Discrete delayed feedback (Pyragas on the map): δ_n = K·(z_n − z_{n−1}); the loop is the
4-D map [dz_{n+1}, dz_n] = [[A + wKᵀ, −wKᵀ], [I, 0]] [dz_n, dz_{n−1}]. K is chosen to
minimise its spectral radius (a grid, then a shrinking pattern search). Its characteristic
polynomial at μ = 1 is det(I − A) whatever K, so an odd number of real multipliers above 1
can never be stabilised (the odd-number limitation); and in one dimension no K stabilises
λ < −3. The design reports the best radius it found, so a failure is a measured number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wallchaos import config

__all__ = ["Design", "left_unstable", "ogy_design", "delayed_design", "delayed_matrix", "odd_number_limited"]


@dataclass(frozen=True)
class Design:
    """A gain and what it promises: ``gain`` (g or K, 2 values), ``kind`` ("ogy", "deadbeat",
    "delayed"), ``radius`` (the closed loop's spectral radius), ``stabilisable`` (radius < 1
    and controllable) and ``reason`` (why not, with the numbers; "" when it is)."""

    gain: np.ndarray
    kind: str
    radius: float
    stabilisable: bool
    reason: str


def _sorted_eig(A):
    mu, V = np.linalg.eig(A)
    order = np.argsort(-np.abs(mu), kind="stable")
    return mu[order], V[:, order]


def left_unstable(A) -> np.ndarray:
    """The unit left eigenvector f_u of A's largest-modulus multiplier (real part, for a real one)."""
    A = np.asarray(A, dtype=np.float64)
    ml, W = np.linalg.eig(A.T)
    f = np.real(W[:, int(np.argmax(np.abs(ml)))])
    return f / np.linalg.norm(f)


def ogy_design(A, w) -> Design:
    """OGY's gain g (δ = g·dz) for z_{n+1} = A dz + w δ; deadbeat placement when not a real saddle."""
    A = np.asarray(A, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    mu, _V = _sorted_eig(A)
    real = np.all(np.abs(mu.imag) <= 1e-12 * np.maximum(1.0, np.abs(mu)))
    if real and abs(mu[0]) > 1.0 > abs(mu[1]):
        lu = float(mu[0].real)
        # Left eigenvector of λ_u: right eigenvector of Aᵀ.
        ml, W = np.linalg.eig(A.T)
        fu = np.real(W[:, int(np.argmin(np.abs(ml - lu)))])
        fw = float(fu @ w)
        if abs(fw) <= config.CONTROL_SINGULAR * np.linalg.norm(fu) * max(np.linalg.norm(w), 1e-300):
            return Design(np.zeros(2), "ogy", float(abs(lu)), False,
                          f"not controllable: w = {w.tolist()} is along the stable direction (f_u·w = {fw:.3g}), "
                          f"unstable multiplier {lu:.4g}")
        g = -lu * fu / fw
        kind = "ogy"
    else:
        C = np.c_[w, A @ w]
        if abs(np.linalg.det(C)) <= config.CONTROL_SINGULAR * max(np.linalg.norm(C) ** 2, 1e-300):
            return Design(np.zeros(2), "deadbeat", float(abs(mu[0])), False,
                          f"not controllable: [w, Aw] is singular, multipliers {np.round(mu, 4).tolist()}")
        # Ackermann: closed loop A + w gᵀ with characteristic polynomial μ², i.e. gᵀ = −[0 1] C⁻¹ A².
        g = -(np.array([0.0, 1.0]) @ np.linalg.solve(C, A @ A))
        kind = "deadbeat"
    radius = float(np.abs(np.linalg.eigvals(A + np.outer(w, g))).max())
    return Design(g, kind, radius, radius < 1.0, "" if radius < 1.0 else f"closed-loop radius {radius:.4g} >= 1")


def delayed_matrix(A, w, K) -> np.ndarray:
    """The 4-D linearisation of discrete delayed feedback δ_n = K·(z_n − z_{n−1})."""
    A = np.asarray(A, dtype=np.float64)
    wk = np.outer(w, K)
    n = A.shape[0]
    return np.block([[A + wk, -wk], [np.eye(n), np.zeros((n, n))]])


def odd_number_limited(A) -> bool:
    """True when A has an odd number of real multipliers above 1 (no delayed feedback can help)."""
    mu = np.linalg.eigvals(np.asarray(A, dtype=np.float64))
    real = np.abs(mu.imag) <= 1e-12 * np.maximum(1.0, np.abs(mu))
    return int(np.sum(real & (mu.real > 1.0))) % 2 == 1


def _radius(A, w, K) -> float:
    return float(np.abs(np.linalg.eigvals(delayed_matrix(A, w, K))).max())


def delayed_design(A, w) -> Design:
    """The K of discrete delayed feedback with the smallest closed-loop spectral radius found."""
    A = np.asarray(A, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    # K's natural scale: a gain that moves the point by about its own displacement.
    scale = 1.0 / max(float(np.linalg.norm(w)), 1e-12) * max(1.0, float(np.abs(np.linalg.eigvals(A)).max()))
    grid = np.linspace(-scale, scale, config.CONTROL_DELAYED_GRID)
    best = (math.inf, np.zeros(2))
    for a in grid:
        for b in grid:
            rad = _radius(A, w, (a, b))
            if rad < best[0]:
                best = (rad, np.array([a, b]))
    rad, K = best
    h = 2.0 * scale / (config.CONTROL_DELAYED_GRID - 1)
    while h > 1e-6 * scale:
        moved = False
        for dk in ((h, 0.0), (-h, 0.0), (0.0, h), (0.0, -h)):
            trial = K + np.array(dk)
            r2 = _radius(A, w, trial)
            if r2 < rad:
                rad, K, moved = r2, trial, True
        if not moved:
            h *= 0.5
    mu = np.linalg.eigvals(A)
    lu = mu[int(np.argmax(np.abs(mu)))]
    if odd_number_limited(A):
        reason = (f"odd-number limitation: an odd number of real multipliers above 1 (unstable {lu.real:.4g}); "
                  f"best closed-loop radius {rad:.4g}")
    elif rad >= 1.0:
        reason = (f"no gain stabilises it: best closed-loop radius {rad:.4g} >= 1 "
                  f"(unstable multiplier {np.round(lu, 4)}; in 1-D delayed feedback reaches only -3 < λ < 1)")
    else:
        reason = ""
    return Design(K, "delayed", rad, rad < 1.0, reason)
