"""From a spec to the work: flat runs, chunks, and the grid Dataset they assemble into.

Everything that could make a run's numbers depend on the chunk it lands in is decided
here, once, from the whole spec: each run's parameters and step count, the section
padding ``max_points``, the sensor range the wall's spatial hash is built for, and each
wall's section period. A chunk is a contiguous slice of one wall's runs in C order over
the axes; it receives those values ready-made, so chunks of any size, computed anywhere,
give the same bits.

Chunk size (:func:`auto_chunk_runs`): a chunk should hold about
``config.CHUNK_STEPS`` RK4 steps per thread that computes it (seconds of work), so that
the fixed cost of a chunk (a Dask task round trip, about a millisecond, and writing one
compressed file, tens of milliseconds) stays below about 1 %; the grid is still cut into
at least ``config.CHUNKS_PER_WORKER`` chunks per worker, so that the work spreads evenly
and an interruption loses little, unless that would make chunks smaller than
``config.MIN_CHUNK_STEPS`` steps per thread.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from wallchaos import config
from wallchaos.integrate.rk4 import METHODS, resolve_section_period, resolve_steps
from wallchaos.model.params import ParameterError
from wallchaos.sweep.grid import RECORDS, default_max_points, grid_dataset, grid_runs
from wallchaos.sweep.spec import SweepSpec

__all__ = ["Plan", "WallPlan", "Chunk", "make_plan", "auto_chunk_runs", "assemble", "grid_frame", "block_shape",
           "canonical_array"]


def canonical_array(arr) -> np.ndarray:
    """A record array in the one form every path gives it: contiguous, and text as the
    narrowest numpy string type that holds it (a netCDF file keeps strings without their
    width, and two chunks' texts may differ in length)."""
    arr = np.asarray(arr)
    if arr.dtype.kind in "OUST":   # T: numpy 2's StringDType, as zarr reads text back
        arr = np.array(arr.tolist(), dtype=str).reshape(arr.shape)
    return np.ascontiguousarray(arr)


@dataclass(frozen=True)
class WallPlan:
    """One wall's runs: flat parameter arrays in C order over the axes, and their steps."""

    index: int
    label: str
    wall: object
    runs: dict
    steps: np.ndarray
    section_period: float


@dataclass(frozen=True)
class Chunk:
    """A contiguous slice ``[start, stop)`` of wall ``wall``'s runs."""

    wall: int
    index: int
    start: int
    stop: int

    @property
    def name(self) -> str:
        return f"w{self.wall:03d}-c{self.index:06d}"


@dataclass(frozen=True)
class Plan:
    """A validated spec turned into runs, with every grid-wide value fixed."""

    spec: SweepSpec
    dims: tuple
    coords: dict
    walls: tuple
    n_steps: int          # the ``steps`` attribute of the results (from the first run's Δt)
    max_points: int
    geometry_R: float     # sensor range of the spatial hash, the grid's largest R
    records: tuple        # Record objects, in the spec's order

    @property
    def n_runs(self) -> int:
        """Runs per wall."""
        return int(self.walls[0].steps.size)

    @property
    def total_runs(self) -> int:
        return self.n_runs * len(self.walls)

    @property
    def total_steps(self) -> int:
        return int(sum(int(w.steps.sum()) for w in self.walls))

    def chunks(self, chunk_runs: int) -> list[Chunk]:
        """Every chunk of ``chunk_runs`` runs (the last of each wall may be shorter)."""
        n = self.n_runs
        return [Chunk(w.index, c, s, min(n, s + chunk_runs))
                for w in self.walls for c, s in enumerate(range(0, n, chunk_runs))]

    @property
    def shape(self) -> tuple:
        """The grid's shape over the axes (one wall's)."""
        return tuple(len(self.coords[d]) for d in self.dims)

    def block_chunks(self, chunk_runs: int) -> list[Chunk]:
        """Chunks that are rectangular blocks of the grid, of :func:`block_shape` (at most
        ``chunk_runs`` runs each), in C order: each is still a contiguous slice of a wall's runs
        (the last block along the cut axis may be shorter), so a Zarr array chunk holds one."""
        block = block_shape(self.shape, chunk_runs)
        # The axis the block cuts (the last one it does not span); the whole grid: the first.
        cut = max([j for j, (b, n) in enumerate(zip(block, self.shape)) if b < n], default=0)
        tail = math.prod(self.shape[cut + 1:])
        rows = math.prod(self.shape[:cut])        # one index of every axis before the cut one
        along, step = self.shape[cut], block[cut]
        slices = [((row * along + s) * tail, (row * along + min(s + step, along)) * tail)
                  for row in range(rows) for s in range(0, along, step)]
        return [Chunk(w.index, c, start, stop) for w in self.walls for c, (start, stop) in enumerate(slices)]

    def chunk_steps(self, chunk: Chunk) -> int:
        return int(self.walls[chunk.wall].steps[chunk.start:chunk.stop].sum())


def make_plan(spec: SweepSpec) -> Plan:
    """Runs and grid-wide values of ``spec`` (which is already validated)."""
    runs, dims, coords = grid_runs(spec.axes, spec.fixed)
    dt = float(runs["dt"][0])
    n_steps = resolve_steps(dt, spec.steps, spec.t_max)
    steps = np.full(runs["phi"].size, n_steps, np.int64)
    if spec.t_max is not None and np.unique(runs["dt"]).size > 1:
        steps = np.array([resolve_steps(d, None, spec.t_max) for d in runs["dt"]], np.int64)
    steps.setflags(write=False)
    for arr in runs.values():
        arr.setflags(write=False)
    walls = tuple(WallPlan(i, label, _bare(w), runs, steps, resolve_section_period(w, spec.section_period))
                  for i, (label, w) in enumerate(zip(spec.labels, spec.walls)))
    max_points = spec.max_points
    if max_points is None:
        # The padding of the point dimension: from the whole grid and every wall, never per chunk.
        max_points = max(default_max_points(int(steps.max()), float(runs["v"].max()), float(runs["dt"].max()),
                                            w.section_period, spec.transient) for w in walls)
    return Plan(spec, dims, coords, walls, n_steps, int(max_points), float(runs["R"].max()),
                tuple(RECORDS[name] for name in spec.records))


def _bare(wall):
    """The wall without its cached geometry, so that a task ships only the vertices."""
    return type(wall)(wall.vertices, wall.kind, wall.name, wall.params)


def auto_chunk_runs(plan: Plan, workers: int = 1, threads: int = 1) -> int:
    """Runs per chunk for ``workers`` processes of ``threads`` threads each (module docstring)."""
    per_run = max(1.0, plan.total_steps / plan.total_runs)
    target = math.ceil(config.CHUNK_STEPS * threads / per_run)
    floor = math.ceil(config.MIN_CHUNK_STEPS * threads / per_run)
    balance = math.ceil(plan.total_runs / (config.CHUNKS_PER_WORKER * max(1, workers)))
    size = max(min(target, balance), floor, threads)
    return int(max(1, min(size, plan.n_runs)))


def block_shape(shape: tuple, chunk_runs: int) -> tuple:
    """The largest block ``(1, ..., 1, m, n_j+1, ..., n_last)`` of a C-ordered grid of
    ``shape`` holding at most ``chunk_runs`` runs (at least one): whole trailing axes, a run of
    ``m`` indices of one axis, single indices of those before it. Such a block is a contiguous
    slice of the flat runs, so chunks of runs and chunks of the labelled grid coincide."""
    shape = tuple(int(n) for n in shape)
    tail = 1
    for j in range(len(shape) - 1, -1, -1):
        if tail * shape[j] > chunk_runs:
            return (1,) * j + (max(1, chunk_runs // tail),) + shape[j + 1:]
        tail *= shape[j]
    return shape


def assemble(plan: Plan, outputs: list[list[tuple[int, dict]]]) -> xr.Dataset:
    """The grid Dataset from each wall's chunk outputs ``[(start, {name: (extra, array)})]``.

    The layout is :func:`run_grid`'s: dimensions are the axes in order (``wall`` first
    when the spec has several walls), plus the records' own (``point``).
    """
    return _combine(plan, [_wall_dataset(plan, wp, _concatenate(plan, wp, chunks))
                           for wp, chunks in zip(plan.walls, outputs)])


def grid_frame(plan: Plan) -> xr.Dataset:
    """The grid Dataset without its record variables: the coordinates and attributes
    :func:`assemble` gives the results (what a store writes before any chunk)."""
    return _combine(plan, [_wall_dataset(plan, wp, {}) for wp in plan.walls])


def _wall_dataset(plan: Plan, wp: WallPlan, full: dict) -> xr.Dataset:
    attrs = dict(steps=int(plan.n_steps), transient=plan.spec.transient, max_points=int(plan.max_points),
                 section_period=wp.section_period, records=",".join(plan.spec.records), method=plan.spec.method,
                 integrator=METHODS[plan.spec.method])
    return grid_dataset(wp.wall, plan.spec.brain, plan.dims, plan.coords, wp.runs, full, attrs)


def _combine(plan: Plan, per_wall: list) -> xr.Dataset:
    if len(per_wall) == 1:
        return per_wall[0]
    ds = xr.concat(per_wall, dim="wall", combine_attrs="drop_conflicts", coords="minimal", compat="equals",
                   data_vars="all")
    ds = ds.assign_coords(wall=np.array(plan.spec.labels, dtype=str))
    ds.attrs["walls"] = json.dumps([{"label": wp.label, **wp.wall.describe()} for wp in plan.walls])
    return ds


def _concatenate(plan: Plan, wp: WallPlan, chunks: list[tuple[int, dict]]) -> dict:
    n = plan.n_runs
    chunks = sorted(chunks, key=lambda c: c[0])
    if not chunks:
        raise ParameterError(f"wall {wp.label!r}: no chunks to assemble")
    names = list(chunks[0][1])
    full = {}
    for name in names:
        extra, first = chunks[0][1][name]
        dtype = first.dtype
        if dtype.kind == "U":
            dtype = np.result_type(*[out[name][1].dtype for _s, out in chunks if name in out])
        arr = np.empty((n,) + first.shape[1:], dtype=dtype)
        filled = 0
        for start, out in chunks:
            if name not in out:
                raise ParameterError(f"chunk at run {start} of wall {wp.label!r} lacks variable {name!r}")
            e, a = out[name]
            if tuple(e) != tuple(extra) or a.shape[1:] != first.shape[1:] or (
                    a.dtype != first.dtype and not a.dtype.kind == first.dtype.kind == "U"):
                raise ParameterError(
                    f"record variable {name!r} has dims {tuple(e)} shape {a.shape[1:]} dtype {a.dtype} in the "
                    f"chunk at run {start}, but {tuple(extra)} {first.shape[1:]} {first.dtype} elsewhere: a "
                    "record's extra dimensions must not depend on the chunk")
            if start != filled:
                raise ParameterError(f"wall {wp.label!r}: runs {filled}..{start - 1} are missing")
            arr[start:start + a.shape[0]] = a
            filled = start + a.shape[0]
        if filled != n:
            raise ParameterError(f"wall {wp.label!r}: runs {filled}..{n - 1} are missing")
        full[name] = (tuple(extra), canonical_array(arr))
    return full
