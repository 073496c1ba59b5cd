"""``wallchaos swarm`` and ``wallchaos animate --swarm`` from the shell."""

import xarray as xr

from wallchaos.cli import main


def test_swarm_to_netcdf_and_animation(tmp_path, capsys):
    out = tmp_path / "swarm.nc"
    assert main(["swarm", "--wall", "square", "--n", "12", "--periods", "3", "--radius", "0.25", "--phi", "0.75pi",
                 "--placement", "random", "--seed", "2", "--steps", "40", "--every", "4", "--out", str(out)]) == 0
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds.sizes["robot"] == 12 and ds.sizes["t"] == 11 and ds.attrs["seed"] == 2
    gif = tmp_path / "swarm.gif"
    assert main(["animate", "--swarm", str(out), "--stride", "5", "--out", str(gif)]) == 0
    assert gif.stat().st_size > 1000


def test_swarm_lists_and_csv(tmp_path):
    out = tmp_path / "s.csv"
    assert main(["swarm", "--n", "3", "--x0", "0,3,6", "--y0=-2,-2.5,-3", "--phi", "pi/4,0.5pi,3/4pi",
                 "--steps", "4", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "t,robot,x,y,theta,s,seen" and lines[2].startswith("0,1,3,-2.5,0,")


def test_swarm_errors_exit_2(tmp_path, capsys):
    assert main(["swarm", "--n", "0", "--phi", "1", "--steps", "4", "--out", str(tmp_path / "a.nc")]) == 2
    assert "n must be an integer >= 1" in capsys.readouterr().err
    assert main(["swarm", "--n", "4", "--phi", "1", "--periods", "1", "--radius", "1", "--steps", "4",
                 "--out", str(tmp_path / "a.nc")]) == 2
    assert "must exceed 2(R + radius)" in capsys.readouterr().err
    assert main(["swarm", "--n", "2", "--phi", "1,x", "--steps", "4", "--out", str(tmp_path / "a.nc")]) == 2
    assert main(["animate", "--swarm", str(tmp_path / "none.nc"), "--out", str(tmp_path / "a.gif")]) == 2
    assert main(["animate", "--out", str(tmp_path / "a.gif")]) == 2
    assert "--phi is required" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_swarm_controller_and_law_params(tmp_path, capsys):
    from pathlib import Path

    examples = Path(__file__).resolve().parent.parent / "controller_examples.py"
    out = tmp_path / "c.nc"
    assert main(["swarm", "--n", "2", "--periods", "2", "--phi", "0.75pi", "--steps", "20",
                 "--controller", f"{examples}:pi_law", "--law-param", "ki=0.1,0.3", "--out", str(out)]) == 0
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["z"].dims == ("t", "robot") and ds.attrs["controller"] == "pi_law"
        assert ds.attrs["law_params"] == '{"ki": [0.1, 0.3]}'
    assert main(["swarm", "--n", "2", "--periods", "2", "--phi", "1", "--steps", "5", "--law", "pid",
                 "--law-param", "kq=1", "--out", str(tmp_path / "b.nc")]) == 2
    assert "kq" in capsys.readouterr().err
    assert main(["swarm", "--n", "2", "--periods", "2", "--phi", "1", "--steps", "5", "--law", "pid",
                 "--controller", f"{examples}:pi_law", "--out", str(tmp_path / "b.nc")]) == 2
    assert "not both" in capsys.readouterr().err
    assert not (tmp_path / "b.nc").exists()


def test_swarm_sensors_from_the_command_line(tmp_path):
    out = tmp_path / "s.nc"
    assert main(["swarm", "--n", "6", "--periods", "2", "--phi", "0.75pi", "--placement", "random", "--seed", "4",
                 "--steps", "20", "--sensor", "noise=0.05,dropout=0.1", "--sensor", "mount=1.1,phi=0.4,R=5.5,delay=2",
                 "--out", str(out)]) == 0
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["reading"].shape == (21, 6, 2) and ds.attrs["seed"] == 4 and '"delay": 2' in ds.attrs["sensors"]
    assert main(["swarm", "--n", "2", "--periods", "3", "--phi", "1", "--steps", "2", "--sensor", "noise=-1",
                 "--out", str(tmp_path / "b.nc")]) == 2
