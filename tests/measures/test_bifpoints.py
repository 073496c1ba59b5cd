"""Bifurcation points: bisection on the logistic map's known cascade, the model's cascade, border collisions."""

import math

import numpy as np
import pytest

from wallchaos.measures import bifpoints as B
from wallchaos.measures.attractors import Signature
from wallchaos.measures.maps import LOGISTIC_DOUBLINGS, logistic_series
from wallchaos.measures.periods import PERIODIC, classify
from wallchaos.model.params import ParameterError
from wallchaos.model.sensor import EDGE_LEFT, INTERIOR, VERTEX


def _logistic_signatures(rs):
    series = logistic_series(np.asarray(rs), 1000, n_transient=100_000)
    out = []
    for s in np.atleast_2d(series):
        reg = classify(s, period_tol=1e-6)
        out.append(Signature(reg.code, reg.period, 1, s[:, None]))
    return out


def _by_period(a, b):
    return 2 if (a.regime, a.period) != (b.regime, b.period) else 0


def test_logistic_doublings_and_feigenbaum_ratios():
    grid = np.append(np.arange(2.9, 3.555, 0.01), 3.566)  # r4 = 3.5644 < 3.566 < r5 = 3.5688
    brackets = B.locate_changes(_logistic_signatures, grid, differ=_by_period,
                                precision=1e-4)
    points = [B.BifurcationPoint.from_bracket(b) for b in brackets]
    assert [p.kind for p in points] == ["period doubling"] * 4
    assert [(p.period_lo, p.period_hi) for p in points] == [(1, 2), (2, 4), (4, 8), (8, 16)]
    for p, r in zip(points, LOGISTIC_DOUBLINGS):
        assert p.phi_hi - p.phi_lo <= 1e-4
        assert p.phi == pytest.approx(r, abs=3e-4)
    (cascade,) = B.find_cascades(points)
    assert cascade.periods == (1, 2, 4, 8, 16)
    # Exact: (r2 − r1)/(r3 − r2) = 4.751, (r3 − r2)/(r4 − r3) = 4.656 (→ 4.669).
    np.testing.assert_allclose(cascade.ratios, [4.751, 4.656], rtol=0.05)


def test_sawtooth_period_doubling_cascade():
    # Regression pin for the cascade 1 → 2 → 4 → 8 (the program's own output, docs/chaos.md); the
    # sides of the first doubling are checked independently below by rerunning them.
    res = B.bifurcation_points("sawtooth", phi=np.linspace(50 / 64, 58 / 64, 17) * math.pi, precision=1e-3)
    doublings = [p for p in res.points if p.kind == "period doubling"]
    assert [(p.period_lo, p.period_hi) for p in doublings][:3] == [(1, 2), (2, 4), (4, 8)]
    assert all(p.phi_hi - p.phi_lo <= 1e-3 for p in res.points)
    assert res.cascades and res.cascades[0].periods[:4] == (1, 2, 4, 8)
    assert len(res.cascades[0].ratios) >= 2
    # The sides are what the bracket says: rerun them.
    from wallchaos.measures.regimes import regime_map

    p = doublings[0]
    ds = regime_map("sawtooth", phi=[p.phi_lo, p.phi_hi], y0=[-2.0], lyapunov=False)
    assert list(ds["period"].values[:, 0]) == [p.period_lo, p.period_hi]
    table = res.table()
    assert set(table["kind"]) >= {"period doubling"} and len(table["phi"]) == len(res.points)


def test_square_border_collision_is_seen_by_the_sensor():
    """Near Φ = 43.14π/64 the square's orbit stops seeing a sector-edge crossing of segment 0.

    Regression pin: the symbol and the bracket are the program's own output (docs/chaos.md);
    that a border collision is *typed* from the sensor's symbols is what is checked by rule in
    test_border_symbols."""
    res = B.bifurcation_points("square", phi=np.array([43, 44]) / 64 * math.pi, precision=1e-3)
    (p,) = res.points
    assert p.border_collision is True and "edge_left@0" in p.disappeared
    assert 43 / 64 * math.pi < p.phi < 44 / 64 * math.pi


def test_orbit_symbols_on_a_flat_wall():
    """Following a flat wall at distance r, a wide sensor sees the nearest point (a segment's
    interior); a narrow one, whose sector misses the perpendicular, sees where its left edge meets the wall."""
    assert B.orbit_symbols("flat", phi=2.0, y0=-3.0, t_max=300) == {(INTERIOR, 0): 1.0}
    assert B.orbit_symbols("flat", phi=0.3, y0=-3.0, t_max=300) == {(EDGE_LEFT, 0): 1.0}


def test_border_symbols():
    lo = {(INTERIOR, 0): 1.0, (EDGE_LEFT, 1): 0.8, (VERTEX, 2): 0.1}
    hi = {(INTERIOR, 0): 1.0, (VERTEX, 3): 0.6, (VERTEX, 2): 0.0}
    assert B.border_symbols(lo, hi) == ([(VERTEX, 3)], [(EDGE_LEFT, 1)])
    assert B.border_symbols(lo, lo) == ([], [])


def test_find_cascades_both_directions():
    def pt(phi, a, b):
        return B.BifurcationPoint(0.0, phi, phi, PERIODIC, PERIODIC, a, b, "period doubling", None)

    up = B.find_cascades([pt(1.0, 1, 2), pt(2.0, 2, 4), pt(2.25, 4, 8)])
    assert up[0].periods == (1, 2, 4, 8) and up[0].ratios == pytest.approx((4.0,))
    down = B.find_cascades([pt(1.0, 8, 4), pt(1.5, 4, 2), pt(3.5, 2, 1)])
    assert down[0].periods == (1, 2, 4, 8) and down[0].ratios == pytest.approx((4.0,))
    assert B.find_cascades([pt(1.0, 1, 2)]) == []


@pytest.mark.parametrize("kw, pattern", [
    (dict(phi=[1.0]), "at least two increasing"),
    (dict(phi=[2.0, 1.0]), "at least two increasing"),
    (dict(phi=[1.0, 2.0], precision=0.0), "precision must be > 0"),
    (dict(phi=[1.0, 2.0], jump_tol=-1.0), "jump_tol must be > 0"),
    (dict(phi=[1.0, 9.0]), r"phi must be in \(0, pi\]"),
])
def test_validation(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        B.bifurcation_points("square", t_max=100, **kw)
