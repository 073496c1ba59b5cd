"""Whole figures: every composer draws and saves with its data, redraws from it; saving is atomic."""


import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

from figure_data import figure_data
from wallchaos.model.params import ParameterError
from wallchaos.paper import figures


@pytest.fixture(scope="module")
def data():
    return figure_data()


def _convergence_table():
    """A small Δt → 0 table of the shape measures.convergence.flow_convergence returns."""
    dims = ("case", "method", "dt")
    spread = np.array([[[1e-2, 5e-3], [1e-4, 6e-6]]])
    return xr.Dataset({"spread": (dims, spread), "lambda_t": (dims, np.array([[[-0.6, -0.6], [-0.6, 3.4]]]))},
                      coords={"case": ["sawtooth 19/64pi"], "method": ["rk4", "events"], "dt": [0.1, 0.05]})


def test_every_composer_draws_and_saves(data, tmp_path):
    cases = [("walls", data["walls"], {}), ("trajectory", data["traj"], {"kinds": ["xy", "y_theta"]}),
             ("path_and_section", data["traj"], {}), ("backward_path", data["traj"], {}),
             ("r_sweep", data["sweep"], {"panels": True}), ("cobweb", data["cobweb"], {}),
             ("bifurcation", data["bif"], {"color_by_y0": True}), ("poincare", data["poincare"], {}),
             ("attractors_3d", data["att"], {}), ("convergence", _convergence_table(), {})]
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


def test_new_figure_is_bare_and_chooses_no_backend():
    import matplotlib
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    before = plt.get_fignums()
    fig = figures.new_figure(4.0, 3.0)
    assert tuple(fig.get_size_inches()) == (4.0, 3.0) and fig.get_layout_engine() is not None
    assert figures.new_figure(4.0, 3.0, layout=None).get_layout_engine() is None
    assert plt.get_fignums() == before and matplotlib.get_backend() == backend


def test_save_figure_is_atomic(tmp_path, monkeypatch):
    fig = Figure()
    fig.subplots().plot([0, 1])
    figures.save_figure(fig, tmp_path / "f.svg")
    assert (tmp_path / "f.svg").exists()

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", boom)
    with pytest.raises(RuntimeError):
        figures.save_figure(fig, tmp_path / "g.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.svg"]


def test_a_composed_figure_carries_its_caption_and_the_data_drawn(data):
    fig = figures.compose(data["walls"], "walls", caption="the four walls")
    texts = [t.get_text() for t in fig.texts]
    assert any("the four walls" in t for t in texts)
    drawn = [ax for ax in fig.axes if ax.lines]
    assert len(drawn) == data["walls"].sizes["wall"]
    row = data["walls"].isel(wall=0)
    np.testing.assert_array_equal(drawn[0].lines[0].get_xdata(), row["x"].values)
