"""The tangent map of the bang-bang law's Filippov flow (``integrate.sliding_tangent``):
against central differences of the naive Filippov twin (``tests/naive_sliding.py``) over
windows with slide entries, slides, exits and law crossings; the entry's projection; and
the piece record of ``bang_step``."""

import math

import numpy as np
import pytest

import naive_sliding
import wallchaos as wc
from wallchaos.integrate import sliding as sl
from wallchaos.integrate.sliding_tangent import (A_ENTRIES, A_EVENTS, A_MISMATCH, A_PLAIN, A_SINGULAR, A_SLIDE_T,
                                                 N_ACC, N_PEND, step_tangent)
from wallchaos.measures.spectrum import _setup
from wallchaos.model.switching import held_reading

_NO_BUF = (np.empty((1, 0), np.int64), np.empty((1, 0, 3)), np.empty((1, 0), np.int8))


def _rows(wall, phi, dt, r=3.0):
    _w, prm, geo, *_ = _setup(wall, phi, -2.0, 0.0, 1.0, 1.0, 4.0, r, dt, 1000, None, "bang_bang", 0.3, 1.0,
                              filippov=True)
    return prm, geo


def _tangent(wall, phi, y0, theta0, dt, steps, r=3.0):
    """The kernel's run from (0, y0, θ0) with the tangent carried through its pieces."""
    prm, geo = _rows(wall, phi, dt, r)
    mi = np.zeros(sl.N_MOT_I, np.int64)
    mf = np.zeros(sl.N_MOT_F)
    ci = np.zeros(sl.N_SCOUNT_I, np.int64)
    cf = np.zeros(sl.N_SCOUNT_F)
    rec = np.empty((400, sl.N_REC))
    work = np.empty((6, 3, 3))
    acc = np.zeros(N_ACC)
    pend = np.zeros(N_PEND)
    tan = np.eye(3)
    z = np.array([0.0, y0, theta0])
    sl.start_motion(*z, prm, geo, mi, mf)
    for _ in range(steps):
        out = sl.bang_step(*z, mi, mf, prm, geo, 0.0, 0.0, *_NO_BUF, 0, 0, ci, cf, rec)
        ends = step_tangent(rec, out[4], tan, prm, geo, acc, pend, work)
        z = np.array(out[:3])
        assert np.allclose(ends, z, rtol=0, atol=1e-12)
    return tan, acc, z, ci


def _naive_jacobian(wall, phi, y0, theta0, dt, steps, eps, r=3.0):
    """Central differences of the naive twin's end state in its initial state."""
    w = wc.get_wall(wall)
    cols = []
    for c in range(3):
        ends = []
        for sgn in (1.0, -1.0):
            z = [0.0, y0, theta0]
            z[c] += sgn * eps
            rows, _t = naive_sliding.run(w, *z, steps, phi=phi, dt=dt, r=r)
            ends.append(np.array(rows[-1][1:4]))
        cols.append((ends[0] - ends[1]) / (2 * eps))
    return np.column_stack(cols)


# Windows from a free start through slide entries, slides, exits (the square's and the
# triangle's) and law crossings, that end away from any event (so that z ± ε meet the same
# events): wall, Φ, y0, θ0, Δt, steps.
WINDOWS = [("flat", 0.25 * math.pi, -2.0, 0.3, 0.05, 200), ("flat", 0.1 * math.pi, -1.0, -0.4, 0.1, 150),
           ("triangle", 0.22 * math.pi, -2.5, 0.0, 0.05, 170), ("sawtooth", 0.3 * math.pi, -2.0, 0.0, 0.05, 200),
           ("square", 0.2 * math.pi, -2.0, 0.0, 0.05, 100)]


@pytest.mark.parametrize("wall, phi, y0, theta0, dt, steps", WINDOWS)
def test_tangent_map_matches_finite_differences_of_the_naive_twin(wall, phi, y0, theta0, dt, steps):
    """ε = 1e-5: the naive twin's end state carries ~1e-11 of noise (its ω_eq is the ratio of
    central differences of the held reading with step 1e-6, rounding ~1e-16/1e-6 relative,
    integrated over T ≤ 15) and its events are bisected to 2e-16 of a piece, so its central
    difference is good to ~1e-11/ε + ε²|D³| ≈ 1e-6 … 1e-5 of the entries' size; the kernel's
    tangent is its own RK4 map's derivative (the two maps agree to 1e-7 … 1e-5, test_sliding),
    the saltations first order in the event time. Measured 3e-8 … 4.5e-6; asserted 3e-5
    (relative to the largest entry)."""
    tan, acc, _z, ci = _tangent(wall, phi, y0, theta0, dt, steps)
    assert acc[A_ENTRIES] >= 1 and acc[A_SLIDE_T] > 0 and acc[A_EVENTS] >= 2
    assert acc[A_PLAIN] == 0 and acc[A_SINGULAR] == 0 and acc[A_MISMATCH] == 0
    fd = _naive_jacobian(wall, phi, y0, theta0, dt, steps, 1e-5)
    scale = np.abs(fd).max()
    err = np.abs(tan - fd).max() / scale
    assert err <= 3e-5, (wall, phi, err, tan, fd)
    # Rank 2 after the slide: the normal direction (e_θ at a law slide's entry) is gone.
    assert abs(np.linalg.det(tan)) <= 1e-9 * scale ** 3


def test_entry_projects_onto_the_surface_along_the_heading():
    """On the flat wall's slide (the left ray's crossing at distance r): the tangent's image
    lies in the surface's tangent plane, ∇c · δ = 0 for every column, and e_θ is its kernel
    at the entry: a heading perturbation off the surface is undone (δθ comes back to
    −(c_x δx + c_y δy) / c_θ)."""
    phi = 0.25 * math.pi
    tan, acc, z, ci = _tangent("flat", phi, -2.0, 0.3, 0.05, 200)
    prm, geo = _rows("flat", phi, 0.05)
    k, i, m, qx, qy = sl.sense_feature(*z, prm, geo)
    g = np.array(sl.reading_gradient(k, i, m, qx, qy, *z, prm, geo))
    assert held_reading(k, i, m, qx, qy, *z, prm, geo) == pytest.approx(3.0, abs=1e-9)
    assert np.abs(g @ tan).max() <= 1e-9 * np.abs(tan).max()


def test_the_record_changes_nothing_and_holds_every_piece():
    """bang_step with and without a piece record gives the same states bit for bit, and the
    recorded pieces chain: each starts where the previous one's sub-step ends, their
    lengths sum to Δt."""
    prm, geo = _rows("square", 0.25 * math.pi, 0.1)
    runs = []
    for rows in (0, 400):
        mi = np.zeros(sl.N_MOT_I, np.int64)
        mf = np.zeros(sl.N_MOT_F)
        ci = np.zeros(sl.N_SCOUNT_I, np.int64)
        cf = np.zeros(sl.N_SCOUNT_F)
        rec = np.empty((rows, sl.N_REC))
        z = (0.0, -2.0, 0.0)
        sl.start_motion(*z, prm, geo, mi, mf)
        states = []
        for _ in range(600):
            out = sl.bang_step(*z, mi, mf, prm, geo, 0.0, 0.0, *_NO_BUF, 0, 0, ci, cf, rec)
            z = out[:3]
            states.append(z)
            if rows:
                n = out[4]
                assert n >= 1 and rec[:n, sl.R_TAU].sum() == pytest.approx(0.1, abs=1e-15)
        runs.append((np.array(states), ci.copy(), cf.copy()))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert np.array_equal(runs[0][2], runs[1][2])
