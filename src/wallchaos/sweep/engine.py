"""Running a sweep's chunks: the embedded executor, Dask, progress and the summary.

A chunk task (:class:`ChunkTask`) carries everything its runs need, already fixed from
the whole spec by :mod:`~wallchaos.sweep.plan`: the wall's vertices, the runs' parameter
rows and steps, the section padding, the spatial hash's range, and the record objects
(their functions travel by reference, so a record registered by any module works on a
worker that can import that module). :func:`run_chunk` integrates the runs, evaluates
the records and, with a store, writes the chunk file itself, so that on a cluster the
results go from each worker to the shared file system without passing the client.

Executors:

- **embedded** (the default): chunks one after the other in this process, each on all
  cores through the numba-parallel batch kernel. Nothing to start.
- **Dask** (``scheduler=`` an address or a ``distributed.Client``; ``workers=N`` starts a
  ``LocalCluster`` of N single-threaded worker processes on 127.0.0.1): one task per
  chunk, on the serial kernel (numba's threading layers are not safe to nest inside
  Dask's worker threads; a worker's parallelism is its processes and threads). A worker
  lost mid-task has its chunk rescheduled by Dask on another.

Every executor computes each run with the same scalar code from the same inputs, so a
sweep's results are bitwise identical whichever runs it, however it is chunked, and
however often it is interrupted and resumed.
"""

from __future__ import annotations

import contextlib
import datetime
import math
import sys
import time
import uuid
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from wallchaos.model.params import ParameterError
from wallchaos.sweep.grid import compute_runs
from wallchaos.sweep.plan import Chunk, Plan, assemble, auto_chunk_runs, canonical_array, make_plan
from wallchaos.sweep.spec import SweepSpec, load_spec
from wallchaos.sweep.location import open_store, store_class

__all__ = ["run_sweep", "execute", "run_chunk", "ChunkTask", "ChunkResult", "SweepSummary"]


# --- one chunk ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ChunkTask:
    """Everything one chunk's computation needs (picklable; small: the chunk's runs only)."""

    chunk: Chunk
    label: str
    wall: object
    runs: dict
    steps: np.ndarray
    law: object            # a Brain (picklable: a controller travels as its source)
    records: tuple
    transient: float
    max_points: int
    section_period: float
    geometry_R: float
    spec_hash: str
    store: object = None   # the store's writer (NetcdfWriter, ZarrWriter), or None: results returned
    method: str = "rk4"

    @property
    def n_steps(self) -> int:
        return int(self.steps.sum())


@dataclass(frozen=True)
class ChunkResult:
    chunk: Chunk
    steps: int
    seconds: float
    out: dict | None       # the record outputs, when there is no store to write them to
    digest: str | None     # the written file's data digest, with a store


def run_chunk(task: ChunkTask, parallel: bool = False, progress=None) -> ChunkResult:
    """Compute one chunk (and write it to the store, if the task names one).

    ``parallel=False`` (the default, and what a Dask task uses) runs the serial kernel;
    the embedded executor passes ``parallel=True``. Results are the same bits either way.
    """
    t0 = time.perf_counter()
    out = compute_runs(task.wall, task.runs, task.steps, law=task.law, records=task.records,
                       transient=task.transient, max_points=task.max_points, section_period=task.section_period,
                       parallel=parallel, progress=progress, geometry_R=task.geometry_R, method=task.method,
                       run_keys=np.arange(task.chunk.start, task.chunk.stop))  # noise keyed on the grid index
    n = task.chunk.stop - task.chunk.start
    for name, (extra, arr) in list(out.items()):
        arr = np.asarray(arr)
        if arr.shape[:1] != (n,) or arr.ndim != 1 + len(extra):
            raise ParameterError(f"record variable {name!r} has shape {arr.shape} for a chunk of {n} runs "
                                 f"with extra dims {tuple(extra)}: a record returns (n_runs, ...) arrays")
        out[name] = (tuple(extra), canonical_array(arr))
    digest = None
    if task.store is not None:
        digest = task.store.write(task.chunk, out, spec_hash=task.spec_hash, label=task.label)
        out = None
    return ChunkResult(task.chunk, task.n_steps, time.perf_counter() - t0, out, digest)


def _task(plan: Plan, chunk: Chunk, store) -> ChunkTask:
    wp = plan.walls[chunk.wall]
    sl = slice(chunk.start, chunk.stop)
    return ChunkTask(chunk, wp.label, wp.wall, {k: np.ascontiguousarray(v[sl]) for k, v in wp.runs.items()},
                     np.ascontiguousarray(wp.steps[sl]), plan.spec.brain, plan.records, plan.spec.transient,
                     plan.max_points, wp.section_period, plan.geometry_R, plan.spec.hash, store, plan.spec.method)


# --- progress and summary ----------------------------------------------------------------


class Progress:
    """A tqdm bar of RK4 steps (rate, time left) that also shows chunks done."""

    def __init__(self, enabled: bool, total_steps: int, total_chunks: int, skipped: int, desc: str):
        self.total_chunks = total_chunks
        self.done = skipped
        self.skipped = skipped
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total_steps, unit="step", unit_scale=True, desc=desc, file=sys.stderr,
                            dynamic_ncols=True, smoothing=0.1)
            self._postfix()

    def _postfix(self):
        extra = f" ({self.skipped} skipped)" if self.skipped else ""
        self.bar.set_postfix_str(f"chunks {self.done}/{self.total_chunks}{extra}", refresh=True)

    def update(self, n: int) -> None:
        """Steps done inside a chunk (the batch kernel calls this)."""
        if self.bar is not None:
            self.bar.update(n)

    def chunk_done(self, steps_not_yet_counted: int = 0) -> None:
        self.done += 1
        if self.bar is not None:
            if steps_not_yet_counted:
                self.bar.update(steps_not_yet_counted)
            self._postfix()

    def close(self):
        if self.bar is not None:
            self.bar.close()


@dataclass
class SweepSummary:
    """What one session of a sweep did (printed at the end; appended to the store's log)."""

    runs: int
    chunks: int
    computed: int
    skipped: int
    corrupt: int
    steps: int
    seconds: float          # the whole session
    setup_seconds: float    # of which starting or reaching the executor and checking the store
    executor: str
    workers: int
    chunk_runs: int
    started: str = ""

    @property
    def steps_per_second(self) -> float:
        """Throughput of the computing part of the session."""
        busy = self.seconds - self.setup_seconds
        return self.steps / busy if busy > 0 else math.nan

    def line(self) -> str:
        corrupt = f", {self.corrupt} damaged and recomputed" if self.corrupt else ""
        return (f"sweep: {self.runs} runs in {self.chunks} chunks of {self.chunk_runs}: {self.computed} computed, "
                f"{self.skipped} already done{corrupt}; {self.steps:.3g} RK4 steps in {self.seconds:.1f} s "
                f"({self.setup_seconds:.1f} s of it setting up), {self.steps_per_second:.3g} steps/s, "
                f"on {self.executor}")


# --- executors ---------------------------------------------------------------------------


class EmbeddedExecutor:
    """Chunks in this process, one after the other, each on all cores (numba threads)."""

    def __init__(self):
        import numba

        self.threads = numba.get_num_threads()
        self.workers = 1
        self.name = f"embedded ({self.threads} threads)"

    def map(self, tasks, done, progress: Progress) -> None:
        for t in tasks:
            done(run_chunk(t, parallel=True, progress=progress))
            progress.chunk_done()

    def close(self):
        pass


class DaskExecutor:
    """Chunk tasks on a Dask cluster: an existing one (``scheduler``) or a LocalCluster."""

    def __init__(self, scheduler=None, workers: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ParameterError("scheduler and workers need dask.distributed: "
                                 "pip install 'wallchaos[dask]'") from None
        self._cluster = None
        self._own_client = True
        if workers is not None:
            # Loopback only, on free ports; the scheduler's HTTP endpoints (health, metrics)
            # too, and no dashboard.
            self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                         host="127.0.0.1", scheduler_port=0, dashboard_address=None,
                                         scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
            self.client = Client(self._cluster)
            where = "a local Dask cluster"
        elif isinstance(scheduler, Client):
            self.client = scheduler
            self._own_client = False
            where = f"Dask at {scheduler.scheduler.address}"
        else:
            try:
                self.client = Client(scheduler, timeout="30s")
            except (OSError, TimeoutError) as exc:
                raise ParameterError(f"scheduler {scheduler!r}: cannot connect: {exc}") from None
            where = f"Dask at {scheduler}"
        threads = self.client.nthreads()
        self.workers = max(1, len(threads))
        self.threads = 1
        self.name = f"{where} ({len(threads)} workers, {sum(threads.values())} threads at the start)"

    def map(self, tasks, done, progress: Progress) -> None:
        from distributed import as_completed

        futures = {}
        # A key of its own for each session: a task of an earlier session (failed, or
        # writing to another store) is never taken for this one's.
        session = uuid.uuid4().hex[:8]
        for t in tasks:
            key = f"wallchaos-chunk-{t.spec_hash[:16]}-{t.chunk.name}-{session}"
            futures[self.client.submit(run_chunk, t, key=key, retries=2, pure=False)] = t
        try:
            for fut in as_completed(list(futures)):
                t = futures.pop(fut)
                res = fut.result()
                fut.release()
                done(res)
                progress.chunk_done(t.n_steps)
        finally:
            if futures:
                self.client.cancel(list(futures))

    def close(self):
        if self._own_client:
            with contextlib.suppress(Exception):
                self.client.close(timeout=20)
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close(timeout=20)


def _check_executor(scheduler, workers) -> None:
    if scheduler is not None and workers is not None:
        raise ParameterError("give either scheduler (an existing Dask cluster) or workers (a local one), not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise ParameterError(f"workers must be a positive integer, got {workers!r}")


def _executor(scheduler, workers):
    _check_executor(scheduler, workers)
    if workers is not None:
        return DaskExecutor(workers=int(workers))
    if scheduler is not None:
        return DaskExecutor(scheduler=scheduler)
    return EmbeddedExecutor()


# --- the sweep ---------------------------------------------------------------------------


def execute(spec: SweepSpec, *, store=None, scheduler=None, workers=None, progress: bool = False,
            summary: bool | None = None) -> xr.Dataset:
    """Run a validated spec's chunks (skipping those already in ``store``) and return the grid.

    See :func:`run_sweep`. ``summary`` (default: as ``progress``) prints the session's
    summary to stderr (it is also appended to the store's ``log.jsonl``).
    """
    plan = make_plan(spec)
    _check_executor(scheduler, workers)
    summary = progress if summary is None else summary
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    t0 = time.perf_counter()
    st = None
    executor = None
    try:
        # Every refusal (a store of another spec, a folder that is not a store ...) comes
        # before any cluster starts; a new store is created once the chunk size is known,
        # and no cluster starts at all for a store that is already complete.
        cls = None if store is None else store_class(store)
        if store is not None:
            st = cls.existing(store, spec, chunk_runs=spec.chunk_runs)
        if st is not None:
            chunk_runs = st.chunk_runs
        elif spec.chunk_runs is not None:
            chunk_runs = spec.chunk_runs
        elif store is None and scheduler is None and workers is None:
            chunk_runs = plan.n_runs  # in memory, embedded: the whole grid in one kernel call
        else:
            # Counted from the workers connected now: an adaptive cluster that has none yet
            # should be given chunk_runs.
            executor = _executor(scheduler, workers)
            chunk_runs = auto_chunk_runs(plan, executor.workers, executor.threads)
        if store is not None and st is None:
            st = cls.create(store, spec, plan, chunk_runs=chunk_runs, layout=_layout(plan) if cls.needs_layout else None)
        chunks = plan.chunks(chunk_runs) if st is None else st.chunks(plan)
        corrupt = []
        done_names = set()
        if st is not None:
            st.remove_partials()
            done_names, corrupt = st.scan(chunks)
        todo = [c for c in chunks if c.name not in done_names]
        if todo and executor is None:
            executor = _executor(scheduler, workers)
        outputs = [[] for _ in plan.walls]

        def done(res: ChunkResult):
            if res.out is not None:
                outputs[res.chunk.wall].append((res.chunk.start, res.out))

        steps_todo = sum(plan.chunk_steps(c) for c in todo)
        ready = time.perf_counter() - t0
        bar = Progress(progress, steps_todo, len(chunks), len(chunks) - len(todo),
                       desc=f"sweep {'+'.join(plan.spec.labels)}")
        try:
            if todo:
                executor.map((_task(plan, c, None if st is None else st.writer()) for c in todo), done, bar)
        finally:
            bar.close()
        if st is not None:
            written = st.written(todo)
            lost = [c.name for c in todo if c.name not in written]
            if lost:
                raise ParameterError(
                    f"{len(lost)} chunks the workers reported written are not in {st.location!r} as this process "
                    f"sees it (e.g. {lost[0]}): with Dask, the store must be a location the workers share (a "
                    "shared file system, or object storage)")
        report = SweepSummary(runs=plan.total_runs, chunks=len(chunks), computed=len(todo),
                              skipped=len(chunks) - len(todo), corrupt=len(corrupt), steps=steps_todo,
                              seconds=time.perf_counter() - t0, setup_seconds=ready,
                              executor=executor.name if executor else "nothing left to compute",
                              workers=executor.workers if executor else 0, chunk_runs=chunk_runs, started=started)
    finally:
        if executor is not None:
            executor.close()
    if st is not None:
        st.remove_partials()  # those of workers killed during this session
        st.log(asdict(report))
    if summary:
        print(report.line(), file=sys.stderr)
    if st is not None:
        return open_store(st.location)
    return assemble(plan, outputs)


def _layout(plan: Plan) -> dict:
    """The record variables of one run (the first): names, extra dimensions, shapes and
    dtypes, which a Zarr store's arrays need before any chunk is computed."""
    return run_chunk(_task(plan, Chunk(0, 0, 0, 1), None)).out


def run_sweep(spec, store=None, *, scheduler=None, workers: int | None = None, chunk_runs: int | None = None,
              progress: bool = True, summary: bool | None = None) -> xr.Dataset:
    """Run a sweep described by a TOML file (or a dict, or a :class:`SweepSpec`).

    Parameters
    ----------
    spec : str, Path, dict or SweepSpec
        The sweep (docs/sweeps.md); validated whole before anything starts.
    store : str or Path, optional
        The resumable chunked store: a ``.zarr`` path or an fsspec URL (``s3://...``) for a
        Zarr store, any other path for a folder of netCDF chunk files (docs/sweeps.md). Run
        again with the same spec, it computes only the chunks not yet there. Default:
        results in memory only.
    scheduler : str or distributed.Client, optional
        An existing Dask cluster to run the chunks on.
    workers : int, optional
        Start a local Dask cluster of this many worker processes for this sweep.
    chunk_runs : int, optional
        Runs per chunk, overriding the spec's (default: the automatic rule, or the store's).
    progress : bool, default True
        Progress bar on stderr.
    summary : bool, optional
        Print the summary line at the end (default: as ``progress``).

    Returns
    -------
    xarray.Dataset
        The grid, laid out as :func:`run_grid`'s result (``wall`` first with several walls);
        from a Zarr store, lazy (see :func:`~wallchaos.sweep.open_store`).
    """
    spec = load_spec(spec, chunk_runs=chunk_runs)
    return execute(spec, store=store, scheduler=scheduler, workers=workers, progress=progress, summary=summary)
