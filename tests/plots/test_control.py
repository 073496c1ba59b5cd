"""The chaos-control figures draw on the axes they are given and return them."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from wallchaos.plots.control import plot_capture, plot_effort  # noqa: E402


def _ds():
    n = 50
    y = np.r_[np.linspace(-3, -6, 20), np.full(n - 20, -5.2)]
    eff = np.r_[np.zeros(20), np.full(n - 20, 1e-4)]
    return xr.Dataset({"y": (("start", "crossing"), y[None]), "theta": (("start", "crossing"), 0 * y[None]),
                       "effort": (("start", "crossing"), eff[None]), "crossings_to_capture": ("start", [21])},
                      attrs={"fixed_y": -5.2, "fixed_theta": 0.3, "switch_on": 10, "delta_max": 0.03, "param": "r"})


def test_plots_use_the_given_axes():
    fig = Figure()
    a, b = fig.subplots(2)
    assert plot_capture(_ds(), 0, ax=a) is a
    assert plot_effort(_ds(), 0, ax=b, label="rk4") is b
    assert len(a.lines) == 4  # points, z*, switch-on, capture
    assert b.get_yscale() == "log" and len(b.lines[0].get_xdata()) == 30
    assert len(fig.axes) == 2
