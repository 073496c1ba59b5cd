"""The netCDF-chunk sweep store: one compressed netCDF file per chunk, and a manifest.

(The Zarr store is :mod:`wallchaos.sweep.zarr_store`; :mod:`wallchaos.sweep.location`
picks one by the location.)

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos._version import __version__
from wallchaos import config
from wallchaos.io import atomic_path
from wallchaos.model.params import ParameterError
from wallchaos.sweep.plan import assemble, canonical_array, make_plan
from wallchaos.sweep.spec import SweepSpec, first_difference

__all__ = ["Store", "ManifestStore", "open_netcdf_store", "write_chunk", "check_same_sweep", "new_manifest", "spec_of", "read_chunk", "CorruptChunk", "data_digest", "STORE_FORMAT"]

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


def _plain(value):
    return value.item() if hasattr(value, "item") else value


def write_chunk(store, chunk, out: dict, *, spec_hash: str, label: str) -> str:
    """Write one chunk's record outputs atomically; returns their digest.

    ``chunk`` is a :class:`~wallchaos.sweep.plan.Chunk`; ``out`` maps variable names to
    ``(extra_dims, array of shape (runs, ...))``. Safe to call from a Dask worker (the
    store folder must then be on a file system the worker shares).

    The file is netCDF-4 (HDF5 with dimension scales, as h5netcdf writes it), written
    with h5py directly: through xarray, creating and attaching a dozen variables cost
    about 100 ms a chunk, h5py does it in about 10.
    """
    import h5py

    folder = Path(store) / CHUNKS
    out = {name: (tuple(extra), canonical_array(arr)) for name, (extra, arr) in out.items()}
    clash = [d for _n, (extra, _a) in out.items() for d in extra if d in out or d == "run"]
    if clash or "run" in out:
        raise ParameterError(f"a record's dimension or variable is named {(clash or ['run'])[0]!r}, like another "
                             "variable or dimension of the chunk: rename it")
    digest = data_digest(out)
    with atomic_path(folder / f"{chunk.name}.nc") as tmp:
        with h5py.File(tmp, "w") as f:
            run = f.create_dataset("run", data=np.arange(chunk.start, chunk.stop, dtype=np.int64))
            run.make_scale("run")
            sizes = {"run": chunk.stop - chunk.start}
            for name, (extra, arr) in out.items():
                dims = ("run",) + extra
                if arr.ndim != len(dims):
                    raise ParameterError(f"record variable {name!r} has {arr.ndim} dimensions, not {len(dims)}")
                for d, size in zip(dims, arr.shape):
                    if d not in sizes:
                        # A dimension without a coordinate, the way netCDF-4 marks one.
                        scale = f.create_dataset(d, data=np.zeros(size, np.float32))
                        scale.make_scale(f"This is a netCDF dimension but not a netCDF variable. {size:10d}")
                        sizes[d] = size
                    elif sizes[d] != size:
                        raise ParameterError(f"dimension {d!r} has length {sizes[d]} and {size} in one chunk")
                if arr.dtype.kind == "U":
                    v = f.create_dataset(name, data=arr.astype(object), dtype=h5py.string_dtype())
                elif arr.dtype.kind == "b":
                    v = f.create_dataset(name, data=arr.astype(np.int8), **_compression(arr))
                    v.attrs["dtype"] = "bool"   # xarray's own convention: it reads this back as bool
                else:
                    v = f.create_dataset(name, data=arr, **_compression(arr))
                for k, d in enumerate(dims):
                    v.dims[k].attach_scale(f[d])
            f.attrs.update(format=STORE_FORMAT, spec_hash=spec_hash, wall_index=chunk.wall, wall_label=label,
                           chunk_index=chunk.index, run_start=chunk.start, run_stop=chunk.stop, data_sha256=digest,
                           variables=json.dumps([[name, list(extra)] for name, (extra, _a) in out.items()]))
        os.chmod(tmp, _FILE_MODE)
    _fsync_dir(folder)
    return digest


def _compression(arr: np.ndarray) -> dict:
    if not arr.size:
        return {}
    return {"compression": "gzip", "compression_opts": config.STORE_COMPLEVEL, "shuffle": True, "fletcher32": True}


def read_chunk(path, chunk, spec_hash: str) -> dict:
    """A chunk file's outputs ``{name: (extra_dims, array)}``, checked; else :class:`CorruptChunk`."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            a = {k: _plain(v) for k, v in f.attrs.items()}
            want = dict(format=STORE_FORMAT, spec_hash=spec_hash, wall_index=chunk.wall, chunk_index=chunk.index,
                        run_start=chunk.start, run_stop=chunk.stop)
            for key, value in want.items():
                if a.get(key) != value:
                    raise CorruptChunk(f"attribute {key} is {a.get(key)!r}, expected {value!r}")
            if not np.array_equal(f["run"][()], np.arange(chunk.start, chunk.stop)):
                raise CorruptChunk("its run coordinate is not the chunk's runs")
            out = {}
            for name, extra in json.loads(a["variables"]):
                v = f[name]
                if h5py.check_string_dtype(v.dtype) is not None:
                    arr = np.array(v.asstr()[()].tolist(), dtype=str).reshape(v.shape)
                else:
                    arr = v[()]
                    if v.attrs.get("dtype") == "bool":
                        arr = arr.astype(bool)
                if arr.shape[:1] != (chunk.stop - chunk.start,) or arr.ndim != 1 + len(extra):
                    raise CorruptChunk(f"variable {name!r} has shape {arr.shape}")
                out[name] = (tuple(extra), canonical_array(arr))
    except CorruptChunk:
        raise
    except Exception as exc:  # h5py raises OSError, KeyError, ValueError ... for damaged files
        raise CorruptChunk(f"unreadable ({type(exc).__name__}: {exc})") from None
    if data_digest(out) != a.get("data_sha256"):
        raise CorruptChunk("its data do not match the digest written with them")
    return out


def check_same_sweep(where: str, manifest: dict, spec: SweepSpec, chunk_runs: int | None) -> None:
    """Refuse to resume the store at ``where`` (whose manifest is ``manifest``) with ``spec``
    when it holds another sweep (naming the first key where the specs differ) or when an
    explicit ``chunk_runs`` is not the store's (its finished chunks could not be reused)."""
    if manifest["spec_hash"] != spec.hash:
        key = first_difference(manifest.get("spec", {}), spec.canonical()) or "its spec"
        raise ParameterError(
            f"store {where!r} holds a different sweep (they differ in {key}; spec hash "
            f"{manifest['spec_hash'][:12]} there, {spec.hash[:12]} here): refusing to mix their results. "
            "Use another --out folder, or delete the store to start over")
    if chunk_runs is not None and chunk_runs != int(manifest["chunk_runs"]):
        raise ParameterError(
            f"store {where!r} is cut into chunks of {manifest['chunk_runs']} runs, so chunk_runs = "
            f"{chunk_runs} cannot resume it: omit chunk_runs or give {manifest['chunk_runs']}")


def new_manifest(fmt: str, spec: SweepSpec, plan, chunk_runs: int, chunks: int) -> dict:
    """What a new store records about its sweep: the spec, its hash, the chunk layout."""
    return {
        "format": fmt,
        "spec_hash": spec.hash,
        "spec": spec.canonical(),
        "description": spec.description,
        "imports": list(spec.imports),
        "chunk_runs": int(chunk_runs),
        "walls": list(spec.labels),
        "dims": list(plan.dims),
        "shape": [len(plan.coords[d]) for d in plan.dims],
        "runs_per_wall": plan.n_runs,
        "chunks": int(chunks),
        "wallchaos_version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def spec_of(where: str, manifest: dict) -> SweepSpec:
    """The spec a store's manifest holds (refused, saying so, when it cannot be read)."""
    try:
        return SweepSpec.from_canonical(manifest["spec"], chunk_runs=manifest["chunk_runs"],
                                        description=manifest.get("description", ""),
                                        imports=manifest.get("imports", ()))
    except (KeyError, TypeError, ValueError) as exc:
        raise ParameterError(f"store {where!r}: its manifest's spec cannot be read: {exc}") from None


@dataclass(frozen=True)
class NetcdfWriter:
    """What a chunk task needs to write its chunk into a netCDF-chunk store (picklable)."""

    path: str

    def write(self, chunk, out: dict, *, spec_hash: str, label: str) -> str:
        return write_chunk(self.path, chunk, out, spec_hash=spec_hash, label=label)


class ManifestStore:
    """What every store's manifest tells: its chunk size and its spec's hash."""

    manifest: dict

    @property
    def chunk_runs(self) -> int:
        return int(self.manifest["chunk_runs"])

    @property
    def spec_hash(self) -> str:
        return self.manifest["spec_hash"]


class Store(ManifestStore):
    """An open store folder (see the module docstring): :meth:`existing`, :meth:`create`, :meth:`open`."""

    needs_layout = False   # each chunk file describes its own variables

    def __init__(self, path: Path, manifest: dict):
        # Absolute: Dask workers write chunks here from their own working folders.
        self.path = Path(path).absolute()
        self.manifest = manifest

    @property
    def location(self) -> str:
        return str(self.path)

    def chunks(self, plan) -> list:
        """The plan's chunks as this store cuts them: flat slices of ``chunk_runs`` runs."""
        return plan.chunks(self.chunk_runs)

    def writer(self) -> NetcdfWriter:
        return NetcdfWriter(str(self.path))

    def written(self, chunks) -> set:
        """Names of those chunks whose file exists (as this process sees the folder)."""
        return {c.name for c in chunks if self.chunk_path(c).exists()}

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
    def existing(cls, path, spec: SweepSpec, *, chunk_runs: int | None) -> "Store | None":
        """The store at ``path`` if it holds ``spec``'s sweep; ``None`` if there is none yet.

        Refuses, before any work, a path that is a file, a folder that is neither empty nor
        a store, a store of another spec (naming the first key where the specs differ),
        and an explicit ``chunk_runs`` other than the store's (its finished chunks could
        not be reused).
        """
        p = Path(path)
        if p.exists() and not p.is_dir():
            raise ParameterError(f"store {str(p)!r} is a file, not a folder")
        if (p / MANIFEST).exists():
            store = cls.open(p)
            check_same_sweep(str(p), store.manifest, spec, chunk_runs)
            (p / CHUNKS).mkdir(exist_ok=True)
            return store
        if p.exists() and any(p.iterdir()):
            raise ParameterError(f"{str(p)!r} is a folder that is not empty and not a sweep store "
                                 f"(no {MANIFEST}): choose a new or empty folder")
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise ParameterError(f"store folder's parent {str(parent)!r} does not exist")
        if not os.access(parent, os.W_OK):
            raise ParameterError(f"store folder's parent {str(parent)!r} is not writable")
        return None

    @classmethod
    def create(cls, path, spec: SweepSpec, plan, *, chunk_runs: int, layout=None) -> "Store":
        """A new store for ``spec`` cut into chunks of ``chunk_runs`` runs (after :meth:`existing`).

        ``layout`` (the record variables, which a Zarr store needs beforehand) is not used:
        each chunk file describes its own variables."""
        p = Path(path)
        manifest = new_manifest(STORE_FORMAT, spec, plan, chunk_runs, len(plan.chunks(int(chunk_runs))))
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


def open_netcdf_store(path) -> xr.Dataset:
    """The results in a finished netCDF-chunk store, read into memory, laid out like
    :func:`run_grid`'s (see :func:`wallchaos.sweep.open_store`).

    Every chunk is read and checked; an incomplete store, or one with a damaged chunk, is
    refused with a message that says how to finish or repair it (run the same sweep
    command again).
    """
    store = Store.open(path)
    plan = make_plan(spec_of(str(path), store.manifest))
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
    refuse_incomplete(str(path), missing, total)
    return assemble(plan, outputs)


def refuse_incomplete(where: str, missing: list, total: int) -> None:
    if missing:
        raise ParameterError(f"store {where!r} is incomplete: {len(missing)} of {total} chunks are missing "
                             f"(e.g. {missing[0]}); run the same sweep command again to finish it")
