"""The saltation-matrix Lyapunov spectrum of the event-located flow: its checks and its naive twin."""

import math

import numpy as np
import pytest

from wallchaos import config
from wallchaos.measures.lyapunov import lyapunov_exponent
from wallchaos.measures.spectrum import finite_difference_spectrum, lyapunov_spectrum
from wallchaos.model.params import DEFAULTS, TRANSIENT, ParameterError

# Runs that never slide, with switches every few steps (sawtooth 19π/64: 41 in T = 300).
STABLE = [("sawtooth", "19/64pi"), ("triangle", "0.3pi"), ("sine", "0.4pi"), ("sawtooth", "15/16pi")]


@pytest.mark.parametrize("wall, phi", STABLE)
def test_spectrum_matches_the_finite_difference_twin(wall, phi):
    """The same QR on the finite-difference Jacobian of the method's own grid step (Python)."""
    res = lyapunov_spectrum(wall, phi=phi, dt=0.05, t_max=400)
    twin = finite_difference_spectrum(wall, phi=phi, dt=0.05, t_max=400)
    assert res.switches > 20 and res.mismatches == 0
    assert (np.abs(res.exponents - twin) <= 2e-3 + 5e-3 * np.abs(twin)).all(), (res.exponents, twin)


@pytest.mark.parametrize("wall, phi", STABLE[:3])
def test_sum_is_the_mean_phase_volume_change_and_one_exponent_is_zero(wall, phi):
    res = lyapunov_spectrum(wall, phi=phi, dt=0.025, t_max=3000)
    # divergence ∫ tr J dt plus Σ log|det S| at the switches, per unit time
    assert res.sum == pytest.approx(res.divergence, rel=1e-3)
    lam = res.exponents
    assert abs(lam[0]) < 1e-3 and lam[1] < -0.1    # the flow direction, then the attracting ones
    two = lyapunov_exponent(wall, phi=phi, dt=0.025, t_max=3000, method="events")
    assert lam[1] == pytest.approx(two.transverse, rel=0.05)


def test_chaotic_largest_exponent_agrees_with_two_trajectories():
    """Sawtooth 121π/128 (the paper's full chaos): λ1 > 0 within 5 % of the two-trajectory estimate."""
    res = lyapunov_spectrum("sawtooth", phi="121/128pi", dt=0.05, t_max=3000)
    two = lyapunov_exponent("sawtooth", phi="121/128pi", dt=0.05, t_max=3000, method="events")
    lam = res.exponents
    assert lam[0] > config.LYAP_ZERO and lam[0] == pytest.approx(two.flow, rel=0.05)
    assert abs(lam[1]) < 1e-3 and res.sum == pytest.approx(res.divergence, rel=1e-3)


def test_the_sum_converges_with_the_step():
    """At Δt = 0.1 the RK4 tangent map of the strongly attracting direction is off (λ3 Δt ≈ −0.3):
    the sum misses the divergence by 0.4 %; at Δt = 0.025 by under 1e-4."""
    gaps = [abs(r.sum / r.divergence - 1) for r in
            (lyapunov_spectrum("sawtooth", phi="19/64pi", dt=dt, t_max=1500) for dt in (0.1, 0.025))]
    assert gaps[1] < gaps[0] / 50 and gaps[1] < 1e-4


def test_a_controller_is_refused():
    """A controller has no held field to linearise: refused by name (bang_bang's sliding is
    measured in tests/measures/test_spectrum_sliding.py, the smooth laws' below)."""
    with pytest.raises(ParameterError, match="events"):
        lyapunov_spectrum("sawtooth", phi=1.0, t_max=300, law="pid")


# Smooth-law runs that slide (the ray slide: a vertex held on an edge ray), periodic:
# (wall, Φ) and their time on the slides at Δt = 0.05, T = 600 (measured 87.9, 24.7 and
# 155.0). The square at 3π/32 passes a corner where the kernel chatters between an edge
# crossing and the next segment (F → M → F, M of no length) every slide: without that
# chatter's projection its "zero" exponent read +0.36.
SLIDING = [("square", "1/4pi", 50.0), ("triangle", "3/16pi", 10.0), ("square", "3/32pi", 100.0)]


@pytest.mark.parametrize("wall, phi, slid", SLIDING)
def test_a_smooth_law_run_that_slides_is_measured_through_its_recorded_pieces(wall, phi, slid):
    """(λ1, λ2, −inf): the flow's zero, and the attracting exponent within 5 % of the
    two-trajectory λ⊥ (measured 2e-7, 5e-4 and 1.5e-3 apart); every recomputed piece ends
    where the kernel's next one starts."""
    res = lyapunov_spectrum(wall, phi=phi, dt=0.05, t_max=600)
    two = lyapunov_exponent(wall, phi=phi, dt=0.05, t_max=600, method="events")
    lam = res.exponents
    assert res.sliding_time > slid and res.sliding_entries > 10 and res.mismatches == 0
    assert lam[2] == -math.inf and res.divergence == -math.inf and "Filippov sliding" in res.measurement
    assert abs(lam[0]) < 1e-3 and lam[1] < -0.1 and res.has_flow_zero and "NOT" not in res.measurement
    assert lam[1] == pytest.approx(two.transverse, rel=0.05)


def test_a_chaotic_smooth_law_run_that_slides():
    """The square at 0.9π is chaotic and slides (two entries in T = 600): λ1 > 0 within 5 %
    of the two-trajectory estimate (measured 0.002 % apart), λ2 the flow's zero."""
    res = lyapunov_spectrum("square", phi=0.9 * math.pi, dt=0.05, t_max=600)
    two = lyapunov_exponent("square", phi=0.9 * math.pi, dt=0.05, t_max=600, method="events")
    lam = res.exponents
    assert res.sliding_entries > 0 and res.mismatches == 0 and lam[2] == -math.inf
    assert lam[0] > config.LYAP_ZERO and lam[0] == pytest.approx(two.flow, rel=0.05)
    assert abs(lam[1]) < 1e-3


@pytest.mark.parametrize("wall, phi", STABLE[:3])
def test_the_recorded_pieces_give_the_reconstructed_spectrum_where_nothing_slides(wall, phi):
    """Two tangent maps built independently: through the kernel's recorded pieces (the one a
    sliding run takes) and through pieces this module locates again on the sensor (a run
    that does not slide); on runs that do not slide they give the same exponents."""
    from wallchaos.measures.spectrum import _recorded_result, _setup
    d = DEFAULTS
    _w, prm, geo, n, n_renorm, n_skip = _setup(wall, phi, d["y0"], d["theta0"], d["v"], d["alpha"], d["R"], d["r"],
                                               0.05, None, 400, "linear", TRANSIENT, config.LYAP_RENORM)
    rec = _recorded_result(prm, geo, n_renorm, n_skip, n, d["y0"], d["theta0"], "linear")
    res = lyapunov_spectrum(wall, phi=phi, dt=0.05, t_max=400)
    assert rec.sliding_time == 0.0 and rec.mismatches == 0 and rec.switches > 20 and res.switches > 20
    assert np.abs(rec.exponents - res.exponents).max() < 1e-6 + 1e-4 * np.abs(res.exponents).max()
    assert rec.divergence == pytest.approx(res.divergence, rel=1e-6)


def test_a_run_through_pieces_beyond_rk4s_stability_says_so():
    """Square π/16 reaches the corner where a slide on a vertex meets the line of a segment
    through it, and some edge-crossing pieces there are cut at the stiff floor with
    τ|∂θ̇/∂θ| beyond RK4's stability interval (6 measured in T = 600): the method's orbit is
    not the flow's there, and the measurement says so (λ2 −0.920 against the two-trajectory
    −0.734 at this Δt, −0.951 and −0.906 at Δt = 0.025 and 0.0125, measured)."""
    res = lyapunov_spectrum("square", phi="pi/16", dt=0.05, t_max=600)
    assert res.sliding_entries > 10 and res.unstable > 0
    assert "beyond RK4's stability interval" in res.measurement and "not the flow's" in res.measurement


@pytest.mark.parametrize("wall", ["square", "triangle"])
def test_stiff_edge_pieces_have_their_tangent_followed_on_sub_steps(wall):
    """At π/16, Δt = 0.0125 the orbit passes the corner where a slide's exit hands over to an
    edge crossing near its pole; one RK4 sub-step of such a piece has a tangent map that grows
    ~9× where the flow's contracts (its stages meet the field's steep part). Followed on
    sub-steps (τ|∂θ̇/∂θ| <= 0.25 each) the spectrum has the flow's zero and the two-trajectory
    λ⊥ (measured 0.8 % and 0.2 % apart); on the kernel's one sub-step λ1 read +0.096 and +0.051."""
    res = lyapunov_spectrum(wall, phi="pi/16", dt=0.0125, t_max=600)
    two = lyapunov_exponent(wall, phi="pi/16", dt=0.0125, t_max=600, method="events")
    assert res.refined > 0 and res.chatters > 0 and res.has_flow_zero and abs(res.exponents[0]) < 1e-3
    assert res.exponents[1] == pytest.approx(two.transverse, rel=0.05)


def test_a_spectrum_without_the_flows_zero_says_it_is_not_the_flows():
    """The check every flow's spectrum passes (an exponent zero along the flow), in words (no
    run of the scan in docs/flow.md trips it now; the two cases that did are above)."""
    from wallchaos.measures.spectrum import FLOW_ZERO, SpectrumResult
    good = SpectrumResult(np.array([2e-4, -0.4, -math.inf]), -math.inf, 100.0, 10, 0, sliding_time=5.0)
    bad = SpectrumResult(np.array([0.36, -0.57, -math.inf]), -math.inf, 100.0, 10, 0, sliding_time=5.0)
    assert good.has_flow_zero and "NOT" not in good.measurement and good.flow_exponent == 2e-4
    assert not bad.has_flow_zero and bad.flow_exponent == 0.36 and abs(bad.flow_exponent) > FLOW_ZERO
    assert "NOT THE FLOW'S" in bad.measurement and "two-trajectory" in bad.measurement
