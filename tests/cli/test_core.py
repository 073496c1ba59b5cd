"""The command line: files written, errors named, non-zero exits and no partial output."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from wallchaos.cli import main


def _csv(path):
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_simulate_csv(tmp_path):
    out = tmp_path / "traj.csv"
    assert main(["simulate", "--wall", "sawtooth", "--phi", "19/64pi", "--steps", "50", "--out", str(out)]) == 0
    header, data = _csv(out)
    assert header == ["t", "x", "y", "theta", "s"]
    assert data.shape == (51, 5)
    assert (np.abs(data[:, 3]) <= math.pi).all() and (data[:, 4] <= 4).all()


def test_simulate_netcdf_has_units_and_parameters(tmp_path):
    out = tmp_path / "traj.nc"
    assert main(["simulate", "--wall", "sine", "--n-segments", "32", "--phi", "0.25pi", "--t-max", "5",
                 "--R", "5", "--r", "2.5", "--alpha", "0.5", "--v", "2", "--dt", "0.05", "--y0", "-3",
                 "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds.sizes["t"] == 101
    assert ds.attrs["phi"] == pytest.approx(math.pi / 4) and ds.attrs["R"] == 5 and ds.attrs["wall_n"] == 32
    assert ds["theta"].attrs["units"] == "rad"
    ds.close()


def test_section_csv(tmp_path):
    out = tmp_path / "sec.csv"
    assert main(["section", "--wall", "square", "--phi", "pi/4", "--t-max", "300", "--out", str(out)]) == 0
    header, data = _csv(out)
    assert header == ["k", "t", "y", "theta", "direction"]
    assert len(data) > 10 and set(np.unique(data[:, 4])) <= {-1.0, 1.0}
    text = out.read_text().splitlines()[1]
    assert text.split(",")[0].isdigit()  # k written as an integer


def test_wall_file_from_cli(tmp_path):
    wall = tmp_path / "bumps.json"
    wall.write_text(json.dumps({"points": [[0, -1], [2, 1], [4, -1]]}))
    out = tmp_path / "sec.nc"
    assert main(["section", "--wall", str(wall), "--phi", "1", "--t-max", "100", "--out", str(out)]) == 0
    assert xr.open_dataset(out).attrs["wavelength"] == 4


@pytest.mark.parametrize("args, message", [
    (["--phi", "0"], "phi must be in (0, pi], got 0.0"),
    (["--phi", "2pi"], "phi must be in (0, pi]"),
    (["--phi", "banana"], "phi must be a number of radians or a multiple of pi"),
    (["--phi", "1", "--R", "-1"], "R must be > 0, got -1.0"),
    (["--phi", "1", "--r", "4.5"], "r must be in [0, R] = [0, 4], got 4.5"),
    (["--phi", "1", "--alpha", "0"], "alpha must be > 0"),
    (["--phi", "1", "--v", "-2"], "v must be > 0"),
    (["--phi", "1", "--dt", "0"], "dt must be > 0"),
    (["--phi", "1", "--dt", "nan"], "dt must be a finite number, got nan"),
    (["--phi", "1", "--y0", "inf"], "y0 must be a finite number, got inf"),
    (["--phi", "1", "--wall", "hexagon"], "unknown wall 'hexagon'"),
    (["--phi", "1", "--amplitude", "0"], "amplitude must be > 0"),
    (["--phi", "1", "--law", "no_such_law"], "unknown control law 'no_such_law'"),
])
def test_bad_input_exits_nonzero_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "out.csv"
    assert main(["simulate", *args, "--steps", "10", "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("steps", ["0", "-5", "1.5", "many"])
def test_bad_step_count(tmp_path, capsys, steps):
    out = tmp_path / "out.csv"
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--phi", "1", "--steps", steps, "--out", str(out)])
    assert exc.value.code == 2
    assert "--steps must be a positive integer" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("content, message", [
    ("x,y\n0,0\n", "at least 2 points"),
    ("0,0\n5,nan\n10,0\n", "not finite"),
    ("0,0\n0,0\n10,0\n", "zero length"),
    ("0,0\n5,1\n10,2\n", "does not close"),
])
def test_malformed_wall_file_from_cli(tmp_path, capsys, content, message):
    wall = tmp_path / "w.csv"
    wall.write_text(content)
    out = tmp_path / "out.csv"
    assert main(["section", "--wall", str(wall), "--phi", "1", "--steps", "10", "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_bad_output_path(tmp_path, capsys):
    assert main(["simulate", "--phi", "1", "--out", str(tmp_path / "x.txt")]) == 2
    assert "must end in one of .csv, .nc" in capsys.readouterr().err
    assert main(["simulate", "--phi", "1", "--out", str(tmp_path / "missing" / "x.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_failed_write_leaves_no_partial_file(tmp_path, monkeypatch):
    from wallchaos import io

    out = tmp_path / "traj.csv"

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(io.np, "savetxt", boom)
    with pytest.raises(RuntimeError):
        main(["simulate", "--phi", "1", "--steps", "10", "--out", str(out)])
    assert list(tmp_path.iterdir()) == []


def test_every_subcommand_has_help():
    from wallchaos.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in sub.choices:
        r = subprocess.run([sys.executable, "-m", "wallchaos.cli", name, "--help"], capture_output=True, text=True)
        assert r.returncode == 0 and "usage: wallchaos" in r.stdout, name


def test_console_script_exit_code(tmp_path):
    r = subprocess.run([sys.executable, "-m", "wallchaos.cli", "simulate", "--phi", "7", "--out",
                        str(tmp_path / "a.csv")], capture_output=True, text=True)
    assert r.returncode == 2 and "phi must be in (0, pi], got 7.0" in r.stderr


def test_missing_optional_dependency_is_named(tmp_path, capsys, monkeypatch):
    import sys

    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if the 'plot' extra were not installed
    assert main(["walls", "--out", str(tmp_path / "w.png")]) == 2
    assert "needs matplotlib, from the 'plot' extra" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
