"""Controllers in sweeps: any chunking and a Dask cluster give the same noisy bits; the spec names the controller."""

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from sweep_helpers import assert_bitwise
from wallchaos.model.params import ParameterError
from wallchaos.sweep import load_spec, run_grid

EXAMPLES = Path(__file__).resolve().parent.parent / "controller_examples.py"
SENSORS = ["noise=0.05,dropout=0.05", "mount=0.7,noise=0.1,delay=2", "mount=-0.7,quantum=0.2"]
KW = dict(axes={"phi": [0.4, 0.9, 1.6, 2.5, 3.0], "y0": [-1.5, -2.5]}, t_max=200, law=f"{EXAMPLES}:three_eyes",
          sensors=SENSORS, seed=11)


@pytest.fixture(scope="module")
def reference():
    return run_grid("square", **KW)


def test_noisy_controller_grid_is_the_same_for_any_chunking_and_on_dask(reference):
    assert reference.attrs["controller"] == "three_eyes" and reference.attrs["seed"] == 11
    for chunk_runs in (1, 3):
        assert_bitwise(reference, run_grid("square", chunk_runs=chunk_runs, **KW))
    assert_bitwise(reference, run_grid("square", workers=2, chunk_runs=4, **KW))
    other = run_grid("square", **{**KW, "seed": 12})
    assert not np.array_equal(other["y_final"].values, reference["y_final"].values)


def test_toml_spec_with_a_controller_and_resume_refuses_an_edited_controller(tmp_path):
    ctl = tmp_path / "mine.py"
    shutil.copy(EXAMPLES, ctl)
    spec = tmp_path / "sweep.toml"
    spec.write_text(textwrap.dedent("""\
        walls = ["square"]
        steps = 500
        law = "mine.py:pi_law"
        seed = 3
        [axes]
        phi = [0.5, 1.0]
        [law_params]
        ki = 0.4
        [[sensors]]
        noise = 0.02
    """))
    s = load_spec(spec)
    h0 = s.hash
    assert s.law == f"{ctl.resolve()}:pi_law" and s.brain.controller.name == "pi_law"
    assert s.canonical()["law_params"] == {"ki": 0.4} and "source_sha256" in s.canonical()["controller"]
    store = tmp_path / "store"
    first = run_grid("square", axes={"phi": [0.5, 1.0]}, steps=500, law=s.law, law_params={"ki": 0.4},
                     sensors=["noise=0.02"], seed=3, store=store)
    assert first.attrs["law_params"] == '{"ki": 0.4}'
    ctl.write_text(ctl.read_text() + "\n# edited\n")
    assert load_spec(spec).hash != h0
    with pytest.raises(ParameterError, match="holds a different sweep.*controller"):
        run_grid("square", axes={"phi": [0.5, 1.0]}, steps=500, law=s.law, law_params={"ki": 0.4},
                 sensors=["noise=0.02"], seed=3, store=store)
    bad = tmp_path / "bad.toml"
    bad.write_text(spec.read_text().replace("ki = 0.4", "kp = 0.4"))
    with pytest.raises(ParameterError, match="law.*no parameter 'kp'"):
        load_spec(bad)


def test_lyapunov_record_under_a_noisy_controller_does_not_depend_on_chunking():
    kw = dict(axes={"phi": [0.5, 2.9]}, steps=3000, law=f"{EXAMPLES}:pi_law", sensors=["noise=0.02,delay=1"],
              seed=2, records=("final", "lyapunov"))
    whole = run_grid("square", **kw)
    assert np.isfinite(whole["lyapunov_transverse"].values).all()
    assert_bitwise(whole, run_grid("square", chunk_runs=1, **kw))
