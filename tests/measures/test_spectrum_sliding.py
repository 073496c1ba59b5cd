"""The Lyapunov spectrum of the bang-bang law's Filippov flow (sliding runs): (λ1, λ2, −inf)
with the closed form on the flat wall, the sum rule where the run slides throughout, the
flow exponent, and λ2 against the two-trajectory estimate (``naive_sliding.two_trajectory``,
the kernel's own steps driven in Python; ``measures.lyapunov`` has no bang-bang variant)."""

import math

import numpy as np
import pytest

import naive_sliding
from wallchaos.measures.spectrum import finite_difference_spectrum, lyapunov_spectrum
from wallchaos.model.params import ParameterError

BB = {"law": "bang_bang"}


def test_flat_wall_slide_has_the_closed_form_spectrum():
    """Parallel to the flat wall at y = −1.5 with r = 1.5 / sin Φ, the whole run slides on the
    left ray's crossing: θ̇ = ω_eq = −v sin θ / (r cos(θ + Φ)) on the surface, so the motion
    along it is neutral (λ1 = 0) and θ relaxes at λ2 = −v / (r cos Φ); the normal direction
    is projected away (λ3 = −inf), and λ1 + λ2 is the area change on the surface."""
    phi = math.pi / 6
    r = 1.5 / math.sin(phi)
    res = lyapunov_spectrum("flat", phi=phi, y0=-1.5, r=r, dt=0.05, t_max=200, **BB)
    lam = res.exponents
    # RK4's multiplier per step is exp(λΔt) to (λΔt)^5/120: relative 1e-9 at λΔt = 0.019
    assert abs(lam[0]) <= 1e-12 and lam[1] == pytest.approx(-1.0 / (r * math.cos(phi)), rel=5e-9)
    assert lam[2] == -math.inf and res.divergence == -math.inf
    # the area change is ∫ tr J dt (the same closed form, to quadrature), the sum the RK4 map's
    assert res.sliding_time == pytest.approx(res.time) and res.area_change == pytest.approx(res.finite_sum, rel=5e-9)
    assert "throughout" in res.measurement and res.mismatches == 0


def test_sum_rule_on_a_run_that_slides_throughout():
    """Sine 0.2π slides all the time after its first entry (18 000 feature changes on the
    surface): λ1 + λ2 = the mean area change on the surface, ∫ tr J dt + Δ log|∇h| over the
    slides plus log|det S| + log(|∇h_G| / |∇h_F|) at the feature changes on it."""
    res = lyapunov_spectrum("sine", phi=0.2 * math.pi, dt=0.05, t_max=1000, **BB)
    assert res.sliding_fraction == 1.0 and res.switches > 1000
    assert math.isfinite(res.area_change)
    assert res.finite_sum == pytest.approx(res.area_change, rel=1e-4)
    assert abs(res.exponents[0]) < 1e-3 and res.exponents[2] == -math.inf


# Periodic orbits that slide part of the time (93 %, 99.6 %, 93 %, 7.8 % of it), with
# entries, exits, law crossings and, on the square, stepped-over corners.
PARTLY = [("sawtooth", 0.3 * math.pi), ("triangle", 0.22 * math.pi), ("square", 0.2 * math.pi),
          ("square", 21 / 32 * math.pi)]


@pytest.mark.parametrize("wall, phi", PARTLY)
def test_partly_sliding_orbit_flow_exponent_and_two_trajectory(wall, phi):
    res = lyapunov_spectrum(wall, phi=phi, dt=0.05, t_max=1500, **BB)
    lam = res.exponents
    assert res.sliding_entries > 10 and 0.0 < res.sliding_fraction < 1.0 and res.mismatches == 0
    assert lam[2] == -math.inf and math.isnan(res.area_change) and "%" in res.measurement
    assert abs(lam[0]) < 1e-3, lam            # the direction along the flow
    two = naive_sliding.two_trajectory(wall, phi=phi, dt=0.05, t_max=1500, transverse=True)
    assert lam[1] < -0.05 and lam[1] == pytest.approx(two, rel=0.05), (lam, two)


def test_non_sliding_runs_keep_three_finite_exponents():
    """A bang-bang run that never slides (the sawtooth at 0.9π loses the wall and circles):
    three finite exponents, the sum equal to the mean phase-volume change."""
    res = lyapunov_spectrum("sawtooth", phi=0.9 * math.pi, dt=0.05, t_max=600, **BB)
    assert res.sliding_time == 0.0 and np.isfinite(res.exponents).all()
    assert "three exponents" in res.measurement
    assert res.sum == pytest.approx(res.divergence, abs=1e-9)


def test_the_finite_difference_twin_still_refuses_bang_bang():
    with pytest.raises(ParameterError, match="bang_bang"):
        finite_difference_spectrum("sawtooth", phi=1.0, t_max=300, law="bang_bang")


def test_chaotic_sliding_run_largest_exponent_agrees_with_two_trajectories():
    """The sawtooth at 19π/32 under bang-bang is chaotic and slides 12 % of the time (found by
    a scan of Φ = kπ/32 on the square and the sawtooth: chaos with sliding at 17 … 21 and 24
    on the sawtooth): λ1 > 0 within 5 % of the two-trajectory λ (measured 0.008 %), the flow
    direction's exponent zero within 1e-3, λ3 = −inf."""
    phi = 19 / 32 * math.pi
    res = lyapunov_spectrum("sawtooth", phi=phi, dt=0.05, t_max=1500, **BB)
    two = naive_sliding.two_trajectory("sawtooth", phi=phi, dt=0.05, t_max=1500)
    lam = res.exponents
    assert 0.05 < res.sliding_fraction < 0.5 and res.stepped_over == 0 and res.singular == 0
    assert lam[0] > 0.1 and lam[0] == pytest.approx(two, rel=0.05), (lam, two)
    assert abs(lam[1]) < 1e-3 and lam[2] == -math.inf
