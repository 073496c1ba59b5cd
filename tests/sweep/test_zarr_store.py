"""The Zarr store, on a local disk and on an S3-compatible server: plain xarray reads it,
lazily; resuming, damaged chunks, refusing another spec; reading one variable of a store
larger than memory."""

import json
import re
import tracemalloc

import dask.array
import dask.config
import fsspec
import numpy as np
import pytest
import xarray as xr
import zarr
from sweep_helpers import assert_bitwise, done_chunks

from wallchaos.model.params import ParameterError
from wallchaos.sweep import open_store, run_grid, run_sweep
from wallchaos.sweep.location import store_class
from wallchaos.sweep.store import Store
from wallchaos.sweep.zarr_store import ZarrStore, is_zarr_location

KW = dict(axes={"phi": np.pi * np.arange(1, 7) / 6, "y0": [-1.0, -3.0]}, t_max=200,
          records=("section", "final", "spread"))


@pytest.fixture(scope="module")
def reference():
    return run_grid("sawtooth", **KW)


def _fs(location):
    return fsspec.url_to_fs(location, use_listings_cache=False, skip_instance_cache=True)


def _open_zarr(location):
    return xr.open_zarr(location)   # the S3 server's address comes from AWS_ENDPOINT_URL


def test_the_location_picks_the_store():
    assert store_class("a.zarr") is ZarrStore and store_class("s3://b/a") is ZarrStore
    assert store_class("memory://x") is ZarrStore and store_class("out/sweep.zarr/") is ZarrStore
    assert store_class("out/sweep.store") is Store and store_class("zarr") is Store
    assert is_zarr_location("file:///tmp/x") and not is_zarr_location("x.zarr.d")


def test_plain_open_zarr_reads_it_lazily_and_labelled(zarr_location, reference):
    ds = run_grid("sawtooth", store=zarr_location, chunk_runs=4, **KW)
    assert_bitwise(reference, ds)
    assert_bitwise(reference, open_store(zarr_location))
    raw = _open_zarr(zarr_location)
    assert isinstance(raw["y"].data, dask.array.Array)
    assert raw["y"].dims == ("phi", "y0", "point") and raw["y"].chunks[:2] == ((2, 2, 2), (2,))
    np.testing.assert_array_equal(raw["phi"].values, reference["phi"].values)
    for name in reference.data_vars:
        np.testing.assert_array_equal(raw[name].values, reference[name].values)
    for name, var in raw.variables.items():
        assert var.attrs["units"] and var.attrs["long_name"], name
    assert raw["y"].attrs["units"] == "length" and raw["theta_final"].attrs["units"] == "rad"
    manifest = json.loads(raw.attrs["sweep_manifest"])
    assert raw.attrs["sweep_spec_hash"] == manifest["spec_hash"] == ZarrStore.open(zarr_location).spec_hash
    assert raw.attrs["sweep_chunk_shape"] == manifest["chunk_shape"] == [2, 2]
    assert manifest["chunk_runs"] == 4 and manifest["chunks"] == 3 and manifest["dims"] == ["phi", "y0"]
    assert {k: v for k, v in raw.attrs.items() if not k.startswith("sweep_")} == reference.attrs
    assert done_chunks(zarr_location) == ["w000-c000000", "w000-c000001", "w000-c000002"]


def test_several_walls_and_every_dtype(tmp_path):
    spec = {"steps": 300, "records": ["section", "final", "spread"], "walls": ["sine", "square"],
            "axes": {"r": [1.5, 3.0], "phi": [0.5, 1.0, 2.0]}, "max_points": 0}
    embedded = run_sweep(spec, progress=False)
    store = tmp_path / "two.zarr"
    ds = run_sweep(spec, store, chunk_runs=2, progress=False)
    assert_bitwise(embedded, ds)
    raw = xr.open_zarr(store)
    assert raw["y"].dims == ("wall", "r", "phi", "point") and raw.sizes["point"] == 0
    assert raw["y"].chunks[:3] == ((1, 1), (1, 1), (2, 1))
    assert raw["wall"].values.tolist() == ["sine", "square"] and raw["wide"].dtype == bool
    assert raw["n_forward"].dtype == np.int64 and raw["spread_label"].values.tolist() == \
        embedded["spread_label"].values.tolist()


def test_memory_url(reference):
    loc = "memory://wallchaos-test/sweep.zarr"
    assert_bitwise(reference, run_grid("sawtooth", store=loc, chunk_runs=5, **KW))
    assert_bitwise(reference, open_store(loc))


def test_resume_computes_only_missing_chunks(zarr_location, reference):
    run_grid("sawtooth", store=zarr_location, chunk_runs=2, **KW)
    fs, root = _fs(zarr_location)
    for name in ("w000-c000001", "w000-c000004"):
        fs.rm(f"{root}/sweep_done/{name}.json")       # a chunk whose marker never came: not done
    ds = run_grid("sawtooth", store=zarr_location, **KW)
    assert_bitwise(reference, ds)
    last = ZarrStore.open(zarr_location).sessions()[-1]
    assert (last["computed"], last["skipped"], last["corrupt"], last["chunks"]) == (2, 4, 0, 6)
    run_grid("sawtooth", store=zarr_location, **KW)
    assert [s["computed"] for s in ZarrStore.open(zarr_location).sessions()] == [6, 2, 0]


def test_damaged_chunks_are_detected_and_recomputed(zarr_location, reference):
    run_grid("sawtooth", store=zarr_location, chunk_runs=2, **KW)
    fs, root = _fs(zarr_location)
    y0 = fs.cat_file(f"{root}/y/c/0/0/0")
    fs.pipe_file(f"{root}/y/c/0/0/0", y0[:len(y0) // 2])               # cut short
    fs.pipe_file(f"{root}/x_final/c/1/0", fs.cat_file(f"{root}/x_final/c/2/0"))   # another chunk's object
    arr = zarr.open_array(zarr.storage.FsspecStore.from_url(zarr_location) if "://" in zarr_location
                          else zarr_location, path="theta", mode="r+")
    arr[3, 1, 0] = arr[3, 1, 0] + 1e-12                                # a valid object, one wrong number
    fs.pipe_file(f"{root}/sweep_done/w000-c000004.json", b'{"format": "wallch')   # a marker cut short
    ds = run_grid("sawtooth", store=zarr_location, **KW)
    assert_bitwise(reference, ds)
    last = ZarrStore.open(zarr_location).sessions()[-1]
    assert (last["computed"], last["corrupt"]) == (4, 4)
    run_grid("sawtooth", store=zarr_location, **KW)          # repaired: all verified, nothing to do
    last = ZarrStore.open(zarr_location).sessions()[-1]
    assert (last["computed"], last["corrupt"], last["skipped"]) == (0, 0, 6)


def _snapshot(location):
    fs, root = _fs(location)
    return {p: fs.cat_file(p) for p in sorted(fs.find(root))}


@pytest.mark.parametrize("change, key", [
    (dict(t_max=201), "t_max"),
    (dict(axes={"phi": np.pi * np.arange(1, 7) / 6 - 1e-15, "y0": [-1.0, -3.0]}), "axes.phi"),
    (dict(records=("section", "final")), "records"),
])
def test_another_spec_is_refused_and_the_store_untouched(zarr_location, change, key):
    run_grid("sawtooth", store=zarr_location, chunk_runs=4, **KW)
    before = _snapshot(zarr_location)
    with pytest.raises(ParameterError, match=re.escape(f"holds a different sweep (they differ in {key}")):
        run_grid("sawtooth", store=zarr_location, **{**KW, **change})
    with pytest.raises(ParameterError, match="differ in walls"):
        run_grid("square", store=zarr_location, **KW)
    with pytest.raises(ParameterError, match="chunks of 4 runs, so chunk_runs = 3 cannot resume"):
        run_grid("sawtooth", store=zarr_location, chunk_runs=3, **KW)
    assert _snapshot(zarr_location) == before


def test_locations_that_are_not_stores_are_refused(tmp_path, s3):
    (tmp_path / "busy.zarr").mkdir()
    (tmp_path / "busy.zarr" / "notes.txt").write_text("mine")
    with pytest.raises(ParameterError, match="not empty and not a sweep store"):
        run_grid("sawtooth", store=tmp_path / "busy.zarr", **KW)
    (tmp_path / "f.zarr").write_text("")
    with pytest.raises(ParameterError, match="is a file"):
        run_grid("sawtooth", store=tmp_path / "f.zarr", **KW)
    with pytest.raises(ParameterError, match="parent"):
        run_grid("sawtooth", store=tmp_path / "no" / "such.zarr", **KW)
    with pytest.raises(ParameterError, match="has no zarr.json"):
        open_store(tmp_path / "busy.zarr")
    with pytest.raises(ParameterError, match="cannot be"):
        run_grid("sawtooth", store="s3://no-such-bucket-here/x.zarr", **KW)
    zarr.open_group(str(tmp_path / "other.zarr"), mode="w").attrs["mine"] = 1
    with pytest.raises(ParameterError, match="not a finished wallchaos-zarr/1 store"):
        run_grid("sawtooth", store=tmp_path / "other.zarr", **KW)


def test_interrupted_creation_is_made_again(tmp_path, reference):
    loc = tmp_path / "s.zarr"
    zarr.open_group(str(loc), mode="w", attributes={"sweep_format": "wallchaos-zarr/1"})  # killed right after
    assert_bitwise(reference, run_grid("sawtooth", store=loc, **KW))


def test_incomplete_store_is_refused_by_open_store(zarr_location):
    run_grid("sawtooth", store=zarr_location, chunk_runs=4, **KW)
    fs, root = _fs(zarr_location)
    fs.rm(f"{root}/sweep_done/w000-c000002.json")
    with pytest.raises(ParameterError, match=r"incomplete: 1 of 3 chunks are missing \(e.g. w000-c000002\)"):
        open_store(zarr_location)


def _traced(fn):
    """``fn()`` and the peak of memory allocated while it ran (numpy's buffers included)."""
    tracemalloc.start()
    try:
        out = fn()
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_reading_one_variable_of_a_store_larger_than_memory(tmp_path, monkeypatch):
    # 128 runs padded to 40 000 section points: the six section variables alone are
    # 6 x 41 MB in memory (a few hundred kB on disk: NaN compresses to nothing). With a budget of a
    # fifth of the store, one variable is reduced over the whole grid, reading its chunks
    # (and only those) one at a time; read whole, it costs itself and dask's pieces, never
    # the store.
    loc = tmp_path / "big.zarr"
    run_grid("square", store=loc, axes={"phi": np.linspace(0.2, 3.0, 128)}, steps=200, max_points=40_000,
             chunk_runs=8)
    ds = open_store(loc)
    total = sum(v.nbytes for v in ds.variables.values())
    budget = total // 5
    assert total > 245e6 and ds["y"].nbytes == 128 * 40_000 * 8 == 40_960_000
    read = []
    get = zarr.storage.LocalStore.get

    async def spy(self, key, *a, **k):
        read.append(key)
        return await get(self, key, *a, **k)

    monkeypatch.setattr(zarr.storage.LocalStore, "get", spy)
    # One chunk at a time, whatever the machine's cores (dask's threads would read as
    # many chunks at once as there are cores).
    monkeypatch.setitem(dask.config.config, "scheduler", "synchronous")
    counts, peak = _traced(lambda: ds["y"].notnull().sum("point").values)
    assert peak < budget, (peak, budget)
    data_keys = [k for k in read if "/c/" in k]
    assert sorted(data_keys) == sorted(f"y/c/{i}/0" for i in range(16))   # its 16 chunks, each once
    read.clear()
    y, peak = _traced(lambda: ds["y"].values)
    assert peak < 2.2 * ds["y"].nbytes < total / 2, (peak, total)
    assert sorted(k for k in read if "/c/" in k) == sorted(f"y/c/{i}/0" for i in range(16))
    assert (counts == (~np.isnan(y)).sum(axis=1)).all() and counts.max() < 100
