"""The chaos figures draw on the axes they are given, make none of their own, and return them."""

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from wallchaos.plots import chaos as plots  # noqa: E402
from wallchaos.measures.bifpoints import BifurcationPoint, BifurcationPoints  # noqa: E402


@pytest.fixture
def regime_ds():
    phi = math.pi * np.arange(1, 9) / 8
    y0 = np.array([-2.0, -3.0])
    rng = np.random.default_rng(0)
    return xr.Dataset(
        {"y": (("phi", "y0", "point"), rng.normal(size=(8, 2, 5))),
         "y_back": (("phi", "y0", "point"), np.full((8, 2, 5), np.nan)),
         "regime": (("phi", "y0"), np.tile([2, 3, 3, 4, 5, 5, 1, 0], (2, 1)).T.astype(np.int8)),
         "lyapunov_transverse": (("phi", "y0"), rng.normal(size=(8, 2)) * 0.05)},
        coords={"phi": phi, "y0": y0})


@pytest.fixture
def basin_ds():
    return xr.Dataset(
        {"attractor": (("y0", "theta0"), np.array([[0, 1, -1], [1, 1, 0]])),
         "attractor_regime": ("attractor_id", np.array([2, 5], np.int8)),
         "attractor_period": ("attractor_id", np.array([1, 0])),
         "attractor_fraction": ("attractor_id", np.array([2 / 6, 3 / 6])),
         "attractor_y": ("attractor_id", np.array([-4.0, -2.9])),
         "cloud_y": (("attractor_id", "point"), np.array([[-4.0, -4.0], [-2.8, -3.0]])),
         "cloud_theta": (("attractor_id", "point"), np.array([[0.1, 0.1], [0.5, 0.6]]))},
        coords={"y0": [-3.0, -2.0], "theta0": [-0.5, 0.0, 0.5]})


def _bare():
    return Figure().subplots()


def test_single_panels_use_the_given_axes(regime_ds, basin_ds):
    before = plt.get_fignums()
    for fn, data in ((plots.plot_bifurcation, regime_ds), (plots.plot_regimes, regime_ds),
                     (plots.plot_exponents, regime_ds), (plots.plot_basins, basin_ds),
                     (plots.plot_attractor_clouds, basin_ds)):
        ax = _bare()
        assert fn(data, ax) is ax
        assert ax.has_data() or ax.collections, fn.__name__
    assert plt.get_fignums() == before


def test_bifurcation_points_rasterised_and_marked(regime_ds):
    ax = _bare()
    plots.plot_bifurcation(regime_ds, ax)
    assert all(c.get_rasterized() for c in ax.collections)
    res = BifurcationPoints("square", [BifurcationPoint(-2.0, 1.0, 1.001, 2, 3, 1, 2, "period doubling", True)], [],
                            regime_ds["phi"].values, np.array([-2.0]), regime_ds["regime"].values[:, :1].T,
                            np.ones((1, 8), np.int64))
    ax = _bare()
    assert plots.plot_bifurcation_points(res, ax) is ax
    assert any(line.get_linestyle() == "--" for line in ax.lines)   # a border collision


def test_regime_map_panels(regime_ds):
    fig = Figure()
    axes = fig.subplots(3, 1, sharex=True)
    assert list(plots.plot_regime_map(regime_ds, axes, zero=0.005)) == list(axes)


def test_lyapunov_figures():
    table = xr.Dataset({"lyapunov": (("d0", "renorm"), np.full((3, 2), 0.09))},
                       coords={"d0": [1e-10, 1e-8, 1e-6], "renorm": [0.5, 2.0]})
    ax = _bare()
    assert plots.plot_lyapunov_settings(table, ax) is ax and len(ax.lines) == 2
    ax = _bare()
    t = np.arange(1.0, 11.0)
    assert plots.plot_lyapunov_history(t, 1 / t, -1 / t, ax=ax) is ax


def test_save_figure_is_atomic(tmp_path, monkeypatch):
    fig = Figure()
    fig.subplots().plot([0, 1])
    plots.save_figure(fig, tmp_path / "f.svg")
    assert (tmp_path / "f.svg").exists()

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", boom)
    with pytest.raises(RuntimeError):
        plots.save_figure(fig, tmp_path / "g.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.svg"]
