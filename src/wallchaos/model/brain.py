"""What drives a robot: its control law or controller, the controller's parameters, its sensors, the seed.

Every entry point that takes ``law=`` resolves it here, once, with :func:`get_brain`:

- a built-in law (``"linear"``, ``"bang_bang"``, ``"saturated"`` or a
  :class:`~wallchaos.model.laws.ControlLaw`) with MODEL.md's single exact sensor runs on
  the kernels' numbered-law path, exactly as before controllers existed;
- a :class:`~wallchaos.model.controllers.Controller`, the name of a library behaviour
  (:data:`wallchaos.model.behaviours.BEHAVIOURS`) or a ``"path/to/file.py:name"`` /
  ``"package.module:name"`` source runs on the controller path (see
  :mod:`wallchaos.model.controllers`); so does a built-in law given other sensors (it is
  then the compiled twin of its numbered branch, reading the first sensor).

A :class:`Brain` knows how to widen the kernels' rows (memory after the state, the
controller's parameters after the model's), what the kernels take (:meth:`Brain.kernel`),
and how to describe itself in a result's attributes and a sweep's identity.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass

import numpy as np

from wallchaos.model.controllers import Controller, controller, load_controller
from wallchaos.model.laws import BANG_BANG, LAWS, LINEAR, SATURATED, ControlLaw, get_law, omega_kernel
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import P_ALPHA, P_LAW, P_SET, param_rows, state_rows
from wallchaos.model.sensors import DEFAULT_SENSORS, Sensor, get_sensors, ring_rows, sensor_table

__all__ = ["Brain", "get_brain", "check_seed", "builtin_controller", "controller_names"]

#: Largest seed (the generator hashes it as a 64-bit word; JSON and netCDF keep int64).
SEED_MAX = 2 ** 63 - 1


def check_seed(seed) -> int:
    """``seed`` as an int in [0, 2^63) (None: 0)."""
    if seed is None:
        return 0
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        if isinstance(seed, float) and seed.is_integer():
            seed = int(seed)
        else:
            raise ParameterError(f"seed = {seed!r}; allowed: an integer in [0, 2^63)")
    if not 0 <= int(seed) <= SEED_MAX:
        raise ParameterError(f"seed = {seed!r}; allowed: an integer in [0, 2^63)")
    return int(seed)


def _behaviours() -> dict:
    # Read at call time: the library may be filled after this module is imported.
    from wallchaos.model import behaviours

    return behaviours.BEHAVIOURS


def controller_names() -> list[str]:
    """Every name ``law=`` accepts: the built-in laws, then the library's behaviours."""
    return list(LAWS) + [k for k in _behaviours() if k not in LAWS]


# The built-in laws on the controller path: the same omega_kernel branch, reading the first sensor.
def _linear(t, s, r, p, ds):
    return omega_kernel(LINEAR, r[0] - p[P_SET], p[P_ALPHA])


def _bang_bang(t, s, r, p, ds):
    return omega_kernel(BANG_BANG, r[0] - p[P_SET], p[P_ALPHA])


def _saturated(t, s, r, p, ds):
    return omega_kernel(SATURATED, r[0] - p[P_SET], p[P_ALPHA])


_BUILTIN_FUNCTIONS = {"linear": _linear, "bang_bang": _bang_bang, "saturated": _saturated}


@functools.lru_cache(maxsize=None)
def builtin_controller(name: str) -> Controller:
    """The built-in law ``name`` as a controller reading the first sensor (bitwise its numbered branch)."""
    law = get_law(name)
    return controller(_BUILTIN_FUNCTIONS[law.name], name=law.name, formula=law.formula,
                      source=f"wallchaos.model.brain:{law.name}")


def __getattr__(name):  # "wallchaos.model.brain:linear" loads in another process (a Dask worker)
    if name in LAWS:
        return builtin_controller(name)
    raise AttributeError(name)


def _resolve_law(law) -> tuple[ControlLaw | None, Controller | None]:
    if isinstance(law, Controller):
        return None, law
    if isinstance(law, ControlLaw) or (isinstance(law, str) and law in LAWS):
        return get_law(law), None
    if isinstance(law, str):
        lib = _behaviours()
        if law in lib:
            return None, lib[law]
        if ":" in law:
            return None, load_controller(law)
    raise ParameterError(f"unknown control law {law!r}: use one of {', '.join(controller_names())}, a Controller, "
                         "or 'path/to/file.py:name' / 'package.module:name'")


@dataclass(frozen=True, eq=False)
class Brain:
    """A resolved ``law=``: a built-in law or a controller, with its parameters, sensors and seed."""

    law: ControlLaw | None
    controller: Controller | None
    law_params: tuple[tuple[str, object], ...]
    sensors: tuple[Sensor, ...]
    seed: int

    @property
    def controlled(self) -> bool:
        """True when the kernels run the controller path (False: MODEL.md's numbered-law path)."""
        return self.controller is not None

    @property
    def name(self) -> str:
        return self.controller.name if self.controller is not None else self.law.name

    @property
    def number(self) -> int:
        """The built-in law's number for the parameter row's law slot (a controller's rows carry -1)."""
        return self.law.number if self.law is not None else -1

    @property
    def builtin(self) -> ControlLaw | None:
        """The built-in law, also when it runs as a controller for other sensors."""
        return self.law

    def params(self) -> dict[str, np.ndarray]:
        return {} if self.controller is None else self.controller.param_values(dict(self.law_params))

    def state_rows(self, runs: dict) -> np.ndarray:
        base = state_rows(runs)
        if self.controller is None:
            return base
        mem = self.controller.memory_row()
        return np.ascontiguousarray(np.hstack([base, np.broadcast_to(mem, (base.shape[0], mem.size))]))

    def param_rows(self, runs: dict, rows: np.ndarray | None = None) -> np.ndarray:
        """Parameter rows: the model's (``rows``, default from ``runs``) then the controller's parameters."""
        base = param_rows(runs, max(self.number, 0)) if rows is None else np.atleast_2d(rows)
        if self.controller is None:
            return base
        n = base.shape[0]
        out = np.empty((n, self.controller.param_width))
        out[:, :base.shape[1]] = base
        out[:, P_LAW] = self.number
        for k, (name, value) in enumerate(self.params().items()):
            value = np.asarray(value, np.float64).ravel()
            if value.size not in (1, n):
                raise ParameterError(f"law parameter {name}: {value.size} values for {n} runs "
                                     "(give one, or one per run)")
            out[:, base.shape[1] + k] = value if value.size == n else value[0]
        return out

    def kernel(self):
        """What the kernels take as ``ctl``: None, or (law, update or None, sensor table, seed)."""
        if self.controller is None:
            return None
        c = self.controller
        return (c.kernel_law, c.update, sensor_table(self.sensors), np.uint64(self.seed))

    @property
    def ring(self) -> int:
        return ring_rows(self.sensors)

    @property
    def noisy(self) -> bool:
        return any(s.noise > 0.0 or s.dropout > 0.0 for s in self.sensors)

    def max_range(self) -> float:
        """The largest fixed sensor range (0 when every sensor uses the run's R)."""
        return max((s.R for s in self.sensors if s.R is not None), default=0.0)

    def where(self) -> str:
        c = self.controller
        return f"controller {c.name!r}" + (f" ({c.source})" if c.source else "")

    def describe(self) -> dict:
        """Attributes of a result (only the law's name on the numbered-law path, as before)."""
        out = {"control_law": self.name}
        if self.controller is None:
            return out
        c = self.controller
        out.update(controller=c.name, controller_source=c.source or "(not loadable: defined interactively)",
                   controller_formula=c.formula,
                   law_params=json.dumps({k: _jsonable(v) for k, v in self.params().items()}),
                   sensors=json.dumps([s.describe() for s in self.sensors]), seed=self.seed)
        return out

    def identity(self) -> dict:
        """What a sweep stores to refuse resuming under another brain."""
        d = self.describe()
        return {k: d[k] for k in sorted(d) if k != "controller_formula"}


def _jsonable(v):
    v = np.asarray(v)
    return v.item() if v.ndim == 0 else v.tolist()


def get_brain(law="linear", *, law_params=None, sensors=None, seed=None) -> Brain:
    """Resolve ``law`` (a name, a Controller, a source string or a :class:`Brain`) with its settings.

    Refused before any work: an unknown law, a controller file that is missing or does
    not compile, a parameter the controller does not declare (or any parameter for a
    built-in law: its gain is ``alpha``), a sensor count other than the controller reads.
    """
    if isinstance(law, Brain):
        if law_params is None and sensors is None and seed is None:
            return law
        law = law.controller if law.controller is not None else law.law
    builtin, ctl = _resolve_law(law)
    sens = get_sensors(sensors)
    seed = check_seed(seed)
    law_params = dict(law_params or {})
    if builtin is not None:
        if law_params:
            raise ParameterError(f"the built-in law {builtin.name!r} has no parameters ({', '.join(law_params)} "
                                 "given); its gain is alpha and its set point r")
        if sens != DEFAULT_SENSORS:
            ctl = builtin_controller(builtin.name)
    if ctl is not None:
        ctl.param_values(law_params)  # refuses an undeclared or non-finite parameter, naming it
        # A built-in law reads the first of any number of sensors; a controller reads what it declares.
        if ctl.sensors > len(sens) or (builtin is None and ctl.sensors != len(sens)):
            raise ParameterError(f"controller {ctl.name!r}" + (f" ({ctl.source})" if ctl.source else "")
                                 + f" reads {ctl.sensors} sensor(s) but {len(sens)} are given (sensors=...)")
    items = tuple((k, law_params[k]) for k in (ctl.param_names if ctl is not None else ()) if k in law_params)
    return Brain(law=builtin, controller=ctl, law_params=items, sensors=sens, seed=seed)

