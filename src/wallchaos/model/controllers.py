"""The controller protocol: a robot's brain as a compiled function a researcher writes.

A controller maps what the robot senses, its own state and time, and its memory to the
turn rate ω (and, if it wants, the speed). It is two compiled functions, the second
optional::

    law(t, s, r, p, ds) -> ω        called at every RK4 stage (it must be smooth in
                                    nothing; it must not write anything but ``ds``)
    update(t, s, r, p) -> None      called once after every completed step

with

``t``
    the time of the stage (float64).
``s``
    the whole state row (float64[::1]): ``s[S_X], s[S_Y], s[S_THETA]`` (θ unwrapped), then
    the controller's continuous memory at ``S_MEM, S_MEM + 1, …`` in the order of
    ``memory=``, then its discrete memory in the order of ``discrete=``.
``r``
    the robot's sensor readings at this stage, one per sensor (float64[::1]); with the
    default single exact sensor ``r[0]`` is MODEL.md's reading s.
``p``
    the run's parameter row (float64[::1]): the model's slots ``P_V, P_ALPHA, P_R, P_SET
    (= r), P_PHI, P_DT, …`` of :mod:`wallchaos.model.rows`, then the controller's own
    parameters at ``P_CTL, P_CTL + 1, …`` in the order of ``params=``.
``ds``
    the state's derivative row, which the law fills for its continuous memory
    (``ds[S_MEM + k]``). The robot's own derivatives are the model's: the kernel sets
    ``ds[D_SPEED]`` to the run's speed v before the call and reads it back after, so a law
    that changes the speed writes it there; x' = speed·cos θ, y' = speed·sin θ and θ' = ω
    are then filled in by the kernel.

Continuous memory is integrated by the same RK4 step as the robot; discrete memory has a
zero derivative (so RK4 carries it over bit for bit) and changes only in ``update``, which
sees the state and the readings at the end of the step and may write any memory slot
(discrete or continuous: a reset). Slots are plain integers so that a kernel reads them as
constants: write ``KP = P_CTL`` at module level, not a dictionary lookup.

The user writes both functions on arrays, as above. Each is compiled inside a small
:func:`numba.cfunc` wrapper to a fixed C signature, :data:`LAW_SIGNATURE` or
:data:`UPDATE_SIGNATURE`, that takes each row as a bare pointer plus the three widths
(``ns`` for ``s`` and ``ds``, ``nr``, ``np``) and rebuilds the arrays inside with
:func:`numba.carray`, so the user's body is compiled into the wrapper and sees exactly the
arrays described above. The integrators receive the wrappers as first-class functions of
that type, so one compiled integrator serves every controller and numba's disk cache
serves every process (a kernel specialised on a particular compiled function would be
recompiled by every process); they call them through :func:`call_law` and
:func:`invoke_update`. Why pointers: numba passes a 1-D array to a C function as seven machine
words, so four rows were 28 words per call, four calls a step; a pointer is one word, and
the user controller's cost over the built-in law fell from 1.13–1.19× to about 1.10× on
the square (docs/controllers.md, "Cost").
The wrapper is cached on disk under a stamp of the user's function (its bytecode, and
its file's path, size and modification time), so editing the file recompiles it.

The linear law of MODEL.md stays a built-in numbered law (:mod:`wallchaos.model.laws`),
compiled into the kernels, so the default runs exactly as before; a controller that
re-implements it gives the same numbers bit for bit.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import math
import os
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numba
import numpy as np
from numba import carray, types
from numba.extending import (NativeValue, intrinsic, models, overload, register_jitable, register_model,
                             typeof_impl, unbox)

from wallchaos._numba_cache import njit
from wallchaos.model.params import ParameterError
from wallchaos.model.rows import N_PARAM, N_STATE, S_X

__all__ = ["Controller", "controller", "load_controller", "call_law", "invoke_update", "LAW_SIGNATURE",
           "UPDATE_SIGNATURE", "S_MEM", "P_CTL", "D_SPEED", "LawToken"]

_ROW = types.float64[::1]
_PTR = types.CPointer(types.float64)
#: What the user writes: ``law(t, s, r, p, ds) -> ω`` on rows.
USER_LAW_SIGNATURE = types.float64(types.float64, _ROW, _ROW, _ROW, _ROW)
#: What the user writes: ``update(t, s, r, p) -> None`` on rows.
USER_UPDATE_SIGNATURE = types.void(types.float64, _ROW, _ROW, _ROW)
#: The compiled law: ``law(t, s, r, p, ds, ns, nr, np) -> ω``, rows as pointers, then the widths.
LAW_SIGNATURE = types.float64(types.float64, _PTR, _PTR, _PTR, _PTR, types.intp, types.intp, types.intp)
#: The compiled update: ``update(t, s, r, p, ns, nr, np) -> None``.
UPDATE_SIGNATURE = types.void(types.float64, _PTR, _PTR, _PTR, types.intp, types.intp, types.intp)

#: First state slot of a controller's memory (continuous first, then discrete).
S_MEM = N_STATE
#: First parameter slot of a controller's own parameters.
P_CTL = N_PARAM
#: The derivative slot through which a law may set the speed (holds v on entry).
D_SPEED = S_X


@intrinsic
def _row_data(typingctx, a):
    """The data pointer of a C-contiguous float64 row (what the compiled wrappers take)."""
    if not (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C" and a.dtype == types.float64):
        return None

    def codegen(context, builder, sig, args):
        return context.make_array(sig.args[0])(context, builder, value=args[0]).data
    return _PTR(a), codegen


class LawToken:
    """A specialised controller's law as the kernels take it: a compile-time handle, not a pointer.

    Its numba type (:class:`LawTokenType`) carries the law's stamp, so a kernel called with
    it is compiled with the user's body in place of the indirect call, and numba's disk
    cache files that compilation under the stamp: a second process loads it, and an edited
    law (a new stamp) is a new type, compiled afresh. The kernel finds the law by its stamp
    in :data:`_SPECIALISED`, which holds every token made in this process.
    """

    __slots__ = ("stamp", "fn")

    def __init__(self, stamp: str, fn):
        self.stamp = stamp
        self.fn = fn
        _SPECIALISED[stamp] = fn

    def __repr__(self):
        return f"LawToken({self.stamp[:12]}…)"


#: stamp → the user's law compiled as a numba function (what a specialised kernel calls).
_SPECIALISED: dict[str, object] = {}


class LawTokenType(types.Type):
    """The numba type of a :class:`LawToken`: one type per stamp (its name holds the stamp)."""

    def __init__(self, stamp: str):
        self.stamp = stamp
        super().__init__(name=f"ControllerLaw({stamp})")


@typeof_impl.register(LawToken)
def _typeof_token(val, c):
    return LawTokenType(val.stamp)


# No data: the type alone says which law, so a token passes as a null pointer.
register_model(LawTokenType)(models.OpaqueModel)


@unbox(LawTokenType)
def _unbox_token(typ, obj, c):
    return NativeValue(c.context.get_constant_null(typ))


def call_law(law, t, s, r, p, ds):
    """``law(t, s, r, p, ds)`` for a compiled controller law: the kernels' one way to call it.

    ``law`` is the C function of :data:`LAW_SIGNATURE` (one compiled kernel serves every
    controller) or, for a specialised controller, its :class:`LawToken` (the kernel is
    compiled around that law). Compiled, the overload below chooses by type; this body
    runs under NUMBA_DISABLE_JIT only.
    """
    if isinstance(law, LawToken):
        return law.fn(t, s, r, p, ds)
    return law(t, _row_data(s), _row_data(r), _row_data(p), _row_data(ds), s.shape[0], r.shape[0], p.shape[0])


@overload(call_law, inline="always")
def _call_law(law, t, s, r, p, ds):
    if isinstance(law, LawTokenType):
        fn = _SPECIALISED[law.stamp]
        return lambda law, t, s, r, p, ds: fn(t, s, r, p, ds)
    return lambda law, t, s, r, p, ds: law(t, _row_data(s), _row_data(r), _row_data(p), _row_data(ds),
                                           s.shape[0], r.shape[0], p.shape[0])


@njit(_nrt=False, inline="always")
def invoke_update(update, t, s, r, p):
    """``update(t, s, r, p)`` for a compiled controller update (never None here: see rk4.call_update)."""
    update(t, _row_data(s), _row_data(r), _row_data(p), s.shape[0], r.shape[0], p.shape[0])

_NAME_OK = str.isidentifier


def _names(kind: str, names, where: str) -> tuple[str, ...]:
    names = tuple(names)
    for n in names:
        if not isinstance(n, str) or not _NAME_OK(n):
            raise ParameterError(f"{where}: {kind} name {n!r} is not an identifier")
    if len(set(names)) != len(names):
        raise ParameterError(f"{where}: a {kind} name is given twice: {names}")
    return names


def _floats(kind: str, names: tuple[str, ...], values, where: str) -> tuple[float, ...]:
    if values is None:
        return (0.0,) * len(names)
    values = tuple(float(x) for x in values)
    if len(values) != len(names):
        raise ParameterError(f"{where}: {kind} has {len(names)} slots {names} but {len(values)} initial values")
    for n, x in zip(names, values):
        if not math.isfinite(x):
            raise ParameterError(f"{where}: initial {kind} {n} = {x} is not finite")
    return values


@dataclass(frozen=True, eq=False)
class Controller:
    """A compiled controller and what the integrators need to know about it.

    Build one with the :func:`controller` decorator (or load one with
    :func:`load_controller`); the fields are checked on construction. Two controllers are
    equal when they come from the same source and declare the same slots.
    """

    name: str
    law: object = field(repr=False)
    update: object = field(repr=False, default=None)
    params: tuple[tuple[str, float], ...] = ()
    memory: tuple[str, ...] = ()
    discrete: tuple[str, ...] = ()
    memory_init: tuple[float, ...] = ()
    discrete_init: tuple[float, ...] = ()
    sensors: int = 1
    formula: str = ""
    source: str = ""
    specialise: bool = False
    #: The user's law as written (Python), which a specialised kernel compiles in.
    py_law: object = field(repr=False, default=None)

    def __post_init__(self):
        where = f"controller {self.name!r}" + (f" ({self.source})" if self.source else "")
        if not isinstance(self.specialise, bool):
            raise ParameterError(f"{where}: specialise = {self.specialise!r}; allowed: True or False")
        if self.specialise and not hasattr(self.py_law, "__code__"):
            raise ParameterError(f"{where}: specialise=True needs the law's Python function (use @controller)")
        if not isinstance(self.law, numba.core.ccallback.CFunc) or self.law._sig != LAW_SIGNATURE:
            raise ParameterError(f"{where}: law must be compiled to {LAW_SIGNATURE} (use @controller)")
        if self.update is not None and (not isinstance(self.update, numba.core.ccallback.CFunc)
                                        or self.update._sig != UPDATE_SIGNATURE):
            raise ParameterError(f"{where}: update must be compiled to {UPDATE_SIGNATURE} (use @controller)")
        names = _names("parameter", (k for k, _ in self.params), where)
        _floats("parameter", names, (v for _, v in self.params), where)
        _names("memory", self.memory + self.discrete, where)
        if len(self.memory_init) != len(self.memory) or len(self.discrete_init) != len(self.discrete):
            raise ParameterError(f"{where}: initial values do not match the memory slots")
        if not isinstance(self.sensors, int) or self.sensors < 1:
            raise ParameterError(f"{where}: sensors = {self.sensors!r}; allowed: an integer ≥ 1")

    def __eq__(self, other):
        return isinstance(other, Controller) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def _key(self):
        return (self.name, self.source, self.params, self.memory, self.discrete, self.memory_init,
                self.discrete_init, self.sensors, self.specialise)

    def __reduce__(self):
        # A compiled function does not pickle; its source does (Dask workers import it).
        if not self.source:
            raise TypeError(f"controller {self.name!r} has no source to be loaded from in another process")
        return (_load, (self.source, self.specialise))

    # --- what the kernels take ------------------------------------------------------
    def specialised(self, on: bool = True) -> "Controller":
        """This controller with every kernel compiled around its law (``on``), or not.

        By default one compiled kernel serves every controller and calls the law through a
        C function pointer. A specialised controller gets kernels of its own, with the law's
        body compiled in: no call, and the compiler sees the law's arithmetic (about 4 %
        less time on the square wall, docs/controllers.md "Cost"). The price is one compile
        of each kernel it is run with (tens of seconds for ``batch_section``), cached on
        disk under the law's stamp, so a second process, or a Dask worker, loads it. Worth
        it for long runs and sweeps; not for a law that is being edited.
        """
        return replace(self, specialise=bool(on))

    @property
    def kernel_law(self):
        """The law as kernels take it: the C function, or a :class:`LawToken` when specialised."""
        if not self.specialise:
            return self.law
        token = self.__dict__.get("_token")
        if token is None:
            fn = self.py_law
            # The same stamp as the C wrapper's cache: the body, its constants, its file's time.
            token = LawToken(_stamp(fn), numba.njit(fn))
            object.__setattr__(self, "_token", token)
        return token

    # --- slots ----------------------------------------------------------------------
    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.params)

    @property
    def defaults(self) -> dict[str, float]:
        return dict(self.params)

    @property
    def state_width(self) -> int:
        """Width of a run's state row under this controller."""
        return N_STATE + len(self.memory) + len(self.discrete)

    @property
    def param_width(self) -> int:
        """Width of a run's parameter row under this controller."""
        return N_PARAM + len(self.params)

    def state_slot(self, name: str) -> int:
        slots = self.memory + self.discrete
        if name not in slots:
            raise ParameterError(f"controller {self.name!r} has no memory {name!r}: it has {slots}")
        return S_MEM + slots.index(name)

    def param_slot(self, name: str) -> int:
        if name not in self.param_names:
            raise ParameterError(f"controller {self.name!r} has no parameter {name!r}: it declares "
                                 f"{self.param_names or 'none'}")
        return P_CTL + self.param_names.index(name)

    def memory_row(self) -> np.ndarray:
        """Initial memory (continuous then discrete), to append to a state row."""
        return np.array(self.memory_init + self.discrete_init, dtype=np.float64)

    def param_values(self, overrides: dict | None = None) -> dict[str, np.ndarray]:
        """The controller's parameters with ``overrides`` applied (scalars or arrays), checked.

        An override that the controller does not declare is refused by name, so a typo
        never runs the default silently.
        """
        overrides = dict(overrides or {})
        unknown = [k for k in overrides if k not in self.param_names]
        if unknown:
            raise ParameterError(f"controller {self.name!r}" + (f" ({self.source})" if self.source else "")
                                 + f" has no parameter {', '.join(map(repr, unknown))}: it declares "
                                 + (", ".join(self.param_names) or "none"))
        out = {}
        for k, default in self.params:
            x = np.asarray(overrides.get(k, default), dtype=np.float64)
            if not np.all(np.isfinite(x)):
                raise ParameterError(f"controller {self.name!r}: parameter {k} = {overrides.get(k)!r} is not finite")
            out[k] = x
        return out


def controller(law=None, *, params=None, memory=(), discrete=(), memory_init=None, discrete_init=None,
               sensors: int = 1, update=None, name: str | None = None, formula: str | None = None,
               source: str | None = None, specialise: bool = False):
    """Decorate ``law(t, s, r, p, ds) -> ω`` to make a :class:`Controller`.

    ``params`` maps each parameter name to its default (slots ``P_CTL + k`` in that order);
    ``memory`` and ``discrete`` name the memory slots (``S_MEM + k``, continuous first);
    ``update(t, s, r, p)`` is the once-per-step update. ``source`` ("module:name" or
    "path/to/file.py:name") is how other processes load it; by default the law's own module
    and name, which is right for a controller defined at module level of an importable
    module or of a file loaded by :func:`load_controller`. ``specialise=True`` compiles
    kernels around this law (:meth:`Controller.specialised`).

    Compilation errors (a wrong signature, an unsupported operation) are reported as a
    :class:`ParameterError` naming the function and numba's reason.
    """
    if law is None:
        return lambda f: controller(f, params=params, memory=memory, discrete=discrete, memory_init=memory_init,
                                    discrete_init=discrete_init, sensors=sensors, update=update, name=name,
                                    formula=formula, source=source, specialise=specialise)
    fname = getattr(law, "__name__", repr(law))
    mod = sys.modules.get(getattr(law, "__module__", ""), None)
    where = f"controller {fname!r} in {getattr(mod, '__wallchaos_source__', getattr(law, '__module__', '?'))}"
    memory = _names("memory", memory, where)
    discrete = _names("memory", discrete, where)
    params = dict(params or {})
    compiled_law = _compile(law, USER_LAW_SIGNATURE, where)
    compiled_update = None if update is None else _compile(update, USER_UPDATE_SIGNATURE, where + " (update)")
    if source is None:
        source = _default_source(law)
    doc = formula if formula is not None else (law.__doc__ or "").strip().split("\n\n")[0]
    return Controller(name=name or fname, law=compiled_law, update=compiled_update,
                      params=tuple((k, float(v)) for k, v in params.items()), memory=memory, discrete=discrete,
                      memory_init=_floats("memory", memory, memory_init, where),
                      discrete_init=_floats("memory", discrete, discrete_init, where),
                      sensors=sensors, formula=" ".join(doc.split()), source=source, specialise=specialise,
                      py_law=getattr(law, "py_func", law))


def _stamp(fn) -> str:
    """What the wrapper's disk cache is keyed on besides its own code: the user's function.

    numba keys a cached closure on its bytecode and its cells; the user's function pickles
    by reference (module and name), which does not change when its body does, so the
    body's bytecode and constants and its file's path, size and time are hashed in.
    """
    code = fn.__code__
    h = hashlib.sha256(code.co_code)
    h.update(repr((code.co_consts, code.co_names, getattr(fn, "__module__", ""), fn.__qualname__)).encode())
    try:
        path = inspect.getsourcefile(fn)
        st = os.stat(path)
        h.update(repr((path, st.st_size, st.st_mtime_ns)).encode())
    except (TypeError, OSError):
        pass  # defined interactively: its bytecode is all there is
    return h.hexdigest()


def _wrap_law(fn, stamp):
    user = register_jitable(fn)

    def law(t, s, r, p, ds, ns, nr, np_):
        stamp  # noqa: B018 (a cell of the closure, so numba's cache key holds it)
        return user(t, carray(s, (ns,)), carray(r, (nr,)), carray(p, (np_,)), carray(ds, (ns,)))
    return numba.cfunc(LAW_SIGNATURE, cache=True)(law)


def _wrap_update(fn, stamp):
    user = register_jitable(fn)

    def update(t, s, r, p, ns, nr, np_):
        stamp  # noqa: B018
        user(t, carray(s, (ns,)), carray(r, (nr,)), carray(p, (np_,)))
    return numba.cfunc(UPDATE_SIGNATURE, cache=True)(update)


def _compile(fn, sig, where: str):
    if not callable(fn):
        raise ParameterError(f"{where}: {fn!r} is not a function")
    fn = getattr(fn, "py_func", fn)  # an @njit function: its Python source is compiled into the wrapper
    if not hasattr(fn, "__code__"):
        raise ParameterError(f"{where}: {fn!r} is not a Python function")
    law = sig is USER_LAW_SIGNATURE
    try:
        return (_wrap_law if law else _wrap_update)(fn, _stamp(fn))
    except Exception as exc:  # numba raises many kinds; the user needs the reason, not the type
        first = str(exc).strip().splitlines()
        raise ParameterError(f"{where} does not compile to {sig}: {first[0] if first else type(exc).__name__}"
                             + ("\n" + "\n".join(first[1:12]) if len(first) > 1 else "")) from exc


def _default_source(fn) -> str:
    mod = sys.modules.get(getattr(fn, "__module__", ""), None)
    origin = getattr(mod, "__wallchaos_source__", None)  # set by load_controller for files
    if origin is not None:
        return f"{origin}:{fn.__name__}"
    if mod is not None and getattr(fn, "__qualname__", "") == fn.__name__:
        return f"{mod.__name__}:{fn.__name__}"
    return ""


def _split(spec: str) -> tuple[str, str]:
    if not isinstance(spec, str) or ":" not in spec:
        raise ParameterError(f"controller {spec!r}: expected 'path/to/file.py:name' or 'package.module:name'")
    where, name = spec.rsplit(":", 1)
    if not where or not name.isidentifier():
        raise ParameterError(f"controller {spec!r}: expected 'path/to/file.py:name' or 'package.module:name'")
    return where, name


def _load(spec: str, specialise: bool) -> Controller:
    # What a pickled controller becomes in another process (see Controller.__reduce__).
    return load_controller(spec, specialise=specialise)


def load_controller(spec: str, *, specialise: bool = False) -> Controller:
    """The :class:`Controller` named by ``"path/to/file.py:name"`` or ``"package.module:name"``.

    ``specialise=True`` gives it kernels compiled around its law (:meth:`Controller.specialised`).

    A file is imported under a module name derived from its absolute path (so two files
    with the same name do not collide, and a Dask worker that loads the same path gets the
    same module). Every failure names the file, the function and the problem.
    """
    where, name = _split(spec)
    if where.endswith(".py"):
        path = Path(where).expanduser().resolve()
        if not path.is_file():
            raise ParameterError(f"controller {spec!r}: file {where} does not exist")
        modname = "wallchaos_user_" + hashlib.sha256(str(path).encode()).hexdigest()[:12]
        module = sys.modules.get(modname)
        if module is None:
            loader_spec = importlib.util.spec_from_file_location(modname, path)
            module = importlib.util.module_from_spec(loader_spec)
            module.__wallchaos_source__ = str(path)
            sys.modules[modname] = module
            try:
                loader_spec.loader.exec_module(module)
            except ParameterError as exc:
                del sys.modules[modname]
                raise ParameterError(f"controller {spec!r}: {exc}") from exc
            except Exception as exc:
                del sys.modules[modname]
                raise ParameterError(f"controller {spec!r}: file {where} fails to import: "
                                     f"{type(exc).__name__}: {exc}") from exc
    else:
        try:
            module = importlib.import_module(where)
        except Exception as exc:
            raise ParameterError(f"controller {spec!r}: module {where} cannot be imported: "
                                 f"{type(exc).__name__}: {exc}") from exc
    obj = getattr(module, name, None)
    if obj is None:
        raise ParameterError(f"controller {spec!r}: {where} has no {name!r}")
    if not isinstance(obj, Controller):
        raise ParameterError(f"controller {spec!r}: {name!r} in {where} is a {type(obj).__name__}, not a "
                             "controller (decorate it with @wallchaos.controller)")
    if not isinstance(specialise, bool):
        raise ParameterError(f"controller {spec!r}: specialise = {specialise!r}; allowed: True or False")
    return obj.specialised(specialise) if specialise != obj.specialise else obj
