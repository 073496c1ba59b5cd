"""``--method rk4|events`` on every command that runs the robot."""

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


def test_events_with_bang_bang_slides_in_simulate_and_in_the_exponent(tmp_path):
    run = tmp_path / "run.nc"
    assert main(["simulate", "--wall", "square", "--phi", "0.2pi", "--steps", "50", "--law", "bang_bang",
                 "--method", "events", "--out", str(run)]) == 0
    assert "sliding" in xr.open_dataset(run)
    # The exponents follow the Filippov flow, the section map's too.
    out = tmp_path / "lyap.nc"
    assert main(["lyapunov", "--wall", "sawtooth", "--phi", "19/32pi", "--t-max", "300", "--dt", "0.05",
                 "--law", "bang_bang", "--method", "events", "--section-map-count", "200", "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds["lyapunov"].values[0] > 0.05 and ds["section_map"].values[0] > 0.3


def test_cli_commands_take_method(tmp_path, capsys):
    out = tmp_path / "reg.nc"
    assert main(["regimes", "--wall", "sawtooth", "--phi-count", "4", "--phi-min", "0.25pi", "--phi-max", "0.5pi",
                 "--y0", "-2", "--t-max", "300", "--method", "events", "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds.attrs["method"] == "events" and "switches" in ds and "regime_series" in ds
    out = tmp_path / "ly.csv"
    assert main(["lyapunov", "--wall", "sawtooth", "--phi", "19/64pi", "--t-max", "300", "--method", "events",
                 "--section-map-count", "50", "--out", str(out)]) == 0
    assert main(["lyapunov", "--wall", "square", "--phi", "1", "--t-max", "300", "--method", "events",
                 "--d0", "0", "--out", str(tmp_path / "bad.csv")]) == 2
    assert "d0" in capsys.readouterr().err and not (tmp_path / "bad.csv").exists()
    out = tmp_path / "bif.nc"
    assert main(["bifurcation", "--wall", "sawtooth", "--phi-count", "8", "--y0", "-2", "--t-max", "200",
                 "--method", "events", "--data", str(out), "--out", str(tmp_path / "bif.png")]) == 0
    assert xr.open_dataset(out).attrs["method"] == "events"


def test_swarm_takes_method_and_refuses_what_events_does_not_integrate(tmp_path, capsys):
    out = tmp_path / "sw.nc"
    args = ["swarm", "--wall", "sawtooth", "--n", "3", "--periods", "3", "--phi", "19/64pi", "--x0", "0,1.2,2.9",
            "--y0=-2,-2.6,-1.7", "--dt", "0.05", "--t-max", "10", "--method", "events", "--out", str(out)]
    assert main(args) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["method"] == "events" and int(ds.switches.sum()) > 0
        assert int(ds.cluster_steps.min()) > 0 and (ds.seen.values >= 0).any()
    bad = tmp_path / "bad.nc"
    assert main(args[:-1] + [str(bad), "--law", "bang_bang"]) != 0
    assert "method 'events'" in capsys.readouterr().err and not bad.exists()
