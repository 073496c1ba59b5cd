"""Small datasets of every figure kind, shared by the plot and figure tests."""

import math

from wallchaos import measures as analysis


def figure_data() -> dict:
    return {
        "walls": analysis.wall_profiles(),
        "traj": analysis.trajectory("sawtooth", phi="19/64pi", t_max=100, transient=0.3),
        "sweep": analysis.r_sweep("sawtooth", phi=math.pi / 64, r=[2.0, 3.0], t_max=60),
        "cobweb": analysis.cobweb("sawtooth", phi="19/64pi", t_max=300, log_shift=2.65),
        "bif": analysis.bifurcation("square", phi_count=6, y0=[-1.0, -2.0, -3.0], t_max=150),
        "poincare": analysis.poincare("square", phi=[math.pi / 2], y0=[-2.0, -3.0], t_max=150),
        "att": analysis.attractor_paths("square", phi=[math.pi / 2], y0=[-2.0, -3.0], t_max=60),
    }
