"""Bifurcation points: where the period changes or the attractor jumps, by bisection.

A coarse Φ grid is run once (``run_grid`` with the ``section`` and ``regime`` records);
each run's attractor is summarised by a :class:`~wallchaos.measures.attractors.Signature`
(regime, period, direction, section cloud). Wherever two neighbours differ -- another
regime or period, or the same period with clouds further apart than ``jump_tol`` (an
attractor jump) -- the interval is bisected: the midpoint is run and the half whose ends
still differ is kept, until it is narrower than ``precision``. An interval whose halves
both match their ends holds no bifurcation (the attractor moved continuously) and is
dropped. Every bisection level runs all open intervals at once, in one ``run_grid``.

Each point is typed from its two sides: ``period doubling`` (period p → 2p or 2p → p,
a fixed point counting as period 1), ``period change``, ``attractor jump`` (same period,
the orbit elsewhere; only periodic orbits are checked for jumps, since two samples of one
chaotic band differ by their sampling as much as by Φ) or ``regime change`` (e.g.
periodic → chaotic).

Period-doubling cascades are chains p → 2p → 4p … of successive doublings along Φ; for
each, the ratios δ_n = (Φ_n − Φ_{n−1}) / (Φ_{n+1} − Φ_n) are reported next to
Feigenbaum's δ = 4.669…, which smooth unimodal maps approach as n → ∞.

Border collisions are told by what the sensor sees on the orbit: on each side of a point
the orbit is integrated with :func:`wallchaos.simulate`, which reports for every state the
sensed point's kind (interior, vertex, left or right sector-edge crossing, none) and
segment. The post-transient orbit is cut into blocks of one period (p section
crossings); a symbol (kind, segment) is *on* the orbit when it is seen in at least half
of the blocks and *off* when in none. A point where a symbol is on at one side and off at
the other -- the sensed point reaches a vertex, or starts or stops being a sector-edge
crossing, or a segment enters or leaves view -- is a border collision; otherwise a
periodic-orbit bifurcation is smooth (as a flip bifurcation is).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.integrate.rk4 import simulate
from wallchaos.labels import label
from wallchaos.model.params import (DEFAULTS, TRANSIENT, T_MAX, ParameterError, check_positive, check_range,
                                    check_steps, parse_phi)
from wallchaos.model.sensor import KIND_NAMES
from wallchaos.sweep import run_grid
from wallchaos.model.walls import get_wall
from wallchaos.io import write_table
from wallchaos.measures.attractors import Signature, grid_signatures, same_attractor
from wallchaos.measures.periods import FIXED_POINT, PERIODIC, REGIMES
from wallchaos.sweep.grid import run_length, transient_drop

__all__ = ["bifurcation_points", "BifurcationPoints", "BifurcationPoint", "Cascade", "Bracket", "locate_changes",
           "orbit_symbols", "border_symbols", "find_cascades", "FEIGENBAUM_DELTA", "write_bifurcation_points"]

#: Feigenbaum's constant δ for period doubling in smooth unimodal maps.
FEIGENBAUM_DELTA = 4.669201609102990


@dataclass(frozen=True)
class Bracket:
    """A parameter interval [lo, hi] whose two ends have different signatures."""

    lo: float
    hi: float
    sig_lo: object
    sig_hi: object


def locate_changes(evaluate, grid, *, differ, precision: float, progress=None) -> list[Bracket]:
    """Bisect every interval of ``grid`` whose ends differ, down to ``precision``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(params) -> list`` of signatures, one per value of a 1-D array (called
        once for the grid, then once per bisection level with all the midpoints).
    grid : array_like
        Increasing parameter values.
    differ : callable
        ``differ(a, b) -> int``: 0 when two signatures are the same, else how strongly they
        differ (the wall's: 2 for another regime, period or direction, 1 for the same with
        the attractor elsewhere). Bisection follows the half that differs more (the left
        one on a tie), so a real period change is not lost to an attractor that drifts.
    precision : float
        Width below which an interval is final.
    progress : tqdm-like, optional
        Updated by one per bisection level.

    Returns
    -------
    list of Bracket
        One per grid interval that holds a change, narrower than ``precision``, in order;
        at most one per interval (the leftmost change the bisection meets).
    """
    precision = check_positive("precision", precision)
    grid = np.asarray(grid, dtype=np.float64)
    if grid.ndim != 1 or grid.size < 2 or not (np.diff(grid) > 0).all():
        raise ParameterError("the bifurcation grid must be at least two increasing values")
    sigs = evaluate(grid)
    open_ = [Bracket(float(grid[i]), float(grid[i + 1]), sigs[i], sigs[i + 1])
             for i in range(grid.size - 1) if differ(sigs[i], sigs[i + 1])]
    done = []
    while open_:
        done += [b for b in open_ if b.hi - b.lo <= precision]
        wide = [b for b in open_ if b.hi - b.lo > precision]
        if not wide:
            break
        mids = np.array([0.5 * (b.lo + b.hi) for b in wide])
        msigs = evaluate(mids)
        open_ = []
        for b, m, sm in zip(wide, mids, msigs):
            left, right = differ(b.sig_lo, sm), differ(sm, b.sig_hi)
            if left and left >= right:
                open_.append(Bracket(b.lo, float(m), b.sig_lo, sm))
            elif right:
                open_.append(Bracket(float(m), b.hi, sm, b.sig_hi))
        if progress is not None:
            progress.update(1)
    return sorted(done, key=lambda b: b.lo)


# --- what the sensor sees on an orbit ----------------------------------------------------


def orbit_symbols(wall, *, phi, y0=DEFAULTS["y0"], theta0=DEFAULTS["theta0"], period: int = 1, v=DEFAULTS["v"],
                  alpha=DEFAULTS["alpha"], R=DEFAULTS["R"], r=DEFAULTS["r"], dt=DEFAULTS["dt"], steps=None,
                  t_max=T_MAX, law="linear", method: str = "rk4", transient=TRANSIENT) -> dict:
    """What the sensor sees on a run's post-transient orbit.

    Returns ``{(kind, segment): share}``: for each symbol -- the sensed point's kind
    (``wallchaos.model.sensor`` codes) and segment (−1 when nothing is seen) -- the share of
    blocks of ``period`` forward section crossings in which it is seen at least once.
    """
    period = check_steps("period", period)
    transient = check_range("transient", transient, 0.0, 1.0, lo_open=False, hi_open=True)
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    traj = simulate(wall, phi=phi, y0=y0, theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt, steps=steps,
                    t_max=t_max, law=law, method=method)
    n = traj.sizes["t"]
    start = transient_drop(n, transient)
    x = traj["x"].values[start:]
    kind = traj["kind"].values[start:].astype(np.int64)
    seg = np.where(kind == 0, -1, traj["segment"].values[start:])
    lam = wall.period if wall.period is not None else 1.0
    cell = np.floor(x / lam)
    # Block b holds the states between the (b·p)-th and ((b+1)·p)-th forward crossing.
    fwd = np.flatnonzero(np.diff(cell) > 0) + 1
    edges = fwd[::period]
    if edges.size < 2:
        edges = np.array([0, x.size])
    blocks = [(edges[i], edges[i + 1]) for i in range(edges.size - 1)]
    counts: dict = {}
    for a, b in blocks:
        for sym in set(zip(kind[a:b].tolist(), seg[a:b].tolist())):
            counts[sym] = counts.get(sym, 0) + 1
    return {sym: c / len(blocks) for sym, c in counts.items()}


def border_symbols(lo: dict, hi: dict, *, on: float = 0.5) -> tuple[list, list]:
    """Symbols on the orbit at one side and off at the other: ``(appeared, disappeared)``."""
    appeared = sorted(s for s, f in hi.items() if f >= on and lo.get(s, 0.0) == 0.0)
    disappeared = sorted(s for s, f in lo.items() if f >= on and hi.get(s, 0.0) == 0.0)
    return appeared, disappeared


def _symbol_text(syms) -> str:
    return " ".join(f"{KIND_NAMES[k]}@{s}" if k else "none" for k, s in syms)


# --- results -----------------------------------------------------------------------------


@dataclass(frozen=True)
class BifurcationPoint:
    """One located bifurcation: its bracket, both sides, its type and the sensor's view."""

    y0: float
    phi_lo: float
    phi_hi: float
    regime_lo: int
    regime_hi: int
    period_lo: int
    period_hi: int
    kind: str
    border_collision: bool | None
    appeared: str = ""
    disappeared: str = ""

    @property
    def phi(self) -> float:
        return 0.5 * (self.phi_lo + self.phi_hi)

    @classmethod
    def from_bracket(cls, b: Bracket, y0: float = 0.0) -> "BifurcationPoint":
        """The point a bracket of two Signatures locates, typed from its sides (no border analysis)."""
        return cls(float(y0), b.lo, b.hi, b.sig_lo.regime, b.sig_hi.regime, b.sig_lo.period, b.sig_hi.period,
                   _kind(b.sig_lo, b.sig_hi), None)


@dataclass(frozen=True)
class Cascade:
    """A chain of period doublings along Φ, its intervals' ratios and Feigenbaum's δ."""

    y0: float
    periods: tuple
    phis: tuple
    ratios: tuple

    def describe(self) -> str:
        chain = " → ".join(str(p) for p in self.periods)
        rat = ", ".join(f"{q:.3f}" for q in self.ratios) or "—"
        return f"periods {chain}; δ_n = {rat} (Feigenbaum {FEIGENBAUM_DELTA:.3f})"


@dataclass(frozen=True)
class BifurcationPoints:
    """Result of :func:`bifurcation_points`: the points, the cascades and the coarse scan."""

    wall: str
    points: list
    cascades: list
    scan_phi: np.ndarray
    scan_y0: np.ndarray
    scan_regime: np.ndarray        # (y0, phi)
    scan_period: np.ndarray        # (y0, phi)
    settings: dict = field(default_factory=dict)

    def table(self) -> dict:
        """The points as columns (for CSV / netCDF)."""
        cols = {name: [] for name in ("y0", "phi", "phi_lo", "phi_hi", "kind", "regime_lo", "regime_hi",
                                      "period_lo", "period_hi", "border_collision", "appeared", "disappeared")}
        for p in self.points:
            cols["y0"].append(p.y0)
            cols["phi"].append(p.phi)
            cols["phi_lo"].append(p.phi_lo)
            cols["phi_hi"].append(p.phi_hi)
            cols["kind"].append(p.kind)
            cols["regime_lo"].append(REGIMES[p.regime_lo])
            cols["regime_hi"].append(REGIMES[p.regime_hi])
            cols["period_lo"].append(p.period_lo)
            cols["period_hi"].append(p.period_hi)
            cols["border_collision"].append("" if p.border_collision is None else
                                            ("yes" if p.border_collision else "no"))
            cols["appeared"].append(p.appeared)
            cols["disappeared"].append(p.disappeared)
        out = {k: np.array(v, dtype=object if k in ("kind", "regime_lo", "regime_hi", "border_collision",
                                                   "appeared", "disappeared") else None) for k, v in cols.items()}
        for k in ("kind", "regime_lo", "regime_hi", "border_collision", "appeared", "disappeared"):
            out[k] = out[k].astype(str)
        return out

    def scan_dataset(self) -> xr.Dataset:
        return label(xr.Dataset({"regime": (("y0", "phi"), self.scan_regime),
                                 "period": (("y0", "phi"), self.scan_period)},
                                coords={"y0": self.scan_y0, "phi": self.scan_phi}))


def _periodic(code: int) -> bool:
    return code in (FIXED_POINT, PERIODIC)


def _kind(a: Signature, b: Signature) -> str:
    pa, pb = a.period, b.period
    if _periodic(a.regime) and _periodic(b.regime):
        if pb == 2 * pa or pa == 2 * pb:
            return "period doubling"
        if pa != pb:
            return "period change"
        return "attractor jump"
    if a.regime == b.regime and pa == pb:
        return "attractor jump"
    return "regime change"


def find_cascades(points, y0: float | None = None) -> list[Cascade]:
    """Chains of successive period doublings (p → 2p → 4p …, in either direction of Φ).

    ``points`` are :class:`BifurcationPoint` of one initial state (or filtered by ``y0``),
    in increasing Φ. A chain needs at least two doublings; ratios need three.
    """
    pts = [p for p in points if (y0 is None or p.y0 == y0) and p.kind == "period doubling"]
    pts.sort(key=lambda p: p.phi)
    out = []
    used = set()
    for reverse in (False, True):
        seq = pts[::-1] if reverse else pts
        for i, p in enumerate(seq):
            if id(p) in used:
                continue
            lo, hi = (p.period_hi, p.period_lo) if reverse else (p.period_lo, p.period_hi)
            if hi != 2 * lo:
                continue
            chain = [p]
            periods = [lo, hi]
            for q in seq[i + 1:]:
                qlo, qhi = (q.period_hi, q.period_lo) if reverse else (q.period_lo, q.period_hi)
                if qlo == periods[-1] and qhi == 2 * qlo:
                    chain.append(q)
                    periods.append(qhi)
            if len(chain) >= 2:
                used.update(id(c) for c in chain)
                phis = [c.phi for c in chain]
                ratios = [(phis[k] - phis[k - 1]) / (phis[k + 1] - phis[k]) for k in range(1, len(phis) - 1)]
                out.append(Cascade(chain[0].y0, tuple(periods), tuple(phis), tuple(ratios)))
    return sorted(out, key=lambda c: min(c.phis))


def bifurcation_points(wall="square", *, phi, y0=DEFAULTS["y0"], theta0: float = DEFAULTS["theta0"],
                       v: float = DEFAULTS["v"], alpha: float = DEFAULTS["alpha"], R: float = DEFAULTS["R"],
                       r: float = DEFAULTS["r"], dt: float = DEFAULTS["dt"], steps: int | None = None,
                       t_max: float | None = T_MAX, law="linear", method: str = "rk4", transient: float = TRANSIENT,
                       precision: float = 1e-4, jump_tol: float = config.ATTRACTOR_TOL, border: bool = True,
                       progress: bool = False) -> BifurcationPoints:
    """Locate the bifurcation points of a wall along Φ, for one or more initial states.

    Parameters
    ----------
    wall : Wall or str, default "square"
    phi : array_like
        The coarse, increasing Φ grid (radians or "k/Npi" strings) that is scanned first.
    y0 : float or array_like, default −2.0
        Initial height(s); each is followed separately (coexisting attractors have their
        own bifurcations).
    theta0, v, alpha, R, r, dt, law, method, steps, t_max, transient
        The runs (defaults 0, 1, 1, 4, 3, 0.1, "linear", t_max = 3000, transient 0.3).
    precision : float, default 1e-4
        Width in Φ (radians) below which a bracket is final.
    jump_tol : float, default 0.1
        Clouds further apart than this (see :mod:`~wallchaos.measures.attractors`) are
        different attractors even with the same regime and period.
    border : bool, default True
        Tell border collisions from the sensor's view of the orbits (one extra run per side).
    progress : bool, default False
        Show a progress bar (grid, then one tick per bisection level and border check).
    """
    wall = get_wall(wall)
    steps, t_max = run_length(steps, t_max)
    precision = check_positive("precision", precision)
    jump_tol = check_positive("jump_tol", jump_tol)
    grid = np.array([parse_phi(q) for q in np.atleast_1d(np.asarray(phi, dtype=object))], dtype=np.float64)
    if grid.size < 2 or not (np.diff(grid) > 0).all():
        raise ParameterError("phi must be at least two increasing values")
    y0s = np.atleast_1d(np.asarray(y0, dtype=np.float64))
    robot = dict(theta0=theta0, v=v, alpha=alpha, R=R, r=r, dt=dt)

    def differ(a, b):
        if (a.regime, a.period, a.direction) != (b.regime, b.period, b.direction):
            return 2
        # Only an orbit of finitely many section points can be said to jump: two samples
        # of one chaotic or quasi-periodic band differ by their sampling as much as by Φ.
        if a.period == 0 or same_attractor(a, b, attractor_tol=jump_tol, by_regime=True):
            return 0
        return 1

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(desc=f"{wall.name} bifurcation points", unit="level")
    points, scans = [], []
    try:
        for y in y0s:
            scan = {}

            def evaluate(phis, _y=y, _scan=scan):
                ds = run_grid(wall, axes={"phi": phis}, fixed={"y0": float(_y), **robot}, steps=steps, t_max=t_max,
                              law=law, method=method, records=("section", "regime"), transient=transient,
                              max_points=config.ATTRACTOR_POINTS)
                if not _scan:
                    _scan.update(regime=ds["regime"].values, period=ds["period"].values)
                return grid_signatures(ds, ("phi",))

            brackets = locate_changes(evaluate, grid, differ=differ, precision=precision, progress=bar)
            scans.append(scan)
            for b in brackets:
                point = BifurcationPoint.from_bracket(b, float(y))
                if border and (_periodic(b.sig_lo.regime) or _periodic(b.sig_hi.regime)):
                    kw = dict(y0=float(y), **robot, steps=steps, t_max=t_max, law=law, method=method, transient=transient)
                    lo = orbit_symbols(wall, phi=b.lo, period=max(b.sig_lo.period, 1), **kw)
                    hi = orbit_symbols(wall, phi=b.hi, period=max(b.sig_hi.period, 1), **kw)
                    a, d = border_symbols(lo, hi)
                    point = replace(point, border_collision=bool(a or d), appeared=_symbol_text(a),
                                    disappeared=_symbol_text(d))
                    if bar is not None:
                        bar.update(1)
                points.append(point)
    finally:
        if bar is not None:
            bar.close()
    cascades = [c for y in y0s for c in find_cascades(points, float(y))]
    return BifurcationPoints(
        wall=wall.name, points=points, cascades=cascades, scan_phi=grid, scan_y0=y0s,
        scan_regime=np.array([s["regime"] for s in scans]), scan_period=np.array([s["period"] for s in scans]),
        settings=dict(precision=precision, jump_tol=jump_tol, transient=float(transient),
                      t_max=-1.0 if t_max is None else float(t_max), steps=-1 if steps is None else int(steps),
                      period_tol=config.PERIOD_TOL))


def write_bifurcation_points(result: BifurcationPoints, path) -> None:
    """The points as a table: CSV (text columns) or netCDF (with the settings as attributes)."""
    write_table(result.table(), path, dim="point", attrs={"wall": result.wall, **result.settings},
                labels={"kind": ("1", "kind of change"), "phi": ("rad", "Phi of the change"),
                        "point": ("1", "bifurcation point number")})
