"""The period-1 orbit of the section map and its linearisation, found from measured section data.

Nothing is entered by hand. A long uncontrolled run's forward section points (y, θ) give
candidates where the orbit nearly returns to itself (close returns: |z_{n+1} − z_n| small);
Newton's method on g(z) = P(z) − z, with the Jacobian by central finite differences of the
section map P (:class:`wallchaos.measures.lyapunov.SectionMap`, which restarts every iterate on
x = 0), refines each to a fixed point z*; A = DP(z*) and the parameter sensitivity
w = ∂P/∂p at z* are central secants over ``config.CONTROL_SECANT_STEP`` (the scale the
control acts on: the fixed-step map has small kinks where switches cross RK4 stages). The functions on a plain map (``jacobian``,
``newton_fixed_point``, ``close_returns``) take any callable, so the tests check them on maps
with known answers (Hénon, a linear saddle).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from wallchaos import config
from wallchaos.integrate.rk4 import batch_section
from wallchaos.control.events import EventSectionMap
from wallchaos.integrate.rk4 import check_method
from wallchaos.measures.lyapunov import section_map
from wallchaos.model.params import DEFAULTS, ParameterError, parse_phi
from wallchaos.model.rows import P_ALPHA, P_SET
from wallchaos.model.walls import get_wall

__all__ = ["FixedPoint", "PARAM_SLOTS", "close_returns", "jacobian", "newton_fixed_point", "find_fixed_point",
           "map_with", "real_or_modulus"]

#: The parameters control may act on, and their slots in the parameter row.
PARAM_SLOTS = {"r": P_SET, "alpha": P_ALPHA}


def _wrapped(d: np.ndarray, angular) -> np.ndarray:
    d = np.array(d, dtype=np.float64)
    if angular is not None:
        d[angular] = (d[angular] + math.pi) % (2 * math.pi) - math.pi
    return d


def close_returns(points, count: int, *, angular=None) -> np.ndarray:
    """The ``count`` points z_n of a series with the smallest max|z_{n+1} − z_n| (angles wrapped), best first."""
    z = np.asarray(points, dtype=np.float64)
    if z.ndim != 2 or z.shape[0] < 2:
        raise ParameterError(f"close returns need a series of at least 2 points (N, d), got shape {z.shape}")
    d = np.abs(_wrapped(z[1:] - z[:-1], None if angular is None else (slice(None), angular))).max(axis=1)
    order = np.argsort(d, kind="stable")[:count]
    return z[order]


def jacobian(f, z, step: float, *, angular=None) -> np.ndarray:
    """Central finite-difference Jacobian of a map ``f`` at ``z`` (output angles' differences wrapped)."""
    z = np.asarray(z, dtype=np.float64)
    J = np.empty((z.size, z.size))
    for k in range(z.size):
        e = np.zeros(z.size)
        e[k] = step
        J[:, k] = _wrapped(np.asarray(f(z + e)) - np.asarray(f(z - e)), angular) / (2 * step)
    return J


def newton_fixed_point(f, z0, *, step: float = config.CONTROL_FD_STEP, fixed_tol: float = config.CONTROL_FIXED_TOL,
                       max_iter: int = config.CONTROL_NEWTON_ITER, max_step: float = config.CONTROL_NEWTON_STEP,
                       angular=None):
    """Newton's method on g(z) = f(z) − z from ``z0``, the Jacobian by central differences.

    Returns ``(z, A, residual, iterations, converged)``: A = Df(z) at the last point and the
    residual max|f(z) − z| (angles wrapped). Converged when the residual is at most
    ``fixed_tol``; a singular or non-finite step stops it unconverged. A step longer than
    ``max_step`` (max norm) is shortened to it.
    """
    z = np.array(z0, dtype=np.float64)
    eye = np.eye(z.size)

    def g(q):
        return _wrapped(np.asarray(f(q)) - q, angular)

    res = math.inf
    A = np.full((z.size, z.size), np.nan)
    for it in range(1, max_iter + 1):
        gz = g(z)
        if not np.isfinite(gz).all():
            return z, A, math.inf, it, False
        A = jacobian(f, z, step, angular=angular)
        res = float(np.abs(gz).max())
        if res <= fixed_tol:
            return z, A, res, it, True
        try:
            dz = np.linalg.solve(A - eye, -gz)
        except np.linalg.LinAlgError:
            return z, A, res, it, False
        if not np.isfinite(dz).all():
            return z, A, res, it, False
        big = float(np.abs(dz).max())
        if big > max_step:  # damped: a far step leaves the region the candidate came from
            dz *= max_step / big
        z = z + dz
    gz = g(z)
    res = float(np.abs(gz).max()) if np.isfinite(gz).all() else math.inf
    return z, jacobian(f, z, step, angular=angular), res, max_iter, res <= fixed_tol


def real_or_modulus(mu: complex) -> float:
    """A multiplier as one number: itself when real, its modulus when complex."""
    return float(mu.real) if abs(mu.imag) <= 1e-12 * max(1.0, abs(mu)) else float(abs(mu))


def map_with(m, slot: int, value: float):
    """The same section map (SectionMap or EventSectionMap) with parameter slot ``slot`` set to ``value``."""
    prm = m.prm.copy()
    prm[slot] = value
    return dataclasses.replace(m, prm=prm)


@dataclass(frozen=True)
class FixedPoint:
    """A period-1 orbit of the section map and its linearisation (see :func:`find_fixed_point`).

    point : (y*, θ*) on the section. jacobian : A = DP(z*). sensitivity : w = ∂P/∂p (the
    controlled parameter). multipliers : A's eigenvalues, largest modulus first.
    return_time : the orbit's period in time. residual : max|P(z*) − z*|. param, value : the
    parameter and its nominal value. visits : the run's section points within ``radius``
    of z* (how often the uncontrolled orbit comes by). candidates : close returns tried.
    """

    point: np.ndarray
    jacobian: np.ndarray
    sensitivity: np.ndarray
    multipliers: np.ndarray
    return_time: float
    residual: float
    param: str
    value: float
    visits: int
    candidates: int
    integrator: str = "rk4"

    @property
    def unstable(self) -> complex:
        return self.multipliers[0]

    def describe(self) -> dict:
        """Flat attributes for a Dataset (numbers only)."""
        mu = self.multipliers
        return {"fixed_y": float(self.point[0]), "fixed_theta": float(self.point[1]),
                "multiplier_unstable": real_or_modulus(mu[0]), "multiplier_stable": real_or_modulus(mu[1]),
                "multipliers_complex": int(abs(mu[0].imag) >= 1e-12), "return_time": self.return_time,
                "fixed_residual": self.residual, "sensitivity_y": float(self.sensitivity[0]),
                "sensitivity_theta": float(self.sensitivity[1]), "visits": self.visits}


def find_fixed_point(wall="square", *, phi, param: str = "r", v=DEFAULTS["v"], alpha=DEFAULTS["alpha"],
                     R=DEFAULTS["R"], r=DEFAULTS["r"], dt=DEFAULTS["dt"], y0: float = DEFAULTS["y0"],
                     t_max: float = config.CONTROL_SEARCH_TIME, candidates: int = config.CONTROL_CANDIDATES,
                     radius: float = config.CONTROL_VISIT_RADIUS, integrator: str = "rk4",
                     guesses=None) -> FixedPoint:
    """The period-1 orbit the uncontrolled robot's section visits most, from measured data.

    A run of ``t_max`` from (0, y0, 0) gives the forward section; its ``candidates`` best
    close returns start Newton's method on the section map (:func:`newton_fixed_point`);
    of the distinct fixed points found, the one with the most section points within
    ``radius`` (in y and θ) is returned, with A, w = ∂P/∂``param`` and the multipliers.
    ``guesses`` (points (y, θ)) are tried before the close returns (the fixed-step orbit
    seeding the event-located one, say). ``integrator`` "events" uses the event-located method for the run and the section map
    (:class:`wallchaos.control.events.EventSectionMap`). Raises ParameterError, naming Φ and
    what was searched, when no period-1 orbit is found.
    """
    integrator = check_method(integrator)
    if param not in PARAM_SLOTS:
        raise ParameterError(f"param must be one of {', '.join(PARAM_SLOTS)}, got {param!r}")
    wall = get_wall(wall)
    phi = parse_phi(phi)
    m = section_map(wall, phi=phi, v=v, alpha=alpha, R=R, r=r, dt=dt)
    if integrator == "events":
        m = EventSectionMap(m.prm, m.geo, m.period, m.max_steps)
    ds = batch_section(wall, phi=phi, y0=y0, v=v, alpha=alpha, R=R, r=r, dt=dt, t_max=t_max, parallel=False,
                       method=integrator)
    fwd = ds.direction.values == 1
    z = np.c_[ds.y.values[fwd], ds.theta.values[fwd]]
    z = z[int(config.CONTROL_SEARCH_SKIP * len(z)):]
    if len(z) < 3:
        raise ParameterError(f"no period-1 orbit found at phi={phi!r}: the uncontrolled run from y0={y0!r} made "
                             f"{len(z)} forward crossings in t_max={t_max:g} (needs at least 3)")

    def P(q):
        return m(q)[0]

    found = []
    best_res = math.inf
    seeds = list(close_returns(z, candidates, angular=1))
    if guesses is not None:
        g = np.asarray(guesses, dtype=np.float64).reshape(-1, 2)
        if not np.isfinite(g).all():
            raise ParameterError(f"guesses must be finite points (y, theta), got {guesses!r}")
        seeds = list(g) + seeds
    for z0 in seeds:
        zs, A, res, _it, ok = newton_fixed_point(P, z0, angular=1)
        best_res = min(best_res, res)
        if not ok:
            continue
        zs = np.array([zs[0], math.remainder(zs[1], 2 * math.pi)])
        if any(np.abs(_wrapped(zs - q[0], 1)).max() < config.CONTROL_DISTINCT for q in found):
            continue
        visits = int((np.abs(_wrapped(z - zs, (slice(None), 1))) <= radius).all(axis=1).sum())
        found.append((zs, A, res, visits))
    if not found:
        raise ParameterError(
            f"no period-1 orbit found at phi={phi!r} (wall {wall.name}): Newton on the section map from the "
            f"{min(candidates, len(z))} best close returns of {len(z)} section points (y in "
            f"[{z[:, 0].min():.3g}, {z[:, 0].max():.3g}], theta in [{z[:, 1].min():.3g}, {z[:, 1].max():.3g}]) "
            f"reached max|P(z) - z| = {best_res:.3g}, not <= {config.CONTROL_FIXED_TOL:g}")
    zs, _A, res, visits = max(found, key=lambda q: q[3])
    A = jacobian(P, zs, config.CONTROL_SECANT_STEP, angular=1)
    slot = PARAM_SLOTS[param]
    p0 = float(m.prm[slot])
    h = config.CONTROL_SECANT_STEP * max(abs(p0), 1.0)
    w = _wrapped(map_with(m, slot, p0 + h)(zs)[0] - map_with(m, slot, p0 - h)(zs)[0], 1) / (2 * h)
    mu = np.linalg.eigvals(A)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    return FixedPoint(point=zs, jacobian=A, sensitivity=w, multipliers=mu, return_time=float(m(zs)[1]),
                      residual=res, param=param, value=p0, visits=visits, candidates=min(candidates, len(z)),
                      integrator=integrator)
