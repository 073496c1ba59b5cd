"""Control laws: ω(e) of each built-in law from its formula, and the refusal of anything else."""

import math

import pytest

import wallchaos as wc
from wallchaos.measures import lyapunov as L
from wallchaos.model.laws import BANG_BANG, LAWS, LINEAR, SATURATED, ControlLaw, get_law, omega_kernel
from wallchaos.model.params import ParameterError
from wallchaos.sweep import run_grid

ALPHA = 3.0


@pytest.mark.parametrize("e", [2.0, -2.0, 0.5, -1e-12, 7.25])
def test_each_law_is_its_formula(e):
    # Expected values from the formulas (MODEL.md and LAWS' texts), written independently of the kernel.
    assert omega_kernel(LINEAR, e, ALPHA) == ALPHA * e
    assert omega_kernel(BANG_BANG, e, ALPHA) == (ALPHA if e > 0 else -ALPHA)
    assert omega_kernel(SATURATED, e, ALPHA) == pytest.approx(ALPHA * math.tanh(e), rel=1e-15)


def test_saturated_scales_outside_the_tanh_and_turns_the_right_way():
    # e = 2: α tanh(2) = 2.892..., not tanh(α·2) = tanh(6) = 0.99998... (α inside the tanh).
    w = omega_kernel(SATURATED, 2.0, ALPHA)
    assert w == pytest.approx(2.8920827402274507, abs=1e-14)
    assert abs(w - math.tanh(6.0)) > 1.0
    assert omega_kernel(SATURATED, -2.0, ALPHA) == pytest.approx(-2.8920827402274507, abs=1e-14)
    # Bounded by α far from the set point, linear (slope α) near it.
    assert omega_kernel(SATURATED, 50.0, ALPHA) == pytest.approx(ALPHA, abs=1e-12)
    assert omega_kernel(SATURATED, 1e-6, ALPHA) == pytest.approx(ALPHA * 1e-6, rel=1e-9)


def test_bang_bang_turns_left_when_far_right_when_near_and_straight_at_r():
    assert omega_kernel(BANG_BANG, 0.3, ALPHA) == +ALPHA    # s > r: counter-clockwise, towards the wall
    assert omega_kernel(BANG_BANG, -0.3, ALPHA) == -ALPHA   # s < r: clockwise, away from it
    assert omega_kernel(BANG_BANG, 0.0, ALPHA) == 0.0


def test_an_impossible_law_number_runs_no_law():
    # No default branch: a number that is no law gives NaN, never another law's ω.
    for number in (3, 7, -1):
        assert math.isnan(omega_kernel(number, 2.0, ALPHA))


def test_laws_are_the_built_in_ones():
    assert set(LAWS) == {"linear", "bang_bang", "saturated"}
    assert sorted(law.number for law in LAWS.values()) == [LINEAR, BANG_BANG, SATURATED] == [0, 1, 2]
    for name, law in LAWS.items():
        assert get_law(name) is law and get_law(law) is law


BAD_LAWS = [("pid", "unknown control law 'pid'"), (7, "unknown control law 7"), (None, "unknown control law None"),
            (ControlLaw("mine", 7, ""), "is not a built-in control law"),
            (ControlLaw("linear", 2, "ω = α (s − r)"), "is not a built-in control law")]


@pytest.mark.parametrize("law, message", BAD_LAWS, ids=[str(b[0]) for b in BAD_LAWS])
def test_get_law_refuses_anything_else(law, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        get_law(law)


ENTRY_POINTS = {
    "simulate": lambda law: wc.simulate("square", phi=1.0, steps=2, law=law),
    "section": lambda law: wc.section("square", phi=1.0, steps=2, law=law),
    "batch_section": lambda law: wc.batch_section("square", phi=[1.0], steps=2, law=law),
    "lyapunov_exponent": lambda law: L.lyapunov_exponent("square", phi=1.0, steps=20, law=law),
    "batch_lyapunov": lambda law: L.batch_lyapunov("square", phi=[1.0], steps=20, law=law),
    "section_map": lambda law: L.section_map("square", phi=1.0, law=law),
    "run_grid": lambda law: run_grid("square", axes={"phi": [1.0]}, steps=2, law=law),
}


@pytest.mark.parametrize("entry", ENTRY_POINTS)
def test_every_entry_point_refuses_a_law_it_cannot_run(entry):
    with pytest.raises(ParameterError, match="is not a built-in control law"):
        ENTRY_POINTS[entry](ControlLaw("mine", 7, ""))
    with pytest.raises(ParameterError, match="unknown control law 'no_such_law'"):
        ENTRY_POINTS[entry]("no_such_law")
