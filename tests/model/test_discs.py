"""The compiled disc-in-sector distance against the naive twin, brute-force sampling and exact cases."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_swarm
from wallchaos.model import discs
from wallchaos.model.params import ParameterError

finite = dict(allow_nan=False, allow_infinity=False)
SPECIAL_PHI = [math.pi, math.pi / 2, 0.75 * math.pi, math.pi / 64, 15 * math.pi / 16, 1e-6, math.pi / 4]


@st.composite
def poses(draw):
    """A robot and a disc, biased towards the degenerate cases of MODEL.md's disc rule."""
    phi = draw(st.sampled_from(SPECIAL_PHI) | st.floats(1e-3, math.pi, **finite))
    R = draw(st.sampled_from([4.0, 1.0, 0.5]) | st.floats(0.1, 10, **finite))
    rho = draw(st.sampled_from([0.0, 0.25, 1.0]) | st.floats(0.0, 3.0, **finite))
    px, py = draw(st.floats(-20, 20, **finite)), draw(st.floats(-20, 20, **finite))
    theta = draw(st.floats(-2 * math.pi, 2 * math.pi, **finite))
    where = draw(st.sampled_from(["free", "inside", "on_circle", "tangent", "behind", "on_ray", "near_range"]))
    side = draw(st.sampled_from([1.0, -1.0]))
    ray = theta + side * phi
    ex, ey = math.cos(ray), math.sin(ray)
    if where == "free":
        dist, ang = draw(st.floats(0, R + rho + 1, **finite)), draw(st.floats(-math.pi, math.pi, **finite))
        cx, cy = px + dist * math.cos(theta + ang), py + dist * math.sin(theta + ang)
    elif where == "inside":
        f, ang = draw(st.floats(0, 1, **finite)), draw(st.floats(-math.pi, math.pi, **finite))
        cx, cy = px + f * rho * math.cos(ang), py + f * rho * math.sin(ang)
    elif where == "on_circle":
        ang = draw(st.floats(-math.pi, math.pi, **finite))
        cx, cy = px + rho * math.cos(ang), py + rho * math.sin(ang)
    elif where == "tangent":
        # The edge ray touches the circle at distance t, from the outside or the inside of the sector.
        t = draw(st.floats(0, R * 1.1, **finite))
        cx, cy = px + t * ex - side * rho * ey * draw(st.sampled_from([1.0, -1.0])), py + t * ey + side * rho * ex
    elif where == "behind":
        dist = draw(st.floats(0, R + rho, **finite))
        ang = theta + math.pi + draw(st.floats(-0.5, 0.5, **finite))
        cx, cy = px + dist * math.cos(ang), py + dist * math.sin(ang)
    elif where == "on_ray":
        t = draw(st.floats(0, R + rho, **finite))
        cx, cy = px + t * ex, py + t * ey
    else:
        ang = draw(st.floats(-math.pi, math.pi, **finite))
        dist = R + rho + draw(st.sampled_from([0.0, 1e-13, -1e-13]))
        cx, cy = px + dist * math.cos(theta + ang), py + dist * math.sin(theta + ang)
    return px, py, theta, phi, R, cx, cy, rho


def _kernel(px, py, theta, phi, R, cx, cy, rho):
    return discs.disc_distance(px, py, theta, cx, cy, phi=phi, R=R, radius=rho)


@settings(max_examples=4000)
@given(poses())
def test_kernel_matches_naive(pose):
    px, py, theta, phi, R, cx, cy, rho = pose
    got = _kernel(*pose)
    want = naive_swarm.disc_distance((px, py), theta, phi, R, (cx, cy), rho)
    if want is None:
        assert got == math.inf
    else:
        assert abs(got - want) <= 1e-12 * max(1.0, R)


@settings(max_examples=150)
@given(poses())
def test_bounded_by_dense_sampling(pose):
    px, py, theta, phi, R, cx, cy, rho = pose
    got = min(_kernel(*pose), R)
    spacing = 0.02 * max(rho, 0.05)
    upper = min(R, naive_swarm.sampled_disc_min((px, py), theta, phi, R, (cx, cy), rho, spacing))
    lower = min(R, naive_swarm.sampled_disc_min((px, py), theta, phi, R, (cx, cy), rho, spacing, widen=True))
    assert got <= upper + 1e-9          # the exact minimum is no farther than any visible sample
    assert got >= lower - spacing - 1e-9  # and no nearer than the widened samples allow


def test_exact_cases():
    # Straight ahead at distance 3 with ρ = 0.5: the nearest point, 2.5 away.
    assert _kernel(0, 0, 0, math.pi / 4, 4, 3, 0, 0.5) == 2.5
    # Inside and on the disc: 0.
    assert _kernel(0, 0, 0, 0.1, 4, 0.2, 0.1, 0.5) == 0.0
    assert _kernel(0, 0, 0, 0.1, 4, 0.0, -0.5, 0.5) == 0.0
    # Behind the robot: not seen for Φ < π, seen for Φ = π.
    assert _kernel(0, 0, 0, 0.9 * math.pi, 4, -3, 0, 0.5) == math.inf
    assert _kernel(0, 0, 0, math.pi, 4, -3, 0, 0.5) == 2.5
    # The nearest point hidden, the disc straddling the left edge ray (Φ = π/4): the ray's first meeting.
    t, kind = discs.disc_distance(0, 0, 0, 0.0, 2.0, phi=math.pi / 4, R=4, radius=1.5, return_kind=True)
    b = 2.0 / math.sqrt(2)
    assert t == pytest.approx(b - math.sqrt(1.5 ** 2 - b ** 2), abs=1e-15) and kind == discs.ROBOT_EDGE_LEFT
    # ρ = 0 is a point: seen only inside the sector.
    assert _kernel(0, 0, 0, math.pi / 4, 4, 1, 0.5, 0.0) == pytest.approx(math.hypot(1, 0.5))
    assert _kernel(0, 0, 0, math.pi / 4, 4, 0.5, 1, 0.0) == math.inf
    # A point disc within ON_ROBOT_REL·R of the robot is the robot's position, in the sector
    # whatever its direction (hypothesis found one 4e-15 away, just outside an edge ray).
    assert _kernel(0.0, 1.0, 0.0, 0.75 * math.pi, 4.0, -2.82842712474619e-15, 0.9999999999999972, 0.0) < 1e-14
    assert _kernel(0, 0, 0, math.pi / 4, 4, -1e-14, 0, 0.0) == 1e-14
    assert _kernel(0, 0, 0, math.pi / 4, 4, -1e-12, 0, 0.0) == math.inf
    # Out of range: the nearest point at R exactly is seen, beyond it not.
    assert _kernel(0, 0, 0, 1.0, 4, 4.5, 0, 0.5) == 4.0
    assert _kernel(0, 0, 0, 1.0, 4, 4.5 + 1e-9, 0, 0.5) == math.inf


def test_monotone_in_phi(rng):
    pts = rng.uniform(-5, 5, (300, 2))
    rho = rng.uniform(0, 1, 300)
    th = rng.uniform(-math.pi, math.pi, 300)
    prev = None
    for phi in np.linspace(0.05, math.pi, 12):
        cur = discs.disc_distance(0.0, 0.0, th, pts[:, 0], pts[:, 1], phi=phi, R=4.0, radius=rho)
        if prev is not None:
            assert (cur <= prev + 1e-12).all()  # a wider sector never sees less
        prev = cur


@pytest.mark.parametrize("kw, name", [(dict(radius=-0.1), "radius"), (dict(R=0.0), "R"), (dict(phi=0.0), "phi"),
                                      (dict(radius=math.nan), "radius")])
def test_refuses_bad_input(kw, name):
    args = dict(phi=1.0, R=4.0, radius=0.25)
    args.update(kw)
    with pytest.raises(ParameterError, match=name):
        discs.disc_distance(0.0, 0.0, 0.0, 1.0, 1.0, **args)
