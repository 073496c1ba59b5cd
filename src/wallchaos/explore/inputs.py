"""The explorer's requests: query fields in, validated runs out, every refusal tied to its field.

Every value goes through the code the CLI and the Python API use (:class:`RobotParams`,
:func:`parse_phi`, :func:`check_finite`, :func:`resolve_steps`, :func:`phi_grid`, the
:class:`Wall` constructors), so the page shows the message a user of the command line
would read. Only what a server must add is here: the limits on the work of one request,
named in the message, and walls that are built-in names or pasted points (a wall file
path is refused: the server reads nothing from disk on a client's behalf).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from wallchaos import config
from wallchaos.integrate.rk4 import resolve_steps
from wallchaos.measures.bifurcation import VALUES, phi_grid
from wallchaos.model.params import PAPER_Y0
from wallchaos.model.params import DEFAULTS, ParameterError, RobotParams, check_finite, check_steps
from wallchaos.model.walls import BUILTIN_WALLS, Wall, get_wall, periodic

__all__ = ["FieldErrors", "RunSpec", "DiagramSpec", "WALL_CHOICES", "FIELDS", "parse_run", "parse_diagram", "canonical",
           "DIAGRAM_FIELDS"]

#: The walls a client may name: the built-in ones, or ``custom`` with pasted points.
WALL_CHOICES = (*BUILTIN_WALLS, "custom")

#: Every query field and its default as the page shows it (the page reads this, so the
#: defaults are written once: DEFAULTS for the robot, config for the run lengths).
FIELDS = {
    "wall": "square", "amplitude": "1", "wavelength": "10", "n_segments": "64", "points": "",
    "phi": "1/4pi", **{k: repr(DEFAULTS[k]) for k in ("r", "R", "alpha", "v", "dt", "x0", "y0", "theta0")},
    "t_max": repr(config.EXPLORE_T_MAX),
    "phi_min": "", "phi_max": "", "phi_count": str(config.EXPLORE_PHI_COUNT), "value": "y",
    "diagram_t_max": repr(config.EXPLORE_DIAGRAM_T_MAX),
}

_ROBOT = ("phi", "v", "alpha", "R", "r", "dt")


class FieldErrors(ParameterError):
    """One message per refused field (``errors``: field name → message)."""

    def __init__(self, errors: dict[str, str]):
        self.errors = dict(errors)
        super().__init__("; ".join(self.errors.values()))


@dataclass(frozen=True)
class RunSpec:
    """One validated run of the explorer: its wall, robot, initial state and length."""

    wall: Wall
    params: RobotParams
    x0: float
    y0: float
    theta0: float
    steps: int

    def run_kwargs(self) -> dict:
        """The keywords of ``wallchaos.simulate`` (without the wall and the length)."""
        return dict(**self.params.as_dict(), x0=self.x0, y0=self.y0, theta0=self.theta0)


@dataclass(frozen=True)
class DiagramSpec:
    """A validated bifurcation diagram: the run's wall and robot over a Φ grid and 9 initial states."""

    run: RunSpec
    phis: tuple[float, ...]
    y0s: tuple[float, ...]
    value: str
    steps: int


class _Collector:
    """Runs each field's check, keeping the first message of every field that fails."""

    def __init__(self):
        self.errors: dict[str, str] = {}

    def check(self, field: str, fn, *args):
        try:
            return fn(*args)
        except ParameterError as exc:
            self.errors.setdefault(field, str(exc))
            return None

    def done(self):
        if self.errors:
            raise FieldErrors(self.errors)


def _text(query, name: str) -> str:
    value = query.get(name)
    if isinstance(value, (list, tuple)):
        value = value[-1] if value else None
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    return FIELDS[name] if value is None or str(value).strip() == "" else str(value).strip()


def _points(text: str) -> list[list[float]]:
    """Pasted wall points: ``x,y`` (or ``x y``) per line, or a JSON list of pairs."""
    text = text.strip()
    if not text:
        raise ParameterError("points: paste one period's vertices, 'x,y' per line (at least 2 points)")
    if text.startswith("["):
        try:
            pts = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ParameterError(f"points are not valid JSON: {exc}") from None
    else:
        pts = []
        for lineno, line in enumerate(text.splitlines(), 1):
            line = line.split("#")[0].strip()
            if not line:
                continue
            cells = line.replace(",", " ").replace(";", " ").split()
            if len(cells) != 2:
                raise ParameterError(f"points line {lineno}: expected 'x,y', got {line!r}")
            pts.append([check_finite(f"points line {lineno} x", cells[0]), check_finite(f"points line {lineno} y", cells[1])])
    if not isinstance(pts, list) or len(pts) > config.EXPLORE_MAX_WALL_POINTS:
        n = len(pts) if isinstance(pts, list) else 0
        raise ParameterError(f"points: at most {config.EXPLORE_MAX_WALL_POINTS} points per wall (the explorer's "
                             f"limit on one request), got {n}")
    return pts


def _wall(c: _Collector, query) -> Wall | None:
    name = _text(query, "wall")
    if name not in WALL_CHOICES:
        c.errors["wall"] = f"wall must be one of {', '.join(WALL_CHOICES)}, got {name!r}"
        return None
    if name == "custom":
        pts = c.check("points", _points, _text(query, "points"))
        return None if pts is None else c.check("points", periodic, pts)
    amplitude = c.check("amplitude", check_finite, "amplitude", _text(query, "amplitude"))
    wavelength = c.check("wavelength", check_finite, "wavelength", _text(query, "wavelength"))
    n = c.check("n_segments", check_steps, "n_segments", _text(query, "n_segments"))
    if n is not None and n > config.EXPLORE_MAX_WALL_POINTS:
        c.errors["n_segments"] = (f"n_segments must be at most {config.EXPLORE_MAX_WALL_POINTS} (the explorer's "
                                  f"limit on one request), got {n}")
    if None in (amplitude, wavelength, n) or c.errors:
        return None
    try:
        return get_wall(name, amplitude=amplitude, wavelength=wavelength, n=n)
    except ParameterError as exc:
        # The wall's own message says which of its parameters is wrong.
        field = "wavelength" if "wavelength" in str(exc) or "period" in str(exc) else "amplitude"
        c.errors[field] = str(exc)
        return None


def _robot(c: _Collector, query) -> RobotParams | None:
    raw = {k: _text(query, k) for k in _ROBOT}
    phi = c.check("phi", RobotParams, raw["phi"])
    base = phi.phi if phi is not None else math.pi / 2
    for k in ("v", "alpha", "dt"):
        c.check(k, lambda k=k: RobotParams(base, **{k: raw[k]}))
    # R alone (r = 0 fits every R), then r against it.
    R = c.check("R", lambda: RobotParams(base, R=raw["R"], r=0.0).R)
    if R is not None:
        c.check("r", lambda: RobotParams(base, R=R, r=raw["r"]))
    if c.errors:
        return None
    return RobotParams(**{k: raw[k] for k in _ROBOT})


def _limited_steps(c: _Collector, field: str, dt: float, t_max: str, limit: int) -> int | None:
    n = c.check(field, resolve_steps, dt, None, t_max)
    if n is not None and n > limit:
        c.errors[field] = (f"{field} must be at most {limit * dt:g} at dt = {dt:g} ({limit} RK4 steps, the "
                           f"explorer's limit on one run), got {t_max} ({n} steps)")
        return None
    return n


def parse_run(query) -> RunSpec:
    """The run a query describes; raises :class:`FieldErrors` naming every bad field."""
    c = _Collector()
    wall = _wall(c, query)
    params = _robot(c, query)
    start = {k: c.check(k, check_finite, k, _text(query, k)) for k in ("x0", "y0", "theta0")}
    steps = None
    if params is not None:
        steps = _limited_steps(c, "t_max", params.dt, _text(query, "t_max"), config.EXPLORE_MAX_RUN_STEPS)
    c.done()
    return RunSpec(wall, params, start["x0"], start["y0"], start["theta0"], steps)


def parse_diagram(query) -> DiagramSpec:
    """The bifurcation diagram a query describes (the run's fields plus the Φ range)."""
    errors = {}
    try:
        run = parse_run(query)
    except FieldErrors as exc:
        errors.update(exc.errors)
        run = None
    c = _Collector()
    count = c.check("phi_count", check_steps, "phi_count", _text(query, "phi_count"))
    if count is not None and count > config.EXPLORE_MAX_PHI_COUNT:
        c.errors["phi_count"] = (f"phi_count must be at most {config.EXPLORE_MAX_PHI_COUNT} (the explorer's limit "
                                 f"on one request), got {count}")
    lo = None if not _text(query, "phi_min") else _text(query, "phi_min")
    hi = None if not _text(query, "phi_max") else _text(query, "phi_max")
    phis = None
    if "phi_count" not in c.errors:
        try:
            phis = phi_grid(count, lo, hi)
        except ParameterError as exc:
            msg = str(exc)
            c.errors["phi_max" if msg.startswith("phi_max") else "phi_min"] = msg
    value = _text(query, "value")
    if value not in VALUES:
        c.errors["value"] = f"value must be one of {', '.join(VALUES)}, got {value!r}"
    steps = None
    if run is not None:
        steps = _limited_steps(c, "diagram_t_max", run.params.dt, _text(query, "diagram_t_max"),
                               config.EXPLORE_MAX_DIAGRAM_STEPS)
    errors.update({k: v for k, v in c.errors.items() if k not in errors})
    if errors:
        raise FieldErrors(errors)
    return DiagramSpec(run, tuple(float(p) for p in phis), tuple(PAPER_Y0), value, steps)


#: The fields a diagram depends on (not Φ, the initial state or the run's length: the
#: diagram starts every run at (0, y0, 0) for the paper's nine y0 over its own Φ grid).
DIAGRAM_FIELDS = tuple(k for k in FIELDS if k not in ("phi", "x0", "y0", "theta0", "t_max"))


def canonical(query, names=DIAGRAM_FIELDS) -> str:
    """The named fields of a query as one string: the same view gives the same key."""
    return json.dumps({name: _text(query, name) for name in names}, sort_keys=True)
