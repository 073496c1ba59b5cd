"""Records: what a grid keeps of each run, looked up by name without import side effects.

A record is a function ``compute(ctx) -> {name: (extra_dims, array of shape (n_runs, ...))}``
of a :class:`~wallchaos.sweep.grid.RunContext` holding one chunk's runs. Names resolve in
this order:

1. the built-in table :data:`BUILTIN_RECORDS`: name → ``"module:function"``, imported
   lazily with :mod:`importlib` the first time the record is needed (so the sweep layer
   names records of the measures layer above it without importing it, and importing a
   module never fills a registry);
2. records a user registered by an explicit :func:`register_record` call;
3. a ``"module:function"`` reference itself (also in TOML specs), e.g.
   ``records = ["section", "mypackage.records:spread"]``.

:data:`RECORDS` is a read-only mapping over all three, name → :class:`Record`.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Callable

from wallchaos.model.params import ParameterError

__all__ = ["Record", "RECORDS", "BUILTIN_RECORDS", "register_record", "get_record", "record_names"]


@dataclass(frozen=True)
class Record:
    """A per-run result: ``compute(ctx) -> {name: (extra_dims, array of shape (n_runs, ...))}``."""

    name: str
    compute: Callable
    description: str = ""


#: The package's records: name → (``"module:function"``, description).
BUILTIN_RECORDS: dict[str, tuple[str, str]] = {
    "section": ("wallchaos.sweep.grid:section_record",
                "section values after the transient, both directions"),
    "final": ("wallchaos.sweep.grid:final_record", "final state of each run"),
    "late_drift": ("wallchaos.measures.bifurcation:late_drift_record",
                   "mean x velocity after the transient time"),
    "regime": ("wallchaos.measures.regimes:regime_record",
               "regime code, period, 0-1 test K and progress of each run"),
    "lyapunov": ("wallchaos.measures.regimes:lyapunov_record",
                 "largest Lyapunov exponents (flow, transverse, map) of each run"),
    "swarm": ("wallchaos.measures.swarm:default_swarm_record",
              "a swarm of 16 robots on 4 periods at each run's parameters: its exponent and order parameters"),
}

_USER: dict[str, Record] = {}
_RESOLVED: dict[str, Record] = {}


def _load(reference: str, name: str, description: str) -> Record:
    module, _, attr = reference.partition(":")
    if not module or not attr:
        raise ParameterError(f"record reference {reference!r} must read 'module:function'")
    try:
        fn = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ParameterError(f"record {name!r}: cannot load {reference!r}: {exc}") from None
    if not callable(fn):
        raise ParameterError(f"record {name!r}: {reference!r} is not a function")
    return Record(name, fn, description)


def register_record(name: str, compute: Callable, description: str = "") -> Record:
    """Make ``compute`` available as record ``name`` of :func:`~wallchaos.sweep.run_grid` and specs.

    Call it explicitly (this package never registers anything on import). Built-in names
    cannot be taken over.

    Parameters
    ----------
    name : str
        The name used in ``records=`` and in a spec's ``records`` list.
    compute : callable
        ``compute(ctx: RunContext) -> {var: (extra_dims, array of shape (n_runs, ...))}``.
        Row j must depend on run j alone and the extra dimensions' lengths must not depend
        on which runs ``ctx`` holds (use ``ctx.max_points`` or constants): sweeps call it
        once per chunk, and their results must not depend on the chunking. Define it at
        module level, so that Dask workers receive it by reference (they import its module).
    description : str, default ""
        One line shown in listings.
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise ParameterError(f"record name must be a non-empty string without ':', got {name!r}")
    if name in BUILTIN_RECORDS:
        raise ParameterError(f"record {name!r} is built in: choose another name")
    if not callable(compute):
        raise ParameterError(f"record {name!r}: compute must be a function, got {compute!r}")
    rec = Record(name, compute, description)
    _USER[name] = rec
    return rec


def get_record(name) -> Record:
    """The :class:`Record` for a built-in or registered name, a ``"module:function"`` reference,
    or a Record itself (returned as is)."""
    if isinstance(name, Record):
        return name
    if not isinstance(name, str):
        raise ParameterError(f"a record is a name or a Record, got {name!r}")
    if name in _USER:
        return _USER[name]
    if name not in _RESOLVED:
        if name in BUILTIN_RECORDS:
            reference, description = BUILTIN_RECORDS[name]
            _RESOLVED[name] = _load(reference, name, description)
        elif ":" in name:
            _RESOLVED[name] = _load(name, name, "")
        else:
            raise ParameterError(f"unknown record {name!r}: use one of {', '.join(record_names())} "
                                 "or a 'module:function' reference")
    return _RESOLVED[name]


def record_names() -> tuple[str, ...]:
    """Built-in names, then registered ones."""
    return tuple(BUILTIN_RECORDS) + tuple(n for n in _USER if n not in BUILTIN_RECORDS)


class _Records(Mapping):
    """Read-only view name → Record over the built-in and registered records (resolved lazily)."""

    def __getitem__(self, name: str) -> Record:
        try:
            return get_record(name)
        except ParameterError:
            raise KeyError(name) from None

    def __contains__(self, name) -> bool:
        if not isinstance(name, str):
            return False
        if name in BUILTIN_RECORDS or name in _USER:
            return True
        try:
            get_record(name)  # a "module:function" reference: loadable or not
        except ParameterError:
            return False
        return True

    def __iter__(self):
        return iter(record_names())

    def __len__(self) -> int:
        return len(record_names())


#: Every record by name (see the module): ``RECORDS["section"].compute``.
RECORDS: Mapping[str, Record] = _Records()
