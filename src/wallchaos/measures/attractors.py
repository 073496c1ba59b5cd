"""Telling attractors apart: the package's two "same attractor" rules, for two purposes.

:func:`same_attractor` / :func:`match_attractors` compare runs' post-transient section
*clouds* in (y, θ) (basins of attraction, attractor jumps at bifurcation points), as
below. :func:`attractor_groups` groups the runs of one bifurcation-diagram column by a
single coordinate's *value sets* (Hausdorff distance within an absolute plus a spread-
relative tolerance), the cheap rule that colours the diagrams.

An attractor is seen through the section points a run leaves after its transient. Two
runs reached the same attractor when their clouds cover each other: the distance used is

    d(A, B) = max( q_0.9 { min_b |a − b| : a in A },  q_0.9 { min_a |a − b| : b in B } )

with |·| the max-norm over the section coordinates (y in lengths, θ in radians, wrapped)
and q_0.9 the 90 % quantile -- a Hausdorff distance that ignores the sparsest tenth of
each cloud. Two finite samples of one chaotic band are as far apart as the band is
sparsely sampled, so each cloud also has a *spacing* s, the same quantile of the
distances from its points to their nearest other point (0 for a periodic orbit, whose
points repeat). Clouds A and B are the same attractor when

    d(A, B) ≤ attractor_tol + max(s_A, s_B)

with ``attractor_tol`` (default ``config.ATTRACTOR_TOL`` = 0.1) above the step-phase jitter of
periodic orbits and below the distance between the distinct attractors found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.model.params import ParameterError, check_positive
from wallchaos.measures.periods import BACKWARD, LEFT, REGIMES
from wallchaos.measures.series import finite_count, hausdorff, spread

__all__ = ["cloud_distance", "cloud_spacing", "thin", "Signature", "same_attractor", "match_attractors",
           "grid_signatures", "attractor_groups"]


class _Partition:
    """Union-find over 0..n-1 (path halving): the connected components of a "same" relation."""

    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        parent = self.parent
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def join(self, a: int, b: int) -> None:
        """Put ``a``'s component under ``b``'s root."""
        self.parent[self.find(a)] = self.find(b)


def thin(cloud, n: int = config.ATTRACTOR_POINTS) -> np.ndarray:
    """At most ``n`` finite rows of a cloud, evenly spaced (all when there are fewer)."""
    c = np.asarray(cloud, dtype=np.float64)
    if c.ndim == 1:
        c = c[:, None]
    c = c[np.isfinite(c).all(axis=1)]
    if c.shape[0] > n:
        c = c[np.linspace(0, c.shape[0] - 1, n).round().astype(np.int64)]
    return c


def _pair_distances(a: np.ndarray, b: np.ndarray, angular) -> np.ndarray:
    dist = np.zeros((a.shape[0], b.shape[0]))
    for col in range(a.shape[1]):
        d = np.abs(a[:, col, None] - b[None, :, col])
        if col == angular:
            d %= 2 * math.pi
            np.minimum(d, 2 * math.pi - d, out=d)
        np.maximum(dist, d, out=dist)
    return dist


def cloud_distance(a, b, *, angular=1, quantile: float = 0.9) -> float:
    """The distance d(A, B) above between two clouds of shape (N, d) (inf when one is empty).

    ``angular`` names the column holding an angle (differences wrapped), None for none.
    """
    a, b = thin(a), thin(b)
    if a.shape[0] == 0 or b.shape[0] == 0:
        return math.inf
    if a.shape[1] != b.shape[1]:
        raise ParameterError(f"clouds of different dimensions: {a.shape[1]} and {b.shape[1]}")
    dist = _pair_distances(a, b, angular)
    return float(max(np.quantile(dist.min(axis=1), quantile), np.quantile(dist.min(axis=0), quantile)))


def cloud_spacing(a, *, angular=1, quantile: float = 0.9) -> float:
    """The spacing s of a cloud: the quantile of its points' distances to their nearest other point."""
    a = thin(a)
    if a.shape[0] < 2:
        return 0.0
    dist = _pair_distances(a, a, angular)
    np.fill_diagonal(dist, np.inf)
    return float(np.quantile(dist.min(axis=1), quantile))


@dataclass(frozen=True, eq=False)
class Signature:
    """What a run's attractor looks like: regime code, period, direction (+1 forward,
    −1 backward, 0 none), its post-transient section cloud (N, d) and that cloud's spacing."""

    regime: int
    period: int
    direction: int
    cloud: np.ndarray
    spacing: float = 0.0

    def describe(self) -> str:
        name = REGIMES[self.regime]
        return f"period {self.period}" if self.period > 1 else name


def same_attractor(a: Signature, b: Signature, *, attractor_tol: float = config.ATTRACTOR_TOL, angular=1,
                   by_regime: bool = True) -> bool:
    """Same direction and clouds within ``attractor_tol`` plus their spacing (see the module); with ``by_regime`` also
    the same regime and period.

    Without ``by_regime`` only the clouds count: a jittered long period and a
    quasi-periodic band on the same closed curve are then one attractor, as they are for
    the flow (the step grid locks the one and not the other).
    """
    if a.direction != b.direction or (a.regime == LEFT) != (b.regime == LEFT):
        return False
    if by_regime and (a.regime, a.period) != (b.regime, b.period):
        return False
    if a.regime == LEFT:
        return True
    return cloud_distance(a.cloud, b.cloud, angular=angular) <= attractor_tol + max(a.spacing, b.spacing)


def match_attractors(signatures, *, attractor_tol: float = config.ATTRACTOR_TOL, angular=1,
                     by_regime: bool = False):
    """Label runs by the attractor they reached.

    Each run is compared with one representative (its first run) of every attractor found
    so far, in run order, and joins the first that :func:`same_attractor` accepts, or
    founds a new one. (Representatives never match each other: the rule is symmetric,
    and each was compared with every earlier one when it founded its attractor.) Runs that
    left the wall get label −1. ``by_regime`` as in :func:`same_attractor` (default False: the
    clouds decide).

    Returns ``(labels, representatives)``: an int array, one label per run (0, 1, … in
    order of first appearance), and the representative Signature of each label.
    """
    attractor_tol = check_positive("attractor_tol", attractor_tol)
    same = dict(attractor_tol=attractor_tol, angular=angular, by_regime=by_regime)
    sigs = list(signatures)
    labels = np.full(len(sigs), -1, np.int64)
    reps: list[int] = []
    for j, s in enumerate(sigs):
        if s.regime == LEFT:
            continue
        for i, rj in enumerate(reps):
            if same_attractor(s, sigs[rj], **same):
                labels[j] = i
                break
        else:
            labels[j] = len(reps)
            reps.append(j)
    return labels, [sigs[r] for r in reps]


def grid_signatures(ds: xr.Dataset, dims: tuple[str, ...]) -> list[Signature]:
    """Signatures of every run of a grid with the section and regime records, in C order over ``dims``."""
    def flat(name):
        v = ds[name].transpose(*dims, ...).values
        return v.reshape(-1, *v.shape[len(dims):])

    y, th, yb, thb = flat("y"), flat("theta"), flat("y_back"), flat("theta_back")
    code, period = flat("regime"), flat("period")
    out = []
    for j in range(code.size):
        backward = int(code[j]) == BACKWARD
        cy, ct = (yb[j], thb[j]) if backward else (y[j], th[j])
        cloud = thin(np.column_stack([cy, ct]))
        direction = 0 if cloud.shape[0] == 0 else (-1 if backward else 1)
        out.append(Signature(int(code[j]), int(period[j]), direction, cloud, cloud_spacing(cloud)))
    return out


def attractor_groups(runs: np.ndarray, circular: bool = False, attractor_abs: float = config.ATTRACTOR_ABS,
                     attractor_rel: float = config.ATTRACTOR_REL) -> np.ndarray:
    """Label the runs of one bifurcation-diagram column by the attractor their values land on.

    Two runs share an attractor when the Hausdorff distance between their value sets is
    at most ``attractor_abs + attractor_rel · max(spread)``; groups are the connected
    components of that relation (single linkage), numbered in order of first appearance.

    Parameters
    ----------
    runs : array, (n_runs, n_points)
        Each run's section values of one coordinate, NaN-padded.
    circular : bool, default False
        The values are angles.

    Returns
    -------
    int array, (n_runs,)
        Group of each run, 0, 1, ...; −1 for a run with no values.
    """
    runs = np.asarray(runs, dtype=np.float64)
    m = runs.shape[0]
    has = finite_count(runs) > 0
    sp = np.nan_to_num(spread(runs), nan=0.0)
    part = _Partition(m)
    for i in range(m):
        for j in range(i + 1, m):
            if not (has[i] and has[j]) or part.find(i) == part.find(j):
                continue
            if hausdorff(runs[i], runs[j], circular) <= attractor_abs + attractor_rel * max(sp[i], sp[j]):
                part.join(j, i)
    labels = np.full(m, -1, np.int64)
    seen: dict[int, int] = {}
    for i in range(m):
        if has[i]:
            labels[i] = seen.setdefault(part.find(i), len(seen))
    return labels
