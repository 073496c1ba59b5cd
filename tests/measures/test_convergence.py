"""The Δt → 0 study: its table on a small case, and the verdict it reads."""

import numpy as np
import pytest

from wallchaos.measures.convergence import flow_convergence, section_residual, verdicts
from wallchaos.model.params import ParameterError


def test_section_residual_finds_the_smallest_period():
    y = np.tile([0.1, 0.2, 0.3], 20)
    th = np.zeros_like(y)
    assert section_residual(y, th, period_tol=1e-12) == (3, 0.0)
    k, r = section_residual(y + np.arange(y.size) * 1e-3, th, period_tol=1e-6)
    assert k == 0 and r == pytest.approx(3e-3, rel=1e-6)  # the best shift, k = 3, drifts by 3e-3


def test_sawtooth_channel_collapses_with_events():
    ds = flow_convergence([("sawtooth", "19/64pi", "channel")], dts=(0.05, 0.025), t_max=800.0, lyapunov=True)
    ev = ds.sel({"method": "events"}).isel(case=0)
    rk = ds.sel({"method": "rk4"}).isel(case=0)
    assert ev["period"].values[-1] == 1 and ev["residual"].values[-1] < 1e-7
    assert (ev["spread"].values < rk["spread"].values).all()
    assert ev["spread"].values[-1] < ev["spread"].values[0] / 16  # at least fourth-order decay
    assert (ev["switches"].values > 0).all() and np.isnan(rk["switches"].values).all()
    assert (ds["lambda_t"].values < 0).all()
    assert verdicts(ds)["sawtooth 19/64pi"].startswith("collapses onto a periodic orbit: period 1")


def test_bad_transient():
    with pytest.raises(ParameterError, match="transient"):
        flow_convergence(transient=1.5)
