"""Fixed-point finding and gain design against maps whose answers are analytic."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

import naive_control as nc
from wallchaos.control import (close_returns, delayed_design, delayed_matrix, jacobian, newton_fixed_point,
                               odd_number_limited, ogy_design)
from wallchaos.control import kernel as K


def test_newton_finds_henon_fixed_points():
    f, fixed, jac = nc.henon()
    for zs in fixed:
        z, A, res, _it, ok = newton_fixed_point(lambda q: np.array(f(q)), np.array(zs) + 0.05)
        assert ok and res <= 1e-10
        np.testing.assert_allclose(z, zs, atol=1e-10)
        np.testing.assert_allclose(A, jac(zs), atol=1e-6)


@given(st.floats(-3, 3), st.floats(-0.9, 0.9), st.floats(-2, 2), st.floats(-2, 2),
       st.floats(-1, 1), st.floats(-1, 1))
def test_newton_on_a_linear_saddle(lu, ls, c0, c1, rot, start):
    """f(z) = A z + c with A = V diag(λu, λs) V⁻¹: z* = (I − A)⁻¹ c, found from anywhere in a few steps."""
    if abs(lu - 1.0) < 0.1 or abs(ls - 1.0) < 0.1:
        return
    V = np.array([[1.0, rot], [0.3, 1.0]])
    A = V @ np.diag([lu, ls]) @ np.linalg.inv(V)
    c = np.array([c0, c1])
    zs = np.linalg.solve(np.eye(2) - A, c)
    z, Aj, res, _it, ok = newton_fixed_point(lambda q: A @ q + c, zs + start, max_step=1e9)
    assert ok
    np.testing.assert_allclose(z, zs, atol=1e-8 * max(1.0, np.abs(zs).max()))
    np.testing.assert_allclose(Aj, A, atol=1e-6 * max(1.0, np.abs(A).max()))


def test_newton_reports_no_fixed_point():
    """A translation has none: Newton stops unconverged, with its residual."""
    _z, _A, res, _it, ok = newton_fixed_point(lambda q: q + np.array([1.0, 0.0]), np.zeros(2))
    assert not ok and res == pytest.approx(1.0)


def test_jacobian_wraps_angles():
    """An angular output that wraps across ±π inside the difference still gives the smooth derivative."""
    f = lambda q: np.array([q[0], math.remainder(q[1] + math.pi, 2 * math.pi)])  # noqa: E731
    J = jacobian(f, np.array([0.0, 1e-9]), 1e-6, angular=1)
    np.testing.assert_allclose(J, np.eye(2), atol=1e-9)


def test_close_returns_best_first():
    z = np.array([[0.0, 0.0], [1.0, 0.0], [1.01, 0.0], [3.0, 3.0], [3.0, 3.0 + 1e-3]])
    out = close_returns(z, 2)
    np.testing.assert_array_equal(out, [[3.0, 3.0], [1.0, 0.0]])


@given(st.floats(1.2, 6), st.sampled_from([1, -1]), st.floats(-0.9, 0.9), st.floats(-2, 2), st.floats(-2, 2),
       st.floats(-1, 1))
def test_ogy_gain_matches_the_formula_and_places_the_multipliers(mag, sign, ls, w0, w1, rot):
    lu = sign * mag
    V = np.array([[1.0, rot], [0.4, 1.0]])
    A = V @ np.diag([lu, ls]) @ np.linalg.inv(V)
    w = np.array([w0, w1])
    d = ogy_design(A, w)
    fu = np.linalg.inv(V)[0]  # left eigenvector of λu
    if abs(fu @ w) < 1e-3:
        return
    assert d.kind == "ogy" and d.stabilisable
    np.testing.assert_allclose(d.gain, nc.ogy_gain(A.tolist(), w.tolist()), rtol=1e-7, atol=1e-9)
    mu = np.sort(np.abs(np.linalg.eigvals(A + np.outer(w, d.gain))))
    np.testing.assert_allclose(mu, np.sort([0.0, abs(ls)]), atol=1e-7)


def test_ogy_uncontrollable_is_said():
    A = np.diag([3.0, 0.5])
    d = ogy_design(A, np.array([0.0, 1.0]))  # w along the stable direction
    assert not d.stabilisable and "not controllable" in d.reason


def test_deadbeat_when_both_unstable():
    A = np.array([[1.5, 1.0], [-1.0, 1.5]])  # complex pair, |μ| > 1
    d = ogy_design(A, np.array([0.0, 1.0]))
    assert d.kind == "deadbeat" and d.stabilisable
    np.testing.assert_allclose(np.linalg.eigvals(A + np.outer([0.0, 1.0], d.gain)), 0.0, atol=1e-6)


def test_delayed_feedback_limits():
    """Odd-number limitation for λu > 1; λu = −2 stabilised; λu = −4.6 not (1-D bound λ > −3)."""
    w = np.array([1.0, 0.0])
    d = delayed_design(np.diag([2.0, 0.3]), w)
    assert odd_number_limited(np.diag([2.0, 0.3])) and not d.stabilisable and "odd-number" in d.reason
    assert d.radius >= 1.0
    d = delayed_design(np.diag([-2.0, 0.3]), w)
    assert d.stabilisable and d.radius < 1.0
    # 1-D check of the design's matrix: z' = λz + k(z − z_prev), char. μ² − (λ + k)μ + k.
    k = d.gain[0]
    roots = np.roots([1.0, -(-2.0 + k), k])
    M = delayed_matrix(np.diag([-2.0, 0.3]), w, d.gain)
    # The 4-D loop decouples: y's two roots, and θ's multipliers 0.3 and 0.
    assert d.radius == pytest.approx(max(np.abs(roots).max(), 0.3), abs=1e-9)
    assert np.abs(np.linalg.eigvals(M)).max() == pytest.approx(d.radius)
    d = delayed_design(np.diag([-4.6, 0.3]), w)
    assert not d.stabilisable and "no gain" in d.reason


@given(st.floats(-6, 0), st.floats(-1, 1), st.floats(-6, 0), st.floats(-1, 1), st.floats(-3, 3), st.floats(-3, 3),
       st.floats(0.01, 1), st.floats(1e-4, 0.1))
def test_law_kernels_match_naive(y, th, zy, zth, gy, gth, radius, dmax):
    g = (gy, gth)
    assert K.ogy_delta(y, th, zy, zth, gy, gth, radius, dmax) == pytest.approx(
        nc.ogy_delta(y, th, zy, zth, g, radius, dmax), abs=1e-15)
    assert K.delayed_delta(y, th, zy, zth, gy, gth, dmax) == pytest.approx(
        nc.clip(gy * (y - zy) + gth * nc.naive.wrap(th - zth), dmax), abs=1e-15)
    assert K.continuous_delta(y, th, gy, 1.0 + abs(gth), dmax) == pytest.approx(
        nc.clip(-gy * (y - th) / (1.0 + abs(gth)), dmax), abs=1e-15)
