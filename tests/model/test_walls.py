import json
import math

import numpy as np
import pytest

from wallchaos.model import walls
from wallchaos.model.params import ParameterError


def test_builtin_vertices_match_model():
    A, lam = 1.5, 8.0
    np.testing.assert_array_equal(walls.square(A, lam).vertices,
                                  [(0, -A), (0, A), (lam / 2, A), (lam / 2, -A), (lam, -A)])
    np.testing.assert_array_equal(walls.triangle(A, lam).vertices,
                                  [(0, 0), (lam / 4, A), (3 * lam / 4, -A), (lam, 0)])
    np.testing.assert_array_equal(walls.sawtooth(A, lam).vertices, [(0, -A), (lam, A), (lam, -A)])
    np.testing.assert_array_equal(walls.flat(lam).vertices, [(0, 0), (lam, 0)])
    s = walls.sine(A, lam, n=16)
    assert s.n_segments == 16
    np.testing.assert_allclose(s.vertices[:, 1], A * np.sin(2 * np.pi * s.vertices[:, 0] / lam), atol=1e-15)
    for w in (walls.square(), walls.triangle(), walls.sawtooth(), walls.sine(), walls.flat()):
        assert w.period == 10.0 and w.periodic


def test_paper_formulas_agree_with_vertices():
    # Square high on the first half period, triangle rising through 0, sawtooth rising.
    sq, tri, saw = walls.square(), walls.triangle(), walls.sawtooth()
    assert sq.vertices[1, 1] == 1 and sq.vertices[2, 0] == 5
    assert tri.vertices[1, 1] > tri.vertices[0, 1] == 0
    assert saw.vertices[1, 1] > saw.vertices[0, 1]


def test_points_cover_range_periodically():
    pts = walls.square().points(-25, 25)
    assert pts[0, 0] <= -25 and pts[-1, 0] >= 25
    assert (np.diff(pts[:, 0]) >= 0).all()


@pytest.mark.parametrize("points, kind, pattern", [
    ([(0, 0)], "periodic", "at least 2 points"),
    ([(0, 0), (1, 1)], "polygon", "at least 3 points"),
    ([(0, 0), (np.nan, 1)], "polyline", "point 1 is not finite"),
    ([(0, 0), (0, 0), (1, 0)], "polyline", "segment 0 has zero length"),
    ([(0, 0), (5, 1), (10, 0.5)], "periodic", "period does not close"),
    ([(0, 0), (5, 1), (0, 0)], "periodic", "a period to the right"),
    ([(0, 0, 0), (1, 1, 1)], "periodic", r"\(n, 2\)"),
])
def test_malformed_walls_are_refused(points, kind, pattern):
    with pytest.raises(ParameterError, match=pattern):
        walls.Wall(points, kind)


def test_unknown_wall_and_kind():
    with pytest.raises(ParameterError, match="unknown wall 'zigzag'"):
        walls.get_wall("zigzag")
    with pytest.raises(ParameterError, match="wall kind"):
        walls.Wall([(0, 0), (1, 0)], "spiral")
    with pytest.raises(ParameterError, match="amplitude must be > 0"):
        walls.square(amplitude=0)
    with pytest.raises(ParameterError, match="wavelength must be > 0"):
        walls.get_wall("sine", wavelength=-1)


def test_wall_files(tmp_path):
    csv = tmp_path / "w.csv"
    csv.write_text("x,y\n0,-1\n3,2\n6,-1\n")
    w = walls.load_wall(csv)
    assert w.periodic and w.period == 6 and w.name == "w"
    js = tmp_path / "arena.json"
    js.write_text(json.dumps({"kind": "polygon", "points": [[-10, -10], [10, -10], [10, 10], [-10, 10]]}))
    a = walls.get_wall(str(js))
    assert a.kind == "polygon" and a.n_segments == 4 and a.period is None
    lst = tmp_path / "line.json"
    lst.write_text(json.dumps([[0, 0], [5, 1], [9, -2]]))
    assert walls.load_wall(lst, kind="polyline").n_segments == 2


@pytest.mark.parametrize("content, suffix, pattern", [
    ("x,y\n0,0\n", ".csv", "at least 2 points"),
    ("x,y\n0,0\n1,oops\n", ".csv", "line 3: not numbers"),
    ("0,0,0\n1,1,1\n", ".csv", "expected 'x,y'"),
    ("0,0\n1,nan\n2,0\n", ".csv", "not finite"),
    ("{not json", ".json", "not valid JSON"),
    ('{"pts": []}', ".json", "needs a 'points' list"),
    ('[[0, 0], [1, "a"]]', ".json", "pairs of numbers"),
    ("0,0\n0,0\n1,0\n", ".csv", "zero length"),
    ("0,0\n5,1\n10,3\n", ".csv", "does not close"),
    ("0 0\n", ".dat", "suffix"),
])
def test_malformed_wall_files(tmp_path, content, suffix, pattern):
    f = tmp_path / f"bad{suffix}"
    f.write_text(content)
    with pytest.raises(ParameterError, match=pattern):
        walls.load_wall(f)


def test_missing_wall_file(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        walls.get_wall(str(tmp_path / "nope.csv"))


@pytest.mark.parametrize("name", ["square", "triangle", "sawtooth", "sine", "flat"])
@pytest.mark.parametrize("R", [0.5, 4.0, 13.0])
def test_hash_lists_every_segment_within_range(name, R, rng):
    """Brute force: every segment copy within R of a point is under an entry of its cell."""
    w = walls.get_wall(name)
    geo = w.geometry(R)
    x_lo, cw, nx, y_lo, ch, ny, lam, _ = geo.grid
    nx, ny = int(nx), int(ny)
    a, b = w.segments
    for _ in range(300):
        px, py = rng.uniform(-3 * lam, 3 * lam), rng.uniform(y_lo - 1, y_lo + ny * ch + 1)
        k = math.floor(px / lam)
        fy = (py - y_lo) / ch
        listed = set()
        if 0 <= fy < ny:
            ix = min(max(int((px - k * lam - x_lo) / cw), 0), nx - 1)
            cell = int(fy) * nx + ix
            for q in range(geo.cell_ptr[cell], geo.cell_ptr[cell + 1]):
                i = geo.node_seg[geo.walk_node[q]]
                if i >= 0:
                    listed.add((int(i), int(geo.walk_copy[q]) + k))
        for m in range(k - 3 - int(R / lam), k + 4 + int(R / lam)):
            for i in range(len(a)):
                p0, p1 = a[i] + [m * lam, 0], b[i] + [m * lam, 0]
                d = p1 - p0
                u = np.clip(np.dot([px, py] - p0, d) / np.dot(d, d), 0, 1)
                if np.hypot(*(p0 + u * d - [px, py])) <= R:
                    assert (i, m) in listed, (name, px, py, i, m)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 64, 100])
def test_walk_boxes_contain_their_subtrees(n):
    """Each walk step's box holds every segment in the subtree it skips."""
    pts = np.column_stack([np.linspace(0, 10, n + 1), np.sin(np.arange(n + 1))])
    pts[-1, 1] = pts[0, 1]
    geo = walls.periodic(pts).geometry(4.0)
    assert sorted(geo.node_seg[geo.node_seg >= 0]) == list(range(n))  # one leaf per segment
    for c in range(len(geo.cell_ptr) - 1):
        lo, hi = geo.cell_ptr[c], geo.cell_ptr[c + 1]
        for q in range(lo, hi):
            assert q < geo.walk_skip[q] <= hi
            box = geo.node_box[geo.walk_node[q]]
            for sub in range(q, geo.walk_skip[q]):
                assert geo.walk_copy[sub] == geo.walk_copy[q]
                i = geo.node_seg[geo.walk_node[sub]]
                if i >= 0:
                    seg = geo.seg[i]
                    assert box[0] <= seg[7] and seg[8] <= box[1] and box[2] <= seg[9] and seg[10] <= box[3]


def test_arena_hash_outside_is_empty():
    w = walls.polygon([(-5, -5), (5, -5), (5, 5), (-5, 5)])
    from wallchaos.model.sensor import sense

    assert sense(w, 100.0, 0.0, 0.0, phi=math.pi) == 4.0
    assert sense(w, 0.0, 0.0, 0.0, phi=math.pi) == 4.0  # the centre is 5 from every side
    assert sense(w, 3.0, 0.0, 0.0, phi=0.1) == pytest.approx(2.0)
