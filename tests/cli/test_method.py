"""``--method rk4|events`` on ``wallchaos simulate`` and ``wallchaos section``."""

import xarray as xr

from wallchaos.cli import main


def test_section_and_simulate_name_their_method(tmp_path):
    out = tmp_path / "sec.nc"
    assert main(["section", "--wall", "sawtooth", "--phi", "19/64pi", "--t-max", "200", "--dt", "0.025",
                 "--method", "events", "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds.attrs["method"] == "events" and ds.attrs["switches"] > 0
    out = tmp_path / "run.nc"
    assert main(["simulate", "--wall", "square", "--phi", "1/4pi", "--steps", "200", "--out", str(out)]) == 0
    assert xr.open_dataset(out).attrs["method"] == "rk4"


def test_events_with_bang_bang_exits_2(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert main(["simulate", "--wall", "square", "--phi", "1", "--steps", "5", "--law", "bang_bang",
                 "--method", "events", "--out", str(out)]) == 2
    assert "bang_bang" in capsys.readouterr().err and not out.exists()
