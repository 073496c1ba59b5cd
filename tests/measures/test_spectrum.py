"""The saltation-matrix Lyapunov spectrum of the event-located flow: its checks and its naive twin."""

import math

import numpy as np
import pytest

from wallchaos import config
from wallchaos.measures.lyapunov import lyapunov_exponent
from wallchaos.measures.spectrum import finite_difference_spectrum, lyapunov_spectrum
from wallchaos.model.params import ParameterError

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


def test_sliding_runs_and_bad_laws_are_refused():
    """A smooth law's run that slides is refused (its kernel records no pieces); bang_bang,
    whose kernel does, is measured (tests/measures/test_spectrum_sliding.py); a controller
    is refused by name."""
    with pytest.raises(ParameterError, match="slides"):
        lyapunov_spectrum("square", phi=0.9 * math.pi, t_max=300)
    with pytest.raises(ParameterError, match="events"):
        lyapunov_spectrum("sawtooth", phi=1.0, t_max=300, law="pid")
