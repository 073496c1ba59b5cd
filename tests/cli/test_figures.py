"""The figure subcommands: each writes its figure and data; bad input exits 2 and writes nothing."""

import shutil

import numpy as np
import pytest
import xarray as xr
from PIL import Image

from wallchaos.cli import main

RUNS = {
    "trajectory": ["trajectory", "--wall", "sawtooth", "--phi", "19/64pi", "--t-max", "50"],
    "trajectory_one": ["trajectory", "--wall", "square", "--phi", "pi/4", "--steps", "300", "--kind", "x_theta",
                       "--no-mod", "--transient", "0.5"],
    "cobweb": ["cobweb", "--wall", "sawtooth", "--phi", "19/64pi", "--t-max", "300", "--log-shift", "2.65"],
    "bifurcation": ["bifurcation", "--wall", "triangle", "--value", "theta", "--phi-count", "6", "--phi-min",
                    "pi/2", "--phi-max", "pi", "--y0", "-1", "-2.5", "--t-max", "100", "--color-by-y0"],
    "poincare": ["poincare", "--wall", "square", "--phi", "3pi/4", "pi", "--y0", "-2", "-3", "--t-max", "100"],
    "walls": ["walls", "--walls", "square", "sawtooth", "--periods", "3"],
}


CASES = [(name, ".png") for name in RUNS] + [("trajectory", ".svg"), ("bifurcation", ".svg"),
                                             ("trajectory", ".pdf"), ("bifurcation", ".pdf")]


@pytest.mark.parametrize("name, suffix", CASES)
def test_figure_commands_write_figure_and_data(tmp_path, name, suffix):
    out = tmp_path / f"fig{suffix}"
    assert main([*RUNS[name], "--out", str(out)]) == 0
    assert out.stat().st_size > 1000
    with xr.open_dataset(tmp_path / "fig.nc") as ds:
        assert ds.attrs["figure"] and ds.attrs["caption"]


def test_bifurcation_command_records_its_grid(tmp_path):
    assert main([*RUNS["bifurcation"], "--out", str(tmp_path / "b.png"), "--data", str(tmp_path / "d.nc")]) == 0
    with xr.open_dataset(tmp_path / "d.nc") as ds:
        np.testing.assert_allclose(ds["phi"].values, np.linspace(np.pi / 2, np.pi, 6))
        np.testing.assert_allclose(ds["y0"].values, [-1.0, -2.5])
        assert ds.attrs["value"] == "theta" and ds.attrs["t_max"] == 100


def test_animate_writes_a_gif(tmp_path):
    out = tmp_path / "robot.gif"
    assert main(["animate", "--wall", "square", "--phi", "pi/4", "--steps", "60", "--stride", "10",
                 "--out", str(out)]) == 0
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 7
    assert (tmp_path / "robot.nc").is_file()


@pytest.mark.skipif(shutil.which("ffmpeg") is not None, reason="ffmpeg is installed here")
def test_mp4_without_ffmpeg_is_refused(tmp_path, capsys):
    assert main(["animate", "--phi", "1", "--steps", "20", "--out", str(tmp_path / "a.mp4")]) == 2
    assert "needs ffmpeg" in capsys.readouterr().err and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, message", [
    (["trajectory", "--phi", "0", "--steps", "10"], "phi must be in (0, pi]"),
    (["trajectory", "--phi", "1", "--steps", "10", "--transient", "1.5"], "transient must be in [0, 1)"),
    (["trajectory", "--phi", "1", "--steps", "10", "--wall", "hexagon"], "unknown wall 'hexagon'"),
    (["cobweb", "--wall", "sawtooth", "--phi", "19/64pi", "--t-max", "300", "--log-shift", "2.6"],
     "log_shift c = 2.6"),
    (["cobweb", "--phi", "1", "--steps", "10", "--log-shift", "nan"], "log_shift must be a finite number"),
    (["bifurcation", "--phi-count", "0"], "phi_count must be a positive integer"),
    (["bifurcation", "--phi-count", "4", "--phi-min", "2", "--phi-max", "1"], "phi_max must be >= phi_min"),
    (["bifurcation", "--phi-count", "4", "--t-max", "-5"], "t_max must be > 0"),
    (["bifurcation", "--phi-count", "4", "--transient", "1"], "transient must be in [0, 1)"),
    (["bifurcation", "--phi-count", "4", "--y0", "-1", "-1"], "y0 values must be distinct"),
    (["bifurcation", "--phi-count", "4", "--r", "9"], "r must be in [0, R]"),
    (["poincare", "--phi", "4", "--t-max", "10"], "phi must be in (0, pi]"),
    (["walls", "--walls", "zigzag"], "unknown wall 'zigzag'"),
    (["walls", "--periods", "0"], "periods must be > 0"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "fig.png"
    assert main([*args, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("out, message", [
    ("fig.jpg", "must end in one of .png, .svg, .pdf"),
    ("missing/fig.png", "does not exist"),
])
def test_bad_figure_path(tmp_path, capsys, out, message):
    assert main([*RUNS["walls"], "--out", str(tmp_path / out)]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, message", [
    (["--steps", "20", "--out", "a.png"], "must end in one of .gif, .mp4"),
    (["--steps", "20", "--out", "a.gif", "--fps", "0"], "fps must be > 0"),
    (["--steps", "5000", "--out", "a.gif", "--stride", "1"], "more than 3000"),
])
def test_bad_animation_input(tmp_path, capsys, args, message):
    args = [str(tmp_path / a) if a.startswith("a.") else a for a in args]
    assert main(["animate", "--phi", "1", *args]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_reproduce_refuses_a_file_as_folder(tmp_path, capsys):
    f = tmp_path / "f"
    f.write_text("")
    assert main(["reproduce", "--quick", "--out", str(f)]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_redraw_command(tmp_path, capsys):
    assert main([*RUNS["walls"], "--out", str(tmp_path / "w.png")]) == 0
    assert main(["redraw", str(tmp_path / "w.nc")]) == 0
    assert (tmp_path / "w.svg").is_file()
    assert main(["redraw", str(tmp_path / "none.nc")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_mp4_goes_through_ffmpeg(tmp_path, monkeypatch):
    """A stand-in ffmpeg that checks the raw frames it is piped and writes the file it is told to."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    fake = bindir / "ffmpeg"
    fake.write_text("#!/bin/sh\n"
                    "for last; do :; done\n"
                    "n=$(wc -c | tr -d ' ')\n"
                    "[ \"$n\" -gt 0 ] || exit 3\n"
                    "printf 'mp4 %s' \"$n\" > \"$last\"\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bindir}:{__import__('os').environ['PATH']}")
    out = tmp_path / "robot.mp4"
    assert main(["animate", "--phi", "1", "--steps", "30", "--stride", "10", "--dpi", "40", "--out", str(out)]) == 0
    text = out.read_text()
    assert text.startswith("mp4 ") and int(text.split()[1]) % 3 == 0  # whole RGB frames were piped
    assert (tmp_path / "robot.nc").is_file() and not list(tmp_path.glob("*.part"))
