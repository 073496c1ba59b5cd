"""``wallchaos swarm-study``: a tiny study end to end (files, report verdicts), and bad input."""

import numpy as np
import pytest

from wallchaos.cli import main
from wallchaos.model.params import ParameterError
from wallchaos.paper import swarm_study

#: A study small enough for a test (the presets' shape, far fewer runs and frames).
TINY = swarm_study.StudySettings(t_max=30.0, members=3, n=(1, 2, 4), periods=2, spreads=(0.0, 0.2), map_phi=2,
                                 map_n=(1, 2), map_t_max=20.0, map_members=1, window=5.0, anim_t=5.0)


def test_tiny_study_writes_figures_data_and_report(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(swarm_study, "QUICK", TINY)
    out = tmp_path / "study"
    rc = main(["swarm-study", "--quick", "--out", str(out), "--members", "2", "--no-progress"])
    assert rc == 0
    names = {p.name for p in out.iterdir()}
    for stem in ("exponent_density", "exponent_spread", "finite_time", "participation", "regime_maps",
                 "order_parameters"):
        assert {stem + ".png", stem + ".svg"} <= names
    assert {"exponent_scan.nc", "map_density.nc", "map_spread.nc", "swarm_study.md", "swarm_study.html",
            "swarm_pi_2.gif", "swarm_60pi_64.gif"} <= names
    text = (out / "swarm_study.md").read_text()
    assert "## Rules" in text and "| question | answer | numbers |" in text
    html = (out / "swarm_study.html").read_text()
    assert "data:image/png;base64," in html and 'src="exponent_density.png"' not in html
    printed = capsys.readouterr().out
    assert "q1:" in printed and "q4:" in printed


def test_the_study_runs_with_located_switches(tmp_path, monkeypatch):
    import xarray as xr

    monkeypatch.setattr(swarm_study, "QUICK", TINY)
    out = tmp_path / "study"
    assert main(["swarm-study", "--quick", "--out", str(out), "--members", "2", "--no-progress",
                 "--method", "events"]) == 0
    text = (out / "swarm_study.md").read_text()
    assert "integration: event-located RK4" in text and "switches; " in text
    # the events default separation, and no warning
    assert "Δt = 0.1; exponents from a separation d0 = 0.0001;" in text and "not to be trusted" not in text
    with xr.open_dataset(out / "map_density.nc") as m, xr.open_dataset(out / "exponent_scan.nc") as scan:
        assert m.attrs["method"] == "events" and m.attrs["d0"] == scan.attrs["d0"] == 1e-4
        assert (scan["switches"].values > 0).all() and (scan["unlocated_switches"].values >= 0).all()


def test_the_step_reaches_every_run(tmp_path, monkeypatch):
    import xarray as xr

    from wallchaos.swarm.lyapunov import swarm_lyapunov

    monkeypatch.setattr(swarm_study, "QUICK", TINY)
    out = tmp_path / "study"
    assert main(["swarm-study", "--quick", "--out", str(out), "--members", "2", "--no-progress", "--dt", "0.05"]) == 0
    assert "Δt = 0.05; exponents from a separation d0 = 1e-08;" in (out / "swarm_study.md").read_text()
    with xr.open_dataset(out / "exponent_scan.nc") as scan, xr.open_dataset(out / "map_density.nc") as m, \
            xr.open_dataset(out / "order_periodic.nc") as op:
        assert scan.attrs["dt"] == 0.05
        # the lone robot's exponent is the one at Δt = 0.05, not at the default step
        direct = swarm_lyapunov("square", n=1, periods=TINY.periods, phi=swarm_study.PHI_PERIODIC, dt=0.05,
                                t_max=TINY.t_max, placement="random", seed=TINY.seed, members=2)
        assert float(scan.swarm_lyapunov_mean[0, 0]) == pytest.approx(float(direct["lyapunov"].mean()), abs=1e-12)
        assert m.attrs["dt"] == 0.05
        # the order parameters are recorded at the default step's times (every 20 steps of 0.05)
        assert np.allclose(np.diff(op["t"].values), 1.0)


def test_the_events_report_warns_below_its_separation(tmp_path, monkeypatch):
    import xarray as xr

    monkeypatch.setattr(swarm_study, "QUICK", TINY)
    out = tmp_path / "study"
    assert main(["swarm-study", "--quick", "--out", str(out), "--members", "2", "--no-progress",
                 "--method", "events", "--dt", "0.05", "--d0", "1e-8", "--t-max", "15", "--map-t-max", "10"]) == 0
    text = (out / "swarm_study.md").read_text()
    assert "switches; " in text and "Δt = 0.05; exponents from a separation d0 = 1e-08;" in text
    assert "not to be trusted" in text and "leave --d0 to its default" in text
    with xr.open_dataset(out / "exponent_scan.nc") as scan, xr.open_dataset(out / "map_density.nc") as m:
        assert scan.attrs["d0"] == m.attrs["d0"] == 1e-8


@pytest.mark.parametrize("args, match", [(["--t-max", "-1"], "t_max"), (["--members", "0"], "members"),
                                         (["--dt", "0"], "dt must be > 0, got 0"),
                                         (["--dt", "25"], "dt must be below the finite-time window 20, got 25"),
                                         (["--d0", "1"], "d0 must be in (0, 1), got 1")])
def test_bad_input_exits_2(tmp_path, capsys, args, match):
    assert main(["swarm-study", "--quick", "--out", str(tmp_path / "x"), *args]) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_an_unknown_method_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["swarm-study", "--quick", "--out", str(tmp_path / "x"), "--method", "euler"])
    assert exc.value.code == 2 and "--method" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    with pytest.raises(ParameterError, match="method must be one of rk4, events, got 'euler'"):
        swarm_study.run_study(tmp_path / "y", settings=TINY, method="euler", progress=False)
    assert not (tmp_path / "y").exists()


def test_out_must_be_a_folder(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("")
    assert main(["swarm-study", "--quick", "--out", str(f), "--t-max", "30", "--members", "2"]) == 2
    assert "folder" in capsys.readouterr().err
