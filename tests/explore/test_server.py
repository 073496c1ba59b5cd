"""The explorer's endpoints, called directly: answers, refusals, limits, cancellation, files."""

import io
import json
import math
import re
import time

import numpy as np
import pytest
import xarray as xr

import wallchaos as wc
from wallchaos import config
from wallchaos.model.params import PAPER_Y0
from wallchaos.explore.server import STATIC


def _lines(resp):
    return [json.loads(line) for line in resp]


def test_fields_and_page(explorer):
    status, meta = explorer.json("api/fields")
    assert status == 200 and meta["fields"]["phi"] == "1/4pi" and "custom" in meta["walls"]
    assert meta["limits"]["max_phi_count"] == config.EXPLORE_MAX_PHI_COUNT
    status, body, headers = explorer.get("")
    assert status == 200 and b"app.js" in body and "frame-ancestors 'none'" in headers["Content-Security-Policy"]
    status, body, _ = explorer.get("static/app.js")
    assert status == 200 and b"requestDiagram" in body


def test_static_files_need_nothing_from_outside():
    # No CDN: every file the page loads ships in the package (the SVG namespace is a name, not a load).
    for path in STATIC.iterdir():
        text = path.read_text()
        urls = [u for u in re.findall(r"https?://[^\s\"'`)]+", text) if u != "http://www.w3.org/2000/svg"]
        assert not urls, (path.name, urls)


def test_run_matches_the_api(explorer):
    status, got = explorer.json("api/run", wall="triangle", phi="3/16pi", t_max="1000")
    assert status == 200
    sec = wc.section("triangle", phi="3/16pi", t_max=1000)
    assert got["section"]["y"] == sec["y"].values.tolist()
    lam = wc.measures.lyapunov_exponent("triangle", phi="3/16pi", t_max=1000)
    assert got["lyapunov"]["transverse"] == lam.transverse
    assert len(got["trajectory"]["x"]) == config.EXPLORE_PATH_STEPS + 1


def test_bad_parameters_are_refused_by_field(explorer):
    status, got = explorer.json("api/run", phi="19/64", r="9", dt="0", wall="custom", points="0,0\n10,1")
    assert status == 400
    errors = got["errors"]
    assert set(errors) == {"r", "dt", "points"}  # 19/64 (no π) is a valid number of radians
    assert errors["dt"] == "dt must be > 0, got 0.0"
    status, got = explorer.json("api/run", phi="pi/0")
    assert status == 400 and got["errors"]["phi"] == "phi has a zero denominator: 'pi/0'"
    status, got = explorer.json("api/run", client="bad id!")
    assert status == 400 and "client must be" in got["errors"]["request"]


def test_limits_are_refused_before_any_work(explorer):
    t = time.perf_counter()
    status, got = explorer.json("api/diagram", phi_count="100000")
    assert status == 400 and "at most 512" in got["errors"]["phi_count"] and "limit" in got["errors"]["phi_count"]
    status, got = explorer.json("api/run", t_max="1e9")
    assert status == 400 and f"{config.EXPLORE_MAX_RUN_STEPS} RK4 steps" in got["errors"]["t_max"]
    assert time.perf_counter() - t < 5  # refused, not computed (a generous bound: no work was done)


def test_diagram_streams_every_column_with_progress(explorer):
    with explorer.stream("api/diagram", client="stream", wall="sawtooth", phi_min="0.8pi", phi_max="0.9pi",
                         phi_count="40", diagram_t_max="200") as resp:
        assert resp.headers["Content-Type"].startswith("application/x-ndjson")
        msgs = _lines(resp)
    assert msgs[0]["type"] == "start" and len(msgs[0]["phi"]) == 40 and msgs[0]["y0"] == list(PAPER_Y0)
    cols = [c for m in msgs if m["type"] == "columns" for c in m["columns"]]
    done = [m["done"] for m in msgs if m["type"] == "columns"]
    assert done == sorted(done) and done[-1] == 40 and msgs[-1]["type"] == "done"
    assert sorted(c["i"] for c in cols) == list(range(40))
    col = next(c for c in cols if c["i"] == 17)
    b = wc.batch_section("sawtooth", phi=[msgs[0]["phi"][17]], y0=list(PAPER_Y0), outer=True, t_max=200)
    for j in range(9):
        fwd = wc.forward(wc.run_section(b, j))["y"].values
        if col["direction"][j] == 1:
            assert col["values"][j] == pytest.approx(fwd[math.ceil(0.3 * fwd.size):], abs=5e-7)


def test_a_new_diagram_cancels_the_one_it_supersedes(explorer):
    first = explorer.stream("api/diagram", client="cancel", phi_count="512", diagram_t_max="600")
    assert json.loads(first.readline())["type"] == "start"
    assert json.loads(first.readline())["type"] == "columns"
    second = explorer.stream("api/diagram", client="cancel", phi_count="16", diagram_t_max="100")
    rest = _lines(first)
    assert rest[-1]["type"] == "cancelled" and rest[-1]["done"] < 512
    assert _lines(second)[-1]["type"] == "done"
    first.close()
    second.close()
    # Another client's diagram is not touched by it.
    with explorer.stream("api/diagram", client="other", phi_count="16", diagram_t_max="100") as resp:
        assert _lines(resp)[-1]["type"] == "done"


def test_closing_the_stream_cancels_the_computation(explorer):
    jobs = explorer.server.app.settings["state"].jobs
    resp = explorer.stream("api/diagram", client="closer", phi_count="512", diagram_t_max="600")
    resp.readline()
    resp.readline()
    resp.close()
    deadline = time.monotonic() + 30
    while jobs.live() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert jobs.live() == 0
    assert jobs.diagram("closer", "anything") is None


def test_downloads_and_nothing_left_on_disk(explorer):
    status, body, headers = explorer.get("api/download/section.csv", wall="square", phi="pi/3", t_max="500")
    assert status == 200 and 'filename="wallchaos-section.csv"' in headers["Content-Disposition"]
    table = np.loadtxt(io.StringIO(body.decode()), delimiter=",", skiprows=1)
    sec = wc.section("square", phi="pi/3", t_max=500)
    assert (table[:, 2] == sec["y"].values).all()
    status, body, _ = explorer.get("api/download/trajectory.nc", phi="pi/3", t_max="50")
    ds = xr.open_dataset(io.BytesIO(body), engine="h5netcdf")
    assert ds.sizes["t"] == 501 and ds["x"].attrs["units"] == "length"
    status, body, _ = explorer.get("api/download/measures.csv", phi="pi/3", t_max="500")
    assert status == 200 and body.startswith(b"phi,") and b"lyapunov_transverse" in body
    # The diagram: only once this client's diagram of this view is complete.
    q = dict(client="dl", phi_count="8", diagram_t_max="100")
    status, got = explorer.json("api/download/diagram.csv", **q)
    assert status == 400 and "not complete yet" in got["errors"]["request"]
    with explorer.stream("api/diagram", **q) as resp:
        _lines(resp)
    status, body, _ = explorer.get("api/download/diagram.nc", **q, phi="0.5")  # Φ of the run does not matter
    ds = xr.open_dataset(io.BytesIO(body), engine="h5netcdf")
    assert ds.sizes["point"] > 0 and set(np.unique(ds["y0"].values)) <= set(PAPER_Y0)
    assert list(explorer.server.tmp.iterdir()) == []
    status, _, _ = explorer.get("api/download/nothing.csv")
    assert status == 404


def test_a_pasted_wall_runs_like_the_same_built_in_wall(explorer):
    points = "\n".join(f"{x!r},{y!r}" for x, y in wc.walls.square().vertices.tolist())
    status, custom = explorer.json("api/run", wall="custom", points=points, phi="3/8pi", t_max="600")
    status_b, builtin = explorer.json("api/run", wall="square", phi="3/8pi", t_max="600")
    assert status == status_b == 200
    assert custom["section"]["y"] == builtin["section"]["y"] and custom["wall"]["name"] == "custom"
    assert custom["lyapunov"] == builtin["lyapunov"]
