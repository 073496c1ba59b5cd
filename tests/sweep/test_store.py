"""The chunked store: round trip, resuming, damaged chunks, and refusing another spec."""

import json
import os
import re

import h5py
import numpy as np
import pytest
import xarray as xr
from sweep_helpers import assert_bitwise, chunk_files

from wallchaos.cli import main
from wallchaos.model.params import ParameterError
from wallchaos.sweep import open_store, run_grid
from wallchaos.sweep.plan import Chunk
from wallchaos.sweep.store import CorruptChunk, Store, read_chunk, write_chunk

KW = dict(axes={"phi": np.pi * np.arange(1, 7) / 6, "y0": [-1.0, -3.0]}, t_max=200,
          records=("section", "final", "spread"))


@pytest.fixture(scope="module")
def reference():
    return run_grid("sawtooth", **KW)


def test_round_trip_is_bitwise_and_plain_netcdf(tmp_path, reference):
    store = tmp_path / "s"
    ds = run_grid("sawtooth", store=store, chunk_runs=5, **KW)
    assert_bitwise(reference, ds)
    assert_bitwise(reference, open_store(store))
    files = chunk_files(store)
    assert [f.name for f in files] == ["w000-c000000.nc", "w000-c000001.nc", "w000-c000002.nc"]
    with xr.open_dataset(files[1], engine="h5netcdf") as one:   # any xarray user can read a chunk
        assert one["run"].values.tolist() == [5, 6, 7, 8, 9]
        assert one["y"].dims == ("run", "point") and one.attrs["spec_hash"] == Store.open(store).spec_hash
        np.testing.assert_array_equal(one["y"].values, reference["y"].values.reshape(12, -1)[5:10])
    with h5py.File(files[0]) as f:
        assert f["y"].compression == "gzip" and f["y"].fletcher32
    manifest = json.loads((store / "manifest.json").read_text())
    assert manifest["chunk_runs"] == 5 and manifest["chunks"] == 3 and manifest["dims"] == ["phi", "y0"]
    assert manifest["spec"]["axes"][0][0] == "phi"


def test_chunk_file_keeps_every_dtype_bit_for_bit(tmp_path):
    store = tmp_path / "s"
    (store / "chunks").mkdir(parents=True)
    c = Chunk(0, 3, 30, 34)
    out = {"f": ((), np.array([np.nan, -0.0, 1e-300, np.inf])),
           "i": (("k",), np.arange(8, dtype=np.int64).reshape(4, 2) - 3),
           "b": ((), np.array([True, False, False, True])),
           "s": ((), np.array(["wide", "", "narrow", "x"])),
           "e": (("point",), np.zeros((4, 0)))}
    digest = write_chunk(store, c, out, spec_hash="abc", label="w")
    back = read_chunk(store / "chunks" / f"{c.name}.nc", c, "abc")
    for name, (extra, arr) in out.items():
        assert back[name][0] == extra and back[name][1].dtype == arr.dtype, name
        assert back[name][1].tobytes() == arr.tobytes(), name
    assert len(digest) == 64 and not list((store / "chunks").glob(".*.part"))
    with pytest.raises(CorruptChunk, match="spec_hash"):
        read_chunk(store / "chunks" / f"{c.name}.nc", c, "other")
    with pytest.raises(CorruptChunk, match="chunk_index"):
        read_chunk(store / "chunks" / f"{c.name}.nc", Chunk(0, 4, 30, 34), "abc")


def test_resume_computes_only_missing_chunks(tmp_path, reference):
    store = tmp_path / "s"
    run_grid("sawtooth", store=store, chunk_runs=2, **KW)
    files = chunk_files(store)
    files[1].unlink()
    files[4].unlink()
    (store / "chunks" / ".w000-c000001.nc.x1y2.part").write_bytes(b"half a file")  # a writer killed mid-way
    ds = run_grid("sawtooth", store=store, **KW)   # chunk size: the store's own
    assert_bitwise(reference, ds)
    last = Store.open(store).sessions()[-1]
    assert (last["computed"], last["skipped"], last["corrupt"], last["chunks"]) == (2, 4, 0, 6)
    assert not list((store / "chunks").glob(".*.part"))
    again = run_grid("sawtooth", store=store, **KW)
    assert Store.open(store).sessions()[-1]["computed"] == 0
    assert_bitwise(reference, again)


def test_damaged_chunks_are_detected_and_recomputed(tmp_path, reference):
    store = tmp_path / "s"
    run_grid("sawtooth", store=store, chunk_runs=3, **KW)
    f = chunk_files(store)
    size = f[0].stat().st_size
    with open(f[0], "r+b") as fh:                       # cut short: a partial file
        fh.truncate(size // 2)
    with h5py.File(f[1], "r+") as h:                     # a valid file with one wrong number
        h["y"][0, 0] = h["y"][0, 0] + 1e-12
    f[2].write_bytes(f[3].read_bytes())                  # the right file in the wrong place
    with pytest.raises(ParameterError, match="damaged chunk"):
        open_store(store)
    ds = run_grid("sawtooth", store=store, **KW)
    assert_bitwise(reference, ds)
    assert Store.open(store).sessions()[-1]["corrupt"] == 3
    assert sorted(p.name for p in (store / "chunks").glob("*.corrupt")) == \
        ["w000-c000000.nc.corrupt", "w000-c000001.nc.corrupt", "w000-c000002.nc.corrupt"]


def _snapshot(store):
    return {p.relative_to(store): p.read_bytes() for p in sorted(store.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("change, key", [
    (dict(t_max=201), "t_max"),
    (dict(axes={"phi": np.pi * np.arange(1, 7) / 6 - 1e-15, "y0": [-1.0, -3.0]}), "axes.phi"),
    (dict(axes={"y0": [-1.0, -3.0], "phi": np.pi * np.arange(1, 7) / 6}), "axes"),
    (dict(fixed={"alpha": 2.0}), "fixed.alpha"),
    (dict(records=("section", "final")), "records"),
])
def test_another_spec_is_refused_and_the_store_untouched(tmp_path, change, key):
    store = tmp_path / "s"
    run_grid("sawtooth", store=store, chunk_runs=4, **KW)
    before = _snapshot(store)
    with pytest.raises(ParameterError, match=re.escape(f"holds a different sweep (they differ in {key}")):
        run_grid("sawtooth", store=store, **{**KW, **change})
    with pytest.raises(ParameterError, match="differ in walls"):
        run_grid("square", store=store, **KW)
    with pytest.raises(ParameterError, match="chunks of 4 runs, so chunk_runs = 3 cannot resume"):
        run_grid("sawtooth", store=store, chunk_runs=3, **KW)
    assert _snapshot(store) == before


def test_cli_refuses_another_spec_with_exit_2(tmp_path, capsys):
    spec = tmp_path / "a.toml"
    spec.write_text('steps = 50\nwalls = ["square"]\n[axes]\nphi = [1.0, 2.0]\n')
    store = tmp_path / "s"
    assert main(["sweep", str(spec), "--out", str(store), "--no-progress"]) == 0
    spec.write_text('steps = 50\nwalls = ["square"]\n[axes]\nphi = [1.0, 2.5]\n')
    assert main(["sweep", str(spec), "--out", str(store), "--no-progress"]) == 2
    assert "differ in axes.phi" in capsys.readouterr().err
    assert open_store(store)["phi"].values.tolist() == [1.0, 2.0]


def test_folders_that_are_not_stores_are_refused(tmp_path):
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(ParameterError, match="not empty and not a sweep store"):
        run_grid("sawtooth", store=tmp_path / "busy", **KW)
    (tmp_path / "f").write_text("")
    with pytest.raises(ParameterError, match="is a file"):
        run_grid("sawtooth", store=tmp_path / "f", **KW)
    with pytest.raises(ParameterError, match="parent"):
        run_grid("sawtooth", store=tmp_path / "no" / "such", **KW)
    with pytest.raises(ParameterError, match="no manifest.json"):
        open_store(tmp_path / "busy")
    (tmp_path / "empty").mkdir()
    run_grid("sawtooth", store=tmp_path / "empty", **KW)   # an empty folder is fine


def test_incomplete_store_is_refused_by_open_store(tmp_path):
    store = tmp_path / "s"
    run_grid("sawtooth", store=store, chunk_runs=4, **KW)
    os.unlink(chunk_files(store)[2])
    with pytest.raises(ParameterError, match=r"incomplete: 1 of 3 chunks are missing \(e.g. w000-c000002\)"):
        open_store(store)
