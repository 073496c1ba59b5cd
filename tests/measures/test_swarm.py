"""Swarms as sweep records: the record against a direct computation, maps by run_grid, resuming a store."""

import math

import numpy as np
import pytest

from wallchaos.measures.swarm import SWARM_OUTPUTS, default_swarm_record, SwarmRecord, swarm_map, swarm_record
from wallchaos.model.params import ParameterError
from wallchaos.swarm.lyapunov import swarm_lyapunov
from wallchaos.sweep import run_grid
from wallchaos.sweep.records import BUILTIN_RECORDS, RECORDS

PHI = [0.5 * math.pi, 60 * math.pi / 64]


def test_builtin_swarm_record_is_listed_and_loads():
    assert "swarm" in BUILTIN_RECORDS
    assert RECORDS["swarm"].compute is default_swarm_record


def test_record_matches_a_direct_computation():
    name = swarm_record(n=3, periods=1, members=2, seed=4)
    ds = run_grid("square", axes={"phi": PHI}, t_max=60, records=("lyapunov", name))
    assert set(SWARM_OUTPUTS) <= set(ds.data_vars)
    for j, phi in enumerate(PHI):
        direct = swarm_lyapunov("square", n=3, periods=1, phi=phi, t_max=60, placement="random", seed=4, members=2)
        assert float(ds.swarm_lyapunov[j]) == direct.attrs["lyapunov_mean"]
        assert 1 / 3 - 1e-12 <= float(ds.participation[j]) <= 1 + 1e-12
    assert np.isfinite(ds.lyapunov).all()  # the lone robot at the same parameters


def test_map_resumes_from_its_store(tmp_path):
    kw = dict(phi=PHI, n=(1, 2), spread=(0.0, 0.2), periods=1, t_max=40, store=tmp_path / "maps")
    first = swarm_map("square", **kw)
    assert first.swarm_lyapunov.dims == ("n", "spread", "phi")
    assert list(first["density"].values) == [1.0, 2.0]
    # a lone robot's "swarm" exponent is its own: the n = 1 row at spread 0 is finite; spreads move only n > 1
    again = swarm_map("square", **kw)  # every chunk is in the store: read back, bitwise the same
    for v in SWARM_OUTPUTS:
        np.testing.assert_array_equal(first[v].values, again[v].values)


def test_map_runs_at_its_step():
    m = swarm_map("square", phi=PHI[:1], n=(2,), periods=1, dt=0.05, t_max=30)
    direct = swarm_lyapunov("square", n=2, periods=1, phi=PHI[0], dt=0.05, t_max=30, placement="random", seed=0)
    assert float(m.swarm_lyapunov[0, 0, 0]) == direct.attrs["lyapunov_mean"] and m.attrs["dt"] == 0.05
    default = swarm_map("square", phi=PHI[:1], n=(2,), periods=1, t_max=30)
    assert float(default.swarm_lyapunov[0, 0, 0]) != direct.attrs["lyapunov_mean"]


def test_spread_draws_around_the_run_value():
    rec = SwarmRecord(n=50, spread=0.4, spread_of="r", seed=1)
    r = np.array(rec.robots({"phi": 1.0, "v": 1.0, "alpha": 1.0, "R": 4.0, "r": 3.0})["r"])
    assert r.min() >= 2.8 and r.max() <= 3.2 and r.std() > 0.05


def test_bad_settings_are_refused():
    with pytest.raises(ParameterError, match="spread_of"):
        SwarmRecord(spread_of="alpha")
    with pytest.raises(ParameterError, match="n"):
        SwarmRecord(n=0)
    with pytest.raises(ParameterError, match=r"d0 must be in \(0, 1\), got 2"):
        SwarmRecord(d0=2.0)
    # a setting left to its method (d0 None) is not in the name: the stores made before it keep theirs
    assert "d0" not in SwarmRecord().name and "d0=1e-06" in SwarmRecord(d0=1e-6).name
    with pytest.raises(ParameterError, match="spread"):
        swarm_map("square", phi=PHI, spread=(-1.0,))
    with pytest.raises(ParameterError, match=r"dt must be in \(0, inf\), got -0.1"):
        swarm_map("square", phi=PHI, dt=-0.1)


def test_map_on_dask_is_the_embedded_map():
    pytest.importorskip("distributed")
    kw = dict(phi=PHI, n=(2,), periods=1, t_max=30)
    dask = swarm_map("square", workers=1, **kw)
    here = swarm_map("square", **kw)
    for v in SWARM_OUTPUTS + ("lyapunov",):
        np.testing.assert_array_equal(dask[v].values, here[v].values)
