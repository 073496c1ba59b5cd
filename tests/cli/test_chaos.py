"""wallchaos lyapunov / regimes / bifurcation-points / basins: files written, bad input refused."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from wallchaos.cli import main


def _rows(path):
    return path.read_text().splitlines()


def test_lyapunov_csv_and_figure(tmp_path):
    out = tmp_path / "l.csv"
    assert main(["lyapunov", "--wall", "square", "--phi", "60/64pi", "--t-max", "600", "--section-map-count", "200",
                 "--out", str(out)]) == 0
    header, row = _rows(out)
    cols = dict(zip(header.split(","), row.split(",")))
    assert float(cols["lyapunov"]) > 0.03 and float(cols["section_map"]) > 0
    assert (tmp_path / "l.png").stat().st_size > 1000


def test_lyapunov_netcdf_keeps_the_history(tmp_path):
    out = tmp_path / "l.nc"
    assert main(["lyapunov", "--phi", "pi/4", "--t-max", "200", "--renorm", "2", "--section-map-count", "0",
                 "--out", str(out), "--figure", str(tmp_path / "l.svg")]) == 0
    ds = xr.open_dataset(out)
    assert ds.sizes["interval"] == 70 and np.isnan(ds["section_map"].values[0])
    ds.close()
    assert (tmp_path / "l.svg").read_text().lstrip().startswith("<?xml")


def test_lyapunov_vary(tmp_path):
    out = tmp_path / "v.csv"
    assert main(["lyapunov", "--phi", "pi/4", "--t-max", "100", "--vary", "--out", str(out)]) == 0
    assert len(_rows(out)) == 26


def test_regimes(tmp_path):
    out = tmp_path / "r.csv"
    assert main(["regimes", "--wall", "sawtooth", "--phi-count", "16", "--phi-min", "0.5pi", "--y0", "-2", "-3",
                 "--t-max", "500", "--out", str(out)]) == 0
    rows = _rows(out)
    assert rows[0].startswith("phi,y0,regime,period") and len(rows) == 1 + 9 * 2
    assert (tmp_path / "r.png").exists()


def test_regimes_netcdf_without_exponents(tmp_path):
    out = tmp_path / "r.nc"
    assert main(["regimes", "--phi-count", "4", "--y0", "-2", "--t-max", "300", "--no-lyapunov", "--var", "theta",
                 "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert "lyapunov" not in ds and ds.sizes["phi"] == 4
    ds.close()


def test_bifurcation_points(tmp_path):
    out = tmp_path / "b.csv"
    assert main(["bifurcation-points", "--wall", "sawtooth", "--phi-count", "32", "--phi-min", "25/32pi",
                 "--phi-max", "29/32pi", "--precision", "1e-3", "--t-max", "1500", "--out", str(out)]) == 0
    rows = _rows(out)
    assert rows[0].startswith("y0,phi,phi_lo,phi_hi,kind") and any("period doubling" in r for r in rows[1:])
    assert (tmp_path / "b.png").exists()


def test_basins(tmp_path):
    out = tmp_path / "b.nc"
    assert main(["basins", "--wall", "triangle", "--phi", "3/4pi", "--y0-count", "3", "--theta0-count", "3",
                 "--theta0-min=-pi/4", "--t-max", "400", "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds["attractor"].shape == (3, 3)
    ds.close()
    assert (tmp_path / "b.png").exists()


@pytest.mark.parametrize("command, args, message", [
    ("lyapunov", ["--phi", "0"], "phi must be in (0, pi]"),
    ("lyapunov", ["--phi", "1", "--d0", "0"], "d0 must be in (0, 1)"),
    ("lyapunov", ["--phi", "1", "--renorm", "-1"], "renorm must be > 0"),
    ("lyapunov", ["--phi", "1", "--transient", "1"], "transient must be in [0, 1)"),
    ("lyapunov", ["--phi", "1", "--t-max", "0"], "--t-max must be > 0"),
    ("lyapunov", ["--phi", "1", "--section-map-count", "-1"], "--section-map-count must be >= 0"),
    ("lyapunov", ["--phi", "1", "--wall", "hexagon"], "unknown wall 'hexagon'"),
    ("lyapunov", ["--phi", "1", "--figure", "f.txt"], "must end in one of .png, .svg, .pdf"),
    ("regimes", ["--phi-count", "0"], "--phi-count must be a positive integer"),
    ("regimes", ["--phi-min", "2", "--phi-max", "1"], "--phi-max must be in"),
    ("regimes", ["--phi-count", "4", "--phi-min", "0.9pi", "--phi-max", "0.95pi"], "fewer than two values"),
    ("regimes", ["--period-tol", "0"], "period_tol must be > 0"),
    ("regimes", ["--max-period", "0"], "max_period must be a positive integer"),
    ("regimes", ["--y0", "nan"], "y0 must be a finite number"),
    ("regimes", ["--r", "5"], "r must be in [0, R]"),
    ("bifurcation-points", ["--precision", "0"], "precision must be > 0"),
    ("bifurcation-points", ["--jump-tol", "-1"], "jump_tol must be > 0"),
    ("basins", ["--phi", "1", "--y0-min", "0", "--y0-max", "-1"], "--y0-min must be <= --y0-max"),
    ("basins", ["--phi", "1", "--theta0-count", "0"], "--theta0-count must be a positive integer"),
    ("basins", ["--phi", "1", "--theta0-min", "banana"], "--theta0-min must be radians or a multiple of pi"),
    ("basins", ["--phi", "1", "--attractor-tol", "0"], "attractor_tol must be > 0"),
])
def test_bad_input_exits_nonzero_and_writes_nothing(tmp_path, capsys, monkeypatch, command, args, message):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out.csv"
    assert main([command, *args, "--t-max", "50", "--out", str(out)] if "--t-max" not in args else
                [command, *args, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_bad_output_suffix(tmp_path, capsys):
    assert main(["regimes", "--out", str(tmp_path / "x.txt")]) == 2
    assert "must end in one of .csv, .nc" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["lyapunov", "regimes", "bifurcation-points", "basins"])
def test_help(command):
    r = subprocess.run([sys.executable, "-m", "wallchaos.cli", command, "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "usage: wallchaos" in r.stdout and "--out" in r.stdout


def test_spectrum_of_a_sliding_run_says_what_was_measured(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["spectrum", "--wall", "sawtooth", "--phi", "0.3pi", "--law", "bang_bang", "--method", "events",
                 "--t-max", "300", "--dt", "0.05", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "lambda3 -inf" in printed and "Filippov sliding" in printed
    header, row = _rows(out)
    cols = dict(zip(header.split(","), row.split(",")))
    assert float(cols["lambda2"]) < -0.3 and cols["lambda3"] == "-inf" and float(cols["sliding_time"]) > 100


def test_spectrum_of_a_smooth_law_run_that_slides(tmp_path, capsys):
    """The linear law's ray slides (square π/4): (λ1, λ2, −inf) through the kernel's pieces,
    with the checks in the row."""
    out = tmp_path / "s.csv"
    assert main(["spectrum", "--wall", "square", "--phi", "0.25pi", "--method", "events", "--t-max", "300",
                 "--dt", "0.05", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "lambda3 -inf" in printed and "Filippov sliding" in printed and "NOT" not in printed
    header, row = _rows(out)
    cols = dict(zip(header.split(","), row.split(",")))
    assert float(cols["lambda2"]) < -0.3 and abs(float(cols["lambda1"])) < 5e-3 and cols["has_flow_zero"] == "1"
    assert float(cols["sliding_time"]) > 20 and int(cols["unstable"]) == 0 and "chatters" in cols


def test_spectrum_needs_events(capsys):
    assert main(["spectrum", "--wall", "sawtooth", "--phi", "0.3pi", "--t-max", "100"]) != 0
    assert "--method events" in capsys.readouterr().err
