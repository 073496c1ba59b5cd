"""Sweep specifications: what a grid of runs is, written in TOML and checked whole.

A :class:`SweepSpec` is frozen and validates itself when built, so a sweep with a bad
value is refused before any run starts or any file is written, with a message naming
the spec key (``axes.phi``, ``walls[1].amplitude``, ``transient`` ...) and the problem.
The same object is built by :func:`load_spec` from a TOML file and by
:func:`~wallchaos.sweep.run_grid` from its keywords, so both share one set of checks and
one canonical form. Its :attr:`~SweepSpec.hash` covers exactly what decides the results
(walls by their vertices, every parameter value, run length, records ...) and nothing
that does not (chunk size, executor, description): a store written for one hash is never
extended with the runs of another.

The TOML format (docs/sweeps.md has the full description and an example)::

    description = "sawtooth bifurcation diagram (paper figure 6)"
    t_max = 3000                 # or steps = 30000
    transient = 0.3
    records = ["section", "final"]

    [[walls]]
    type = "sawtooth"            # a built-in wall, or file = "my_wall.csv"
    amplitude = 1.0

    [axes]                       # the grid: the outer product, in this order
    phi = { start = 1, stop = 512, step = 1, times = "pi", over = 512 }
    y0 = [-1.0, -1.5, -2.0]

    [fixed]
    R = 4.0
"""

from __future__ import annotations

import difflib
import hashlib
import importlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wallchaos.integrate.rk4 import check_method
from wallchaos.model.brain import get_brain
from wallchaos.model.params import (TRANSIENT, ParameterError, check_finite, check_range, check_run_values,
                                    check_set_point, check_steps, parse_phi)
from wallchaos.model.walls import BUILTIN_WALLS, KINDS, Wall, load_wall
from wallchaos.sweep.grid import DEFAULTS
from wallchaos.sweep.records import get_record

__all__ = ["SweepSpec", "load_spec", "spec_from_dict", "first_difference", "PARAMETERS"]

#: Run parameters an axis or a fixed value may set, in the order of MODEL.md.
PARAMETERS = tuple(DEFAULTS)

#: Parameters given in radians, which also accept multiples of π ("19/64pi", "pi/4").
ANGLES = ("phi", "theta0")

TOP_KEYS = ("description", "imports", "walls", "axes", "fixed", "steps", "t_max", "transient", "records",
            "max_points", "law", "method", "section_period", "chunk_runs", "law_params", "sensors", "seed")
BUILTIN_KEYS = ("type", "amplitude", "wavelength", "n", "label")
FILE_KEYS = ("file", "kind", "label")
RANGE_KEYS = ("start", "stop", "num", "step", "times", "over")

SPEC_FORMAT = "wallchaos-sweep/1"


def _fail(key: str, problem: str):
    # "t_max must be > 0" already names its key; "axes.y0: y0 must be ..." adds where it is.
    raise ParameterError(problem if problem.startswith(f"{key} ") else f"{key}: {problem}")


# --- values ------------------------------------------------------------------------------


def _number(key: str, value, *, angle: bool = False) -> float:
    """A finite float from a TOML value; angles may be strings such as '19/64pi'."""
    if isinstance(value, str):
        if not angle:
            _fail(key, f"must be a number, got the string {value!r}")
        try:
            value = parse_phi(value)
        except ParameterError as exc:
            _fail(key, str(exc).replace("phi must", "must"))
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        _fail(key, f"must be a number, got {type(value).__name__} {value!r}")
    try:
        return check_finite(key, value)
    except ParameterError:
        _fail(key, f"must be a finite number, got {value!r}")


def _integer(key: str, value, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        _fail(key, f"must be an integer, got {type(value).__name__} {value!r}")
    if int(value) < minimum:
        _fail(key, f"must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _range_values(key: str, table: dict, angle: bool) -> np.ndarray:
    """An axis given as a table: ``{start, stop, num}`` or ``{start, stop, step}``, scaled.

    ``num`` gives ``numpy.linspace(start, stop, num)`` (both ends included); ``step`` gives
    ``start + i·step`` for every i that does not pass ``stop`` (stop included when it is on
    the grid, to 1e-9 of a step). Each value x then becomes ``(times · x) / over``, so
    ``{start = 1, stop = N, step = 1, times = "pi", over = N}`` is exactly
    ``numpy.pi * numpy.arange(1, N + 1) / N``, the paper's Φ_k = kπ/N.
    """
    unknown = [k for k in table if k not in RANGE_KEYS]
    if unknown:
        _fail(f"{key}.{unknown[0]}", f"unknown key in a range: use {', '.join(RANGE_KEYS)}")
    for need in ("start", "stop"):
        if need not in table:
            _fail(key, f"a range needs 'start' and 'stop' (and 'num' or 'step'); '{need}' is missing")
    if ("num" in table) == ("step" in table):
        _fail(key, "a range needs exactly one of 'num' (number of values) and 'step' (spacing)")
    start = _number(f"{key}.start", table["start"], angle=angle)
    stop = _number(f"{key}.stop", table["stop"], angle=angle)
    if "num" in table:
        num = table["num"]
        if isinstance(num, bool) or not isinstance(num, int):
            _fail(f"{key}.num", f"must be an integer, got {type(num).__name__} {num!r}")
        if num < 1:
            _fail(f"{key}.num", f"the axis is empty: num must be >= 1 for a non-empty grid, got {num}")
        x = np.linspace(start, stop, num)
    else:
        step = _number(f"{key}.step", table["step"], angle=angle)
        if step == 0:
            _fail(f"{key}.step", "must not be 0")
        span = (stop - start) / step
        if span < -1e-9:
            _fail(key, f"the axis is empty: a step of {step:g} never goes from {start:g} to {stop:g} "
                       "(a non-empty range needs the step's sign to point from start to stop)")
        count = int(math.floor(span + 1e-9)) + 1
        if count > 100_000_000:
            _fail(key, f"the range has {count} values; that is not a sweep axis")
        x = start + np.arange(count) * step
    times = _number(f"{key}.times", table.get("times", 1.0), angle=True)
    over = _number(f"{key}.over", table.get("over", 1.0))
    if over == 0:
        _fail(f"{key}.over", "must not be 0")
    # Same operation order as numpy.pi * k / N, so a spec can match such a grid bit for bit.
    return (times * x) / over


def _axis_values(key: str, name: str, raw) -> np.ndarray:
    angle = name in ANGLES
    if isinstance(raw, np.ndarray) and raw.dtype.kind in "fiu":
        if raw.ndim > 1:
            _fail(key, f"an axis must be a non-empty list of values, got an array of shape {raw.shape}")
        values = np.atleast_1d(raw).astype(np.float64)
        if not np.isfinite(values).all():
            bad = values[~np.isfinite(values)][0]
            _fail(key, f"{name} must be a finite number, got {float(bad)!r}")
    elif isinstance(raw, dict):
        values = _range_values(key, raw, angle)
    elif isinstance(raw, (int, float, str, np.integer, np.floating)) and not isinstance(raw, bool):
        # From Python a scalar is a one-value axis (run_grid has always accepted it).
        values = np.array([_number(key, raw, angle=angle)])
    elif isinstance(raw, (list, tuple, np.ndarray)):
        values = np.array([_number(f"{key}[{i}]", v, angle=angle) for i, v in enumerate(raw)], np.float64)
    else:
        _fail(key, f"an axis must be a list of values or a range table {{start, stop, num|step}}, got "
                   f"{type(raw).__name__} {raw!r} (put single values under [fixed])")
    if values.size == 0:
        _fail(key, "the axis is empty: give a non-empty list of values")
    return values


# --- the specification -------------------------------------------------------------------


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: walls × the outer product of parameter axes, and what to keep of each run.

    Frozen; every field is checked when it is built (messages name the spec key).

    Parameters
    ----------
    walls : tuple of Wall
        One or several walls. With several, results gain a leading ``wall`` dimension.
    axes : dict
        ``{name: values}`` for parameters among ``phi, x0, y0, theta0, v, alpha, R, r, dt``
        (radians for angles, lengths and times in the model's units); the grid is their
        outer product, with dimensions in this order.
    fixed : dict, optional
        Values of parameters that are not axes; the others take MODEL.md's defaults
        (x0 = 0, y0 = −2, θ0 = 0, v = 1, α = 1, R = 4, r = 3, Δt = 0.1). Φ must be an axis
        or fixed.
    steps, t_max : int or float, optional
        Run length, RK4 steps or time (at most one; t_max = T_MAX, 3000, when neither is given).
    transient : float, default 0.3
        Fraction of each run's section values discarded, in [0, 1).
    records : tuple of str, default ("section", "final")
        Records to compute for each run: built-in or registered names, or ``"module:function"``
        references (see :mod:`wallchaos.sweep.records`).
    max_points : int, optional
        Section values kept per run and direction; default from the whole grid
        (:func:`wallchaos.sweep.grid.default_max_points`).
    law : str, default "linear"
        Control law name, library behaviour name, or controller source
        (``"path/to/file.py:name"``, resolved against the spec file's folder, or
        ``"package.module:name"``): Dask workers load it from there.
    law_params : dict, optional
        The controller's parameters (TOML table ``[law_params]``), one value each.
    sensors : tuple, optional
        The robots' sensors (``[[sensors]]`` tables or ``"mount=...,phi=..."`` strings).
    seed : int, optional
        Seed of the sensors' noise; each run's key is its index in the grid.
    method : {"rk4", "events"}, default "rk4"
        Integration method (MODEL.md's fixed step, or the event-located one of docs/flow.md,
        with Filippov sliding for bang_bang);
        with "events" every run also records its
        ``switches``, ``unlocated_switches`` and ``sliding_segments``.
    section_period : float, optional
        Spacing λ of the section lines (default each wall's period).
    chunk_runs : int, optional
        Runs per chunk (default: the rule of :func:`wallchaos.sweep.plan.auto_chunk_runs`).
        Does not change results.
    labels : tuple of str, optional
        Names of the walls on the ``wall`` dimension (default the walls' names, which must
        then differ).
    description : str, default ""
        Free text, kept in the store's manifest; does not change results.
    imports : tuple of str, default ()
        Modules imported before the records are looked up (modules whose import calls
        :func:`~wallchaos.sweep.records.register_record`; a ``"module:function"`` record
        needs none).
    """

    walls: tuple
    axes: dict
    fixed: dict = field(default_factory=dict)
    steps: int | None = None
    t_max: float | None = None
    transient: float = TRANSIENT
    records: tuple = ("section", "final")
    max_points: int | None = None
    law: str = "linear"
    method: str = "rk4"
    section_period: float | None = None
    law_params: dict = field(default_factory=dict)
    sensors: tuple | None = None
    seed: int | None = None
    chunk_runs: int | None = None
    labels: tuple | None = None
    description: str = ""
    imports: tuple = ()

    def __post_init__(self):
        imports = tuple(self.imports)
        for i, mod in enumerate(imports):
            if not isinstance(mod, str):
                _fail(f"imports[{i}]", f"must be a module name, got {mod!r}")
            try:
                importlib.import_module(mod)
            except ImportError as exc:
                _fail(f"imports[{i}]", f"cannot import module {mod!r}: {exc}")
        object.__setattr__(self, "imports", imports)

        walls = tuple(self.walls) if isinstance(self.walls, (list, tuple)) else (self.walls,)
        if not walls:
            _fail("walls", "give at least one wall")
        for i, w in enumerate(walls):
            if not isinstance(w, Wall):
                _fail(f"walls[{i}]", f"must be a Wall, got {w!r}")
        labels = tuple(w.name for w in walls) if self.labels is None else tuple(self.labels)
        if len(labels) != len(walls) or not all(isinstance(s, str) and s for s in labels):
            _fail("walls", f"need one non-empty label per wall, got {labels!r}")
        dup = [s for s in labels if labels.count(s) > 1]
        if dup:
            _fail("walls", f"two walls are both labelled {dup[0]!r}: give each a distinct 'label'")
        object.__setattr__(self, "walls", walls)
        object.__setattr__(self, "labels", labels)

        if not isinstance(self.axes, dict):
            _fail("axes", f"must be a table of parameter axes, got {self.axes!r}")
        fixed = dict(self.fixed or {})
        for where, table in (("axes", self.axes), ("fixed", fixed)):
            for k in table:
                if k not in PARAMETERS:
                    _fail(f"{where}.{k}", f"unknown grid parameter {k!r}: use {', '.join(PARAMETERS)}")
        both = [k for k in self.axes if k in fixed]
        if both:
            _fail(f"fixed.{both[0]}", f"parameter {both[0]!r} is both an axis and fixed")
        axes = {k: _axis_values(f"axes.{k}", k, v) for k, v in self.axes.items()}
        fixed = {k: _number(f"fixed.{k}", v, angle=k in ANGLES) for k, v in fixed.items()}
        if "phi" not in axes and "phi" not in fixed:
            _fail("axes.phi", "phi must be given, as an axis or a fixed value")
        _check_ranges(axes, fixed)
        for arr in axes.values():
            arr.setflags(write=False)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "fixed", fixed)

        if self.steps is not None and self.t_max is not None:
            _fail("steps", "give either steps or t_max, not both")
        if self.steps is not None:
            try:
                object.__setattr__(self, "steps", check_steps("steps", self.steps))
            except ParameterError as exc:
                _fail("steps", str(exc))
        if self.t_max is not None:
            object.__setattr__(self, "t_max", _positive("t_max", self.t_max))
        try:
            object.__setattr__(self, "transient", check_range("transient", _number("transient", self.transient),
                                                              0.0, 1.0, lo_open=False, hi_open=True))
        except ParameterError as exc:
            _fail("transient", str(exc))

        records = (self.records,) if isinstance(self.records, str) else tuple(self.records)
        if not records:
            _fail("records", "give at least one record")
        for i, name in enumerate(records):
            if not isinstance(name, str):
                _fail(f"records[{i}]", f"must be a record name, got {name!r}")
            try:
                get_record(name)
            except ParameterError as exc:
                _fail(f"records[{i}]", f"{exc} (records registered by other modules need those modules in "
                                       "'imports')")
        if len(set(records)) != len(records):
            _fail("records", f"a record is listed twice: {list(records)!r}")
        object.__setattr__(self, "records", records)

        if self.max_points is not None:
            object.__setattr__(self, "max_points", _integer("max_points", self.max_points, minimum=0))
        if not isinstance(self.law, str):
            _fail("law", f"must be a control law's name or a controller's source, got {self.law!r}")
        if not isinstance(self.law_params, dict):
            _fail("law_params", f"must be a table of parameter values, got {self.law_params!r}")
        object.__setattr__(self, "law_params", {k: _number(f"law_params.{k}", v) for k, v in
                                                self.law_params.items()})
        if self.sensors is not None:
            object.__setattr__(self, "sensors", tuple(self.sensors))
        try:
            self.brain
        except ParameterError as exc:
            _fail("law", str(exc))
        try:
            check_method(self.method, self.brain)
        except ParameterError as exc:
            _fail("method", str(exc))
        if self.section_period is not None:
            object.__setattr__(self, "section_period", _positive("section_period", self.section_period))
        else:
            for i, w in enumerate(walls):
                if w.period is None:
                    _fail("section_period", f"wall {labels[i]!r} is not periodic: give section_period, "
                                            "the spacing of the section lines x = k·λ")
        if self.chunk_runs is not None:
            object.__setattr__(self, "chunk_runs", _integer("chunk_runs", self.chunk_runs, minimum=1))
        if not isinstance(self.description, str):
            _fail("description", f"must be a string, got {self.description!r}")

    # --- derived ---------------------------------------------------------------------------

    @property
    def brain(self):
        """The resolved law, controller parameters, sensors and seed (:func:`wallchaos.model.brain.get_brain`)."""
        return get_brain(self.law, law_params=self.law_params, sensors=self.sensors, seed=self.seed)

    @property
    def n_runs(self) -> int:
        """Runs per wall (the size of the grid of axes)."""
        return int(np.prod([a.size for a in self.axes.values()], dtype=np.int64))

    def canonical(self) -> dict:
        """Everything that decides the results, as plain JSON data (exact float reprs)."""
        return {
            "format": SPEC_FORMAT,
            "walls": [{"label": lab, "name": w.name, "kind": w.kind, "params": _plain(w.params),
                       "vertices": w.vertices.tolist()} for lab, w in zip(self.labels, self.walls)],
            "axes": [[k, v.tolist()] for k, v in self.axes.items()],
            "fixed": {k: (self.fixed[k] if k in self.fixed else DEFAULTS[k])
                      for k in PARAMETERS if k not in self.axes},
            "steps": self.steps,
            "t_max": self.t_max,
            "transient": self.transient,
            "records": list(self.records),
            "max_points": self.max_points,
            "law": self.law,
            "section_period": self.section_period,
            # Only named when not MODEL.md's fixed step, so that every rk4 spec keeps its hash
            # (and its stores stay valid).
            **({"method": self.method} if self.method != "rk4" else {}),
            # Only under a controller, so that the hash of a built-in-law sweep is what it always was.
            **(_controller_canonical(self.brain) if self.brain.controlled else {}),
        }

    @property
    def hash(self) -> str:
        """SHA-256 of :meth:`canonical`: two specs with the same hash give the same results."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    @classmethod
    def from_canonical(cls, data: dict, *, chunk_runs=None, description: str = "", imports=()) -> "SweepSpec":
        """Rebuild a spec from :meth:`canonical` (as a store's manifest holds it)."""
        if data.get("format") != SPEC_FORMAT:
            raise ParameterError(f"sweep spec format {data.get('format')!r} is not {SPEC_FORMAT!r}")
        walls = tuple(Wall(w["vertices"], w["kind"], w["name"], w["params"]) for w in data["walls"])
        axes = {k: np.asarray(v, np.float64) for k, v in data["axes"]}
        fixed = {k: v for k, v in data["fixed"].items() if v is not None}
        return cls(walls=walls, axes=axes, fixed=fixed, steps=data["steps"], t_max=data["t_max"],
                   transient=data["transient"], records=tuple(data["records"]), max_points=data["max_points"],
                   law=data["law"], method=data.get("method", "rk4"), section_period=data["section_period"],
                   chunk_runs=chunk_runs,
                   law_params=data.get("law_params", {}), sensors=data.get("sensors"), seed=data.get("seed"),
                   labels=tuple(w["label"] for w in data["walls"]), description=description,
                   imports=tuple(imports))


def _controller_canonical(brain) -> dict:
    """A controlled sweep's settings and the controller's identity: its description and, for a
    file, a hash of the file's text (so resuming a store after the controller was edited is refused)."""
    ident = brain.identity()
    path = brain.controller.source.rsplit(":", 1)[0]
    if path.endswith(".py") and Path(path).is_file():
        ident["source_sha256"] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return {"law_params": {k: float(v) for k, v in brain.law_params},
            "sensors": [s.describe() for s in brain.sensors], "seed": brain.seed, "controller": ident}


def _plain(params: dict) -> dict:
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in params.items()}


def _positive(key: str, value) -> float:
    x = _number(key, value)
    if not x > 0:
        _fail(key, f"{key.rsplit('.', 1)[-1]} must be > 0, got {value!r}")
    return x


def _check_ranges(axes: dict, fixed: dict) -> None:
    """MODEL.md's ranges (model.params' one check), each refused under the key that set the value."""
    def values(name):
        if name in axes:
            return f"axes.{name}", axes[name]
        return (f"fixed.{name}" if name in fixed else f"the default {name}"), \
            np.atleast_1d(np.float64(fixed.get(name, DEFAULTS[name])))

    for name in ("phi", "v", "alpha", "R", "dt"):
        key, arr = values(name)
        try:
            check_run_values(name, arr)
        except ParameterError as exc:
            _fail(key, str(exc))
    r_key, r = values("r")
    R_key, R = values("R")
    try:
        # The grid is an outer product: every r meets every R.
        check_set_point(r[:, None], R[None, :], R_from=None if R_key.startswith("the default") else R_key)
    except ParameterError as exc:
        _fail(r_key, str(exc))


# --- TOML ----------------------------------------------------------------------------------


def _wall_entry(i: int, raw, base: Path) -> tuple[Wall, str | None]:
    key = f"walls[{i}]"
    if isinstance(raw, str):
        raw = {"file": raw} if Path(raw).suffix.lower() in (".csv", ".json", ".txt") else {"type": raw}
    if not isinstance(raw, dict):
        _fail(key, f"a wall is a table with 'type' (a built-in wall) or 'file', got {raw!r}")
    label = raw.get("label")
    if label is not None and (not isinstance(label, str) or not label):
        _fail(f"{key}.label", f"must be a non-empty string, got {label!r}")
    if ("type" in raw) == ("file" in raw):
        _fail(key, "give exactly one of 'type' (a built-in wall: "
                   f"{', '.join(BUILTIN_WALLS)}) and 'file' (a .csv/.json file of points)")
    if "type" in raw:
        unknown = [k for k in raw if k not in BUILTIN_KEYS]
        if unknown:
            _fail(f"{key}.{unknown[0]}", f"unknown key for a built-in wall: use {', '.join(BUILTIN_KEYS)}")
        name = raw["type"]
        if name not in BUILTIN_WALLS:
            _fail(f"{key}.type", f"unknown wall {name!r}: use one of {', '.join(BUILTIN_WALLS)}")
        kw = {}
        for k in ("amplitude", "wavelength"):
            if k in raw:
                kw[k] = _positive(f"{key}.{k}", raw[k])
        if "n" in raw:
            if name != "sine":
                _fail(f"{key}.n", f"only the sine wall has a number of segments n, not {name!r}")
            kw["n"] = _integer(f"{key}.n", raw["n"], minimum=1)
        if name == "flat" and "amplitude" in kw:
            _fail(f"{key}.amplitude", "the flat wall has no amplitude")
        try:
            return BUILTIN_WALLS[name](**kw), label
        except ParameterError as exc:
            _fail(key, str(exc))
    unknown = [k for k in raw if k not in FILE_KEYS]
    if unknown:
        _fail(f"{key}.{unknown[0]}", f"unknown key for a wall file: use {', '.join(FILE_KEYS)}")
    path = raw["file"]
    if not isinstance(path, str):
        _fail(f"{key}.file", f"must be a path, got {path!r}")
    kind = raw.get("kind")
    if kind is not None and kind not in KINDS:
        _fail(f"{key}.kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    p = Path(path)
    if not p.is_absolute():
        p = base / p
    try:
        return load_wall(p, kind), label
    except ParameterError as exc:
        _fail(f"{key}.file", str(exc))


def spec_from_dict(raw: dict, *, base=".", chunk_runs=None) -> SweepSpec:
    """A :class:`SweepSpec` from parsed TOML (wall files relative to ``base``).

    ``chunk_runs`` overrides the spec's own value when given.
    """
    if not isinstance(raw, dict):
        raise ParameterError(f"a sweep spec is a table of keys, got {raw!r}")
    unknown = [k for k in raw if k not in TOP_KEYS]
    if unknown:
        hint = difflib.get_close_matches(unknown[0], TOP_KEYS, n=1)
        _fail(unknown[0], "unknown key" + (f" (did you mean {hint[0]!r}?)" if hint else "")
              + f": use {', '.join(TOP_KEYS)}")
    for k in ("walls", "axes"):
        if k not in raw:
            _fail(k, "missing: a sweep needs [[walls]] and [axes]")
    walls_raw = raw["walls"]
    if isinstance(walls_raw, (str, dict)):
        walls_raw = [walls_raw]
    if not isinstance(walls_raw, list) or not walls_raw:
        _fail("walls", "give at least one wall ([[walls]] tables or a list of names)")
    base = Path(base)
    entries = [_wall_entry(i, w, base) for i, w in enumerate(walls_raw)]
    walls = tuple(w for w, _ in entries)
    labels = tuple(lab or w.name for w, lab in entries)
    for k in ("axes", "fixed"):
        if k in raw and not isinstance(raw[k], dict):
            _fail(k, f"must be a table [{k}] of parameters, got {raw[k]!r}")
    if not raw["axes"]:
        _fail("axes", "the grid is empty: give at least one axis (a list of values or a range)")
    for k, v in raw["axes"].items():
        if not isinstance(v, (list, dict)):
            _fail(f"axes.{k}", f"an axis must be a list of values or a range table {{start, stop, num|step}}, "
                               f"got {type(v).__name__} {v!r} (put single values under [fixed])")
    if "steps" not in raw and "t_max" not in raw:
        _fail("steps", "give the run length: steps (RK4 steps) or t_max (time)")
    for k in ("records", "imports"):
        if k in raw and not isinstance(raw[k], list):
            _fail(k, f"must be a list of names, got {raw[k]!r}")
    if "steps" in raw:
        _integer("steps", raw["steps"], minimum=1)
    if "law" in raw and not isinstance(raw["law"], str):
        _fail("law", f"must be a control law name, got {raw['law']!r}")
    if "method" in raw and not isinstance(raw["method"], str):
        _fail("method", f"must be rk4 or events, got {raw['method']!r}")
    kwargs = {k: raw[k] for k in ("steps", "t_max", "transient", "max_points", "law", "method", "section_period",
                                  "chunk_runs", "description", "law_params", "sensors", "seed") if k in raw}
    if "law" in kwargs and ".py:" in kwargs["law"] and not Path(kwargs["law"].rsplit(":", 1)[0]).is_absolute():
        # A controller file is named relative to the spec file, like a wall file.
        where, name = kwargs["law"].rsplit(":", 1)
        kwargs["law"] = f"{(base / where).resolve()}:{name}"
    if isinstance(kwargs.get("sensors"), (dict, str)):
        kwargs["sensors"] = [kwargs["sensors"]]
    if chunk_runs is not None:
        kwargs["chunk_runs"] = chunk_runs
    return SweepSpec(walls=walls, labels=labels, axes=raw["axes"], fixed=raw.get("fixed", {}),
                     records=tuple(raw.get("records", ("section", "final"))),
                     imports=tuple(raw.get("imports", ())), **kwargs)


def load_spec(spec, *, chunk_runs=None) -> SweepSpec:
    """A validated :class:`SweepSpec` from a TOML file, a parsed dict, or a spec.

    Errors name the file and the key: ``sweep.toml: axes.phi: phi must be in (0, pi], got 4.0``.
    """
    if isinstance(spec, SweepSpec):
        if chunk_runs is None:
            return spec
        from dataclasses import replace

        return replace(spec, chunk_runs=chunk_runs)
    if isinstance(spec, dict):
        return spec_from_dict(spec, chunk_runs=chunk_runs)
    path = Path(spec)
    if not path.is_file():
        raise ParameterError(f"sweep spec {str(path)!r} does not exist")
    try:
        raw = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path.name}: not valid TOML: {exc}") from None
    try:
        return spec_from_dict(raw, base=path.parent, chunk_runs=chunk_runs)
    except ParameterError as exc:
        raise ParameterError(f"{path.name}: {exc}") from None


def first_difference(a, b, key: str = "") -> str | None:
    """The first key path where two canonical specs differ (for a clear refusal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{key}.{k}".lstrip(".")
            d = first_difference(a[k], b[k], f"{key}.{k}")
            if d:
                return d.lstrip(".")
        return None
    if isinstance(a, list) and isinstance(b, list):
        # Axes are [name, values] pairs: name the axis rather than its position.
        if all(isinstance(x, list) and len(x) == 2 and isinstance(x[0], str) for x in a + b) and a and b:
            return first_difference(dict(a), dict(b), key) or \
                (f"{key} (order)" if [x[0] for x in a] != [x[0] for x in b] else None)
        if len(a) != len(b):
            return f"{key} (length {len(a)} vs {len(b)})"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{key}[{i}]")
            if d:
                return d
        return None
    return None if a == b else key
