"""``method`` through run_grid, sweeps (TOML key), the chaos functions and the CLI."""

import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.measures import basins_of_attraction, bifurcation, poincare, regime_map, trajectory
from wallchaos.measures.lyapunov import batch_lyapunov, section_map_lyapunov
from wallchaos.measures.spectrum import finite_difference_spectrum
from wallchaos.model.params import ParameterError
from wallchaos.sweep import open_store, run_grid, run_sweep

PHIS = [0.3 * math.pi, 19 / 64 * math.pi]


def test_run_grid_events_equals_batch_section_and_records_switches():
    ds = run_grid("sawtooth", axes={"phi": PHIS, "y0": [-2.0]}, t_max=300, method="events",
                  records=("section", "lyapunov"), transient=0.0)
    ref = wc.batch_section("sawtooth", phi=PHIS, y0=-2.0, t_max=300, method="events")
    assert ds.attrs["method"] == "events" and "located" in ds.attrs["integrator"]
    np.testing.assert_array_equal(ds["switches"].values[:, 0], ref["switches"].values)
    np.testing.assert_array_equal(ds["sliding_segments"].values[:, 0], ref["sliding_segments"].values)
    for j in range(2):
        sel = (ref["run_index"].values == j) & (ref["direction"].values == 1)
        got = ds["y"].values[j, 0]
        np.testing.assert_array_equal(got[np.isfinite(got)], ref["y"].values[sel])
    lam = batch_lyapunov("sawtooth", phi=PHIS, y0=-2.0, t_max=300, transient=0.0, method="events")
    np.testing.assert_array_equal(ds["lyapunov_transverse"].values[:, 0], lam["lyapunov_transverse"].values)
    rk = run_grid("sawtooth", axes={"phi": PHIS}, t_max=300)
    assert rk.attrs["method"] == "rk4" and "switches" not in rk


def test_bang_bang_with_events_runs_on_grids_and_is_refused_by_the_finite_difference_twin_naming_it():
    # run_grid's runs go through the Filippov-sliding kernel (docs/flow.md) ...
    g = run_grid("square", axes={"phi": [0.6, 1.0]}, t_max=100, law="bang_bang", method="events")
    b = wc.batch_section("square", phi=[0.6, 1.0], t_max=100, law="bang_bang", method="events")
    np.testing.assert_array_equal(g["switches"].values.ravel(), b["switches"].values)
    np.testing.assert_array_equal(g["y_final"].values.ravel(), b["y_final"].values)
    # ... the spectrum's finite-difference twin holds the reference's motion, meaningless on a
    # slide, and says so (the regime map, the exponents and the section map take it:
    # tests/measures/test_lyapunov_sliding.py).
    with pytest.raises(ParameterError, match="bang_bang"):
        finite_difference_spectrum("square", phi=1.0, t_max=10.0, law="bang_bang")


def test_toml_sweep_with_events_resumes_into_the_same_store(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('t_max = 200\nmethod = "events"\nrecords = ["section", "final"]\n[[walls]]\ntype = "triangle"\n'
                    '[axes]\nphi = [0.9, 1.4]\ny0 = [-2.0, -3.0]\n')
    run_sweep(spec, tmp_path / "store", chunk_runs=1, progress=False)
    ds = open_store(tmp_path / "store")
    assert ds.attrs["method"] == "events" and (ds["switches"].values > 0).all()
    whole = run_grid("triangle", axes={"phi": [0.9, 1.4], "y0": [-2.0, -3.0]}, t_max=200, method="events")
    np.testing.assert_array_equal(ds["switches"].values, whole["switches"].values)
    np.testing.assert_array_equal(ds["y_final"].values, whole["y_final"].values)


def test_chaos_functions_take_the_method():
    rm = regime_map("sawtooth", phi=PHIS, y0=[-2.0], t_max=600, method="events")
    assert rm.attrs["method"] == "events" and (rm["switches"].values > 0).all()
    assert (rm["lyapunov_transverse"].values < 0).all()
    assert rm.attrs["lyapunov_d0"] == 1e-4  # the events exponents' d0; the fixed step's below
    assert regime_map("sawtooth", phi=PHIS[:1], y0=[-2.0], t_max=100).attrs["lyapunov_d0"] == 1e-8
    bif = bifurcation("sawtooth", phi=PHIS, y0=[-2.0], t_max=300, method="events")
    assert bif.attrs["method"] == "events"
    assert poincare("square", phi=[1.0], y0=[-2.0], t_max=300, method="events").attrs["method"] == "events"
    b = basins_of_attraction("square", phi=2.4, y0=[-2.0, -3.0], theta0=[0.0], t_max=300, method="events")
    assert b.sizes["y0"] == 2
    tr = trajectory("sawtooth", phi=PHIS[1], t_max=100, method="events")
    assert tr.attrs["method"] == "events" and tr.sizes["crossing"] > 0
    ev = section_map_lyapunov("sawtooth", phi=PHIS[1], n=200, method="events")
    rk = section_map_lyapunov("sawtooth", phi=PHIS[1], n=200)
    assert ev.exponent < 0 and abs(ev.exponent - rk.exponent) < 0.1 * abs(rk.exponent)

