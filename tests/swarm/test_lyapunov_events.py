"""The swarm's exponent with event-located steps (swarm_lyapunov(..., method="events")): against
the single robot's events exponent, robots out of reach, the plain events run, its own settings,
and the records and study that carry it."""

import math

import numpy as np
import pytest

from wallchaos import config
from wallchaos.measures.lyapunov import lyapunov_exponent
from wallchaos.measures.swarm import SwarmRecord
from wallchaos.swarm.lyapunov import default_d0, swarm_lyapunov
from wallchaos.swarm.run import swarm

CHAOTIC = 60 * math.pi / 64
#: Three robots that see each other and the wall (tests/swarm/test_events.py's clusters).
CLUSTER = dict(n=3, periods=3, x0=[0.0, 1.2, 2.9], y0=[-2.0, -2.6, -1.7])


@pytest.mark.parametrize("wall, phi", [("square", CHAOTIC), ("triangle", 0.3 * math.pi)])
def test_one_robot_is_the_single_robots_events_exponent_bit_for_bit(wall, phi):
    # both from their default d0 (1e-4 with events), and from the fixed step's 1e-8 given
    for d0 in (None, config.LYAP_D0):
        ds = swarm_lyapunov(wall, n=1, phi=phi, x0=[0.0], y0=[-2.0], t_max=400, transverse=True, method="events",
                            d0=d0)
        one = lyapunov_exponent(wall, phi=phi, t_max=400, method="events", d0=d0)
        assert ds.attrs["d0"] == one.d0 == (config.LYAP_EVENTS_D0 if d0 is None else d0)
        assert float(ds.lyapunov[0]) == one.flow
        assert float(ds.lyapunov_transverse[0]) == one.transverse
    # (the same event steps, the same renormalisations: a moved copy senses afresh in both)
    assert ds.attrs["method"] == "events" and "event-located" in ds.attrs["estimator"]
    assert int(ds.switches[0]) > 0


def test_robots_out_of_reach_give_the_largest_of_their_events_exponents():
    kw = dict(n=2, periods=300, phi=[CHAOTIC, 0.15 * math.pi], x0=[0.0, 1500.0], y0=[-2.0, -2.0], t_max=600)
    ds = swarm_lyapunov("square", method="events", **kw)
    single = [lyapunov_exponent("square", phi=p, x0=x, y0=-2.0, t_max=600, method="events").flow
              for p, x in zip(kw["phi"], kw["x0"])]
    assert single[0] > 0.05 and abs(single[1]) < 5e-3
    assert float(ds.lyapunov[0]) == pytest.approx(max(single), rel=1e-3)
    assert float(ds.share[0, 0]) > 0.99
    assert int(ds.cluster_steps[0]) == 0  # never a cluster of two: both robots ran the single robot's step


def test_a_cluster_that_sees_itself_runs_the_plain_events_run_and_its_settings_do_not_matter():
    kw = dict(phi=CHAOTIC, dt=0.025, t_max=300, method="events", **CLUSTER)
    vals = [float(swarm_lyapunov("square", d0=d0, **kw).lyapunov[0]) for d0 in (1e-6, 1e-8)]
    ds = swarm_lyapunov("square", **kw)
    run = swarm("square", every=100, **kw)
    # the reference is the plain run: the same located switches, slides and cluster steps
    for k in ("switches", "unlocated_switches", "sliding_segments", "cluster_steps"):
        assert int(ds[k][0]) == int(run[k].sum()), k
    assert int(ds.cluster_steps[0]) > 0 and int(ds.sliding_segments[0]) > 0
    # chaotic, and the same exponent from separations 100 times apart (no noise floor of the steps)
    assert min(vals) > 0.03
    assert abs(vals[0] - vals[1]) <= 0.02 * abs(vals[1]), vals


def test_the_events_default_d0_gives_the_dense_swarms_exponent_at_every_step():
    # the study's dense swarm at π/2 (16 robots on 4 periods): from d0 = 1e-4 (the events
    # default) Δt = 0.1 and 0.025 agree (0.27 and 0.25); from 1e-8 the event steps' errors that
    # are not smooth in the state kick the two trajectories apart (1.04 at Δt = 0.1)
    kw = dict(n=16, periods=4, phi=math.pi / 2, t_max=200, placement="random", seed=0, members=4, method="events")
    coarse, fine = (swarm_lyapunov("square", dt=dt, **kw) for dt in (0.1, 0.025))
    assert coarse.attrs["d0"] == fine.attrs["d0"] == config.LYAP_EVENTS_D0 == default_d0("events")
    assert default_d0("rk4") == config.LYAP_D0
    assert swarm_lyapunov("square", **{**kw, "method": "rk4", "t_max": 20}).attrs["d0"] == config.LYAP_D0
    assert coarse.attrs["lyapunov_mean"] > 0.1
    assert coarse.attrs["lyapunov_mean"] == pytest.approx(fine.attrs["lyapunov_mean"], rel=0.15)
    kicked = swarm_lyapunov("square", dt=0.1, d0=1e-8, **kw)
    assert kicked.attrs["lyapunov_mean"] > 2 * coarse.attrs["lyapunov_mean"]


def test_members_in_parallel_and_one_after_another_agree_bit_for_bit(monkeypatch):
    kw = dict(phi=CHAOTIC, dt=0.05, t_max=120, method="events", members=3, transverse=True, seed=4,
              **CLUSTER)
    par = swarm_lyapunov("square", **kw)
    monkeypatch.setattr(config, "SWARM_PARALLEL_MIN", 1)  # members one after another, clusters on the threads
    ser = swarm_lyapunov("square", **kw)
    for k in ("lyapunov", "lyapunov_transverse", "participation", "switches", "cluster_steps"):
        np.testing.assert_array_equal(par[k].values, ser[k].values, err_msg=k)
    assert len(set(par.lyapunov.values)) == 3


def test_the_swarm_record_integrates_with_the_grids_method():
    rec = SwarmRecord(n=3, periods=2, members=1, every=50)
    p = dict(wall="square", phi=CHAOTIC, v=1.0, alpha=1.0, R=4.0, r=3.0, dt=0.05, theta0=0.0)
    ev = rec.one(p, 2000, "linear", 0.3, "events")
    rk = rec.one(p, 2000, "linear", 0.3, "rk4")
    direct = swarm_lyapunov("square", n=3, periods=2, placement="random", seed=0, phi=CHAOTIC, dt=0.05,
                            steps=2000, method="events")
    assert ev["swarm_lyapunov"] == float(direct.lyapunov[0])
    assert ev["swarm_lyapunov"] != rk["swarm_lyapunov"]
