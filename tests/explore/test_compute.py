"""What the explorer computes is what the public API gives."""

import math

import numpy as np
import pytest

import wallchaos as wc
from wallchaos.explore.compute import diagram_chunk, diagram_order, diagram_table, regime_of, run_payload
from wallchaos.explore.inputs import parse_diagram, parse_run
from wallchaos.measures import classify, lyapunov_exponent
from wallchaos.model.params import PAPER_Y0


@pytest.mark.parametrize("count, chunk", [(512, 16), (7, 3), (1, 16), (100, 16)])
def test_diagram_order_is_coarse_to_fine_and_complete(count, chunk):
    chunks = diagram_order(count, chunk)
    flat = np.concatenate(chunks)
    assert sorted(flat.tolist()) == list(range(count))
    assert all(len(c) <= chunk for c in chunks)
    if count >= 2 * chunk:
        # The first chunk already spans the range: its columns are spread, not neighbours.
        assert chunks[0].max() - chunks[0].min() >= count // 2


def test_run_payload_matches_the_api():
    q = {"wall": "sawtooth", "phi": "19/64pi", "y0": "-3", "t_max": "800"}
    spec = parse_run(q)
    got = run_payload(spec)
    traj = wc.simulate("sawtooth", phi="19/64pi", y0=-3.0, steps=3000)
    assert got["trajectory"]["x"] == pytest.approx(traj["x"].values, abs=1e-6)
    sec = wc.section("sawtooth", phi="19/64pi", y0=-3.0, t_max=800)
    assert got["section"]["y"] == sec["y"].values.tolist()
    lam = lyapunov_exponent("sawtooth", phi="19/64pi", y0=-3.0, t_max=800)
    assert got["lyapunov"]["transverse"] == lam.transverse and got["lyapunov"]["flow"] == lam.flow
    fwd = wc.forward(sec)
    n = fwd.sizes["crossing"]
    kept = fwd.isel(crossing=slice(math.ceil(0.3 * n), None))
    ref = classify(kept["y"].values, kept["theta"].values, y_back=[], theta_back=[],
                   progress=int(kept["k"].values[-1] - kept["k"].values[0]))
    assert got["regime"]["name"] == ref.name and got["regime"]["period"] == ref.period
    assert got["cobweb"]["u"] == kept["y"].values.tolist()
    assert got["params"]["phi_text"] == "19/64π"


def test_a_run_too_short_for_an_exponent_still_draws():
    got = run_payload(parse_run({"t_max": "0.5"}))
    assert "too short" in got["lyapunov"]["error"]
    assert "at least 2" in got["cobweb"]["error"]
    assert got["regime"]["name"] == "left"


def test_diagram_chunk_matches_batch_section():
    spec = parse_diagram({"wall": "triangle", "phi_min": "0.6pi", "phi_max": "0.9pi", "phi_count": "8",
                          "diagram_t_max": "300", "value": "theta"})
    cols = diagram_chunk(spec, np.array([5, 2]))
    b = wc.batch_section("triangle", phi=[spec.phis[5], spec.phis[2]], y0=list(PAPER_Y0), outer=True, t_max=300)
    for i, col in enumerate(cols):
        for j in range(len(PAPER_Y0)):
            run = i * len(PAPER_Y0) + j
            sec = wc.run_section(b, run)
            fwd = wc.forward(sec)["theta"].values
            assert col["direction"][j] in (1, -1, 0)
            if col["direction"][j] == 1:
                assert col["values"][j].tolist() == fwd[math.ceil(0.3 * fwd.size):].tolist()
    table = diagram_table(spec, cols)
    assert set(table.data_vars) == {"phi", "y0", "theta", "direction"}
    assert table["theta"].attrs["units"] == "rad"
    assert table.sizes["point"] == sum(len(v) for c in cols for v in c["values"])


def test_backward_runs_are_kept_as_backward():
    # The sawtooth at 15π/16: robots that drive in −x have only backward crossings.
    spec = parse_diagram({"wall": "sawtooth", "phi_min": "15/16pi", "phi_max": "15/16pi", "phi_count": "1",
                          "diagram_t_max": "600"})
    col = diagram_chunk(spec, np.array([0]))[0]
    sec = wc.section("sawtooth", phi="15/16pi", y0=PAPER_Y0[0], t_max=600)
    reg = regime_of(sec)
    assert reg.name == "backward" and col["direction"][0] == -1
    back = wc.backward(sec)["y"].values
    assert col["values"][0].tolist() == back[math.ceil(0.3 * back.size):].tolist()
