"""The swarm's largest exponent: known answers (one robot, robots out of range), settings, the PR twin."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_swarm_order
import wallchaos as wc
from wallchaos.measures.lyapunov import lyapunov_exponent
from wallchaos.model.params import ParameterError
from wallchaos.swarm.lyapunov import confidence_interval, finite_time, participation_ratio, swarm_lyapunov

CHAOTIC = 60 * math.pi / 64


@pytest.mark.parametrize("phi", [CHAOTIC, math.pi / 2])
def test_one_robot_is_the_single_robot(phi):
    ds = swarm_lyapunov("square", n=1, phi=phi, x0=[0.0], y0=[-2.0], t_max=600, transverse=True)
    one = lyapunov_exponent("square", phi=phi, t_max=600)
    assert abs(float(ds.lyapunov[0]) - one.flow) <= 1e-3
    assert abs(float(ds.lyapunov_transverse[0]) - one.transverse) <= 1e-3
    assert float(ds.lyapunov[0]) == one.flow  # in fact bit for bit: the same steps, the same sums
    assert float(ds.participation[0]) == 1.0


def test_robots_out_of_range_give_the_largest_individual_exponent():
    # a chaotic robot and a periodic one, 1500 apart on a ring of 3000: they never meet in 800 time units
    kw = dict(n=2, periods=300, phi=[CHAOTIC, math.pi / 2], x0=[0.0, 1500.0], y0=[-2.0, -2.0], t_max=800)
    assert (wc.swarm("square", every=10, **kw).seen.values < 0).all()
    ds = swarm_lyapunov("square", **kw)
    single = [lyapunov_exponent("square", phi=p, x0=x, y0=-2.0, t_max=800).flow for p, x in
              zip(kw["phi"], kw["x0"])]
    assert single[0] > 0.03 and abs(single[1]) < 5e-3
    assert float(ds.lyapunov[0]) == pytest.approx(max(single), rel=1e-3)
    assert float(ds.share[0, 0]) > 0.99  # the chaotic robot carries the separation
    assert float(ds.participation[0]) == pytest.approx(1.0, abs=0.01)


def test_settings_do_not_change_the_exponent():
    kw = dict(n=6, periods=2, phi=CHAOTIC, t_max=600, placement="random", seed=1, members=2)
    vals = np.array([swarm_lyapunov("square", d0=d0, renorm=tau, **kw).attrs["lyapunov_mean"]
                     for d0, tau in ((1e-10, 1.0), (1e-8, 1.0), (1e-6, 1.0), (1e-8, 0.5), (1e-8, 2.0))])
    assert vals.min() > 0.05
    assert (vals.max() - vals.min()) / vals.mean() <= 0.05, vals


def test_ensemble_interval_and_finite_time():
    ds = swarm_lyapunov("square", n=3, periods=1, phi=CHAOTIC, t_max=200, placement="random", seed=2, members=4)
    assert ds.sizes["member"] == 4 and len(set(ds.lyapunov.values)) == 4
    m, lo, hi = confidence_interval(ds.lyapunov.values)
    assert ds.attrs["lyapunov_mean"] == pytest.approx(m) and lo < m < hi
    ft = finite_time(ds, 20.0)
    # windows cover whole intervals; their mean is the exponent over the windows covered
    k = int(round(20.0 / ds.attrs["renorm"]))
    cover = ds.log_growth.values[:, :ft.sizes["window"] * k].sum(axis=1) / (ft.sizes["window"] * k * ds.attrs["renorm"])
    np.testing.assert_allclose(ft.mean("window").values, cover, rtol=1e-12)
    np.testing.assert_allclose(ds.share.sum("robot").values, 1.0, rtol=1e-9)
    assert ((ds.participation >= 1) & (ds.participation <= 3)).all()
    with pytest.raises(ParameterError, match="window"):
        finite_time(ds, 1e6)


def test_confidence_interval_matches_student_t():
    rng = np.random.default_rng(0)
    v = rng.normal(size=32)
    m, lo, hi = confidence_interval(v)
    t31 = 2.0395134  # Student's t, 0.975 quantile, 31 degrees of freedom
    assert hi - m == pytest.approx(t31 * v.std(ddof=1) / math.sqrt(32), rel=1e-4)
    assert math.isnan(confidence_interval([1.0])[1])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), min_size=1, max_size=12),
       st.booleans())
def test_participation_ratio_matches_naive(rows, zero):
    sep = np.array(rows) * (0.0 if zero else 1.0)
    w = np.empty(len(rows))
    pr, d = participation_ratio(sep, w)
    want, want_w = naive_swarm_order.participation_ratio(sep.tolist())
    assert pr == pytest.approx(want, rel=1e-12, abs=0)
    np.testing.assert_allclose(w, want_w, rtol=1e-12, atol=1e-300)
    assert d == pytest.approx(math.sqrt(float((sep ** 2).sum())), rel=1e-12)


def test_bad_input_is_refused():
    kw = dict(n=2, periods=1, phi=CHAOTIC, t_max=50)
    for bad, match in ((dict(d0=0.0), "d0"), (dict(renorm=-1.0), "renorm"), (dict(members=0), "members"),
                       (dict(transient=1.0), "transient"), (dict(perturbation=[0, 0, 0]), "perturbation"),
                       (dict(perturbation="sideways"), "perturbation"), (dict(t_max=0.5), "too short"),
                       (dict(out="x.nc"), "out")):
        with pytest.raises(ParameterError, match=match):
            swarm_lyapunov("square", **{**kw, **bad})
