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
         "regime": (("phi", "y0"), np.tile([2, 3, 3, 4, 5, 7, 1, 0], (2, 1)).T.astype(np.int8)),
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


def _offsets(collection) -> np.ndarray:
    return np.asarray(collection.get_offsets())


def test_panels_draw_on_the_given_axes_and_make_no_figure(regime_ds, basin_ds):
    before = plt.get_fignums()
    for fn, data in ((plots.plot_bifurcation, regime_ds), (plots.plot_regimes, regime_ds),
                     (plots.plot_exponents, regime_ds), (plots.plot_basins, basin_ds),
                     (plots.plot_attractor_clouds, basin_ds)):
        ax = _bare()
        assert fn(data, ax) is ax
    assert plt.get_fignums() == before


def test_bifurcation_draws_every_finite_section_value_at_its_phi(regime_ds):
    ds = regime_ds.copy()
    ds["y"][0, 0, 3:] = np.nan                       # padding is not drawn
    ds["y_back"][2, 1, 0] = 7.0                      # one backward value, drawn apart
    ax = plots.plot_bifurcation(ds, _bare())
    fwd, back = ax.collections
    vals = ds["y"].values.reshape(8, -1)
    want = np.column_stack([np.repeat(ds["phi"].values, vals.shape[1]), vals.ravel()])
    np.testing.assert_array_equal(_offsets(fwd), want[np.isfinite(want[:, 1])])
    np.testing.assert_array_equal(_offsets(back), [[ds["phi"].values[2], 7.0]])
    assert fwd.get_rasterized() and ax.get_ylabel() == "y at x = kλ" and ax.get_xlim() == (0, math.pi)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0", "π/4", "π/2", "3π/4", "π"]
    assert len(plots.plot_bifurcation(ds, _bare(), backward=False).collections) == 1


def test_regimes_colour_each_cell_by_its_code(regime_ds):
    ax = plots.plot_regimes(regime_ds, _bare())
    mesh = ax.collections[0]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(2, 8), regime_ds["regime"].values.T)
    assert [t.get_text() for t in ax.get_yticklabels()] == ["-2", "-3"] and ax.get_ylabel() == "y0"
    names = [t.get_text() for t in ax.get_legend().get_texts()]
    assert names == ["left (2)", "backward (2)", "fixed point (2)", "periodic (4)", "quasi-periodic (2)",
                     "chaotic (2)", "disputed (2)"]
    # A disputed cell has a colour of its own, drawn where the code says.
    rgba = mesh.to_rgba(np.asarray(mesh.get_array()).reshape(2, 8))
    disputed = regime_ds["regime"].values.T == 7
    colours = {tuple(c) for c in rgba[disputed]}
    assert colours == {matplotlib.colors.to_rgba(plots.REGIME_COLORS[7])}
    assert not any(tuple(c) in colours for c in rgba[~disputed])


def test_exponents_one_line_per_initial_state_with_the_zero_band(regime_ds):
    ax = plots.plot_exponents(regime_ds, _bare(), zero=0.005)
    lam = regime_ds["lyapunov_transverse"].values
    points = [ln for ln in ax.lines if ln.get_marker() == "."]
    assert len(points) == 2
    for j, ln in enumerate(points):
        np.testing.assert_array_equal(ln.get_xdata(), regime_ds["phi"].values)
        np.testing.assert_array_equal(ln.get_ydata(), lam[:, j])
    assert ax.get_ylabel() == "λ⊥ [1/time]"
    (band,) = ax.patches
    ys = band.get_transform().transform(band.get_path().vertices)[:, 1]
    lo, hi = ax.transData.inverted().transform([[0, ys.min()], [0, ys.max()]])[:, 1]
    assert lo == pytest.approx(-0.005) and hi == pytest.approx(0.005)


def test_bifurcation_points_step_and_mark_each_point():
    phi = math.pi * np.arange(1, 9) / 8
    period = np.array([[1, 1, 2, 2, 4, 0, 0, 1]])
    regime = np.array([[2, 2, 3, 3, 3, 5, 5, 2]], np.int8)
    pts = [BifurcationPoint(-2.0, 0.7, 0.8, 2, 3, 1, 2, "period doubling", True),
           BifurcationPoint(-2.0, 2.0, 2.1, 3, 5, 4, 0, "regime change", False),
           BifurcationPoint(-3.0, 1.0, 1.1, 2, 3, 1, 2, "period doubling", None)]   # another y0: not drawn
    res = BifurcationPoints("square", pts, [], phi, np.array([-2.0]), regime, period)
    ax = plots.plot_bifurcation_points(res, _bare())
    step = ax.lines[0]
    np.testing.assert_array_equal(step.get_xdata(), phi)
    np.testing.assert_array_equal(step.get_ydata(), [1, 1, 2, 2, 4, np.nan, np.nan, 1])
    np.testing.assert_array_equal(ax.lines[1].get_xdata(), phi[5:7])       # the chaotic columns
    marks = ax.lines[2:]
    assert [ln.get_xdata()[0] for ln in marks] == [pytest.approx(0.75), pytest.approx(2.05)]
    assert [ln.get_linestyle() for ln in marks] == ["--", "-"]             # dashed: a border collision
    assert [ln.get_color() for ln in marks] == [plots.KIND_COLORS["period doubling"],
                                                 plots.KIND_COLORS["regime change"]]
    assert ax.get_ylabel() == "period"


def test_regime_map_stacks_diagram_regimes_and_exponent(regime_ds):
    axes = Figure().subplots(3, 1, sharex=True)
    out = plots.plot_regime_map(regime_ds, axes, zero=0.005, title="square wall")
    assert list(out) == list(axes)
    assert axes[0].get_title() == "square wall" and axes[0].get_xlabel() == "" and axes[1].get_xlabel() == ""
    assert axes[0].collections and axes[1].collections and axes[2].get_ylabel() == "λ⊥ [1/time]"


def test_basins_colour_each_state_by_its_attractor(basin_ds):
    ax = plots.plot_basins(basin_ds, _bare())
    np.testing.assert_array_equal(np.asarray(ax.collections[0].get_array()).reshape(2, 3),
                                  basin_ds["attractor"].values + 1)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["0: fixed point, y≈-4.00 (33%)", "1: chaotic, y≈-2.90 (50%)", "left the wall (17%)"]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("θ0 [rad]", "y0")


def test_attractor_clouds_draw_each_cloud(basin_ds):
    ax = plots.plot_attractor_clouds(basin_ds, _bare())
    for i, c in enumerate(ax.collections):
        np.testing.assert_array_equal(_offsets(c), np.column_stack([basin_ds["cloud_theta"].values[i],
                                                                    basin_ds["cloud_y"].values[i]]))
    assert len(ax.collections) == 2 and ax.get_xlabel() == "θ at x = kλ"


def test_lyapunov_settings_one_line_per_interval():
    vals = np.array([[0.09, 0.091], [0.092, 0.093], [0.094, 0.095]])
    table = xr.Dataset({"lyapunov": (("d0", "renorm"), vals)}, coords={"d0": [1e-10, 1e-8, 1e-6], "renorm": [0.5, 2.0]})
    ax = plots.plot_lyapunov_settings(table, _bare())
    assert [ln.get_label() for ln in ax.lines] == ["Δt = 0.5", "Δt = 2"]
    for k, ln in enumerate(ax.lines):
        np.testing.assert_array_equal(ln.get_xdata(), [1e-10, 1e-8, 1e-6])
        np.testing.assert_array_equal(ln.get_ydata(), vals[:, k])
    assert ax.get_xscale() == "log" and ax.get_ylabel() == "λ (flow) [1/time]"


def test_lyapunov_history_draws_both_running_estimates():
    t = np.arange(1.0, 11.0)
    ax = plots.plot_lyapunov_history(t, 1 / t, -1 / t, ax=_bare())
    flow, trans = ax.lines[:2]
    np.testing.assert_array_equal(flow.get_ydata(), 1 / t)
    np.testing.assert_array_equal(trans.get_ydata(), -1 / t)
    assert (flow.get_label(), trans.get_label()) == ("flow", "transverse")
    assert ax.get_xlabel() == "time after the transient"


def test_convergence_one_line_per_case_and_method():
    dts = np.array([0.1, 0.05, 0.025])
    spread = np.array([[[1e-2, 5e-3, 2e-3], [1e-4, 6e-6, 4e-7]], [[3e-2, 2e-2, 1e-2], [2e-2, 1e-2, 2e-2]]])
    ds = xr.Dataset({"spread": (("case", "method", "dt"), spread),
                     "lambda_t": (("case", "method", "dt"), -spread)},
                    coords={"case": ["sawtooth 19/64pi", "square 1/4pi"], "method": ["rk4", "events"], "dt": dts})
    ax = plots.plot_convergence(ds, _bare())
    assert len(ax.lines) == 4 and ax.get_xscale() == "log" and ax.get_yscale() == "log"
    for ln, (c, m) in zip(ax.lines, [(0, 0), (0, 1), (1, 0), (1, 1)]):
        np.testing.assert_array_equal(ln.get_xdata(), dts)
        np.testing.assert_array_equal(ln.get_ydata(), spread[c, m])
        assert ln.get_linestyle() == ("--" if m == 0 else "-")
    assert ax.lines[0].get_color() == ax.lines[1].get_color() != ax.lines[2].get_color()
    ds["lambda_t"][1, 1, 0] = 3.4                               # off the scale: at the edge, marked
    lam = plots.plot_convergence(ds, _bare(), var="lambda_t")
    assert lam.get_yscale() == "linear" and lam.get_ylabel() == "λ⊥ [1/time]"
    assert lam.lines[3].get_ydata()[0] == plots.LAMBDA_CLIP and lam.lines[4].get_marker() == "^"
    assert [t.get_text() for t in lam.get_xticklabels()] == ["0.1", "0.05", "0.025"]
