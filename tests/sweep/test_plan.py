"""Planning: the chunk-size rule, chunk layout, and grid-wide values fixed once."""

import math

import numpy as np
import pytest

from wallchaos import config
from wallchaos.sweep import SweepSpec
from wallchaos.sweep.plan import auto_chunk_runs, make_plan
from wallchaos.model.walls import sawtooth, square


def plan_of(n_phi, steps, walls=(sawtooth(),), **kw):
    labels = tuple(f"w{i}" for i in range(len(walls)))
    return make_plan(SweepSpec(walls=walls, labels=labels, axes={"phi": np.linspace(0.1, 3.0, n_phi)},
                               steps=steps, **kw))


def test_chunks_cover_each_wall_in_order():
    plan = plan_of(10, 100, walls=(sawtooth(), square()))
    chunks = plan.chunks(4)
    assert [(c.wall, c.index, c.start, c.stop) for c in chunks] == [
        (0, 0, 0, 4), (0, 1, 4, 8), (0, 2, 8, 10), (1, 0, 0, 4), (1, 1, 4, 8), (1, 2, 8, 10)]
    assert chunks[4].name == "w001-c000001" and plan.chunk_steps(chunks[2]) == 200
    assert plan.total_runs == 20 and plan.total_steps == 2000


def test_chunk_rule():
    # Long runs: one chunk aims at CHUNK_STEPS steps per thread ...
    big = plan_of(20000, 30000)
    per_chunk = math.ceil(config.CHUNK_STEPS / 30000)
    assert auto_chunk_runs(big, workers=2, threads=1) == per_chunk
    assert auto_chunk_runs(big, workers=1, threads=2) == 2 * per_chunk
    # ... but a grid is cut into >= CHUNKS_PER_WORKER chunks per worker while chunks stay
    # above MIN_CHUNK_STEPS per thread ...
    mid = plan_of(4000, 30000)
    size = auto_chunk_runs(mid, workers=4, threads=1)
    assert size == math.ceil(4000 / (config.CHUNKS_PER_WORKER * 4))
    assert size * 30000 >= config.MIN_CHUNK_STEPS
    # ... and no finer than that: a small grid stays in a few chunks, whatever the workers.
    small = plan_of(100, 1000)
    assert auto_chunk_runs(small, workers=64, threads=1) == 100
    tiny_runs = plan_of(5000, 1000)
    assert auto_chunk_runs(tiny_runs, workers=64, threads=1) == math.ceil(config.MIN_CHUNK_STEPS / 1000)
    # A parallel chunk has at least one run per thread.
    assert auto_chunk_runs(plan_of(3, 10**8), workers=1, threads=2) == 2


def test_grid_wide_values_are_fixed_once():
    spec = SweepSpec(walls=(sawtooth(wavelength=5.0), square()), labels=("a", "b"),
                     axes={"R": [2.0, 6.0], "dt": [0.1, 0.2]}, fixed={"phi": 1.0, "r": 1.0, "v": 2.0},
                     t_max=100, transient=0.5)
    plan = make_plan(spec)
    assert plan.geometry_R == 6.0
    assert plan.walls[0].steps.tolist() == [1000, 500, 1000, 500]
    # The shortest section period (5) and the longest run give the padding, for both walls.
    assert plan.max_points == math.ceil(1000 * 2.0 * 0.2 / 5.0 * 0.5) + 8
    assert [w.section_period for w in plan.walls] == [5.0, 10.0]
    with pytest.raises(ValueError):
        plan.walls[0].runs["phi"][0] = 2.0       # runs are shared by every chunk: read-only


def test_spatial_hash_range_is_checked_and_does_not_change_results():
    from wallchaos.integrate.rk4 import batch_runs, run_section_kernel
    from wallchaos.model.params import ParameterError
    from wallchaos.model.walls import sine

    wall = sine(n=24)
    runs = batch_runs(phi=np.array([0.3, 1.2, 2.9]), R=np.array([2.0, 4.0, 4.0]), r=1.5, y0=-2.0)
    steps = np.full(3, 3000, np.int64)
    a = run_section_kernel(wall, runs, steps, "linear", 10.0)
    b = run_section_kernel(wall, runs, steps, "linear", 10.0, geometry_R=9.0, parallel=False)
    for x, y in zip(a, b):
        assert x.tobytes() == y.tobytes()   # a wider hash lists more, and culling removes it exactly
    with pytest.raises(ParameterError, match="geometry_R must be >= every run's R"):
        run_section_kernel(wall, runs, steps, "linear", 10.0, geometry_R=3.0)


@pytest.mark.parametrize("shape, chunk_runs, block", [
    ((7, 3), 1, (1, 1)), ((7, 3), 2, (1, 2)), ((7, 3), 3, (1, 3)), ((7, 3), 7, (2, 3)), ((7, 3), 99, (7, 3)),
    ((4, 3, 5), 16, (1, 3, 5)), ((4, 3, 5), 14, (1, 2, 5)), ((4, 3, 5), 45, (3, 3, 5)),
])
def test_block_chunks_are_contiguous_blocks_of_the_grid(shape, chunk_runs, block):
    from wallchaos.sweep.plan import block_shape

    assert block_shape(shape, chunk_runs) == block
    axes = {name: np.linspace(0.5, 1.5, n) for name, n in zip(("phi", "y0", "r"), shape)}
    plan = make_plan(SweepSpec(walls=(sawtooth(), square()), labels=("a", "b"), axes=axes, steps=10))
    chunks = plan.block_chunks(chunk_runs)
    for w in (0, 1):
        mine = [c for c in chunks if c.wall == w]
        assert [c.index for c in mine] == list(range(len(mine)))
        assert mine[0].start == 0 and mine[-1].stop == math.prod(shape)
        assert all(a.stop == b.start for a, b in zip(mine, mine[1:]))        # contiguous, in order
        index = np.arange(math.prod(shape)).reshape(shape)
        for c in mine:                                                      # each one a block
            where = np.argwhere((index >= c.start) & (index < c.stop))
            lo, hi = where.min(axis=0), where.max(axis=0) + 1
            assert np.prod(hi - lo) == c.stop - c.start <= max(1, chunk_runs)
            assert all(h - l <= b for l, h, b in zip(lo, hi, block))
