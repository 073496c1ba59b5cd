"""Plot functions draw on the Axes they are given (a bare Figure's), return it, and compute nothing."""

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from figure_data import figure_data
from wallchaos import measures as analysis
from wallchaos import plots  # noqa: E402
from wallchaos.model.params import ParameterError  # noqa: E402


@pytest.fixture(scope="module")
def data():
    return figure_data()


def _ax():
    return Figure().add_subplot()


def _drew(ax):
    return ax.lines or ax.collections or ax.patches


@pytest.mark.parametrize("call", [
    lambda d, ax: plots.plot_wall(d["walls"], ax=ax, wall="triangle"),
    lambda d, ax: plots.plot_trajectory(d["traj"], ax=ax, kind="xy"),
    lambda d, ax: plots.plot_trajectory(d["traj"], ax=ax, kind="x_theta"),
    lambda d, ax: plots.plot_trajectory(d["traj"], ax=ax, kind="y_theta", mod=False),
    lambda d, ax: plots.plot_trajectory(d["traj"], ax=ax, kind="t_x"),
    lambda d, ax: plots.plot_r_sweep(d["sweep"], ax=ax),
    lambda d, ax: plots.plot_r_sweep(d["sweep"], ax=ax, mod=False, fit_path=True),
    lambda d, ax: plots.plot_section_series(d["traj"], ax=ax),
    lambda d, ax: plots.plot_cobweb(d["cobweb"], ax=ax),
    lambda d, ax: plots.plot_bifurcation(d["bif"], ax=ax),
    lambda d, ax: plots.plot_bifurcation(d["bif"], ax=ax, color_by_y0=True, show_backward=True),
    lambda d, ax: plots.plot_run_motion(d["bif"], ax=ax),
    lambda d, ax: plots.plot_poincare(d["poincare"].isel(phi=0), ax=ax),
    lambda d, ax: plots.plot_robot_frame(d["traj"], 50, ax=ax),
])
def test_plot_draws_on_the_given_axes(data, call):
    ax = _ax()
    assert call(data, ax) is ax
    assert _drew(ax)


def test_axes_are_labelled_in_the_papers_terms(data):
    ax = plots.plot_bifurcation(data["bif"], ax=_ax())
    assert ax.get_xlabel() == "Φ/π" and ax.get_ylabel() == "y at x = kλ"
    ax = plots.plot_trajectory(data["traj"], ax=_ax(), kind="x_theta")
    assert ax.get_xlabel() == "x mod λ" and ax.get_ylabel() == "θ (rad)"
    ax = plots.plot_cobweb(data["cobweb"], ax=_ax())
    assert "2.65" in ax.get_xlabel() and "log" in ax.get_xlabel()


def test_frames_fitted_to_the_path_hold_it(data):
    ds = analysis.poincare("square", phi=[15 * math.pi / 16], y0=[-2.0, -3.0], t_max=300).isel(phi=0)
    assert np.isfinite(ds["y_back"].values).any()  # the case where the frame is fitted
    ax = plots.plot_poincare(ds, ax=_ax())
    y = ds["y"].values[np.isfinite(ds["y"].values)]
    th = ds["theta"].values[np.isfinite(ds["theta"].values)]
    assert ax.get_ylim()[0] <= y.min() and ax.get_ylim()[1] >= y.max()
    assert ax.get_xlim()[0] <= th.min() and ax.get_xlim()[1] >= th.max()
    ax = plots.plot_trajectory(data["traj"], ax=_ax(), mod=False, fit_path=True)
    assert ax.get_xlim()[0] <= data["traj"]["x"].values.min() and ax.get_xlim()[1] >= data["traj"]["x"].values.max()
    assert ax.get_xlim()[1] - ax.get_xlim()[0] < 2 * np.ptp(data["traj"]["x"].values)


def test_3d_view_needs_3d_axes(data):
    fig = Figure()
    ax3 = fig.add_subplot(projection="3d")
    assert plots.plot_attractors_3d(data["att"].isel(phi=0), ax=ax3) is ax3
    assert plots.plot_attractors_3d(data["att"].isel(phi=0), ax=fig.add_subplot(projection="3d"), color_by="y0")
    with pytest.raises(ParameterError, match="3-D Axes"):
        plots.plot_attractors_3d(data["att"].isel(phi=0), ax=_ax())
    with pytest.raises(ParameterError, match="color_by"):
        plots.plot_attractors_3d(data["att"].isel(phi=0), ax=ax3, color_by="mood")


def test_axes_made_only_when_none_given(data):
    ax = plots.plot_wall(data["walls"])
    assert ax.figure is not None and ax.lines


def test_plot_argument_errors(data):
    with pytest.raises(ParameterError, match="kind must be one of"):
        plots.plot_trajectory(data["traj"], ax=_ax(), kind="xz")
    with pytest.raises(ParameterError, match="wall must be one of"):
        plots.plot_wall(data["walls"], ax=_ax(), wall="flat")
    with pytest.raises(ParameterError, match=r"frame i must be in \[0, 1000\]"):
        plots.plot_robot_frame(data["traj"], 5000, ax=_ax())


def test_backward_runs_are_marked(data):
    bif = analysis.bifurcation("flat", phi=[1.0, 1.5], y0=[-50.0], theta0=math.pi, r=4.0, t_max=120)
    ax = plots.plot_bifurcation(bif, ax=_ax())
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "runs drifting in −x" in labels and "backward-only runs" in labels


# --- what is drawn: the data on the axes, the labels ------------------------------------------


def test_wall_draws_its_vertices(data):
    ax = plots.plot_wall(data["walls"], ax=_ax(), wall="triangle")
    row = data["walls"].sel(wall="triangle")
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), row["x"].values)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), row["y"].values)
    assert ax.get_title(loc="left") == "triangle" and (ax.get_xlabel(), ax.get_ylabel()) == ("x", "y")


@pytest.mark.parametrize("kind, h, v, labels", [
    ("xy", "x_mod", "y", ("x mod λ", "y")),
    ("x_theta", "x_mod", "theta", ("x mod λ", "θ (rad)")),
    ("y_theta", "y", "theta", ("y", "θ (rad)")),
])
def test_trajectory_draws_every_state_split_at_the_transient(data, kind, h, v, labels):
    d = data["traj"]
    ax = plots.plot_trajectory(d, ax=_ax(), kind=kind)
    settled = d["settled"].values.astype(bool)
    transient, path = ax.lines[:2]
    np.testing.assert_array_equal(transient.get_xdata(), d[h].values[~settled])
    np.testing.assert_array_equal(path.get_xdata(), d[h].values[settled])
    np.testing.assert_array_equal(path.get_ydata(), d[v].values[settled])
    assert (transient.get_label(), path.get_label()) == ("transient", "path")
    assert (ax.get_xlabel(), ax.get_ylabel()) == labels
    if kind == "xy":   # the wall over one period, under x mod λ
        np.testing.assert_array_equal(ax.lines[2].get_xdata(), d["wall_period_x"].values)


def test_cobweb_draws_the_return_map_and_the_staircase(data):
    d = data["cobweb"]
    ax = plots.plot_cobweb(d, ax=_ax())
    stair, points = ax.lines[0], ax.lines[-1]
    np.testing.assert_array_equal(stair.get_xdata(), d["stair_x"].values)
    np.testing.assert_array_equal(points.get_xdata(), d["u_prev"].values)
    np.testing.assert_array_equal(points.get_ydata(), d["u_next"].values)
    assert ax.get_xlabel() == r"$\log(y_{n} + 2.65)$" and ax.get_ylabel() == r"$\log(y_{n+1} + 2.65)$"


def test_poincare_draws_each_initial_state(data):
    d = data["poincare"].isel(phi=0)
    ax = plots.plot_poincare(d, ax=_ax(), show_backward=False)
    assert [ln.get_label() for ln in ax.lines] == ["y0 = -2", "y0 = -3"]
    for j, ln in enumerate(ax.lines):
        np.testing.assert_array_equal(ln.get_xdata(), d["theta"].values[j])
        np.testing.assert_array_equal(ln.get_ydata(), d["y"].values[j])
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("θ at x = kλ (rad)", "y at x = kλ")
