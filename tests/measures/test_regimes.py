"""Regime maps through run_grid: consistency with the exponent, records, chunking, files."""

import math
import pickle

import numpy as np
import pytest
import xarray as xr

from wallchaos import config
from wallchaos.measures import regimes as Rg
from wallchaos.measures.lyapunov import batch_lyapunov
from wallchaos.measures.periods import CHAOTIC, REGIMES
from wallchaos.model.params import ParameterError
from wallchaos.sweep import RECORDS, run_grid
from wallchaos.sweep.grid import compute_runs, grid_runs

# Φ values (×π/64) of the bifurcation diagrams that are clearly regular or clearly chaotic.
CASES = {"square": [4, 20, 40, 53, 57, 60, 63], "sawtooth": [10, 30, 54, 61, 62], "triangle": [20, 35, 59, 60]}


@pytest.mark.parametrize("wall", sorted(CASES))
def test_regimes_agree_with_the_exponent_sign(wall):
    """Chaotic by the section series (no period, 0–1 test K >= 0.5) <=> λ⊥ > 0, for three initial states."""
    phis = np.array(CASES[wall]) / 64 * math.pi
    ds = Rg.regime_map(wall, phi=phis, y0=[-2.0, -3.0, -4.0])
    np.testing.assert_array_equal(ds["regime"].values, ds["regime_series"].values)   # nothing disputed here
    chaotic = ds["regime_series"].values == CHAOTIC
    assert chaotic.any() and (~chaotic).any()
    np.testing.assert_array_equal(chaotic, ds["lyapunov_transverse"].values > config.LYAP_ZERO)
    np.testing.assert_array_equal(chaotic, ds["lyapunov"].values > config.LYAP_ZERO)
    assert (ds["lyapunov_map"].values[chaotic] > 0).all()


def test_regime_map_layout():
    ds = Rg.regime_map("sawtooth", phi=["10/64pi", "54/64pi"], y0=[-2.0, -3.0], t_max=600)
    assert ds["regime"].dims == ("phi", "y0") and ds["y"].dims == ("phi", "y0", "point")
    assert ds["regime"].attrs["flag_meanings"].split()[2] == "fixed_point"
    assert ds["lyapunov"].attrs["units"] == "1/time" and ds["lyapunov_map"].attrs["units"] == "1/crossing"
    assert ds.attrs["period_tol"] == config.PERIOD_TOL
    np.testing.assert_allclose(ds["phi"].values, np.array([10, 54]) / 64 * math.pi)


def test_lyapunov_record_is_the_batch_kernel():
    phis = np.pi * np.array([0.2, 0.93])
    ds = run_grid("square", axes={"phi": phis, "y0": [-2.0, -4.0]}, t_max=500, records=("lyapunov",))
    ref = batch_lyapunov("square", phi=phis, y0=[-2.0, -4.0], outer=True, t_max=500)
    np.testing.assert_array_equal(ds["lyapunov"].values.ravel(), ref["lyapunov"].values)
    np.testing.assert_array_equal(ds["lyapunov_transverse"].values.ravel(), ref["lyapunov_transverse"].values)


def test_records_are_module_level_and_picklable():
    for name in ("regime", "lyapunov"):
        fn = RECORDS[name].compute
        assert fn.__module__ == "wallchaos.measures.regimes"
        assert pickle.loads(pickle.dumps(fn)) is fn


def test_records_do_not_depend_on_the_chunking():
    """A chunk of runs gives the same record values as the whole grid (what a Dask worker sees)."""
    runs, _, _ = grid_runs({"phi": np.pi * np.array([0.1, 0.6, 0.95]), "y0": [-2.0, -3.0]})
    steps = np.full(6, 4000, np.int64)
    kw = dict(records=("regime", "lyapunov"), transient=0.3, max_points=400)
    whole = compute_runs("triangle", runs, steps, **kw)
    for part in (slice(0, 2), slice(2, 6)):
        sub = {k: v[part] for k, v in runs.items()}
        got = compute_runs("triangle", sub, steps[part], **kw)
        for name, (_, arr) in got.items():
            np.testing.assert_array_equal(arr, whole[name][1][part], err_msg=name)


def test_reclassify_with_another_tolerance():
    """At a tiny tolerance the step-locked long period of the square at Φ = 3π/64 shows (22)."""
    ds = Rg.regime_map("square", phi=["3/64pi"], y0=[-2.0], lyapunov=False)
    assert REGIMES[int(ds["regime"][0, 0])] == "fixed point"
    fine = Rg.regime_map("square", phi=["3/64pi"], y0=[-2.0], lyapunov=False, period_tol=1e-9)
    assert int(fine["period"][0, 0]) == 22 and fine.attrs["period_tol"] == 1e-9
    again = Rg.reclassify(ds, period_tol=1e-9)
    assert int(again["period"][0, 0]) == 22


def test_write_regime_map(tmp_path):
    ds = Rg.regime_map("square", phi=["pi/4", "15/16pi"], y0=[-2.0], t_max=400)
    Rg.write_regime_map(ds, tmp_path / "m.nc")
    Rg.write_regime_map(ds, tmp_path / "m.csv")
    back = xr.open_dataset(tmp_path / "m.nc")
    np.testing.assert_array_equal(back["regime"].values, ds["regime"].values)
    back.close()
    header = (tmp_path / "m.csv").read_text().splitlines()[0].split(",")
    assert header == Rg.REGIME_COLUMNS[:-2]        # switches and sliding_segments: events runs only
    table = np.loadtxt(tmp_path / "m.csv", delimiter=",", skiprows=1)
    assert table.shape == (2, len(header))
    np.testing.assert_allclose(table[:, header.index("lyapunov")], ds["lyapunov"].values.ravel())


@pytest.mark.parametrize("kw, pattern", [
    (dict(phi=[]), "non-empty"),
    (dict(phi=[1.0], period_tol=-1.0), "period_tol must be > 0"),
    (dict(phi=[1.0], max_period=0), "max_period must be a positive integer"),
    (dict(phi=[1.0], transient=1.5), r"transient must be in \[0, 1\)"),
    (dict(phi=[1.0], t_max=1.0), "too short"),
])
def test_validation(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        Rg.regime_map("square", **{"t_max": 100, **kw})


def test_progress_in_blocks_gives_the_same_map():
    phis = math.pi * np.arange(1, 7) / 6
    plain = Rg.regime_map("square", phi=phis, y0=[-2.0, -3.0], t_max=300)
    shown = Rg.regime_map("square", phi=phis, y0=[-2.0, -3.0], t_max=300, progress=True)
    xr.testing.assert_identical(plain, shown)
