"""The two-trajectory exponents of the bang-bang law's Filippov flow (``method="events"``).

The compiled kernel (``measures.lyapunov._benettin_sliding``) against its plain-Python twin
(``naive_sliding.two_trajectory``: the same method, the sliding kernel's steps driven one by
one from Python), against an independent estimate (the saltation-matrix spectrum of the
variational equations, ``measures.spectrum``), and through ``batch_lyapunov``, the regime
map, a TOML sweep's exponent records and the CLI (tests/cli/test_method.py).
"""

import math

import numpy as np
import pytest

import naive_sliding
import wallchaos as wc
from wallchaos.measures import lyapunov_spectrum, regime_map
from wallchaos.measures.lyapunov import batch_lyapunov, lyapunov_exponent, section_map, section_map_lyapunov
from wallchaos.measures.periods import REGIMES
from wallchaos.sweep import open_store, run_sweep

BB = dict(law="bang_bang", method="events")


@pytest.mark.parametrize("wall, phi", [("sawtooth", 0.3 * math.pi),   # law slides on s = r, 93 % of the time
                                       ("square", 0.2 * math.pi)])    # ray slides and stepped-over corners too
def test_kernel_equals_its_python_twin(wall, phi):
    res = lyapunov_exponent(wall, phi=phi, dt=0.05, t_max=200, **BB)
    flow = naive_sliding.two_trajectory(wall, phi=phi, dt=0.05, t_max=200)
    trans = naive_sliding.two_trajectory(wall, phi=phi, dt=0.05, t_max=200, transverse=True)
    # The same arithmetic in the same order: equal but for the summation of the logarithms.
    assert res.flow == pytest.approx(flow, rel=1e-12, abs=1e-15)
    assert res.transverse == pytest.approx(trans, rel=1e-12, abs=1e-15)
    assert res.transverse < -0.3 and abs(res.flow) < 1e-2 and res.collapsed == 0  # 140 time units measured


def test_exponents_agree_with_the_saltation_spectrum_and_the_batch_with_the_single_run():
    """Periodic orbits that slide part of the time (λ⊥ against the spectrum's λ2) and a chaotic
    one that slides 12 % of the time (λ and λ⊥ against λ1), T = 1500, Δt = 0.05. Measured here:
    −0.552334 / −0.552335, −0.079946 / −0.079934, and 0.142322 (λ), 0.142120 (λ⊥) / 0.142330."""
    phis = [0.3 * math.pi, 21 / 32 * math.pi, 19 / 32 * math.pi]
    walls = ["sawtooth", "square", "sawtooth"]
    for j, (wall, phi) in enumerate(zip(walls, phis)):
        ds = batch_lyapunov(wall, phi=[phi], dt=0.05, t_max=1500, **BB)
        sp = lyapunov_spectrum(wall, phi=phi, dt=0.05, t_max=1500, law="bang_bang")
        lam1, lam2, lam3 = sp.exponents
        assert lam3 == -math.inf
        trans = float(ds["lyapunov_transverse"].values[0])
        if j < 2:
            assert trans < -0.05 and trans == pytest.approx(lam2, rel=0.01), (wall, phi, trans, sp.exponents)
            assert abs(float(ds["lyapunov"].values[0])) < 1e-3
        else:
            assert lam1 > 0.05 and trans == pytest.approx(lam1, rel=0.05), (trans, sp.exponents)
            assert float(ds["lyapunov"].values[0]) == pytest.approx(lam1, rel=0.05)
        # The reference is the sliding kernel's own run: the counts are batch_section's.
        sec = wc.batch_section(wall, phi=[phi], dt=0.05, t_max=1500, **BB)
        assert int(ds["switches"].values[0]) == int(sec["switches"].values[0]) > 0
        assert int(ds["sliding_segments"].values[0]) == int(sec["sliding_segments"].values[0]) > 0
        assert ds.attrs["method"] == "events" and ds.attrs["control_law"] == "bang_bang"
        if j == 0:
            one = lyapunov_exponent(wall, phi=phi, dt=0.05, t_max=1500, **BB)
            assert one.transverse == trans and one.flow == float(ds["lyapunov"].values[0])


def test_regime_map_and_sweep_records_take_the_filippov_flow(tmp_path):
    phis = [0.3 * math.pi, 19 / 32 * math.pi]
    rm = regime_map("sawtooth", phi=phis, y0=[-2.0], t_max=1500, dt=0.05, **BB)
    names = [REGIMES[int(c)] for c in rm["regime"].values.ravel()]
    lam = rm["lyapunov_transverse"].values.ravel()
    assert names[0] != "chaotic" and rm["period"].values.ravel()[0] >= 1 and lam[0] < -0.3
    assert names[1] == "chaotic" and lam[1] > 0.05
    assert (rm["switches"].values > 0).all() and rm.attrs["method"] == "events"
    spec = tmp_path / "s.toml"
    spec.write_text('t_max = 300\nmethod = "events"\nlaw = "bang_bang"\nrecords = ["regime", "lyapunov"]\n'
                    '[[walls]]\ntype = "sawtooth"\n[axes]\nphi = [0.9424777960769379]\ny0 = [-2.0]\n'
                    '[fixed]\ndt = 0.05\n')
    run_sweep(spec, tmp_path / "store", progress=False)
    got = open_store(tmp_path / "store")
    ref = batch_lyapunov("sawtooth", phi=[0.3 * math.pi], y0=-2.0, dt=0.05, t_max=300, **BB)
    np.testing.assert_array_equal(got["lyapunov_transverse"].values.ravel(), ref["lyapunov_transverse"].values)


@pytest.mark.parametrize("wall, phi, tol", [("sawtooth", 0.3 * math.pi, 1e-8),   # measured 2.7e-10
                                            ("sine", 0.2 * math.pi, 1e-5)])       # 8.5e-7: slides throughout
def test_section_map_follows_the_filippov_flow(wall, phi, tol):
    """An iterate restarts at (0, y, θ) with the motion sensed there, so it differs from the
    long run's next crossing by the restarted step grid and, mid-slide, by the slide's level
    (the long run keeps the level it entered on, ~1e-6 off s = r on the sine; a restart flies
    back onto s = r first). Its exponent per unit time is the flow's λ⊥ (−0.55220 / −0.55233
    and −0.41202 / −0.41204 measured)."""
    sec = wc.section(wall, phi=phi, dt=0.05, t_max=300, **BB)
    m = section_map(wall, phi=phi, dt=0.05, **BB)
    y, th = sec["y"].values, sec["theta"].values
    for j in range(10):
        p, t = m([y[j], th[j]])
        assert abs(p[0] - y[j + 1]) < tol and abs(math.remainder(p[1] - th[j + 1], 2 * math.pi)) < tol, j
        assert t == pytest.approx(sec["t"].values[j + 1] - sec["t"].values[j], abs=1e-6)
    sm = section_map_lyapunov(wall, phi=phi, dt=0.05, n=600, **BB)
    lam = lyapunov_exponent(wall, phi=phi, dt=0.05, t_max=1000, **BB)
    assert sm.left_at is None and sm.per_time == pytest.approx(lam.transverse, rel=0.01)
