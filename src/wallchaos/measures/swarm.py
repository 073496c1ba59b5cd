"""Swarms as sweep records, and regime maps of swarms over Φ × density and Φ × heterogeneity.

A grid of :func:`wallchaos.sweep.run_grid` is a grid of single-robot runs; the ``swarm``
record turns each run's parameters (Φ, v, α, R, r, Δt, y0, θ0 and the run length) into a
swarm of such robots -- ``n`` of them on a ring of ``periods`` periods, placed at random
(seeded), with an optional spread of Φ, r or v across the robots -- and keeps per run:

``swarm_lyapunov``, ``swarm_lyapunov_ci``
    The swarm's largest exponent (:mod:`wallchaos.swarm.lyapunov`), the mean over
    ``members`` initial conditions, and the half width of its 95 % interval (NaN for one).
``participation``
    The mean participation ratio of the separation over the robots, divided by n (1/n:
    one robot carries it, 1: all alike).
order parameters
    The post-transient means of :func:`wallchaos.swarm.order.order_parameters` of the
    reference run: ``clusters``, ``largest_cluster`` (as a fraction of n), ``spacing_cv``,
    ``robot_readings``, ``polarisation``, ``backwards``, ``overlapping``.

With the built-in ``lyapunov`` record in the same grid each cell also holds the lone
robot's exponent at the same parameters. The record is a frozen, picklable object, so it
runs unchanged embedded or on a Dask worker, and a store resumes it like any grid.
``"swarm"`` (in :data:`~wallchaos.sweep.records.BUILTIN_RECORDS`) is :data:`DEFAULT_SWARM`'s;
:func:`swarm_record` registers one with other settings under a name that spells them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.labels import label
from wallchaos.model.params import DEFAULTS, TRANSIENT, ParameterError, check_range, check_steps
from wallchaos.swarm.lyapunov import default_d0, member_states, setup_lyapunov
from wallchaos.swarm.order import order_parameters
from wallchaos.swarm.run import run_setup
from wallchaos.swarm.setup import build_setup
from wallchaos.sweep import run_grid
from wallchaos.sweep.records import RECORDS, register_record

__all__ = ["SwarmRecord", "DEFAULT_SWARM", "default_swarm_record", "swarm_record", "swarm_map", "SWARM_OUTPUTS", "SPREADS"]

#: Parameters whose spread across the robots a map can vary.
SPREADS = ("phi", "r", "v")

#: The per-run variables of the swarm record.
SWARM_OUTPUTS = ("swarm_lyapunov", "swarm_lyapunov_ci", "participation", "clusters", "largest_cluster",
                 "spacing_cv", "robot_readings", "polarisation", "backwards", "overlapping")
_ORDER = ("clusters", "largest_cluster", "spacing_cv", "robot_readings", "polarisation", "backwards", "overlapping")


@dataclass(frozen=True)
class SwarmRecord:
    """The swarm record's settings; calling it on a :class:`~wallchaos.sweep.grid.RunContext` computes it.

    n robots on a ring of ``periods`` periods, random placement seeded by ``seed`` (band
    below the wall as :func:`wallchaos.swarm`), body radius ``radius``; ``spread`` > 0
    draws ``spread_of`` (one of :data:`SPREADS`) uniformly in [p − spread/2, p + spread/2]
    around the run's value p (Φ clipped to (0, π], r to [0, R], v above 0), seeded alike;
    ``members`` initial conditions for the exponent, started ``d0`` apart (None: the grid's
    method's, :func:`wallchaos.swarm.lyapunov.default_d0`); order parameters recorded every
    ``every`` steps.
    """

    n: int = config.SWARM_STUDY_N
    periods: int = config.SWARM_STUDY_PERIODS
    radius: float = config.SWARM_RADIUS
    spread: float = 0.0
    spread_of: str = "phi"
    members: int = 1
    seed: int = 0
    every: int = config.SWARM_STUDY_EVERY
    d0: float | None = None

    def __post_init__(self):
        check_steps("n", self.n)
        check_steps("periods", self.periods)
        check_steps("members", self.members)
        check_steps("every", self.every)
        check_range("spread", self.spread, 0.0, math.inf, lo_open=False, hi_open=True)
        if self.d0 is not None:
            check_range("d0", self.d0, 0.0, 1.0, lo_open=True, hi_open=True)
        if self.spread_of not in SPREADS:
            raise ParameterError(f"spread_of must be one of {', '.join(SPREADS)}, got {self.spread_of!r}")

    @property
    def name(self) -> str:
        """The record's name: its settings, so stores of other settings are told apart (a
        setting left to its method's default, None, is not named)."""
        return "swarm(" + ",".join(f"{k}={v}" for k, v in asdict(self).items() if v is not None) + ")"

    def robots(self, p: dict) -> dict:
        """Per-robot values of the spread parameter around the run's value (scalars for the rest)."""
        out = {k: p[k] for k in ("phi", "v", "alpha", "R", "r")}
        if self.spread > 0:
            rng = np.random.default_rng([self.seed, 1])
            vals = p[self.spread_of] + self.spread * (rng.random(self.n) - 0.5)
            lo, hi = {"phi": (1e-9, math.pi), "r": (0.0, p["R"]), "v": (1e-9, math.inf)}[self.spread_of]
            out[self.spread_of] = list(np.clip(vals, lo, hi))
        return out

    def one(self, p: dict, steps: int, law, transient: float, method: str = "rk4") -> dict:
        """The record's values for one run's parameters ``p``, integrated by ``method`` (the grid's)."""
        setup = build_setup(p["wall"], n=self.n, periods=self.periods,
                            radius=self.radius, placement="random", seed=self.seed, theta0=p["theta0"],
                            dt=p["dt"], steps=steps, every=self.every, law=law, method=method, **self.robots(p))
        X0 = member_states(setup, self.members, seed=self.seed)
        # members run one per thread (a record computes its chunk's runs one after another)
        ly = setup_lyapunov(setup, initial=X0, d0=self.d0, transient=transient, seed=self.seed)
        op = order_parameters(run_setup(setup), transient=transient)
        half = ly.attrs["lyapunov_ci_high"] - ly.attrs["lyapunov_mean"]
        out = {"swarm_lyapunov": ly.attrs["lyapunov_mean"], "swarm_lyapunov_ci": half,
               "participation": float(ly["participation"].mean()) / self.n}
        out.update({k: op.attrs[f"mean_{k}"] for k in _ORDER})
        out["largest_cluster"] /= self.n
        return out

    def __call__(self, ctx) -> dict:
        n_runs = ctx.steps.size
        vals = {k: np.full(n_runs, np.nan) for k in SWARM_OUTPUTS}
        for j in range(n_runs):
            p = {k: float(ctx.runs[k][j]) for k in ("phi", "v", "alpha", "R", "r", "dt", "theta0")}
            p["wall"] = ctx.wall
            for k, v in self.one(p, int(ctx.steps[j]), ctx.law, ctx.transient, ctx.method).items():
                vals[k][j] = v
        return {k: ((), v) for k, v in vals.items()}


#: The built-in ``swarm`` record's settings (config's study settings: 16 robots on 4 periods, one member).
DEFAULT_SWARM = SwarmRecord()


def default_swarm_record(ctx) -> dict:
    """The built-in ``swarm`` record: :data:`DEFAULT_SWARM` on the chunk's runs."""
    return DEFAULT_SWARM(ctx)


def swarm_record(**settings) -> str:
    """Register a swarm record with these :class:`SwarmRecord` settings; returns its name for ``records=``."""
    rec = SwarmRecord(**settings)
    if rec.name not in RECORDS:
        register_record(rec.name, rec, "a swarm of robots at each run's parameters: exponent and order parameters")
    return rec.name


def swarm_map(wall="square", *, phi, n=(config.SWARM_STUDY_N,), spread=(0.0,), spread_of: str = "phi",
              periods: int = config.SWARM_STUDY_PERIODS, radius: float = config.SWARM_RADIUS, members: int = 1,
              seed: int = 0, y0: float | None = None, dt: float | None = None, d0: float | None = None,
              steps=None, t_max=None, transient: float = TRANSIENT, method: str = "rk4", store=None,
              scheduler=None, workers=None, progress: bool = False) -> xr.Dataset:
    """Swarm exponent, lone exponent and order parameters over Φ × n × spread, by :func:`run_grid`.

    Each (n, spread) pair is one ``run_grid`` over Φ with the ``lyapunov`` record (the lone
    robot, starting at (0, y0, θ0)) and a :func:`swarm_record`; with ``store`` each pair
    has its own resumable store under that folder (``n<N>_spread<S>``). ``method`` integrates
    the lone robot and the swarm alike ("events": the event-located swarm) at step ``dt``
    (MODEL.md's default when None), the swarm's exponent from separation ``d0`` (None: the
    method's, :func:`wallchaos.swarm.lyapunov.default_d0`). ``scheduler`` /
    ``workers`` send the chunks to Dask. Density is ``n / periods`` robots per period
    (coordinate ``density``).

    Returns a Dataset on (n, spread, phi): :data:`SWARM_OUTPUTS` and ``lyapunov`` (the lone
    robot's flow exponent).
    """
    ns = [check_steps("n", q) for q in np.atleast_1d(n)]
    spreads = [check_range("spread", s, 0.0, math.inf, lo_open=False, hi_open=True) for s in np.atleast_1d(spread)]
    fixed = {} if y0 is None else {"y0": float(y0)}
    if dt is not None:
        fixed["dt"] = check_range("dt", dt, 0.0, math.inf, lo_open=True, hi_open=True)
    pairs = [(q, s) for q in ns for s in spreads]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(pairs), desc=f"swarm map ({len(np.atleast_1d(phi))} phi)", unit="slice")
    if store is not None:
        Path(store).mkdir(parents=True, exist_ok=True)
    rows = []
    for q, s in pairs:
        name = swarm_record(n=q, periods=periods, radius=radius, spread=s, spread_of=spread_of, members=members,
                            seed=seed, d0=d0)
        sub = None if store is None else str(Path(store) / f"n{q}_spread{s:g}")
        ds = run_grid(wall, axes={"phi": phi}, fixed=fixed, steps=steps, t_max=t_max, records=("lyapunov", name),
                      transient=transient, method=method, store=sub, scheduler=scheduler, workers=workers)
        rows.append(ds[list(SWARM_OUTPUTS) + ["lyapunov"]].expand_dims(n=[q], spread=[s]))
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    out = xr.combine_by_coords(rows, combine_attrs="drop_conflicts")
    out = out.assign_coords(density=("n", np.asarray(out["n"].values, float) / periods))
    out.attrs.update(periods=periods, radius=radius, members=members, seed=seed, spread_of=spread_of,
                     transient=transient, method=method, dt=fixed.get("dt", DEFAULTS["dt"]),
                     d0=default_d0(method) if d0 is None else float(d0))
    for k in ("swarm_lyapunov", "swarm_lyapunov_ci", "lyapunov"):
        out[k].attrs["units"] = "1/time"
    out["lyapunov"].attrs["long_name"] = "lone robot's largest Lyapunov exponent"
    out["swarm_lyapunov"].attrs["long_name"] = "swarm's largest Lyapunov exponent"
    return label(out)
