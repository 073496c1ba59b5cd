"""Lyapunov exponents under a controller: the user's linear law is the built-in bit for bit; failures give NaN."""

import math
from pathlib import Path

import numpy as np
import pytest

from wallchaos.measures.lyapunov import batch_lyapunov, lyapunov_exponent, section_map
from wallchaos.model.controllers import load_controller
from wallchaos.model.params import ParameterError

EXAMPLES = Path(__file__).resolve().parent.parent / "controller_examples.py"


def test_user_linear_law_gives_the_built_in_exponents_bit_for_bit():
    lin = load_controller(f"{EXAMPLES}:linear_copy")
    a = lyapunov_exponent("square", phi=60 * math.pi / 64, steps=20000)
    b = lyapunov_exponent("square", phi=60 * math.pi / 64, steps=20000, law=lin)
    assert (a.flow, a.transverse, a.map) == (b.flow, b.transverse, b.map)
    A = batch_lyapunov("sawtooth", phi=[0.5, 2.9], steps=10000)
    B = batch_lyapunov("sawtooth", phi=[0.5, 2.9], steps=10000, law=lin)
    for v in ("lyapunov", "lyapunov_transverse", "lyapunov_map", "crossings_forward"):
        np.testing.assert_array_equal(A[v].values, B[v].values)


def test_memory_noise_and_failures():
    res = batch_lyapunov("square", phi=[0.5, 2.9], steps=6000, law=load_controller(f"{EXAMPLES}:pi_law"),
                         sensors=["noise=0.01"], seed=1)
    assert np.isfinite(res["lyapunov_transverse"].values).all() and res.attrs["controller"] == "pi_law"
    stopped = batch_lyapunov("square", phi=[0.5], steps=3000, law=load_controller(f"{EXAMPLES}:blows_up"))
    assert np.isnan(stopped["lyapunov"].values).all()  # the reference became non-finite at t = 5
    with pytest.raises(ParameterError, match="section_map"):
        section_map("square", phi=0.5, law=load_controller(f"{EXAMPLES}:linear_copy"))
