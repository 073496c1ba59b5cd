"""The sweep store: one compressed netCDF file per chunk, and a manifest.

Layout of a store folder::

    STORE/
      manifest.json        the spec (canonical form), its SHA-256, the chunk layout
      log.jsonl            one line per session: chunks computed, skipped, time, rate
      chunks/
        w000-c000000.nc    wall 0, runs [0, chunk_runs) in C order over the axes
        w000-c000001.nc    ...

Each chunk file is an ordinary netCDF-4 file (readable with ``xarray.open_dataset``):
every record variable on a ``run`` dimension (the flat run index, a coordinate) plus the
record's own dimensions, zlib-compressed with HDF5's Fletcher-32 checksums, and in its
attributes the spec hash, its place in the grid and the SHA-256 of its data.

Safety: a chunk file is written to a temporary file beside it, flushed to disk (fsync)
and renamed onto its name, so it exists whole or not at all, whatever kills the writer.
A chunk is done exactly when its file exists and passes :func:`read_chunk`'s checks
(attributes match this spec and place, data digest matches); on resuming, a file that
fails them is moved aside to ``*.corrupt`` and its chunk computed again, and leftover
temporary files are removed. The manifest is written once, when the store is created,
and a store whose spec hash differs from the one being run is refused: results of two
different sweeps are never mixed.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import xarray as xr

from .. import __version__, config
from ..io import atomic_path
from ..params import ParameterError
from .plan import assemble, canonical_array, make_plan
from .spec import SweepSpec, first_difference

__all__ = ["Store", "open_store", "write_chunk", "read_chunk", "CorruptChunk", "data_digest", "STORE_FORMAT"]

STORE_FORMAT = "wallchaos-store/1"
MANIFEST = "manifest.json"
CHUNKS = "chunks"
LOG = "log.jsonl"


# mkstemp makes files private (0600); a store is shared like any other results folder.
_UMASK = os.umask(0)
os.umask(_UMASK)
_FILE_MODE = 0o666 & ~_UMASK


class CorruptChunk(Exception):
    """A chunk file that is unreadable, partial, or not the chunk it should be."""


def data_digest(out: dict) -> str:
    """SHA-256 of a chunk's variables (names, dims, dtypes, shapes and bytes)."""
    h = hashlib.sha256()
    for name in sorted(out):
        extra, arr = out[name]
        arr = canonical_array(arr)
        h.update(json.dumps([name, list(extra), arr.dtype.str, list(arr.shape)]).encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def _fsync_dir(path: Path) -> None:
    # The rename itself must reach the disk, not only the file's data.
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _encoding(arr: np.ndarray) -> dict:
    if arr.dtype.kind in "fiub" and arr.size:
        return {"zlib": True, "complevel": config.STORE_COMPLEVEL, "shuffle": True, "fletcher32": True,
                "_FillValue": None}
    return {"_FillValue": None} if arr.dtype.kind in "fiu" else {}


def write_chunk(store, chunk, out: dict, *, spec_hash: str, label: str) -> str:
    """Write one chunk's record outputs atomically; returns their digest.

    ``chunk`` is a :class:`~wallchaos.sweep.plan.Chunk`; ``out`` maps variable names to
    ``(extra_dims, array of shape (runs, ...))``. Safe to call from a Dask worker (the
    store folder must then be on a file system the worker shares).
    """
    folder = Path(store) / CHUNKS
    digest = data_digest(out)
    data = {name: (("run",) + tuple(extra), arr) for name, (extra, arr) in out.items()}
    ds = xr.Dataset(data, coords={"run": np.arange(chunk.start, chunk.stop, dtype=np.int64)})
    ds.attrs.update(format=STORE_FORMAT, spec_hash=spec_hash, wall_index=chunk.wall, wall_label=label,
                    chunk_index=chunk.index, run_start=chunk.start, run_stop=chunk.stop, data_sha256=digest)
    encoding = {name: _encoding(np.asarray(arr)) for name, (_e, arr) in out.items()}
    with atomic_path(folder / f"{chunk.name}.nc") as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
        os.chmod(tmp, _FILE_MODE)
    _fsync_dir(folder)
    return digest


def read_chunk(path, chunk, spec_hash: str) -> dict:
    """A chunk file's outputs ``{name: (extra_dims, array)}``, checked; else :class:`CorruptChunk`."""
    try:
        with xr.open_dataset(path, engine="h5netcdf", mask_and_scale=False, decode_times=False,
                             decode_timedelta=False, cache=False) as ds:
            ds.load()
    except Exception as exc:  # h5py raises OSError, KeyError, ValueError ... for damaged files
        raise CorruptChunk(f"unreadable ({type(exc).__name__}: {exc})") from None
    a = ds.attrs
    want = dict(format=STORE_FORMAT, spec_hash=spec_hash, wall_index=chunk.wall, chunk_index=chunk.index,
                run_start=chunk.start, run_stop=chunk.stop)
    for key, value in want.items():
        got = a.get(key)
        got = got.item() if hasattr(got, "item") else got
        if got != value:
            raise CorruptChunk(f"attribute {key} is {got!r}, expected {value!r}")
    run = ds["run"].values if "run" in ds.coords else None
    if run is None or not np.array_equal(run, np.arange(chunk.start, chunk.stop)):
        raise CorruptChunk("its run coordinate is not the chunk's runs")
    out = {}
    for name, var in ds.data_vars.items():
        if not var.dims or var.dims[0] != "run":
            raise CorruptChunk(f"variable {name!r} is not on the run dimension")
        out[name] = (tuple(var.dims[1:]), canonical_array(var.values))
    if data_digest(out) != a.get("data_sha256"):
        raise CorruptChunk("its data do not match the digest written with them")
    return out


class Store:
    """An open store folder (see the module docstring); made by :meth:`prepare` or :meth:`open`."""

    def __init__(self, path: Path, manifest: dict):
        self.path = Path(path)
        self.manifest = manifest

    @property
    def chunk_runs(self) -> int:
        return int(self.manifest["chunk_runs"])

    @property
    def spec_hash(self) -> str:
        return self.manifest["spec_hash"]

    def chunk_path(self, chunk) -> Path:
        return self.path / CHUNKS / f"{chunk.name}.nc"

    @classmethod
    def open(cls, path) -> "Store":
        """An existing store (refused, with the reason, when it is not one)."""
        p = Path(path)
        man = p / MANIFEST
        if not man.is_file():
            raise ParameterError(f"{str(p)!r} is not a sweep store (it has no {MANIFEST})")
        try:
            manifest = json.loads(man.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ParameterError(f"store {str(p)!r}: {MANIFEST} cannot be read: {exc}") from None
        if not isinstance(manifest, dict) or manifest.get("format") != STORE_FORMAT:
            raise ParameterError(f"store {str(p)!r}: {MANIFEST} is not a {STORE_FORMAT} manifest")
        return cls(p, manifest)

    @classmethod
    def prepare(cls, path, spec: SweepSpec, plan, *, chunk_runs: int | None, default_chunk_runs) -> "Store":
        """Open the store for ``spec``, or create it; a store of another spec is refused.

        ``chunk_runs`` is the chunk size asked for (``None``: the store's own, or
        ``default_chunk_runs()`` for a new store). A different explicit size for an
        existing store is refused, since its finished chunks could not be reused.
        """
        p = Path(path)
        if p.exists() and not p.is_dir():
            raise ParameterError(f"store {str(p)!r} is a file, not a folder")
        if (p / MANIFEST).exists():
            store = cls.open(p)
            if store.spec_hash != spec.hash:
                where = first_difference(store.manifest.get("spec", {}), spec.canonical()) or "its spec"
                raise ParameterError(
                    f"store {str(p)!r} holds a different sweep (they differ in {where}; spec hash "
                    f"{store.spec_hash[:12]} there, {spec.hash[:12]} here): refusing to mix their results. "
                    "Use another --out folder, or delete the store to start over")
            if chunk_runs is not None and chunk_runs != store.chunk_runs:
                raise ParameterError(
                    f"store {str(p)!r} is cut into chunks of {store.chunk_runs} runs, so chunk_runs = "
                    f"{chunk_runs} cannot resume it: omit chunk_runs or give {store.chunk_runs}")
            (p / CHUNKS).mkdir(exist_ok=True)
            return store
        if p.exists() and any(p.iterdir()):
            raise ParameterError(f"{str(p)!r} is a folder that is not empty and not a sweep store "
                                 f"(no {MANIFEST}): choose a new or empty folder")
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise ParameterError(f"store folder's parent {str(parent)!r} does not exist")
        size = int(chunk_runs if chunk_runs is not None else default_chunk_runs())
        manifest = {
            "format": STORE_FORMAT,
            "spec_hash": spec.hash,
            "spec": spec.canonical(),
            "description": spec.description,
            "imports": list(spec.imports),
            "chunk_runs": size,
            "walls": list(spec.labels),
            "dims": list(plan.dims),
            "shape": [len(plan.coords[d]) for d in plan.dims],
            "runs_per_wall": plan.n_runs,
            "chunks": len(plan.chunks(size)),
            "wallchaos_version": __version__,
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        }
        p.mkdir(exist_ok=True)
        # The manifest first: a store killed right after has it and no chunks, and resumes.
        with atomic_path(p / MANIFEST) as tmp:
            tmp.write_text(json.dumps(manifest, indent=1))
            os.chmod(tmp, _FILE_MODE)
        _fsync_dir(p)
        (p / CHUNKS).mkdir(exist_ok=True)
        _fsync_dir(p)
        return cls(p, manifest)

    def remove_partials(self) -> int:
        """Delete temporary files left by writers that were killed; returns how many."""
        n = 0
        for f in (self.path / CHUNKS).glob(".*.part"):
            with contextlib.suppress(FileNotFoundError):
                f.unlink()
                n += 1
        return n

    def scan(self, chunks) -> tuple[set, list]:
        """Which chunks are done; damaged files are moved aside to ``*.corrupt``.

        Returns ``(done, corrupt)``: the names of the chunks whose files pass
        :func:`read_chunk`, and ``(name, reason)`` for each file that did not.
        """
        done, corrupt = set(), []
        present = {f.name for f in (self.path / CHUNKS).glob("w*-c*.nc")}
        for c in chunks:
            if f"{c.name}.nc" not in present:
                continue
            path = self.chunk_path(c)
            try:
                read_chunk(path, c, self.spec_hash)
            except CorruptChunk as exc:
                corrupt.append((c.name, str(exc)))
                os.replace(path, path.with_suffix(".nc.corrupt"))
                continue
            done.add(c.name)
        return done, corrupt

    def log(self, entry: dict) -> None:
        """Append one session's summary to ``log.jsonl`` (informative, not part of the results)."""
        with open(self.path / LOG, "a") as fh:
            fh.write(json.dumps(entry) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def sessions(self) -> list[dict]:
        """The summaries of every session that finished, oldest first."""
        f = self.path / LOG
        if not f.exists():
            return []
        return [json.loads(line) for line in f.read_text().splitlines() if line.strip()]


def open_store(path) -> xr.Dataset:
    """The results in a finished store, as one Dataset laid out like :func:`run_grid`'s.

    Every chunk is read and checked; an incomplete store, or one with a damaged chunk, is
    refused with a message that says how to finish or repair it (run the same sweep
    command again).
    """
    store = Store.open(path)
    m = store.manifest
    try:
        spec = SweepSpec.from_canonical(m["spec"], chunk_runs=m["chunk_runs"], description=m.get("description", ""),
                                        imports=m.get("imports", ()))
    except (KeyError, TypeError, ValueError) as exc:
        raise ParameterError(f"store {str(path)!r}: its manifest's spec cannot be read: {exc}") from None
    plan = make_plan(spec)
    outputs = [[] for _ in plan.walls]
    missing, bad = [], []
    for c in plan.chunks(store.chunk_runs):
        p = store.chunk_path(c)
        if not p.exists():
            missing.append(c.name)
            continue
        try:
            outputs[c.wall].append((c.start, read_chunk(p, c, store.spec_hash)))
        except CorruptChunk as exc:
            bad.append(f"{c.name} ({exc})")
    total = len(plan.chunks(store.chunk_runs))
    if bad:
        raise ParameterError(f"store {str(path)!r}: {len(bad)} damaged chunk file(s), e.g. {bad[0]}; "
                             "run the sweep again to recompute them")
    if missing:
        raise ParameterError(f"store {str(path)!r} is incomplete: {len(missing)} of {total} chunks are missing "
                             f"(e.g. {missing[0]}); run the same sweep command again to finish it")
    return assemble(plan, outputs)
