"""Drawing a swarm frame: sectors coloured by what each robot sees."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import wallchaos as wc  # noqa: E402
from wallchaos.model import walls  # noqa: E402
from wallchaos.model.params import ParameterError  # noqa: E402
from wallchaos.plots.swarm import SEEN_COLOURS, plot_swarm_frame, swarm_wall  # noqa: E402


def test_frame_colours_follow_seen():
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_hex

    ds = wc.swarm("square", n=16, periods=4, phi="0.75pi", placement="random", seed=3, steps=30, every=10)
    fig, ax = plt.subplots()
    assert plot_swarm_frame(ds, 2, ax=ax) is ax
    wedges = ax.collections[0]
    colours = [to_hex(c, keep_alpha=False) for c in wedges.get_facecolors()]
    seen = ds["seen"].values[2]
    assert SEEN_COLOURS["wall"] in colours and set(colours) <= set(SEEN_COLOURS.values())
    assert len(colours) >= 16  # one sector per robot, more where a sector crosses the ring's ends
    assert ax.get_xlim() == (0.0, 40.0)
    assert np.isin(seen, [-2, -1]).any()
    plt.close(fig)
    with pytest.raises(ParameterError, match="frame i must be in"):
        plot_swarm_frame(ds, 99)


def test_arena_wall_round_trip():
    arena = walls.polygon([(-5, -5), (5, -5), (5, 5), (-5, 5)], name="box")
    ds = wc.swarm(arena, n=5, phi=1.0, seed=1, steps=3)
    w = swarm_wall(ds)
    assert w.kind == "polygon" and np.array_equal(w.vertices, arena.vertices)
