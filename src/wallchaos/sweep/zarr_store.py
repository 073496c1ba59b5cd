"""The Zarr (v3) sweep store: one labelled array per record variable, at any fsspec location.

A store is an ordinary Zarr v3 group that ``xarray.open_zarr(location)`` opens by itself,
lazily: every record variable is an array on the grid's dimensions (``wall`` first with
several walls, then the axes, then the record's own such as ``point``), the axes are
coordinate arrays, and every variable has ``units`` and ``long_name``. The group's
attributes are those of :func:`~wallchaos.sweep.run_grid`'s Dataset plus the store's own,
all named ``sweep_*``: the manifest (the spec in canonical form, its SHA-256, the chunk
layout) as JSON, the spec hash, and the chunk shape. Metadata are consolidated once, when
the store is created, and never change afterwards.

Chunks: a sweep chunk is a rectangular block of the grid
(:func:`~wallchaos.sweep.plan.block_shape`), and exactly one chunk of every Zarr array,
so that each task writes whole objects and no two tasks write the same one. The location
is a local path (``results.zarr``) or any fsspec URL (``s3://bucket/sweep.zarr``,
``gs://...``, ``memory://...``): a Dask worker writes its chunk straight there, with no
file system shared with the client. Credentials and endpoints come from the usual places
of the file system's client library (for S3: ``AWS_*`` environment variables or
``~/.aws``), on every worker.

Safety: a Zarr chunk object is written whole or not at all (an atomic rename on a local
disk, a single PUT on object storage). A sweep chunk is done exactly when its *completion
marker* ``sweep_done/<chunk>.json`` exists (written after all the chunk's arrays, holding
the spec hash, the chunk's place and the SHA-256 of its data) and the data read back match
that digest. On resuming, every marked chunk is verified; a chunk whose data or marker are
damaged loses its marker and is computed again (its objects are overwritten). Other keys
of the store (``sweep_log/``: one JSON object per session) are outside the Zarr hierarchy.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
import uuid
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos.labels import SECTION_RECORD, VARIABLES
from wallchaos.model.params import ParameterError
from wallchaos.sweep.plan import block_shape, canonical_array, grid_frame, make_plan
from wallchaos.sweep.spec import SweepSpec
from wallchaos.sweep.store import (CorruptChunk, ManifestStore, check_same_sweep, data_digest, new_manifest, refuse_incomplete,
                                   spec_of)

__all__ = ["ZarrStore", "ZarrWriter", "open_zarr_store", "is_zarr_location", "ZARR_FORMAT", "VARIABLE_ATTRS"]

ZARR_FORMAT = "wallchaos-zarr/1"
DONE = "sweep_done"
LOGS = "sweep_log"
#: The group attributes that describe the store rather than the results.
STORE_ATTRS = ("sweep_format", "sweep_manifest", "sweep_spec_hash", "sweep_chunk_shape")

#: ``(units, long_name)`` of the variables the package's records and grids write (the
#: package's one table, :data:`wallchaos.labels.VARIABLES`). A variable not listed (a
#: record of another module) gets ``units = "unknown"``.
VARIABLE_ATTRS = {**VARIABLES, **SECTION_RECORD}

_FILL = {"f": np.nan, "c": np.nan, "i": 0, "u": 0, "b": False, "U": ""}


def _attrs(name: str) -> dict:
    units, long_name = VARIABLE_ATTRS.get(name, ("unknown", name.replace("_", " ")))
    return {"units": units, "long_name": long_name}


def is_zarr_location(location) -> bool:
    """A Zarr store's location: any URL (``scheme://...``) or a path ending in ``.zarr``."""
    text = str(location)
    return "://" in text or text.rstrip("/").endswith(".zarr")


def _zarr():
    try:
        import zarr
    except ImportError:
        raise ParameterError("a .zarr or URL store needs zarr (and fsspec, s3fs for S3): "
                             "pip install 'wallchaos[zarr]'") from None
    return zarr


def _is_local(location: str) -> bool:
    return "://" not in location or location.startswith("file://")


def _absolute(location) -> str:
    # Local paths absolute: Dask workers write from their own working folders.
    text = str(location)
    if text.startswith("file://"):
        text = text[len("file://"):]
    return str(Path(text).absolute()) if _is_local(text) else text.rstrip("/")


def _zstore(location: str, storage_options=None, read_only: bool = False):
    """The zarr Store object for a location (LocalStore, or FsspecStore for a URL)."""
    zarr = _zarr()
    if _is_local(location):
        return zarr.storage.LocalStore(location, read_only=read_only)
    return zarr.storage.FsspecStore.from_url(location, storage_options=dict(storage_options or {}),
                                             read_only=read_only)


def _sync(coro):
    from zarr.core.sync import sync

    return sync(coro)


def _get(zs, key: str) -> bytes | None:
    from zarr.core.buffer import default_buffer_prototype

    buf = _sync(zs.get(key, prototype=default_buffer_prototype()))
    return None if buf is None else buf.to_bytes()


def _put(zs, key: str, data: bytes) -> None:
    from zarr.core.buffer import cpu

    _sync(zs.set(key, cpu.Buffer.from_bytes(data)))


def _list(zs, prefix: str) -> list[str]:
    async def gather():
        return [k async for k in zs.list_prefix(prefix)]

    return _sync(gather())


@contextlib.contextmanager
def _quiet():
    # zarr warns that consolidated metadata are not (yet) in the v3 spec, and about the
    # store's own keys outside the hierarchy: both are known and intended here.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
        warnings.filterwarnings("ignore", message=".*not recognized as a component of a Zarr hierarchy.*")
        yield


def _group(zs, mode: str):
    with _quiet():
        return _zarr().open_group(store=zs, mode=mode, zarr_format=3, use_consolidated=True)


def _region(shape: tuple, block: tuple, chunk, walls: bool) -> tuple:
    """The index of a block chunk's runs in the arrays (``wall`` first when ``walls``):
    single indices before the axis the block cuts, a range along it, whole axes after it
    (as :meth:`~wallchaos.sweep.plan.Plan.block_chunks` makes them)."""
    cut = max([j for j, (b, n) in enumerate(zip(block, shape)) if b < n], default=0)
    tail = math.prod(shape[cut + 1:])
    start = np.unravel_index(chunk.start, shape)
    region = [slice(int(i), int(i) + 1) for i in start[:cut]]
    region.append(slice(int(start[cut]), int(start[cut]) + (chunk.stop - chunk.start) // tail))
    region += [slice(0, n) for n in shape[cut + 1:]]
    return ((slice(chunk.wall, chunk.wall + 1),) if walls else ()) + tuple(region)


@dataclass(frozen=True)
class ZarrWriter:
    """What a chunk task needs to write its chunk into a Zarr store (picklable, small)."""

    location: str
    store_id: str          # changes when a store is made again at the same location
    shape: tuple           # the grid (one wall's)
    block: tuple
    walls: bool            # a leading wall dimension
    variables: tuple       # names the store has arrays for

    def write(self, chunk, out: dict, *, spec_hash: str, label: str) -> str:
        """Write one block chunk's variables, then its completion marker; returns the digest."""
        if set(out) != set(self.variables):
            raise ParameterError(f"chunk {chunk.name} has variables {sorted(out)}, but the store was made for "
                                 f"{sorted(self.variables)}: a record's variables must not depend on the chunk")
        zs, arrays = _writer_arrays(self)
        region = _region(self.shape, self.block, chunk, self.walls)
        lead = tuple(s.stop - s.start for s in region)
        digest = data_digest(out)
        for name, (extra, arr) in out.items():
            a = arrays[name]
            if arr.shape[1:] != a.shape[len(lead):]:
                raise ParameterError(f"record variable {name!r} has shape {arr.shape[1:]} per run in chunk "
                                     f"{chunk.name}, but {a.shape[len(lead):]} in the store: a record's extra "
                                     "dimensions must not depend on the chunk")
            a[region] = arr.reshape(lead + arr.shape[1:])
        marker = dict(format=ZARR_FORMAT, spec_hash=spec_hash, wall_index=chunk.wall, wall_label=label,
                      chunk_index=chunk.index, run_start=chunk.start, run_stop=chunk.stop, data_sha256=digest)
        _put(zs, f"{DONE}/{chunk.name}.json", json.dumps(marker).encode())
        return digest


# A worker writes many chunks of one store: its metadata are read once per process.
_OPEN: dict = {}


def _writer_arrays(w: ZarrWriter):
    key = (w.location, w.store_id)
    if key not in _OPEN:
        zs = _zstore(w.location)
        try:
            g = _group(zs, "r+")
        except Exception as exc:  # zarr's GroupNotFoundError, the client library's errors
            raise ParameterError(f"store {w.location!r} cannot be opened where this chunk runs ({type(exc).__name__}:"
                                 f" {exc}): with Dask, the store must be a location the workers share (a shared "
                                 "file system, or object storage)") from None
        _OPEN.clear()
        _OPEN[key] = zs, {name: g[name] for name in w.variables}
    return _OPEN[key]


def _write_skeleton(zarr, zs, layout: dict, frame, lead_shape, lead_chunk, lead_dims, attrs: dict) -> None:
    """A new store's metadata and coordinates; the manifest (in ``attrs``) last."""
    codecs = dict(compressors=zarr.codecs.ZstdCodec(level=1, checksum=True))
    # The format attribute first, the manifest last: a store killed in between has no
    # manifest and is made again (see ZarrStore.existing).
    g = zarr.open_group(store=zs, mode="w", zarr_format=3, attributes={"sweep_format": ZARR_FORMAT})
    for name, (extra, one) in layout.items():
        one = canonical_array(one)
        extra_shape = one.shape[1:]
        g.create_array(name, shape=lead_shape + extra_shape, dtype=str if one.dtype.kind == "U" else one.dtype,
                       chunks=lead_chunk + tuple(max(1, n) for n in extra_shape),
                       fill_value=_FILL.get(one.dtype.kind, 0), dimension_names=lead_dims + tuple(extra),
                       attributes=_attrs(name), **codecs)
    for name, coord in frame.coords.items():
        values = canonical_array(coord.values)
        a = g.create_array(name, shape=values.shape, dtype=str if values.dtype.kind == "U" else values.dtype,
                           chunks=values.shape, dimension_names=coord.dims, attributes=_attrs(name), **codecs)
        a[...] = values
    g.attrs.update(attrs)
    zarr.consolidate_metadata(zs)


class ZarrStore(ManifestStore):
    """An open Zarr sweep store (see the module docstring): :meth:`existing`, :meth:`create`, :meth:`open`."""

    needs_layout = True

    def __init__(self, location: str, manifest: dict, storage_options=None):
        self.location = location
        self.manifest = manifest
        self.storage_options = storage_options
        self._zs = _zstore(location, storage_options)

    path = property(lambda self: self.location)

    def chunks(self, plan) -> list:
        return plan.block_chunks(self.chunk_runs)

    def writer(self) -> ZarrWriter:
        m = self.manifest
        return ZarrWriter(self.location, m["store_id"], tuple(m["shape"]), tuple(m["chunk_shape"]),
                          len(m["walls"]) > 1, tuple(m["variables"]))

    @classmethod
    def open(cls, location, storage_options=None) -> "ZarrStore":
        """An existing store (refused, with the reason, when it is not one)."""
        loc = _absolute(location)
        zs = _zstore(loc, storage_options, read_only=True)
        try:
            meta = _get(zs, "zarr.json")
        except Exception as exc:  # the client library's own errors (no bucket, no access ...)
            raise ParameterError(f"store {loc!r} cannot be read: {type(exc).__name__}: {exc}") from None
        if meta is None:
            raise ParameterError(f"{loc!r} is not a sweep store (it has no zarr.json)")
        try:
            attrs = json.loads(meta).get("attributes", {})
            manifest = json.loads(attrs["sweep_manifest"]) if attrs.get("sweep_format") == ZARR_FORMAT else None
        except (ValueError, KeyError, TypeError, AttributeError):
            manifest = None
        if not isinstance(manifest, dict) or "spec_hash" not in manifest:
            raise ParameterError(f"store {loc!r} is a Zarr group but not a finished {ZARR_FORMAT} store")
        return cls(loc, manifest, storage_options)

    @classmethod
    def existing(cls, location, spec: SweepSpec, *, chunk_runs: int | None) -> "ZarrStore | None":
        """The store at ``location`` if it holds ``spec``'s sweep; ``None`` if there is none yet.

        Refuses, before any work, a location that holds something other than a store, a
        store of another spec (naming the first key where the specs differ) and an explicit
        ``chunk_runs`` other than the store's. A store whose creation was interrupted (its
        group exists, its manifest not yet) is made again.
        """
        loc = _absolute(location)
        if _is_local(loc):
            p = Path(loc)
            if p.exists() and not p.is_dir():
                raise ParameterError(f"store {loc!r} is a file, not a folder")
            if not p.parent.is_dir():
                raise ParameterError(f"store folder's parent {str(p.parent)!r} does not exist")
        zs = _zstore(loc)
        try:
            meta = _get(zs, "zarr.json")
            keys = [] if meta is not None else _list(zs, "")
        except Exception as exc:
            raise ParameterError(f"store {loc!r} cannot be reached: {type(exc).__name__}: {exc}") from None
        if meta is not None:
            attrs = json.loads(meta).get("attributes", {})
            if attrs.get("sweep_format") == ZARR_FORMAT and "sweep_manifest" not in attrs:
                return None   # killed while it was being created: nothing in it yet
            store = cls.open(loc)
            check_same_sweep(loc, store.manifest, spec, chunk_runs)
            return store
        if keys:
            raise ParameterError(f"{loc!r} is not empty and not a sweep store (no zarr.json): "
                                 "choose a new or empty location")
        return None

    @classmethod
    def create(cls, location, spec: SweepSpec, plan, *, chunk_runs: int, layout: dict) -> "ZarrStore":
        """A new store for ``spec`` (after :meth:`existing`); ``layout`` maps each record
        variable to ``(extra_dims, array of one run)``, which fixes its arrays' shape and dtype."""
        zarr = _zarr()
        loc = _absolute(location)
        walls = len(plan.walls) > 1
        block = block_shape(plan.shape, int(chunk_runs))
        manifest = new_manifest(ZARR_FORMAT, spec, plan, chunk_runs, len(plan.block_chunks(int(chunk_runs))))
        manifest.update(chunk_shape=list(block), store_id=uuid.uuid4().hex, variables=list(layout))
        frame = grid_frame(plan)
        lead_dims = (("wall",) if walls else ()) + tuple(plan.dims)
        lead_shape = ((len(plan.walls),) if walls else ()) + plan.shape
        lead_chunk = ((1,) if walls else ()) + block
        zs = _zstore(loc)
        try:
            with _quiet():
                _write_skeleton(zarr, zs, layout, frame, lead_shape, lead_chunk, lead_dims,
                                {**frame.attrs, "sweep_manifest": json.dumps(manifest), "sweep_spec_hash": spec.hash,
                                 "sweep_chunk_shape": list(block)})
        except ParameterError:
            raise
        except Exception as exc:
            raise ParameterError(f"store {loc!r} cannot be created: {type(exc).__name__}: {exc}") from None
        return cls(loc, manifest)

    def remove_partials(self) -> int:
        """Nothing to remove: a Zarr chunk object is written whole or not at all."""
        return 0

    def _markers(self) -> set:
        return {k[len(DONE) + 1:-len(".json")] for k in _list(self._zs, DONE + "/") if k.endswith(".json")}

    def written(self, chunks) -> set:
        """Names of those chunks whose completion marker exists (as this process sees the store)."""
        marked = self._markers()
        return {c.name for c in chunks if c.name in marked}

    def _check(self, chunk, arrays: dict) -> None:
        raw = _get(self._zs, f"{DONE}/{chunk.name}.json")
        try:
            marker = json.loads(raw)
        except (TypeError, ValueError) as exc:
            raise CorruptChunk(f"its completion marker cannot be read ({exc})") from None
        want = dict(format=ZARR_FORMAT, spec_hash=self.spec_hash, wall_index=chunk.wall, chunk_index=chunk.index,
                    run_start=chunk.start, run_stop=chunk.stop)
        for key, value in want.items():
            if marker.get(key) != value:
                raise CorruptChunk(f"its marker's {key} is {marker.get(key)!r}, expected {value!r}")
        w = self.writer()
        region = _region(w.shape, w.block, chunk, w.walls)
        n = chunk.stop - chunk.start
        out = {}
        try:
            for name in w.variables:
                a = arrays[name]
                arr = np.asarray(a[region])
                arr = arr.reshape((n,) + arr.shape[len(region):])
                dims = a.metadata.dimension_names[len(region):]
                out[name] = (tuple(dims), canonical_array(arr))
        except Exception as exc:  # codecs raise their own errors for damaged objects
            raise CorruptChunk(f"unreadable ({type(exc).__name__}: {exc})") from None
        if data_digest(out) != marker.get("data_sha256"):
            raise CorruptChunk("its data do not match the digest written with them")

    def scan(self, chunks) -> tuple[set, list]:
        """Which chunks are done, their data verified; damaged ones lose their marker.

        Returns ``(done, corrupt)`` as :meth:`wallchaos.sweep.store.Store.scan` does.
        """
        marked = self._markers()
        done, corrupt = set(), []
        todo = [c for c in chunks if c.name in marked]
        if not todo:
            return done, corrupt
        g = _group(self._zs, "r")
        arrays = {name: g[name] for name in self.manifest["variables"]}
        for c in todo:
            try:
                self._check(c, arrays)
            except CorruptChunk as exc:
                corrupt.append((c.name, str(exc)))
                _sync(self._zs.delete(f"{DONE}/{c.name}.json"))
                continue
            done.add(c.name)
        return done, corrupt

    def log(self, entry: dict) -> None:
        """Record one session's summary as its own object (object stores cannot append)."""
        _put(self._zs, f"{LOGS}/{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.json", json.dumps(entry).encode())

    def sessions(self) -> list[dict]:
        """The summaries of every session that finished, oldest first."""
        return [json.loads(_get(self._zs, k)) for k in sorted(_list(self._zs, LOGS + "/"))]


def open_zarr_store(location, storage_options=None) -> xr.Dataset:
    """A finished Zarr store's results, lazily (see :func:`wallchaos.sweep.open_store`)."""
    store = ZarrStore.open(location, storage_options)
    m = store.manifest
    plan = make_plan(spec_of(store.location, m))
    chunks = store.chunks(plan)
    marked = store.written(chunks)
    refuse_incomplete(store.location, [c.name for c in chunks if c.name not in marked], len(chunks))
    with _quiet():
        ds = xr.open_zarr(store._zs, consolidated=True, zarr_format=3)
    ds = ds[list(m["variables"])]
    for name in STORE_ATTRS:
        ds.attrs.pop(name, None)
    # Text is small (a label per run): in memory, as the narrowest numpy string type, as
    # run_grid gives it.
    text = {name: var.copy(data=canonical_array(var.values))
            for name, var in ds.variables.items() if var.dtype.kind not in "biufc"}
    ds = ds.assign_coords({k: v for k, v in text.items() if k in ds.coords})
    return ds.assign({k: v for k, v in text.items() if k not in ds.coords})
