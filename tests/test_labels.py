"""xarray's conventions on every result: units and long names, a time index, crossing numbers, the version.

Walks every public producer with small inputs (wallchaos.labels applies the labels in one
place; this checks that nothing escapes it), then the time index of ``simulate`` in use.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import wallchaos as wc
from wallchaos.labels import ATTRIBUTE_UNITS, VARIABLES, label, unlabelled
from wallchaos.measures import (attractor_paths, basins_of_attraction, batch_lyapunov, bifurcation,
                                bifurcation_points, cobweb, lyapunov_settings, poincare, r_sweep, regime_map,
                                trajectory, wall_profiles)
from wallchaos.model.params import RUN_PARAMETERS
from wallchaos.sweep.api import run_grid

PHI = 0.9

PRODUCERS = {
    "simulate": lambda: wc.simulate("square", phi=PHI, steps=50),
    "simulate_every": lambda: wc.simulate("square", phi=PHI, steps=50, every=5),
    "section": lambda: wc.section("square", phi=PHI, steps=500),
    "forward": lambda: wc.forward(wc.section("square", phi=PHI, steps=500)),
    "batch_section": lambda: wc.batch_section("square", phi=[PHI, 1.0], steps=500),
    "bifurcation": lambda: bifurcation("sawtooth", phi_count=3, y0=[-2.0], t_max=60),
    "bifurcation_theta": lambda: bifurcation("sawtooth", value="theta", phi_count=2, y0=[-2.0], t_max=60),
    "cobweb": lambda: cobweb("sawtooth", phi=PHI, steps=600),
    "cobweb_log": lambda: cobweb("sawtooth", phi=PHI, steps=600, log_shift=10.0),
    "trajectory": lambda: trajectory("sawtooth", phi=PHI, steps=300),
    "r_sweep": lambda: r_sweep("sawtooth", phi=PHI, r=[2.0, 3.0], steps=50),
    "attractor_paths": lambda: attractor_paths("square", phi=[PHI], y0=[-2.0], t_max=10),
    "poincare": lambda: poincare("square", phi=PHI, y0=[-2.0], t_max=60),
    "wall_profiles": lambda: wall_profiles(),
    "regime_map": lambda: regime_map("square", phi=[PHI, 1.0], y0=[-2.0], t_max=60),
    "basins": lambda: basins_of_attraction("square", phi=PHI, y0=[-2.0, -1.5], theta0=[0.0], t_max=60),
    "bifpoints_scan": lambda: bifurcation_points("square", phi=[0.8, 0.9], y0=-2.0, t_max=60,
                                                 precision=0.05).scan_dataset(),
    "batch_lyapunov": lambda: batch_lyapunov("square", phi=[PHI], t_max=60),
    "lyapunov_settings": lambda: lyapunov_settings("square", phi=PHI, d0=(1e-8,), renorm=(1.0,), t_max=60),
    "swarm": lambda: wc.swarm("square", n=3, phi=PHI, steps=300),
    "run_grid": lambda: run_grid("square", axes={"phi": [PHI, 1.0]}, t_max=60,
                                 records=("section", "final", "regime", "lyapunov")),
}


@pytest.fixture(scope="module")
def results():
    return {name: make() for name, make in PRODUCERS.items()}


@pytest.mark.parametrize("name", list(PRODUCERS))
def test_every_variable_and_coordinate_has_units_and_long_name(results, name):
    ds = results[name]
    assert ds.variables, name
    assert unlabelled(ds) == [], f"{name}: no units/long_name on {unlabelled(ds)}"
    for var_name, var in ds.variables.items():
        assert var.attrs["units"] and var.attrs["units"] != "unknown", (name, var_name)
        assert var.attrs["long_name"], (name, var_name)
    assert ds.attrs["wallchaos_version"] == wc.__version__


@pytest.mark.parametrize("name", list(PRODUCERS))
def test_parameter_attributes_carry_their_units(results, name):
    ds = results[name]
    for key, units in ATTRIBUTE_UNITS.items():
        if key in ds.attrs and np.isscalar(ds.attrs[key]) and not isinstance(ds.attrs[key], str):
            assert ds.attrs[f"{key}_units"] == units, (name, key)
    # and no units for a parameter that is not there
    assert all(k[:-6] in ds.attrs for k in ds.attrs if k.endswith("_units")), name


def test_run_parameters_of_a_simulation_have_their_units(results):
    attrs = results["simulate"].attrs
    for k in RUN_PARAMETERS:
        assert attrs[f"{k}_units"] == VARIABLES[k][0]
    assert attrs["phi_units"] == "rad" and attrs["v_units"] == "length/time"


def test_label_keeps_a_producers_own_attributes_and_drops_stale_units():
    ds = xr.Dataset({"x": ("t", [1.0]), "mystery": ("t", [2.0])}, coords={"t": [0.0]},
                    attrs={"r_units": "length", "phi": 0.5})
    ds["x"].attrs["long_name"] = "my x"
    label(ds, mystery=("1", "a pure number"))
    assert ds["x"].attrs == {"long_name": "my x", "units": "length"}
    assert ds["mystery"].attrs == {"units": "1", "long_name": "a pure number"}
    assert ds["t"].attrs["units"] == "time"
    assert "r_units" not in ds.attrs and ds.attrs["phi_units"] == "rad"
    assert unlabelled(xr.Dataset({"q": ("n", [1])})) == ["q"]


def test_unlabelled_names_a_variable_without_units():
    ds = wc.simulate("square", phi=PHI, steps=5)
    del ds["x"].attrs["units"]
    assert unlabelled(ds) == ["x"]


# --- simulate's time index ------------------------------------------------------------------


def test_simulate_time_is_an_index_coordinate_in_time_units():
    traj = wc.simulate("square", phi=PHI, steps=40, dt=0.25)
    assert traj["x"].dims == ("t",) and "t" in traj.indexes
    np.testing.assert_array_equal(traj["t"].values, np.arange(41) * 0.25)
    assert traj["t"].attrs["units"] == "time" and traj["t"].attrs["long_name"] == "time"
    assert traj.sel(t=5.0)["x"].item() == traj["x"].values[20]
    assert traj.sel(t=5.1, method="nearest")["x"].item() == traj["x"].values[20]
    assert traj.sel(t=slice(2.0, 3.0)).sizes["t"] == 5
    mid = traj.interp(t=[1.125])
    np.testing.assert_allclose(mid["x"].values, [(traj["x"].values[4] + traj["x"].values[5]) / 2], rtol=0,
                               atol=1e-15)


def test_every_keeps_the_kept_times():
    traj = wc.simulate("square", phi=PHI, steps=100, every=7)
    np.testing.assert_array_equal(traj["t"].values, np.arange(0, 101, 7) * 0.1)
    full = wc.simulate("square", phi=PHI, steps=100)
    np.testing.assert_array_equal(traj["x"].values, full["x"].values[::7])
    assert traj.sel(t=traj["t"].values[3])["x"].item() == full["x"].values[21]


def test_coarsen_is_the_resample_of_a_float_time_index():
    # resample needs a datetime/timedelta index; on t in time units coarsen averages blocks
    # (docs/vocabulary.md), and a timedelta view of t makes resample itself work.
    traj = wc.simulate("square", phi=PHI, steps=99, dt=0.1)
    means = traj["x"].coarsen(t=10, boundary="trim").mean()
    np.testing.assert_allclose(means.values, traj["x"].values[:100].reshape(10, 10).mean(axis=1), rtol=1e-15)
    np.testing.assert_allclose(means["t"].values, np.arange(10) + 0.45, rtol=1e-12)
    as_td = traj.assign_coords(t=pd.to_timedelta(traj["t"].values, unit="s"))
    per_unit = as_td["x"].resample(t="1s").mean()
    np.testing.assert_allclose(per_unit.values, means.values, rtol=1e-12)


def test_plotting_draws_against_t():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj = wc.simulate("square", phi=PHI, steps=30, every=3)
    fig, ax = plt.subplots()
    try:
        (line,) = traj["x"].plot(ax=ax)
        np.testing.assert_array_equal(line.get_xdata(), traj["t"].values)
        np.testing.assert_array_equal(line.get_ydata(), traj["x"].values)
        assert ax.get_xlabel() == "time [time]"
        assert "x position" in ax.get_ylabel() and "[length]" in ax.get_ylabel()
    finally:
        plt.close(fig)


# --- section crossings ----------------------------------------------------------------------


def test_section_crossings_are_numbered_from_zero(results):
    sec = results["section"]
    np.testing.assert_array_equal(sec["crossing"].values, np.arange(sec.sizes["crossing"]))
    assert sec.sizes["crossing"] > 0
    batch = results["batch_section"]
    np.testing.assert_array_equal(batch["crossing"].values, np.arange(batch.sizes["crossing"]))
    np.testing.assert_array_equal(batch["run"].values, [0, 1])
    one = wc.run_section(batch, 1)
    np.testing.assert_array_equal(one["crossing"].values, np.arange(int(batch["count"][1])))
    np.testing.assert_array_equal(one["y"].values, batch["y"].values[int(batch["first"][1]):])
    fwd = results["forward"]
    # forward() keeps each crossing's number in the whole section
    np.testing.assert_array_equal(sec["y"].sel(crossing=fwd["crossing"]).values, fwd["y"].values)
    sw = results["swarm"]
    np.testing.assert_array_equal(sw["crossing"].values, np.arange(sw.sizes["crossing"]))
    assert sw.sizes["crossing"] > 0 and sw["x"].dims == ("t", "robot")


# --- the version ----------------------------------------------------------------------------


def test_cli_version_is_the_recorded_version(tmp_path):
    out = subprocess.run([sys.executable, "-m", "wallchaos", "--version"], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == f"wallchaos {wc.__version__}"
    path = tmp_path / "run.nc"
    subprocess.run([sys.executable, "-m", "wallchaos", "simulate", "--phi", "0.9", "--steps", "20", "--out",
                    str(path)], check=True, capture_output=True)
    with xr.open_dataset(path) as ds:
        assert ds.attrs["wallchaos_version"] == out.split()[1] == wc.__version__
        assert ds["x"].dims == ("t",) and ds["t"].attrs["units"] == "time"
        assert unlabelled(ds) == []


def test_written_tables_are_labelled(tmp_path, results):
    from wallchaos.measures import write_bifurcation_points

    res = bifurcation_points("square", phi=[0.8, 0.9], y0=-2.0, t_max=60, precision=0.05)
    path = tmp_path / "points.nc"
    write_bifurcation_points(res, path)
    with xr.open_dataset(path) as ds:
        assert unlabelled(ds) == [] and ds.attrs["wallchaos_version"] == wc.__version__


@pytest.mark.parametrize("suffix", [".zarr", ".store"])
def test_sweep_stores_are_labelled_when_opened(tmp_path, suffix):
    from wallchaos.sweep import open_store

    location = str(tmp_path / f"grid{suffix}")
    kw = dict(axes={"phi": [PHI, 1.0], "y0": [-2.0, -1.5]}, t_max=60, records=("section", "final", "regime"))
    ran = run_grid("square", store=location, chunk_runs=2, **kw)
    opened = open_store(location)
    for ds in (ran, opened):
        assert unlabelled(ds) == [] and ds.attrs["wallchaos_version"] == wc.__version__
    assert opened["y"].attrs["long_name"] == "y at forward section crossings"
    assert opened.attrs["R_units"] == "length" and "phi_units" not in opened.attrs  # phi is an axis here


def test_files_the_cli_writes_are_labelled(tmp_path):
    from wallchaos.cli import main

    runs = {
        "lyapunov.nc": ["lyapunov", "--phi", "pi/4", "--t-max", "100", "--renorm", "2", "--section-map-count", "20",
                        "--figure", str(tmp_path / "l.svg")],
        "section.nc": ["section", "--phi", "0.9", "--steps", "500"],
        "regimes.nc": ["regimes", "--phi-count", "4", "--y0", "-2", "--t-max", "100", "--no-lyapunov"],
    }
    for name, argv in runs.items():
        assert main(argv + ["--out", str(tmp_path / name)]) == 0, name
        with xr.open_dataset(tmp_path / name) as ds:
            assert unlabelled(ds) == [], (name, unlabelled(ds))
            assert ds.attrs["wallchaos_version"] == wc.__version__
