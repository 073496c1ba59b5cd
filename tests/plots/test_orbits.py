"""Plot functions draw on the Axes they are given (a bare Figure's), return it, and compute nothing."""

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from wallchaos import measures as analysis
from wallchaos.paper import figures
from wallchaos import plots  # noqa: E402
from wallchaos.model.params import ParameterError  # noqa: E402


@pytest.fixture(scope="module")
def data():
    return {
        "walls": analysis.wall_profiles(),
        "traj": analysis.trajectory("sawtooth", phi="19/64pi", t_max=100, transient=0.3),
        "sweep": analysis.r_sweep("sawtooth", phi=math.pi / 64, r=[2.0, 3.0], t_max=60),
        "cobweb": analysis.cobweb("sawtooth", phi="19/64pi", t_max=300, log_shift=2.65),
        "bif": analysis.bifurcation("square", phi_count=6, y0=[-1.0, -2.0, -3.0], t_max=150),
        "poincare": analysis.poincare("square", phi=[math.pi / 2], y0=[-2.0, -3.0], t_max=150),
        "att": analysis.attractor_paths("square", phi=[math.pi / 2], y0=[-2.0, -3.0], t_max=60),
    }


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


def test_every_composer_draws_and_saves(data, tmp_path):
    cases = [("walls", data["walls"], {}), ("trajectory", data["traj"], {"kinds": ["xy", "y_theta"]}),
             ("path_and_section", data["traj"], {}), ("backward_path", data["traj"], {}),
             ("r_sweep", data["sweep"], {"panels": True}), ("cobweb", data["cobweb"], {}),
             ("bifurcation", data["bif"], {"color_by_y0": True}), ("poincare", data["poincare"], {}),
             ("attractors_3d", data["att"], {})]
    assert {c[0] for c in cases} == set(figures.COMPOSERS)
    for name, ds, opts in cases:
        res = figures.save(ds, name, [tmp_path / f"{name}.png"], caption=f"caption of {name}", **opts)
        assert res["figures"][0].read_bytes()[:4] == b"\x89PNG"
        with xr.open_dataset(res["data"]) as back:
            assert back.attrs["figure"] == name and back.attrs["caption"] == f"caption of {name}"
        out = figures.redraw(res["data"], [tmp_path / f"{name}_again.svg"])
        assert out[0].read_text().count("<svg") == 1


def test_save_and_redraw_refuse_bad_files(data, tmp_path):
    with pytest.raises(ParameterError, match="must end in one of .png, .svg, .pdf"):
        figures.save_figure(Figure(), tmp_path / "a.jpg")
    with pytest.raises(ParameterError, match="unknown figure"):
        figures.compose(data["walls"], "histogram")
    with pytest.raises(ParameterError, match="does not exist"):
        figures.redraw(tmp_path / "nothing.nc", [tmp_path / "x.png"])
    plain = tmp_path / "plain.nc"
    xr.Dataset({"a": ("x", np.arange(3))}).to_netcdf(plain, engine="h5netcdf")
    with pytest.raises(ParameterError, match="no 'figure' attribute"):
        figures.redraw(plain, [tmp_path / "x.png"])
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    with pytest.raises(ParameterError, match="cannot be read as netCDF"):
        figures.redraw(junk, [tmp_path / "x.png"])
    assert not (tmp_path / "x.png").exists()


def test_describe_run_states_the_parameters(data):
    text = figures.describe_run(data["traj"].attrs)
    for part in ("sawtooth wall", "A = 1", "λ = 10", "Φ = 19/64π", "R = 4", "r = 3", "α = 1", "Δt = 0.1",
                 "y0 = -2", "T = 100", "first 30 % discarded"):
        assert part in text, part
