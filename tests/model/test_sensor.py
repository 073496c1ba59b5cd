"""The compiled sensor against the naive reference, brute force, properties and exact cases."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import naive
from conftest import WALL_NAMES
from wallchaos.model import sensor
from wallchaos.model import walls
from wallchaos.model.params import ParameterError

WALLS = {name: walls.get_wall(name) for name in WALL_NAMES}
SPECIAL_PHI = [math.pi, math.pi / 2, math.pi / 64, 15 * math.pi / 16, 19 * math.pi / 64, 1e-6, math.pi / 4]
finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def poses(draw, wall):
    """A pose, Φ and R, biased towards MODEL.md's degenerate cases."""
    lam = wall.period
    a, b = wall.segments
    m = draw(st.integers(-3, 3))
    i = draw(st.integers(0, len(a) - 1))
    A, B = a[i] + [m * lam, 0.0], b[i] + [m * lam, 0.0]
    where = draw(st.sampled_from(["free", "free", "vertex", "on_segment", "on_line", "near_vertex"]))
    if where == "free":
        p = np.array([draw(st.floats(-3 * lam, 3 * lam, **finite)), draw(st.floats(-7.0, 4.0, **finite))])
    elif where == "vertex":
        p = A.copy()
    elif where == "on_segment":
        u = draw(st.sampled_from([0.0, 0.5, 1.0, 0.25]) | st.floats(0.0, 1.0))
        p = A + u * (B - A)
    elif where == "on_line":
        p = A + draw(st.floats(-3.0, 4.0, **finite)) * (B - A)
    else:
        p = A + np.array([draw(st.floats(-1e-6, 1e-6, **finite)), draw(st.floats(-1e-6, 1e-6, **finite))])
    phi = draw(st.sampled_from(SPECIAL_PHI) | st.floats(1e-6, math.pi, **finite))
    R = draw(st.sampled_from([4.0, 4.0, 1.0]) | st.floats(0.25, 12.0, **finite))
    # A heading that makes an edge ray parallel to some segment, run through a vertex, etc.
    j = draw(st.integers(0, len(a) - 1))
    seg_angle = math.atan2(b[j, 1] - a[j, 1], b[j, 0] - a[j, 0]) + draw(st.sampled_from([0.0, math.pi]))
    V = a[j] + [draw(st.integers(-2, 2)) * lam, 0.0]
    aim = math.atan2(V[1] - p[1], V[0] - p[0])
    how = draw(st.sampled_from(["free", "free", "left_parallel", "right_parallel", "left_vertex",
                                "right_vertex", "along", "at_vertex"]))
    theta = {
        "free": draw(st.floats(-4.0, 4.0, **finite)),
        "left_parallel": seg_angle - phi,
        "right_parallel": seg_angle + phi,
        "left_vertex": aim - phi,
        "right_vertex": aim + phi,
        "along": seg_angle,
        "at_vertex": aim,
    }[how]
    return float(p[0]), float(p[1]), float(theta), float(phi), float(R)


def _fast(wall, x, y, theta, phi, R):
    return sensor.sense(wall, x, y, theta, phi=phi, R=R)


def _dyadic(case):
    """The pose moved onto a 2^-20 grid, where mirror images and shifts are exact.

    Symmetry is then tested without depending on how an ill-conditioned grazing pose
    rounds, and without landing within the on-the-robot tolerance of a wall.
    """
    x, y, th, phi, R = case
    return round(x * 2**20) / 2**20, round(y * 2**20) / 2**20, th, phi, R


def _assume_well_conditioned(wall, x, y, th, phi, R):
    """Skip poses where rounding the heading by 1e-16 moves the reading by more than 1e-13.

    A ray grazing a segment at an angle β has dt/dθ ≈ t/β: a symmetry or shift that
    rounds θ differently can then move the reading far more than 1e-12, although both
    values are correct for the poses actually computed.
    """
    s = _fast(wall, x, y, th, phi, R)
    for dx, dy, dth in ((1e-9, 0, 0), (0, 1e-9, 0), (0, 0, 1e-9), (0, 0, -1e-9), (-1e-9, 0, 0)):
        assume(abs(_fast(wall, x + dx, y + dy, th + dth, phi, R) - s) < 1e-6)


@pytest.mark.parametrize("name", WALL_NAMES)
def test_sensor_matches_naive_reference(name):
    """10^4 property-generated cases per wall type, within 1e-12."""
    wall = WALLS[name]

    @settings(max_examples=10_000)
    @given(poses(wall))
    def check(case):
        x, y, theta, phi, R = case
        fast = _fast(wall, x, y, theta, phi, R)
        ref = naive.sense(wall, x, y, theta, phi, R)
        assert abs(fast - ref) <= 1e-12, (case, fast, ref)

    check()


@pytest.mark.parametrize("name", WALL_NAMES)
def test_sensor_matches_naive_on_seeded_batches(name, rng):
    wall = WALLS[name]
    n = 1000
    x, y, th = rng.uniform(-40, 40, n), rng.uniform(-8, 4, n), rng.uniform(-7, 7, n)
    for phi in (math.pi / 64, 0.7, 2.4, math.pi):
        for R in (4.0, 2.0):
            fast = sensor.sense(wall, x, y, th, phi=phi, R=R)
            ref = np.array([naive.sense(wall, *c, phi, R) for c in zip(x, y, th)])
            np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", WALL_NAMES)
def test_sensor_against_brute_force_sampling(name, rng):
    """Exact reading <= sampled minimum, and >= it minus the sampling spacing."""
    wall = WALLS[name]
    h = 0.01
    for _ in range(120):
        x, y, th = rng.uniform(-15, 15), rng.uniform(-6, 3), rng.uniform(-4, 4)
        phi, R = rng.uniform(0.01, math.pi), rng.uniform(1, 6)
        s = _fast(wall, x, y, th, phi, R)
        assert s <= naive.sampled_min(wall, x, y, th, phi, R, h) + 1e-12
        assert s >= naive.sampled_min(wall, x, y, th, phi, R, h, widen=True) - h


@pytest.mark.parametrize("name", WALL_NAMES)
@settings(max_examples=600)
@given(data=st.data())
def test_sensor_properties(name, data):
    wall = WALLS[name]
    x, y, theta, phi, R = data.draw(poses(wall))
    s = _fast(wall, x, y, theta, phi, R)
    assert 0.0 <= s <= R
    # A wider field of view never sees farther.
    phi2 = data.draw(st.floats(phi, math.pi))
    assert _fast(wall, x, y, theta, phi2, R) <= s + 1e-12
    # Periodicity: a shift by kλ changes nothing. On a dyadic grid the shift is exact, so
    # the comparison does not depend on how ill-conditioned a grazing configuration is;
    # the sine wall's vertices are not dyadic, so there only well-conditioned poses count.
    k = data.draw(st.integers(-50, 50))
    x, y, theta, phi, R = _dyadic((x, y, theta, phi, R))
    s = _fast(wall, x, y, theta, phi, R)
    if name == "sine":
        _assume_well_conditioned(wall, x, y, theta, phi, R)
    assert _fast(wall, x + k * wall.period, y, theta, phi, R) == pytest.approx(s, abs=1e-12)


# Each wall's symmetry as a map of poses: the reading is unchanged by it.
SYMMETRIES = {
    # square and triangle: mirror about x = λ/4, (x, y, θ) -> (λ/2 − x, y, π − θ)
    "square": lambda x, y, th: (5.0 - x, y, math.pi - th),
    "triangle": lambda x, y, th: (5.0 - x, y, math.pi - th),
    # sawtooth: half turn about (λ/2, 0), (x, y, θ) -> (λ − x, −y, θ + π)
    "sawtooth": lambda x, y, th: (10.0 - x, -y, th + math.pi),
    # flat: any mirror x -> −x
    "flat": lambda x, y, th: (-x, y, math.pi - th),
}


@pytest.mark.parametrize("name", list(SYMMETRIES))
@settings(max_examples=2000)
@given(data=st.data())
def test_symmetry(name, data):
    w = WALLS[name]
    x, y, th, phi, R = _dyadic(data.draw(poses(w)))
    _assume_well_conditioned(w, x, y, th, phi, R)
    assert _fast(w, *SYMMETRIES[name](x, y, th), phi, R) == pytest.approx(_fast(w, x, y, th, phi, R), abs=1e-12)


@pytest.mark.parametrize("name", WALL_NAMES)
def test_on_the_wall_reads_zero(name, rng):
    wall = WALLS[name]
    a, b = wall.segments
    for i in range(len(a)):
        for u in (0.0, 0.3, 1.0):
            p = a[i] + u * (b[i] - a[i]) + [rng.integers(-5, 5) * 10.0, 0]
            for phi in (1e-3, 1.0, math.pi):
                assert _fast(wall, p[0], p[1], rng.uniform(-4, 4), phi, 4.0) == pytest.approx(0.0, abs=1e-12)


def test_full_disc_is_distance_to_wall(rng):
    # Φ = π: the reading is the plain distance to the wall, capped at R.
    w = WALLS["triangle"]
    a, b = w.segments
    for _ in range(300):
        p = np.array([rng.uniform(-20, 20), rng.uniform(-6, 4)])
        best = 4.0
        for m in range(-4, 5):
            for i in range(len(a)):
                A, B = a[i] + [10.0 * m, 0], b[i] + [10.0 * m, 0]
                u = np.clip(np.dot(p - A, B - A) / np.dot(B - A, B - A), 0, 1)
                best = min(best, np.hypot(*(A + u * (B - A) - p)))
        assert _fast(w, p[0], p[1], rng.uniform(-4, 4), math.pi, 4.0) == pytest.approx(best, abs=1e-12)


def test_no_wall_in_range_reads_R():
    assert _fast(WALLS["square"], 3.0, -50.0, 1.0, 2.0, 4.0) == 4.0
    assert _fast(WALLS["flat"], 0.0, -4.0, math.pi / 2, 0.5, 4.0) == 4.0  # exactly R away


def test_segment_along_an_edge_ray_is_seen_at_its_nearest_point():
    # Robot on the line of the flat wall's segment, left of it, heading so that the left
    # edge ray runs along the wall: the nearest point of the wall on that ray is straight ahead.
    w = walls.polyline([(0.0, 0.0), (10.0, 0.0)])
    phi = 0.3
    rep = sensor.sense(w, -2.5, 0.0, -phi, phi=phi, R=4.0, return_details=True)
    assert rep.s == pytest.approx(2.5, abs=1e-12)
    np.testing.assert_allclose(rep.point, [0.0, 0.0], atol=1e-12)


def test_details_report_what_was_seen():
    w = WALLS["square"]
    # Straight below the middle of the top segment, looking up: its interior.
    rep = sensor.sense(w, 2.5, -2.0, math.pi / 2, phi=0.5, return_details=True)
    assert rep.kind == sensor.INTERIOR and rep.s == pytest.approx(3.0) and rep.segment == 1
    np.testing.assert_allclose(rep.point, [2.5, 1.0])
    # Looking along +x under the low part, the nearest visible point is on a sector edge.
    rep = sensor.sense(w, 7.0, -2.0, 0.0, phi=0.4, return_details=True)
    assert rep.kind == sensor.EDGE_LEFT and rep.s == pytest.approx(1 / math.sin(0.4))
    # Just beside a corner the corner itself is the nearest point.
    rep = sensor.sense(w, -0.5, 1.5, 0.0, phi=math.pi, return_details=True)
    assert rep.kind == sensor.VERTEX and rep.s == pytest.approx(math.hypot(0.5, 0.5))
    np.testing.assert_allclose(rep.point, [0.0, 1.0])
    # Nothing in range.
    rep = sensor.sense(w, 0.0, -40.0, 0.0, phi=1.0, return_details=True)
    assert rep.kind == sensor.NONE and rep.segment == -1 and np.isnan(rep.point).all()


@pytest.mark.parametrize("name", WALL_NAMES)
def test_reported_point_is_on_the_segment_at_distance_s(name, rng):
    wall = WALLS[name]
    a, b = wall.segments
    x, y, th = rng.uniform(-20, 20, 2000), rng.uniform(-6, 3, 2000), rng.uniform(-4, 4, 2000)
    rep = sensor.sense(wall, x, y, th, phi=1.1, return_details=True)
    seen = rep.kind != sensor.NONE
    assert seen.any()
    dist = np.hypot(rep.point[seen, 0] - x[seen], rep.point[seen, 1] - y[seen])
    np.testing.assert_allclose(dist, rep.s[seen], atol=1e-12)
    A = a[rep.segment[seen]] + np.column_stack([rep.copy[seen] * 10.0, np.zeros(seen.sum())])
    d = (b - a)[rep.segment[seen]]
    q = rep.point[seen] - A
    cross = q[:, 0] * d[:, 1] - q[:, 1] * d[:, 0]
    np.testing.assert_allclose(cross / np.hypot(d[:, 0], d[:, 1]), 0.0, atol=1e-9)
    vert = rep.kind[seen] == sensor.VERTEX
    assert vert.sum() == 0 or np.isclose(np.minimum(np.hypot(*(q[vert]).T), np.hypot(*(q[vert] - d[vert]).T)), 0).all()


def test_sense_validates():
    with pytest.raises(ParameterError, match="phi"):
        sensor.sense("square", 0, 0, 0, phi=0.0)
    with pytest.raises(ParameterError, match="R must be > 0"):
        sensor.sense("square", 0, 0, 0, phi=1.0, R=-1)
    with pytest.raises(ParameterError, match="x must be a finite number"):
        sensor.sense("square", [0, np.nan], 0, 0, phi=1.0)


@st.composite
def user_walls(draw):
    """Random periodic walls (overhangs and vertical pieces included) and arenas."""
    kind = draw(st.sampled_from(["periodic", "polygon", "polyline"]))
    n = draw(st.integers(2 if kind != "polygon" else 3, 12))
    coord = st.floats(-6.0, 6.0, **finite)
    pts = [(draw(coord), draw(coord)) for _ in range(n)]
    if draw(st.booleans()) and n > 2:
        pts[1] = (pts[0][0], pts[1][1])  # a vertical piece
    if kind == "periodic":
        lam = draw(st.floats(0.5, 15.0, **finite))
        pts = [(0.0, pts[0][1])] + [(abs(x) % lam, y) for x, y in pts[1:]] + [(lam, pts[0][1])]
    d = np.diff(np.array(pts + ([pts[0]] if kind == "polygon" else [])), axis=0)
    assume((np.hypot(d[:, 0], d[:, 1]) > 1e-6).all())
    return walls.Wall(pts, kind)


@settings(max_examples=1500)
@given(wall=user_walls(), data=st.data())
def test_sensor_matches_naive_on_user_walls(wall, data):
    a, b = wall.segments
    i = data.draw(st.integers(0, len(a) - 1))
    u = data.draw(st.sampled_from([0.0, 1.0]) | st.floats(-0.5, 1.5, **finite))
    offset = data.draw(st.sampled_from([0.0]) | st.floats(-5.0, 5.0, **finite))
    p = a[i] + u * (b[i] - a[i]) + [offset, data.draw(st.floats(-5.0, 5.0, **finite))]
    theta = data.draw(st.floats(-4.0, 4.0, **finite))
    phi = data.draw(st.sampled_from(SPECIAL_PHI) | st.floats(1e-6, math.pi, **finite))
    R = data.draw(st.floats(0.25, 10.0, **finite))
    fast = _fast(wall, p[0], p[1], theta, phi, R)
    assert abs(fast - naive.sense(wall, p[0], p[1], theta, phi, R)) <= 1e-12


def test_kernels_agree_with_their_python_source(tmp_path):
    """The kernels run as plain Python (NUMBA_DISABLE_JIT=1) give the same numbers.

    This catches semantics that differ between numba and Python (integer division,
    float %, truthiness), and lets coverage tools see the kernels' lines.
    """
    import subprocess
    import sys

    code = (
        "import numpy as np, wallchaos as wc;"
        "rng = np.random.default_rng(5);"
        "x, y, t = rng.uniform(-20, 20, 300), rng.uniform(-6, 3, 300), rng.uniform(-4, 4, 300);"
        "s = [wc.sense(w, x, y, t, phi=p) for w in ('square', 'sine') for p in (0.3, 2.0, np.pi)];"
        "tr = wc.simulate('sawtooth', phi=1.0, steps=300);"
        "b = wc.batch_section('triangle', phi=[0.5, 2.5], steps=3000);"
        "import sys; np.save(sys.argv[1], np.concatenate([np.ravel(s), tr.y.values, tr.s.values, b.y.values,"
        " b.theta.values]))"
    )
    out = {}
    for jit in ("0", "1"):
        env = dict(__import__("os").environ, NUMBA_DISABLE_JIT=jit)
        path = tmp_path / f"jit{jit}.npy"
        r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr.decode()
        out[jit] = np.load(path)
    np.testing.assert_array_equal(out["0"], out["1"])


@pytest.mark.parametrize("name", WALL_NAMES)
def test_a_state_that_is_not_finite_sees_nothing(name):
    """A position that is not finite sees nothing. Before, its grid cell was int() of NaN
    (undefined) and the walk read outside the tables: the events kernel's NaN state on the
    square at π/8, Δt = 0.003125 ended in a segmentation fault in one of two runs."""
    R = 4.0
    geo = tuple(walls.get_wall(name).geometry(R))
    c, s = math.cos(0.3 * math.pi), math.sin(0.3 * math.pi)
    for px, py in ((math.nan, -2.0), (1.0, math.nan), (math.inf, -2.0), (1.0, -math.inf), (math.nan, math.nan)):
        got = sensor.sensor_kernel(px, py, 1.0, 0.0, c, s, False, R, geo)
        assert got[0] == R and math.isnan(got[1]) and math.isnan(got[2]), (px, py, got)
        assert got[3] == -1 and got[5] == sensor.NONE, (px, py, got)
