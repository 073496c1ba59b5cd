"""A swarm's set-up: every bad input refused before any work, naming the parameter and its range."""

import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.model import walls
from wallchaos.model.params import ParameterError
from wallchaos.swarm import build_setup, run_setup

ARENA = walls.polygon([(-8, -6), (8, -6), (8, 6), (-8, 6)], name="box")


@pytest.mark.parametrize("kw, match", [
    (dict(n=0), r"n must be an integer >= 1, got 0"),
    (dict(n=-3), r"n must be an integer >= 1"),
    (dict(n=2.5), r"n must be an integer >= 1"),
    (dict(n=4, radius=-0.1), r"radius must be >= 0, got -0.1 \(robot 0\)"),
    (dict(n=4, radius=[0.1, 0.2, -1.0, 0.1]), r"radius must be >= 0, got -1.0 \(robot 2\)"),
    (dict(n=4, periods=1, R=4.0, radius=1.0), r"periods: .*L = 10.*must exceed 2\(R \+ radius\) = 10.*periods >= 2"),
    (dict(n=4, phi=0.0), r"phi must be in \(0, pi\]"),
    (dict(n=4, phi=[1.0, 1.0, 4.0, 1.0]), r"phi must be in \(0, pi\], got 4.0 \(robot 2\)"),
    (dict(n=4, r=5.0), r"r must be in \[0, R\], got 5.0"),
    (dict(n=4, v=0.0), r"v must be > 0"),
    (dict(n=4, alpha=[1, 1, 1]), r"alpha must be one value or a list of n = 4 values, got 3"),
    (dict(n=3, x0=[0, 1, 2], y0=[-2, -2]), r"y0 must be one value or a list of n = 3 values, got 2"),
    (dict(n=3, x0=[0, math.nan, 2], y0=-2.0), r"x0 must be a finite number, got nan \(robot 1\)"),
    (dict(n=3, theta0=math.inf), r"theta0 must be a finite number"),
    (dict(n=3, R=[4, math.inf, 4]), r"R must be a finite number, got inf \(robot 1\)"),
    (dict(n=3, dt=0.0), r"dt must be > 0"),
    (dict(n=3, every=0), r"every must be a positive integer"),
    (dict(n=3, steps=10, t_max=5), r"either steps or t_max"),
    (dict(n=3, repulsion=-1.0), r"repulsion must be > 0"),
    (dict(n=3, placement="grid"), r"placement must be one of even, random, explicit"),
    (dict(n=3, placement="random", x0=1.0), r"placement 'random' chooses x0 and y0 itself"),
    (dict(n=3, placement="explicit"), r"placement 'explicit' needs x0"),
    (dict(n=3, periods=0), r"periods must be an integer >= 1"),
    (dict(n=3, phi=("gauss", 0, 1)), r"phi: a distribution is"),
    (dict(n=3, radius=("uniform", 1, 0)), r"radius: uniform bounds"),
    (dict(n=3, phi=None), r"phi .* is required"),
    (dict(), r"n \(the number of robots, >= 1\) is required"),
])
def test_refused_before_any_work(kw, match):
    args = dict(phi=1.0, steps=5)
    args.update(kw)
    with pytest.raises(ParameterError, match=match):
        build_setup("square", **args)


def test_arena_refusals():
    with pytest.raises(ParameterError, match=r"robot 1 at \(9, 0\) is outside arena 'box'"):
        build_setup(ARENA, n=2, phi=1.0, x0=[0.0, 9.0], y0=[0.0, 0.0], steps=5)
    with pytest.raises(ParameterError, match=r"placement 'even' needs a periodic wall"):
        build_setup(ARENA, n=2, phi=1.0, placement="even", steps=5)
    with pytest.raises(ParameterError, match=r"periods applies to a periodic wall"):
        build_setup(ARENA, n=2, phi=1.0, periods=3, steps=5)


def test_csv_refusals(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("x0,speed\n1,2\n")
    with pytest.raises(ParameterError, match=r"unknown column\(s\) \['speed'\]"):
        build_setup("square", params=bad, phi=1.0, steps=5)
    bad.write_text("x0,phi\n1,abc\n")
    with pytest.raises(ParameterError, match=r"line 2, column phi: not a number"):
        build_setup("square", params=bad, steps=5)
    ok = tmp_path / "ok.csv"
    ok.write_text("x0,phi\n1,0.5\n2,0.5\n")
    with pytest.raises(ParameterError, match=r"has 2 robot rows but n = 3"):
        build_setup("square", params=ok, n=3, steps=5)
    with pytest.raises(ParameterError, match=r"phi is given both as a keyword and as a column"):
        build_setup("square", params=ok, phi=1.0, steps=5)
    with pytest.raises(ParameterError, match=r"no such CSV file"):
        build_setup("square", params=tmp_path / "none.csv", phi=1.0, steps=5)


def test_bad_output_refused_before_work(tmp_path):
    with pytest.raises(ParameterError, match=r"must end in one of .nc, .csv"):
        wc.swarm("square", n=2, phi=1.0, steps=5, out=tmp_path / "a.txt")
    with pytest.raises(ParameterError, match=r"output folder"):
        wc.swarm("square", n=2, phi=1.0, steps=5, out=tmp_path / "missing" / "a.nc")
    assert not list(tmp_path.iterdir())


def test_failed_run_leaves_no_file(tmp_path, monkeypatch):
    from wallchaos.swarm import run as run_module  # noqa: F401 (the module, for patching)
    import sys

    mod = sys.modules["wallchaos.swarm.run"]

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(mod, "run_chunk", boom)
    with pytest.raises(KeyboardInterrupt):
        wc.swarm("square", n=2, phi=1.0, steps=5, out=tmp_path / "a.nc")
    assert not list(tmp_path.iterdir())


def test_defaults_and_attributes():
    s = build_setup("square", n=9, phi="0.75pi")
    assert s.periods == 3 and s.ring_length == 30.0 and s.steps == 30000 and s.placement == "even"
    assert (s.robots["radius"] == 0.25).all() and (s.robots["R"] == 4.0).all()
    ds = run_setup(build_setup("flat", n=2, phi=1.0, steps=3))
    assert ds.attrs["n_robots"] == 2 and ds.attrs["wall"] == "flat" and ds["s"].attrs["units"] == "length"
    assert np.array_equal(ds["t"].values, [0.0, 0.1, 0.2, 0.30000000000000004])
