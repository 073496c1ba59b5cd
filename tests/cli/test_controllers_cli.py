"""--controller, --law-param, --sensor and --seed on the command line: results, attributes, refusals (exit 2)."""

from pathlib import Path

import numpy as np
import xarray as xr

from wallchaos.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "controller_examples.py"


def test_simulate_with_a_controller_file_parameters_sensors_and_seed(tmp_path):
    out = tmp_path / "run.nc"
    assert main(["simulate", "--wall", "square", "--phi", "0.3pi", "--steps", "200", "--controller",
                 f"{EXAMPLES}:pi_law", "--law-param", "ki=0.5", "--sensor", "noise=0.01,quantum=0.01",
                 "--seed", "9", "--out", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["controller"] == "pi_law" and ds.attrs["controller_source"].endswith("pi_law")
        assert ds.attrs["law_params"] == '{"ki": 0.5}' and ds.attrs["seed"] == 9 and '"noise": 0.01' in ds.attrs["sensors"]


def test_section_with_a_controller_is_the_built_in_law(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["section", "--wall", "square", "--phi", "0.3pi", "--steps", "3000", "--out", str(a)]) == 0
    assert main(["section", "--wall", "square", "--phi", "0.3pi", "--steps", "3000", "--controller",
                 f"{EXAMPLES}:linear_copy", "--out", str(b)]) == 0
    assert np.array_equal(np.loadtxt(a, delimiter=",", skiprows=1), np.loadtxt(b, delimiter=",", skiprows=1))


def test_bad_controllers_exit_2_naming_the_problem(tmp_path, capsys):
    out = tmp_path / "x.nc"
    base = ["simulate", "--wall", "square", "--phi", "0.3pi", "--steps", "10", "--out", str(out)]
    cases = [(["--controller", f"{tmp_path}/missing.py:f"], "does not exist"),
             (["--controller", f"{EXAMPLES}:pi_law", "--law-param", "kp=1"], "no parameter 'kp'"),
             (["--controller", f"{EXAMPLES}:pi_law", "--law-param", "ki"], "NAME=VALUE"),
             (["--controller", f"{EXAMPLES}:nan_at_start"], "omega = nan"),
             (["--sensor", "delay=-1"], "sensor delay"),
             (["--controller", f"{EXAMPLES}:linear_copy", "--law", "saturated"], "not both"),
             (["--specialise"], "give --controller")]
    for extra, message in cases:
        assert main(base + extra) == 2, extra
        assert message in capsys.readouterr().err, extra
    assert not out.exists()


def test_simulate_specialised_is_the_same_run(tmp_path):
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    base = ["simulate", "--wall", "square", "--phi", "19/64pi", "--steps", "3000", "--controller",
            f"{EXAMPLES}:linear_copy"]
    assert main(base + ["--out", str(a)]) == 0
    assert main(base + ["--specialise", "--out", str(b)]) == 0
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        for v in ("x", "y", "theta_unwrapped", "s"):
            assert np.array_equal(da[v].values, db[v].values), v
