"""The report: Markdown to self-contained HTML, and the rules that turn measures into verdicts."""

import math

import numpy as np
import pytest
import xarray as xr
from PIL import Image

from wallchaos.paper import claims
from wallchaos.paper import report
from wallchaos.measures.bifurcation import density, measure_columns
from wallchaos.model.params import ParameterError


def test_markdown_subset_to_html(tmp_path):
    Image.new("RGB", (3, 3), "blue").save(tmp_path / "f.png")
    text = ("# Title\n\nSome *emphasis* and `code`.\n\n| a | b |\n|---|---|\n| 1 | x \\| y |\n\n"
            "- one\n- two\n\n```\nliteral <tag>\n```\n\n![a figure](f.png)\n\n![remote](https://example.org/x.png)\n")
    page = report.markdown_to_html(text, title="T & U", base=tmp_path)
    assert page.startswith("<!DOCTYPE html>") and "<title>T &amp; U</title>" in page
    assert "<h1>Title</h1>" in page and "<em>emphasis</em>" in page and "<code>code</code>" in page
    assert "<table>" in page and "<td>x | y</td>" in page and "<li>two</li>" in page
    assert "literal &lt;tag&gt;" in page
    assert 'src="data:image/png;base64,' in page and 'src="https://example.org/x.png"' in page


def test_missing_image_is_an_error(tmp_path):
    with pytest.raises(ParameterError, match="report image 'gone.png' does not exist"):
        report.markdown_to_html("![x](gone.png)", base=tmp_path)


# --- verdict rules on synthetic diagrams -------------------------------------------------


def _diagram(values, phis=None, value="y"):
    """A bifurcation-like dataset from values (phi, y0, point), measured as the real one is."""
    values = np.asarray(values, dtype=float)
    n_phi, n_y0, _ = values.shape
    phis = np.pi * np.arange(1, n_phi + 1) / n_phi if phis is None else np.asarray(phis)
    ds = xr.Dataset(
        {value: (("phi", "y0", "point"), values),
         f"{value}_back": (("phi", "y0", "point"), np.full_like(values, np.nan)),
         "x_final": (("phi", "y0"), np.full((n_phi, n_y0), 100.0)),
         "late_drift": (("phi", "y0"), np.full((n_phi, n_y0), 1.0))},
        coords={"phi": phis, "y0": -1.0 - 0.5 * np.arange(n_y0)},
        attrs={"value": value, "direction": "forward", "x0": 0.0, "steps": 1000, "dt": 0.1, "wall": "test"},
    )
    return density(measure_columns(ds), bins=50)


def _chaos(rng, n, centre, width):
    return centre + width * rng.random(n)


def test_onset_disconnect_and_sharp_transition_are_found():
    rng = np.random.default_rng(1)
    n_phi, n_y0, n_pt = 64, 3, 80
    vals = np.empty((n_phi, n_y0, n_pt))
    for i in range(n_phi):
        for j in range(n_y0):
            if i < 40:
                vals[i, j] = -2.0 + 0.01 * i                       # a fixed point moving slowly
            else:
                vals[i, j] = _chaos(rng, n_pt, -4.0, 1.5)           # wide chaos, after a jump
    ds = _diagram(vals)
    phis = ds["phi"].values
    assert claims.irregular_onset(ds) == pytest.approx(phis[40])
    assert claims.visible_onset(ds) == pytest.approx(phis[40])
    d = claims.disconnects(ds)
    assert [p for p, _ in d] == [pytest.approx(phis[40])]
    s = claims.sharp_transitions(ds)
    assert [p for p, _ in s] == [pytest.approx(phis[40])]
    assert claims.full_chaos_onset(ds) == pytest.approx(phis[40])


def test_band_doublings_are_counted():
    n_pt = 64
    cols = []
    for bands in (1, 1, 2, 2, 4, 4, 8):
        base = np.array([-5.0 + k for k in range(bands)])
        cols.append(np.tile(base, n_pt // bands)[:n_pt])
    vals = np.array(cols)[:, None, :]
    ds = _diagram(vals, phis=np.linspace(0.5, 1.0, 7) * np.pi)
    d = claims.band_doublings(ds, 0.0, np.pi)
    assert d[2] == pytest.approx(ds["phi"].values[2]) and d[4] == pytest.approx(ds["phi"].values[4])
    assert d[8] == pytest.approx(ds["phi"].values[6])
    # Periodic columns: periods 1, 2, 4, 8 found.
    assert list(ds["period"].values[:, 0]) == [1, 1, 2, 2, 4, 4, 8]


def test_converging_runs_are_not_irregular():
    t = np.arange(200)
    conv = -3.0 + np.exp(-t / 15.0) * np.cos(2.1 * t)
    ds = _diagram(np.tile(conv, (4, 2, 1)))
    assert (ds["period"].values == 0).all() and (ds["settling"].values < 0.1).all()
    assert math.isnan(claims.irregular_onset(ds))


def test_claim_verdicts_only_take_known_values():
    assert set(report.VERDICT_MARK) == {claims.AGREES, claims.DIFFERS, claims.UNDECIDED}
    c = claims.Claim("k", "paper", "found", claims.AGREES, ["fig01"], {"x": np.float64(1.5), "y": math.nan})
    assert c.as_dict()["numbers"] == {"x": 1.5, "y": None}
