"""A swarm's validated set-up: its domain, each robot's parameters and starting pose.

Everything a run needs is checked here, before any work, and every refusal names the
parameter, the offending value (and robot) and the allowed range. Per-robot values may
be a scalar (every robot), a list of N values, a distribution with the run's seed
(``("uniform", lo, hi)`` or ``("normal", mean, sd)``), or a column of a CSV file.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wallchaos import config
from wallchaos.integrate.rk4 import resolve_steps
from wallchaos.model.brain import SEED_MAX, get_brain
from wallchaos.model.params import DEFAULTS, ParameterError, check_positive, check_steps, parse_phi
from wallchaos.model.sensors import DEFAULT_SENSORS, get_sensors, sensor_table
from wallchaos.model.walls import Wall, get_wall

__all__ = ["SwarmSetup", "build_setup", "PLACEMENTS", "PER_ROBOT", "inside_polygon"]

PLACEMENTS = ("even", "random", "explicit")

#: Per-robot quantities, in the order they are stored (``radius`` is the body's ρ).
PER_ROBOT = ("phi", "v", "alpha", "R", "r", "radius", "x0", "y0", "theta0")
_DEFAULT = {**DEFAULTS, "radius": config.SWARM_RADIUS}
_DISTRIBUTIONS = ("uniform", "normal")


@dataclass(frozen=True, eq=False)
class SwarmSetup:
    """A validated swarm: wall, domain, per-robot arrays (length n), run length and options."""

    wall: Wall
    n: int
    periods: int | None      #: periods of the ring (None in an arena)
    ring_length: float       #: L = periods·λ on a ring, 0 in an arena
    robots: dict             #: name -> (n,) float64 array, names PER_ROBOT
    dt: float
    steps: int
    every: int
    law: object               #: the robots' Brain (a built-in law, or one controller for the swarm)
    repulsion: float          #: soft-repulsion stiffness k (0: none)
    section_period: float     #: λ of the section lines x = kλ (0: no section)
    placement: str
    seed: int | None
    #: The robots' sensors: None (MODEL.md's one exact sensor), one tuple of Sensors shared by
    #: every robot, or (per robot) a tuple of n such tuples, all of one length.
    sensors: tuple | None = None
    #: Each robot's key in the sensors' noise generator (default its index).
    robot_keys: np.ndarray | None = None
    #: "rk4" (MODEL.md's fixed step) or "events" (switches located: :mod:`wallchaos.swarm.events`).
    method: str = "rk4"

    @property
    def per_robot_sensors(self) -> bool:
        return self.sensors is not None and isinstance(self.sensors[0], tuple)

    def sensor_tables(self) -> np.ndarray:
        """(1 or n, sensors, columns): the kernels' sensor table, shared or one per robot (by index)."""
        if self.per_robot_sensors:
            return np.stack([sensor_table(s) for s in self.sensors])
        return sensor_table(self.sensors)[None]

    def sensor_ring(self) -> int:
        """Rows of each robot's ring buffer: the largest delay over all sensors and robots, + 1."""
        lists = self.sensors if self.per_robot_sensors else (self.sensors,)
        return max(sen.delay for lst in lists for sen in lst) + 1

    def sensor_reach(self) -> float:
        """The largest range any sensor of any robot reads (a sensor's own R, or its robot's)."""
        return _sensor_reach(self.sensors, self.robots["R"])

    def attrs(self) -> dict:
        a = {"n_robots": self.n, "dt": self.dt, "steps": self.steps, "every": self.every,
             "placement": self.placement, "repulsion": self.repulsion, "section_period": self.section_period,
             "method": self.method}
        if self.periods is not None:
            a.update(periods=self.periods, ring_length=self.ring_length)
        if self.seed is not None:
            a["seed"] = self.seed
        return a


def _sensor_reach(sensors, R: np.ndarray) -> float:
    """max(R_max, every sensor's own range): what ``simulate`` builds the wall's geometry for.

    A sensor mounted at an angle looks from the robot's centre: only its range adds reach.
    """
    if sensors is None:
        return float(R.max())
    lists = sensors if isinstance(sensors[0], tuple) else (sensors,)
    return max([float(R.max())] + [sen.R for lst in lists for sen in lst if sen.R is not None])


def _robot_sensors(sensors, n):
    """``sensors=`` as None (MODEL.md's sensor), a shared tuple, or a tuple of n tuples (one list per robot).

    A list whose every item is itself a list or tuple is one list of sensors per robot;
    anything else is one list for every robot (what ``simulate`` takes).
    """
    if sensors is None:
        return None
    per_robot = (isinstance(sensors, (list, tuple)) and len(sensors) > 0
                 and all(isinstance(q, (list, tuple)) for q in sensors))
    if not per_robot:
        shared = get_sensors(sensors)
        return None if shared == DEFAULT_SENSORS else shared
    if len(sensors) != n:
        raise ParameterError(f"sensors: a list of sensors per robot needs n = {n} lists, got {len(sensors)}")
    lists = tuple(get_sensors(list(q)) for q in sensors)
    for i, q in enumerate(lists):
        if len(q) != len(lists[0]):
            raise ParameterError(f"sensors: every robot needs the same number of sensors (the controller reads "
                                 f"a fixed number); robot 0 has {len(lists[0])}, robot {i} has {len(q)}")
    if all(q == DEFAULT_SENSORS for q in lists):
        return None
    if all(q == lists[0] for q in lists):
        return lists[0]
    return lists


def _robot_keys(keys, n) -> np.ndarray:
    if keys is None:
        return np.arange(n, dtype=np.int64)
    arr = np.asarray(keys, dtype=object).ravel() if np.ndim(keys) else np.asarray([keys], dtype=object)
    if arr.size != n:
        raise ParameterError(f"robot_keys must be a list of n = {n} integers, got {arr.size}")
    for i, k in enumerate(arr):
        if isinstance(k, float) and k.is_integer():
            k = int(k)
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= int(k) <= SEED_MAX:
            raise ParameterError(f"robot_keys must be integers in [0, 2^63), got {k!r} (robot {i})")
    return np.array([int(k) for k in arr], dtype=np.int64)


def _read_csv(path) -> dict[str, np.ndarray]:
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"params: no such CSV file {str(p)!r}")
    with open(p, newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ParameterError(f"params: {str(p)!r} is empty")
    head = [h.strip() for h in rows[0]]
    unknown = [h for h in head if h not in PER_ROBOT]
    if unknown:
        raise ParameterError(f"params: {str(p)!r} has unknown column(s) {unknown}; allowed: {', '.join(PER_ROBOT)}")
    body = rows[1:]
    if not body:
        raise ParameterError(f"params: {str(p)!r} has no robot rows")
    out = {}
    for c, name in enumerate(head):
        vals = []
        for line, row in enumerate(body, start=2):
            if len(row) != len(head):
                raise ParameterError(f"params: {str(p)!r} line {line} has {len(row)} fields, expected {len(head)}")
            text = row[c].strip()
            try:
                vals.append(parse_phi(text) if name == "phi" else float(text))
            except (ParameterError, ValueError):
                raise ParameterError(f"params: {str(p)!r} line {line}, column {name}: not a number: {text!r}") from None
        out[name] = np.array(vals, dtype=np.float64)
    return out


def _values(name, value, n, rng) -> np.ndarray:
    """One per-robot quantity as an (n,) array (not yet range-checked)."""
    if isinstance(value, tuple) and value and isinstance(value[0], str):
        kind = value[0]
        if kind not in _DISTRIBUTIONS or len(value) != 3:
            raise ParameterError(f"{name}: a distribution is ('uniform', lo, hi) or ('normal', mean, sd), got {value!r}")
        a, b = (float(parse_phi(q)) if name == "phi" else float(q) for q in value[1:])
        if kind == "uniform":
            if not (math.isfinite(a) and math.isfinite(b) and a <= b):
                raise ParameterError(f"{name}: uniform bounds must be finite with lo <= hi, got {value!r}")
            return rng.uniform(a, b, n)
        if not (math.isfinite(a) and math.isfinite(b) and b >= 0):
            raise ParameterError(f"{name}: normal needs a finite mean and sd >= 0, got {value!r}")
        return rng.normal(a, b, n)
    if isinstance(value, str):
        value = parse_phi(value) if name == "phi" else value
    arr = np.asarray(value, dtype=object)
    if name == "phi" and arr.ndim == 1:
        arr = np.array([parse_phi(q) if isinstance(q, str) else q for q in arr], dtype=object)
    try:
        arr = np.asarray(arr, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or a list of {n} numbers, got {value!r}") from None
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.ndim != 1 or arr.size != n:
        raise ParameterError(f"{name} must be one value or a list of n = {n} values, got {arr.size}")
    return arr.copy()


def _check(name, arr, ok, shown):
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{name} must be a finite number, got {float(arr[i])!r} (robot {i})")
    bad = ~ok(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{name} must be {shown}, got {float(arr[i])!r} (robot {i})")


def inside_polygon(vertices: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Even–odd rule: True where (x, y) is inside the closed polygon (points on an edge may go either way)."""
    inside = np.zeros(np.shape(x), bool)
    a = vertices
    b = np.roll(vertices, -1, axis=0)
    for (ax, ay), (bx, by) in zip(a, b):
        crosses = (ay > y) != (by > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = ax + (y - ay) * (bx - ax) / (by - ay)
        inside ^= crosses & (x < xc)
    return inside


def _place(wall, placement, n, L, given, rng, band):
    """Starting x, y (arrays) for the placement; ``given`` holds the x0/y0 the user passed."""
    if placement == "explicit":
        for k in ("x0", "y0"):
            if given[k] is None:
                raise ParameterError(f"placement 'explicit' needs {k} (one value per robot)")
        return given["x0"], given["y0"]
    if placement == "even":
        if not wall.periodic:
            raise ParameterError(f"placement 'even' needs a periodic wall; wall '{wall.name}' is a {wall.kind}: "
                                 f"give x0 and y0, or placement 'random' in a polygon arena")
        start = 0.0 if given["x0"] is None else given["x0"]
        x = start + np.arange(n) * (L / n)
        y = np.full(n, DEFAULTS["y0"]) if given["y0"] is None else given["y0"]
        return x, y
    # random
    for k in ("x0", "y0"):
        if given[k] is not None:
            raise ParameterError(f"placement 'random' chooses x0 and y0 itself: do not give {k}")
    if wall.periodic:
        lo_wall = wall.bounds_y()[0]
        far, near = band if band is not None else config.SWARM_BAND
        if not (math.isfinite(far) and math.isfinite(near) and far > near >= 0):
            raise ParameterError(f"band must be (far, near) with far > near >= 0 below the wall, got {band!r}")
        return rng.uniform(0.0, L, n), rng.uniform(lo_wall - far, lo_wall - near, n)
    if wall.kind != "polygon":
        raise ParameterError(f"placement 'random' needs a periodic wall or a polygon arena; wall '{wall.name}' "
                             f"is an open polyline: give x0 and y0")
    v = wall.vertices
    xs, ys = np.empty(0), np.empty(0)
    for _ in range(1000):
        cx = rng.uniform(v[:, 0].min(), v[:, 0].max(), 2 * n)
        cy = rng.uniform(v[:, 1].min(), v[:, 1].max(), 2 * n)
        keep = inside_polygon(v, cx, cy)
        xs, ys = np.concatenate([xs, cx[keep]]), np.concatenate([ys, cy[keep]])
        if xs.size >= n:
            return xs[:n], ys[:n]
    raise ParameterError(f"placement 'random': could not find points inside arena '{wall.name}'")


def _check_method(method, law, repulsion, sensors) -> str:
    """The swarm's method: "rk4", or "events" for the smooth built-in laws with MODEL.md's one
    exact sensor and no repulsion (the cases :mod:`wallchaos.swarm.events` integrates)."""
    from wallchaos.integrate.events import SMOOTH_LAWS
    from wallchaos.integrate.rk4 import METHODS

    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "rk4":
        return method
    # A name, or a resolved law (a sweep's records hand on its Brain) of the same kind.
    name = law if isinstance(law, str) else getattr(law, "name", None)
    plain = isinstance(law, str) or (not getattr(law, "controlled", True)
                                     and tuple(getattr(law, "sensors", DEFAULT_SENSORS)) == DEFAULT_SENSORS)
    if name not in SMOOTH_LAWS or not plain:
        raise ParameterError(f"a swarm with method 'events' takes law one of {', '.join(SMOOTH_LAWS)} "
                             f"(the built-in laws smooth in s), got {law!r}; use method 'rk4'")
    if repulsion is not None:
        raise ParameterError(f"a swarm with method 'events' has no repulsion (its overlap force switches "
                             f"at contact, an event not located), got repulsion={repulsion!r}; use method 'rk4'")
    if sensors is not None:
        raise ParameterError("a swarm with method 'events' reads MODEL.md's one exact sensor, got "
                             f"sensors={sensors!r}; use method 'rk4'")
    return method


def build_setup(wall="square", *, n=None, periods=None, radius=None, phi=None, placement=None,
                x0=None, y0=None, theta0=None, v=None, alpha=None, R=None, r=None, dt=None,
                steps=None, t_max=None, every=1, seed=None, band=None, params=None,
                repulsion=None, law="linear", law_params=None, section_period=None, sensors=None,
                robot_keys=None, method="rk4") -> SwarmSetup:
    """Validate everything a swarm run needs (see :func:`wallchaos.swarm.swarm`)."""
    wall = get_wall(wall)
    method = _check_method(method, law, repulsion, sensors)
    # One law or controller for the swarm. Its robots read MODEL.md's one exact sensor plus
    # the discs, or the sensors given (get_brain refuses a controller that reads another
    # number of sensors; a built-in law given other sensors runs as its controller twin).
    if sensors is None:
        law = get_brain(law, law_params=law_params)
    given = dict(phi=phi, v=v, alpha=alpha, R=R, r=r, radius=radius, x0=x0, y0=y0, theta0=theta0)
    if params is not None:
        table = _read_csv(params)
        for k, col in table.items():
            if given[k] is not None:
                raise ParameterError(f"{k} is given both as a keyword and as a column of params {str(params)!r}")
            given[k] = col
        rows = next(iter(table.values())).size
        if n is None:
            n = rows
        elif check_steps("n", n) != rows:
            raise ParameterError(f"params {str(params)!r} has {rows} robot rows but n = {n}")
    if n is None:
        lists = [np.size(given[k]) for k in ("x0", "y0") if given[k] is not None and np.ndim(given[k]) == 1]
        if not lists:
            raise ParameterError("n (the number of robots, >= 1) is required")
        n = lists[0]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ParameterError(f"n must be an integer >= 1, got {n!r}")
    n = int(n)
    sens = _robot_sensors(sensors, n)
    if sens is not None:
        # The sensors' noise is keyed on the swarm's seed (0 when none is given), as simulate's.
        one = next((q for q in sens if q != DEFAULT_SENSORS), sens[0]) if isinstance(sens[0], tuple) else sens
        law = get_brain(law, law_params=law_params, sensors=one, seed=seed)
    elif sensors is not None:  # MODEL.md's one exact sensor, given explicitly: the plain path
        law = get_brain(law, law_params=law_params)
    keys = _robot_keys(robot_keys, n)
    if given["phi"] is None:
        raise ParameterError("phi (the half field of view, in (0, pi]) is required")
    seed_v = None if seed is None else int(seed)
    rng = np.random.default_rng(seed_v)
    dt = check_positive("dt", DEFAULTS["dt"] if dt is None else dt)
    every = check_steps("every", every)
    n_steps = resolve_steps(dt, steps, t_max)
    k = 0.0 if repulsion is None else check_positive("repulsion", repulsion)

    robots = {}
    for name in ("phi", "v", "alpha", "R", "r", "radius", "theta0"):
        value = given[name]
        robots[name] = _values(name, _DEFAULT[name] if value is None else value, n, rng)
    pos_given = {kk: (None if given[kk] is None else _values(kk, given[kk], n, rng)) for kk in ("x0", "y0")}
    _check("phi", robots["phi"], lambda a: (a > 0) & (a <= math.pi), "in (0, pi]")
    for name in ("v", "alpha", "R"):
        _check(name, robots[name], lambda a: a > 0, "> 0")
    _check("radius", robots["radius"], lambda a: a >= 0, ">= 0")
    _check("theta0", robots["theta0"], lambda a: np.ones(a.shape, bool), "finite")
    _check("r", robots["r"], lambda a: (a >= 0) & (a <= robots["R"]), "in [0, R]")
    for kk, arr in pos_given.items():
        if arr is not None:
            _check(kk, arr, lambda a: np.ones(a.shape, bool), "finite")
    if k > 0 and k * 2.0 * float(robots["radius"].max()) > 1e3:
        raise ParameterError(f"repulsion must be at most 1e3 / (2 radius) = {1e3 / (2 * robots['radius'].max()):g} "
                             f"(its fixed-point sum has a bounded range), got {k!r}")

    if placement is None:
        listed = given["x0"] is not None and (np.ndim(given["x0"]) == 1 or not wall.periodic)
        placement = "explicit" if listed else ("even" if wall.periodic else "random")
    if placement not in PLACEMENTS:
        raise ParameterError(f"placement must be one of {', '.join(PLACEMENTS)}, got {placement!r}")

    reach = _sensor_reach(sens, robots["R"]) + float(robots["radius"].max())
    if wall.periodic:
        if periods is None:
            periods = max(1, math.ceil(n / 4))
        if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
            raise ParameterError(f"periods must be an integer >= 1, got {periods!r}")
        periods = int(periods)
        L = periods * wall.period
        if not L > 2.0 * reach:
            need = math.floor(2.0 * reach / wall.period) + 1
            raise ParameterError(
                f"periods: the ring of {periods} period(s) has length L = {L:g}, which must exceed "
                f"2(R + radius) = {2 * reach:g} (R: the largest sensor range) so that no robot sees two images "
                f"of another; use periods >= {need}")
    else:
        if periods is not None:
            raise ParameterError(f"periods applies to a periodic wall; wall '{wall.name}' is a {wall.kind}")
        L = 0.0
    xs, ys = _place(wall, placement, n, L, pos_given, rng, band)
    if wall.kind == "polygon":
        out = ~inside_polygon(wall.vertices, xs, ys)
        if out.any():
            i = int(np.flatnonzero(out)[0])
            raise ParameterError(f"x0, y0: robot {i} at ({xs[i]:g}, {ys[i]:g}) is outside arena '{wall.name}'; "
                                 f"every robot must start inside the polygon")
    for name, value in law.params().items():
        if value.size not in (1, n):
            raise ParameterError(f"law parameter {name} must be one value or a list of n = {n} values, "
                                 f"got {value.size}")
    robots["x0"] = np.asarray(xs, np.float64)
    robots["y0"] = np.asarray(ys, np.float64)
    if section_period is not None:
        lam = check_positive("section_period", section_period)
    else:
        lam = wall.period if wall.periodic else 0.0
    return SwarmSetup(wall=wall, n=n, periods=periods if wall.periodic else None, ring_length=L,
                      robots=robots, dt=dt, steps=n_steps, every=every, law=law, repulsion=k,
                      section_period=float(lam), placement=placement, seed=seed_v, sensors=sens,
                      robot_keys=keys, method=method)
