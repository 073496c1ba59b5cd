"""``wallchaos reproduce --quick``: every figure, its data and the report, checked."""

import json
import math
import re

import numpy as np
import pytest
import xarray as xr

import naive_figures
import wallchaos as wc
from wallchaos.paper import reproduce as rp
from wallchaos.model.params import PAPER_Y0
from wallchaos.cli import main
from wallchaos.model.params import ParameterError


@pytest.fixture
def out(quick_out):
    return quick_out


def _open(path):
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def test_every_figure_and_its_data_exist(out):
    for spec in rp.FIGURES:
        for suffix in (".png", ".svg", ".nc"):
            f = out / f"{spec.stem}{suffix}"
            assert f.is_file() and f.stat().st_size > 1000, f
        assert (out / f"{spec.stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert b"<svg" in (out / f"{spec.stem}.svg").read_bytes()[:2000]
    assert len(rp.FIGURES) == 13
    # Nothing half-written is left behind.
    assert not [p for p in out.iterdir() if p.name.endswith(".part")]


def test_bifurcation_data_have_the_papers_protocol(out):
    st = rp.ReproduceSettings.coarse()
    for stem, wall, value in (("fig06_bifurcation_sawtooth_y", "sawtooth", "y"),
                              ("fig08_bifurcation_triangle_theta", "triangle", "theta"),
                              ("fig09_bifurcation_square_y", "square", "y")):
        ds = _open(out / f"{stem}.nc")
        assert ds.attrs["wall"] == wall and ds.attrs["value"] == value and ds.attrs["direction"] == "forward"
        assert ds.sizes["phi"] == st.phi_count and ds.sizes["y0"] == 9
        np.testing.assert_allclose(ds["phi"].values, math.pi * np.arange(1, st.phi_count + 1) / st.phi_count)
        np.testing.assert_allclose(ds["y0"].values, PAPER_Y0)
        assert ds.attrs["steps"] == round(st.t_max / 0.1) and ds.attrs["transient"] == 0.3
        assert (ds.attrs["R"], ds.attrs["r"], ds.attrs["alpha"], ds.attrs["v"], ds.attrs["dt"]) == (4, 3, 1, 1, 0.1)
        assert ds[value].dims == ("phi", "y0", "point") and f"{value}_back" in ds
        assert ds["density"].shape == (st.phi_count, ds.sizes["bin"])
        for name in ("n_distinct", "spread", "jump", "n_bands", "n_groups", "n_drifting_back", "n_backward_only"):
            assert ds[name].dims == ("phi",), name
        for name in ("period", "spread_run", "late_drift", "motion", "settling"):
            assert ds[name].dims == ("phi", "y0"), name
        # Kept values: the forward crossings after the first 30 %.
        kept = np.isfinite(ds[value].values).sum(axis=-1)
        np.testing.assert_array_equal(kept, ds["n_forward"].values - np.ceil(0.3 * ds["n_forward"].values - 1e-9))
        assert ds.attrs["figure"] == "bifurcation" and ds.attrs["caption"]


def test_a_bifurcation_column_matches_the_naive_reference(out):
    """Φ = 3π/64 on the sawtooth, all nine runs, against the plain-Python integrator and section.

    The naive runs cover the first 5000 of the 10000 steps; the kept values they reach
    (those after the first 30 % of each run's crossings) must equal the stored ones.
    """
    ds = _open(out / "fig06_bifurcation_sawtooth_y.nc")
    k = 3
    phi = float(ds["phi"].values[k - 1])
    assert phi == pytest.approx(3 * math.pi / 64)
    steps = 5000
    ref = naive_figures.bifurcation_column(wc.get_wall("sawtooth"), phi, list(PAPER_Y0), steps, transient=0.0)
    compared = 0
    for j in range(9):
        n_total = int(ds["n_forward"].values[k - 1, j])
        drop = math.ceil(0.3 * n_total - 1e-9)
        naive_kept = np.array(ref[j][drop:])
        got = ds["y"].values[k - 1, j]
        got = got[np.isfinite(got)][:naive_kept.size]
        assert naive_kept.size > 10
        np.testing.assert_allclose(got, naive_kept, rtol=0, atol=1e-9)
        compared += naive_kept.size
    assert compared > 100


def test_other_data_files_hold_what_their_figures_draw(out):
    walls = _open(out / "fig01_walls.nc")
    assert list(walls["wall"].values) == ["sine", "square", "triangle", "sawtooth"]
    low = _open(out / "fig02_sawtooth_path_pi_64.nc")
    assert low.attrs["phi"] == pytest.approx(math.pi / 64) and (low["x_mod"].values < 10).all()
    sweep = _open(out / "fig03_r_sweep.nc")
    np.testing.assert_allclose(sweep["r"].values, [1.5, 2.0, 2.5, 3.0, 3.5])
    cob = _open(out / "fig05_cobweb_sawtooth.nc")
    assert cob.attrs["log_shift"] == 2.65
    np.testing.assert_allclose(cob["u"].values, np.log(cob["raw"].values + 2.65))
    back = _open(out / "fig07_sawtooth_backward_15pi_16.nc")
    assert back.attrs["phi"] == pytest.approx(15 * math.pi / 16)
    poin = _open(out / "fig10_poincare_square.nc")
    np.testing.assert_allclose(poin["phi"].values, [49 * math.pi / 64, 15 * math.pi / 16])
    assert poin["y"].dims == ("phi", "y0", "point") and poin.sizes["y0"] == 9
    att = _open(out / "fig12_attractors_3d_square.nc")
    assert att["x_mod"].dims == ("phi", "y0", "t") and att["phi"].values[0] == pytest.approx(49 * math.pi / 64)
    ext = _open(out / "fig13_r_extremes.nc")
    np.testing.assert_allclose(ext["r"].values, [4.0, 0.0])
    planes = _open(out / "fig11_phase_planes_sawtooth.nc")
    assert json.loads(planes.attrs["figure_options"])["kinds"] == ["xy", "x_theta", "y_theta"]


def test_report_sets_each_claim_beside_a_verdict(out):
    md = (out / "report.md").read_text()
    claims = json.loads((out / "claims.json").read_text())
    keys = {c["key"] for c in claims}
    for key in ("sawtooth_channel", "dies_down_half_pi", "sawtooth_period_doubling", "sawtooth_backward",
                "triangle_first_chaos", "triangle_disconnect", "square_first_chaos", "square_disconnect_y0",
                "square_sharp_transition", "r_extremes"):
        assert key in keys, key
    assert all(c["verdict"] in ("agrees", "differs", "cannot be decided") for c in claims)
    for spec in rp.FIGURES:
        assert f"]({spec.stem}.png)" in md, spec.stem
    assert "How the verdicts are reached" in md and "Beyond the paper" not in md


def test_report_asks_whether_each_claim_survives_dt_to_zero(out):
    md = (out / "report.md").read_text()
    assert "## Does it survive Δt → 0?" in md and "**The rule.**" in md and "](flow_convergence.png)" in md
    ds = _open(out / "flow_convergence.nc")
    assert list(ds["method"].values) == ["rk4", "events"] and list(ds["dt"].values) == [0.1, 0.05, 0.025]
    assert ds.sizes["case"] == 5 and set(ds["verdict"].values) <= {"periodic orbit", "chaos survives",
                                                                   "aperiodic, not chaotic"}
    # The sawtooth's channel at 19π/64 is a periodic orbit of the flow; its full chaos at 121π/128 survives.
    verdict = dict(zip(ds["case"].values, ds["verdict"].values))
    assert verdict["sawtooth 19/64pi"] == "periodic orbit" and verdict["sawtooth 121/128pi"] == "chaos survives"
    for case in ds["case"].values:
        assert f"{case.replace('pi', 'π')}" in md


def test_html_report_is_self_contained(out):
    page = (out / "report.html").read_text()
    srcs = re.findall(r'<img[^>]*src="([^"]+)"', page)
    assert len(srcs) == len(rp.FIGURES) + 1       # and the "Does it survive Δt → 0?" figure
    assert all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "<table>" in page and "agrees" in page


def test_redraw_from_saved_data(out, tmp_path):
    target = tmp_path / "again.png"
    assert main(["redraw", str(out / "fig09_bifurcation_square_y.nc"), "--out", str(target)]) == 0
    assert target.read_bytes()[:4] == b"\x89PNG"


def test_out_dir_checks(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ParameterError, match="is not a folder"):
        rp.check_out_dir(f)
    with pytest.raises(ParameterError, match="parent"):
        rp.check_out_dir(tmp_path / "a" / "b")
    with pytest.raises(ParameterError, match="phi_count must be >= 8"):
        rp.ReproduceSettings(phi_count=2)


def test_a_section_with_a_table_and_an_image_reaches_the_html(tmp_path):
    """What the "beyond the paper" section holds (a table, a linked PNG) survives into the HTML, inlined."""
    from PIL import Image

    from wallchaos.paper import report

    Image.new("RGB", (4, 4), "red").save(tmp_path / "lyap.png")
    text = "### Lyapunov exponents\n\n| Φ | λ |\n|---|---|\n| π/4 | 0.1 |\n\n![lyap](lyap.png)\n"
    page = report.markdown_to_html(text, base=tmp_path)
    assert "<table>" in page and 'src="data:image/png;base64,' in page


def test_claims_of_chaos_read_the_lyapunov_exponent(out):
    """Where the paper names chaos, the verdict rests on λ⊥ of the nine runs there."""
    from wallchaos.paper.claims import LYAPUNOV_POINTS

    lyap = _open(out / "lyapunov_claims.nc")
    assert lyap.sizes["run"] == 9 * len(LYAPUNOV_POINTS)
    for wall, phi in LYAPUNOV_POINTS:
        sel = (lyap["wall"].values == wall) & np.isclose(lyap["phi"].values, phi)
        assert sel.sum() == 9 and np.isfinite(lyap["lyapunov_transverse"].values[sel]).all()
    claims = {c["key"]: c for c in json.loads((out / "claims.json").read_text())}
    for key in ("sawtooth_channel", "triangle_first_chaos", "square_first_chaos"):
        L = claims[key]["numbers"]["lyapunov"]
        assert L["runs"] == 9 and "Transverse Lyapunov exponents" in claims[key]["finding"]
        if L["reading"] == "not chaotic":
            assert claims[key]["verdict"] == "differs"
