"""The shared renormalisation of the two-trajectory method against its naive twin, bit for bit."""

import math

import numpy as np
from hypothesis import given, strategies as st

import naive_chaos
from wallchaos._numba_cache import njit
from wallchaos.integrate.renormalise import renormalise, renormalise_transverse

_F = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@njit(_nrt=False)
def _both(ref, copy, fl, d0, u, m, out):
    """Both renormalisations of ``copy`` (rows 0 and 1 of ``out``); returns their (log, collapsed, f)."""
    a = out[0]
    b = out[1]
    sep = out[2]
    for i in range(m):
        a[i] = copy[i]
        b[i] = copy[i]
    la, ca, fa = renormalise(ref, a, sep, d0, u, m)
    lb, cb, fb = renormalise_transverse(ref, b, sep, fl, d0, u, m)
    return la, ca, fa, lb, cb, fb


@st.composite
def _cases(draw):
    m = draw(st.integers(3, 6))
    ref = [draw(_F) for _ in range(m)]
    kind = draw(st.sampled_from(["near", "equal", "far", "nan", "along"]))
    if kind == "equal":  # a vanished separation: the copy is re-seeded
        copy = list(ref)
    elif kind == "nan":
        copy = [math.nan] + ref[1:]
    else:
        scale = 1e-8 if kind in ("near", "along") else 1.0
        copy = [ref[i] + scale * draw(st.floats(-1.0, 1.0)) for i in range(m)]
    fl = [draw(_F) for _ in range(m)]
    if draw(st.booleans()):
        fl[draw(st.integers(0, m - 1))] = 0.0
    if kind == "along":  # a separation along the flow: nothing transverse is left
        copy = [ref[i] + 1e-9 * fl[i] for i in range(m)]
    if all(x == 0.0 for x in fl):
        fl[0] = 1.0
    u = [1.0 / math.sqrt(m)] * m
    return ref, copy, fl, draw(st.sampled_from([1e-8, 1e-6, 0.5])), u


@given(_cases())
def test_renormalise_matches_naive(case):
    ref, copy, fl, d0, u = case
    m = len(ref)
    out = np.zeros((3, m))
    la, ca, fa, lb, cb, fb = _both(np.array(ref), np.array(copy), np.array(fl), d0, np.array(u), m, out)
    for row, log, col, f, flow in ((0, la, ca, fa, None), (1, lb, cb, fb, fl)):
        new, nlog, ncol, nf = naive_chaos.renormalise(ref, copy, d0, u, flow)
        assert out[row].tolist() == new
        assert (log, col, f) == (nlog, ncol, nf)


def test_renormalise_pulls_back_to_d0():
    out = np.zeros((3, 3))
    ref = np.array([1.0, -2.0, 0.3])
    la, ca, fa, lb, cb, fb = _both(ref, ref + np.array([3e-6, 4e-6, 0.0]), np.array([0.0, 0.0, 1.0]), 1e-8,
                                   np.full(3, 3 ** -0.5), 3, out)
    assert ca == 0 and math.isclose(la, math.log(500.0)) and math.isclose(fa, 1e-8 / 5e-6)
    assert math.isclose(np.linalg.norm(out[0] - ref), 1e-8, rel_tol=1e-6)  # the subtraction rounds at 1e-16
    # Separation along the flow (θ) removed: the transverse copy collapses only when nothing is left.
    out2 = np.zeros((3, 3))
    _both(ref, ref + np.array([0.0, 0.0, 1e-6]), np.array([0.0, 0.0, 1.0]), 1e-8, np.full(3, 3 ** -0.5), 3, out2)
    np.testing.assert_array_equal(out2[1], ref + 1e-8 * np.full(3, 3 ** -0.5))
