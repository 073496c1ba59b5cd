"""The figure of docs/controllers.md's "Chaos control": OGY capture on the square at Φ = 60π/64.

Run: python examples/control_figure.py docs/images/control_capture.png
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from wallchaos.control import control_experiment, find_fixed_point, section_jitter  # noqa: E402
from wallchaos.plots.control import plot_capture, plot_effort  # noqa: E402

PHI = "60/64pi"
kw = dict(starts=4, seed=3, crossings=500, switch_on=100, hold=100)
fp = find_fixed_point("square", phi=PHI)
rk = control_experiment("square", phi=PHI, fixed_point=fp, **kw)
fpe = find_fixed_point("square", phi=PHI, integrator="events", t_max=1000.0, guesses=[fp.point])
ev = control_experiment("square", phi=PHI, fixed_point=fpe, integrator="events", lyapunov=False, **kw)
j = int(np.flatnonzero(rk.captured.values & ev.captured.values)[0])
fig, (a, b) = plt.subplots(2, 1, figsize=(6.5, 5.2), sharex=True, layout="constrained")
plot_capture(rk, j, ax=a)
plot_effort(rk, j, ax=b, label="rk4 (MODEL.md)")
plot_effort(ev, j, ax=b, label="events", color="C4", bound=False)
a.set_title(f"square, Φ = 60π/64: OGY on r, |δr| ≤ 1 % of r, start {j} "
            f"(y0 = {rk.y0.values[j]:.2f}, θ0 = {rk.theta0.values[j]:.2f})", fontsize=8)
fig.savefig(sys.argv[1], dpi=130)
print(f"start {j}: captured at {int(rk.crossings_to_capture[j])} (rk4), {int(ev.crossings_to_capture[j])} (events); "
      f"effort after {float(rk.effort_after[j]):.3g} / {float(ev.effort_after[j]):.3g}; lyapunov_transverse "
      f"{float(rk.lyapunov_transverse[j]):.4f}")
for name, d in (("rk4", rk), ("events", ev)):
    print(f"{name} section jitter over 200 crossings from capture: median "
          f"{section_jitter(d, 'square', start=j, count=200):.3g}, largest "
          f"{section_jitter(d, 'square', start=j, count=200, quantile=1.0):.3g}")
