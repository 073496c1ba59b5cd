"""Result files: atomic writes (a failure leaves nothing), exact CSV round trips, early refusal of bad paths."""

import csv
import math
import os

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

import wallchaos
from wallchaos import io
from wallchaos.model.params import ParameterError


def test_atomic_path_publishes_only_on_success(tmp_path):
    dest = tmp_path / "out.csv"
    with io.atomic_path(dest) as tmp:
        assert tmp.parent == tmp_path and tmp != dest
        tmp.write_text("done\n")
        assert not dest.exists()
    assert dest.read_text() == "done\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    umask = os.umask(0)
    os.umask(umask)
    assert dest.stat().st_mode & 0o777 == 0o666 & ~umask


@pytest.mark.parametrize("exc", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_a_failed_write_leaves_nothing_and_keeps_the_old_file(tmp_path, exc):
    dest = tmp_path / "out.csv"
    with pytest.raises(type(exc)):
        with io.atomic_path(dest) as tmp:
            tmp.write_text("half")
            raise exc
    assert list(tmp_path.iterdir()) == []
    dest.write_text("old")
    with pytest.raises(type(exc)):
        with io.atomic_path(dest) as tmp:
            tmp.write_text("half")
            raise exc
    assert dest.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_netcdf_failing_midway_leaves_nothing(tmp_path, monkeypatch):
    def broken(self, path, **kw):
        with open(path, "wb") as fh:
            fh.write(b"\x89HDF partial")
        raise OSError("interrupted")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)
    ds = xr.Dataset({"a": ("row", np.arange(3.0))})
    with pytest.raises(OSError, match="interrupted"):
        io.write_dataset(ds, tmp_path / "r.nc")
    assert list(tmp_path.iterdir()) == []


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=50, deadline=None)
@given(x=st.lists(finite, min_size=1, max_size=20), data=st.data())
def test_csv_round_trip_is_exact(tmp_path_factory, x, data):
    n = len(x)
    k = data.draw(st.lists(st.integers(-2**62, 2**62), min_size=n, max_size=n))
    d = data.draw(st.lists(st.sampled_from([-1, 1]), min_size=n, max_size=n))
    ds = xr.Dataset({"x": ("row", np.array(x)), "k": ("row", np.array(k, np.int64)),
                     "direction": ("row", np.array(d, np.int8))})
    path = tmp_path_factory.mktemp("csv") / "t.csv"
    io.write_dataset(ds, path, ["k", "x", "direction"])
    with open(path) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["k", "x", "direction"]
    assert [int(r[0]) for r in rows[1:]] == k
    assert [float(r[1]) for r in rows[1:]] == x          # 17 significant digits: every bit back
    assert [int(r[2]) for r in rows[1:]] == d


def test_empty_dataset_writes_a_header(tmp_path):
    io.write_dataset(xr.Dataset({"t": ("row", np.zeros(0))}), tmp_path / "e.csv", ["t"])
    assert (tmp_path / "e.csv").read_text() == "t\n"


def test_write_table_round_trip_with_strings_and_special_values(tmp_path):
    cols = {"name": ["a", "b,c", "d"], "value": [0.1, math.nan, -math.inf], "n": np.array([1, 2, 3])}
    io.write_table(cols, tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows == [["name", "value", "n"], ["a", "0.1", "1"], ["b,c", "nan", "2"], ["d", "-inf", "3"]]
    io.write_table({"value": [0.1, 0.25]}, tmp_path / "t.nc", dim="point", attrs={"wall": "square"})
    with xr.open_dataset(tmp_path / "t.nc") as ds:
        assert ds["value"].dims == ("point",) and ds["value"].values.tolist() == [0.1, 0.25]
        assert ds.attrs["wall"] == "square"


@pytest.mark.parametrize("name, message", [
    ("r.txt", "must end in one of .csv, .nc"),
    ("missing/r.csv", "output folder .* does not exist"),
    ("adir.csv", "is a folder"),
])
def test_bad_output_paths_are_refused_before_any_work(tmp_path, name, message):
    (tmp_path / "adir.csv").mkdir()
    with pytest.raises(ParameterError, match=message):
        io.check_output(tmp_path / name)


def test_netcdf_attributes_drop_none_and_store_booleans_as_ints(tmp_path):
    ds = xr.Dataset({"a": ("row", np.arange(2.0), {"flag": True, "gone": None})}, attrs={"ok": False, "x": None})
    io.write_dataset(ds, tmp_path / "a.nc")
    with xr.open_dataset(tmp_path / "a.nc") as back:
        assert back.attrs == {"ok": 0, "wallchaos_version": wallchaos.__version__}
        assert back["a"].attrs == {"flag": 1}
        np.testing.assert_array_equal(back["a"].values, [0.0, 1.0])
    # the original is not changed by the labels the file gets
    assert ds.attrs == {"ok": False, "x": None} and ds["a"].attrs == {"flag": True, "gone": None}


def test_written_files_get_the_packages_labels(tmp_path):
    ds = xr.Dataset({"y": ("crossing", [1.0]), "lyapunov": ("crossing", [0.1])}, attrs={"phi": 0.5})
    io.write_dataset(ds, tmp_path / "b.nc")
    with xr.open_dataset(tmp_path / "b.nc") as back:
        assert back["y"].attrs == {"units": "length", "long_name": "y position"}
        assert back["lyapunov"].attrs["units"] == "1/time" and back.attrs["phi_units"] == "rad"
    assert "units" not in ds["y"].attrs and "phi_units" not in ds.attrs
