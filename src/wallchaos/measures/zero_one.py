"""The 0–1 test for chaos (Gottwald & Melbourne) on a section series.

For an observable φ_1 … φ_N (here a Poincaré section series) and a frequency c, the
translation variables are ``p_c(n) = Σ_{j≤n} φ_j cos(jc)`` and ``q_c(n) = Σ_{j≤n} φ_j sin(jc)``.
For regular dynamics (p, q) stays bounded; for chaotic dynamics it behaves like a
Brownian motion, so its mean-square displacement ``M_c(n)`` grows linearly in n. The
test statistic is ``K_c = corr(n, D_c(n))`` over n = 1 … n_cut, with the *modified*
displacement ``D_c(n) = M_c(n) − (E φ)² (1 − cos nc) / (1 − cos c)`` (the oscillating term
that a non-zero mean adds), and ``K`` is the median of K_c over random c in (π/5, 4π/5),
which discards the few resonant c at which even a periodic series gives K_c ≈ 1.

K ≈ 0 means regular (periodic or quasi-periodic), K ≈ 1 chaotic. It needs no phase space
reconstruction and no exponent; its reliability grows with N (Gottwald & Melbourne
recommend N of a few thousand; the paper's protocol leaves about 200 section points per
run, for which K of a regular series is typically below 0.3 and of a chaotic one above 0.7).

Reference: G. A. Gottwald and I. Melbourne, "On the implementation of the 0–1 test for
chaos", SIAM J. Appl. Dyn. Syst. 8, 129–145 (2009).
"""

from __future__ import annotations

import math

import numpy as np

from wallchaos import config
from wallchaos.model.params import ParameterError, check_range, check_steps

__all__ = ["zero_one_test", "zero_one_kc"]

#: Fewest values a series needs (n_cut = N/10 must leave a correlation over >= 4 lags).
MIN_LENGTH = 40


def _msd(phi: np.ndarray, c: np.ndarray, n_cut: int) -> np.ndarray:
    """M_c(n) for n = 1..n_cut, every c at once: mean over j of |z_{j+n} − z_j|², z = p + i q.

    The sum of squared increments is expanded as Σ|z_{j+n}|² + Σ|z_j|² − 2 Re Σ z_{j+n} z̄_j,
    the last term an autocorrelation computed by FFT, so the cost is O(N log N) per c.
    """
    n = phi.size
    j = np.arange(1, n + 1)
    z = np.cumsum(phi[None, :] * np.exp(1j * np.outer(c, j)), axis=1)
    size = 1 << (2 * n - 1).bit_length()
    f = np.fft.fft(z, size, axis=1)
    acf = np.fft.ifft(f * np.conj(f), axis=1)[:, 1:n_cut + 1].real  # Σ_j z_{j+n} z̄_j
    a2 = np.abs(z) ** 2
    csum = np.concatenate([np.zeros((c.size, 1)), np.cumsum(a2, axis=1)], axis=1)
    lags = np.arange(1, n_cut + 1)
    tail = csum[:, n][:, None] - csum[:, lags]          # Σ_{j>=n} |z_j|²
    head = csum[:, n - lags]                              # Σ_{j<N-n} |z_j|²
    return (tail + head - 2.0 * acf) / (n - lags)[None, :]


def zero_one_kc(series, c, *, n_cut: float = config.ZERO_ONE_N_CUT) -> np.ndarray:
    """K_c for each frequency in ``c`` (the statistic before the median). See :func:`zero_one_test`."""
    phi = _series(series)
    c = np.atleast_1d(np.asarray(c, dtype=np.float64))
    cut = _n_cut(phi.size, n_cut)
    mean = phi.mean()
    scale = np.abs(phi).max()
    if not np.ptp(phi) > 1e-12 * max(scale, 1e-300):
        # A constant series is the fixed point: bounded translation variables, K = 0.
        return np.zeros(c.size)
    # In blocks of frequencies, so memory stays bounded (~2^22 complex values) whatever n_c.
    block = max(1, (1 << 22) // (1 << (2 * phi.size - 1).bit_length()))
    m = np.concatenate([_msd(phi, c[i:i + block], cut) for i in range(0, c.size, block)], axis=0)
    lags = np.arange(1, cut + 1)
    osc = mean * mean * (1.0 - np.cos(np.outer(c, lags))) / (1.0 - np.cos(c))[:, None]
    d = m - osc
    xi = lags - lags.mean()
    dd = d - d.mean(axis=1, keepdims=True)
    den = np.sqrt((xi * xi).sum() * (dd * dd).sum(axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        kc = (dd * xi).sum(axis=1) / den
    return np.where(den > 0, kc, 0.0)


def zero_one_test(series, *, n_c: int = config.ZERO_ONE_N_C, c_range=config.ZERO_ONE_C_RANGE,
                  seed: int = config.ZERO_ONE_SEED, n_cut: float = config.ZERO_ONE_N_CUT) -> float:
    """The 0–1 test's K for a series: near 0 regular, near 1 chaotic.

    Parameters
    ----------
    series : array_like, 1-D
        The observable, e.g. the forward section values y (or θ) after the transient;
        at least 40 finite values.
    n_c : int, default 100
        Number of random frequencies c.
    c_range : (float, float), default (π/5, 4π/5)
        Interval the frequencies are drawn from (radians), inside (0, π).
    seed : int, default config.ZERO_ONE_SEED
        Seed of the frequencies: the same series always gives the same K.
    n_cut : float, default 0.1
        Largest lag of the mean-square displacement, as a fraction of the length N.

    Returns
    -------
    float
        The median over c of K_c = corr(n, D_c(n)), in [−1, 1].
    """
    n_c = check_steps("n_c", n_c)
    try:
        lo, hi = (float(v) for v in c_range)
    except (TypeError, ValueError):
        raise ParameterError(f"c_range must be two numbers, got {c_range!r}") from None
    lo = check_range("c_range[0]", lo, 0.0, math.pi, lo_open=True, hi_open=True)
    hi = check_range("c_range[1]", hi, lo, math.pi, lo_open=True, hi_open=True, shown=f"({lo:g}, pi)")
    c = np.random.default_rng(seed).uniform(lo, hi, n_c)
    return float(np.median(zero_one_kc(series, c, n_cut=n_cut)))


def _series(series) -> np.ndarray:
    try:
        phi = np.asarray(series, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("series must be numbers") from None
    if phi.ndim != 1:
        raise ParameterError(f"series must be 1-D, got shape {phi.shape}")
    if not np.isfinite(phi).all():
        raise ParameterError("series must be finite (drop NaN padding first)")
    if phi.size < MIN_LENGTH:
        raise ParameterError(f"series must have at least {MIN_LENGTH} values for the 0-1 test, got {phi.size}")
    return phi


def _n_cut(n: int, frac) -> int:
    frac = check_range("n_cut", frac, 0.0, 0.5, lo_open=True, hi_open=False)
    return max(4, int(n * frac))
