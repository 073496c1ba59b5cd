"""Units and long names of every variable the package returns or writes, applied in one place.

Every producer (``simulate``, ``section``, the sweeps, the measures) ends with
:func:`label`, which gives each variable and coordinate of its Dataset the ``units`` and
``long_name`` of :data:`VARIABLES` (a name's own attributes win, so a producer can say
more about one variable), records the package version (``wallchaos_version``) and, for
every run parameter stored as a Dataset attribute, its units in an attribute
``<name>_units`` (CF's per-attribute style: netCDF attributes cannot hold a mapping).
Units are the model's own: lengths in the wall's length unit, time in its time unit
(MODEL.md has none fixed), angles in radians, ``"1"`` for counts, codes and ratios.
"""

from __future__ import annotations

import numbers

from wallchaos._version import __version__

__all__ = ["VARIABLES", "SECTION_RECORD", "ATTRIBUTE_UNITS", "label", "unlabelled"]

_RUN = {
    "phi": ("rad", "half field of view of the sensor (Phi)"),
    "x0": ("length", "initial x"),
    "y0": ("length", "initial y"),
    "theta0": ("rad", "initial heading"),
    "v": ("length/time", "speed"),
    "alpha": ("rad/(time*length)", "turn gain"),
    "R": ("length", "sensor range"),
    "r": ("length", "set distance to the wall"),
    "dt": ("time", "RK4 time step"),
}

#: ``name: (units, long_name)`` of every variable and coordinate the package produces.
VARIABLES = {
    **_RUN,
    # trajectories (simulate, trajectory, r_sweep, attractor_paths)
    "t": ("time", "time"),
    "x": ("length", "x position"),
    "y": ("length", "y position"),
    "theta": ("rad", "heading, wrapped to (-pi, pi]"),
    "theta_unwrapped": ("rad", "heading, continuous"),
    "s": ("length", "sensor reading"),
    "sensed_x": ("length", "x of the wall point the sensor saw"),
    "sensed_y": ("length", "y of the wall point the sensor saw"),
    "segment": ("1", "wall segment the sensor saw"),
    "copy": ("1", "wall period copy the sensor saw"),
    "kind": ("1", "what the sensor saw (flag)"),
    "x_mod": ("length", "x modulo the wall period"),
    "settled": ("1", "after the transient (flag)"),
    # section crossings (section, batch_section, trajectory's sec_*)
    "crossing": ("1", "section crossing number"),
    "run": ("1", "run number"),
    "run_index": ("1", "run of the crossing"),
    "k": ("1", "section line x = k*lambda"),
    "direction": ("1", "crossing direction (+1 forward, -1 backward)"),
    "steps": ("1", "RK4 steps"),
    "first": ("1", "first crossing of the run"),
    "count": ("1", "crossings of the run"),
    # the event-located method (integrate.events)
    "switches": ("1", "switches of the seen feature located in the run"),
    "unlocated_switches": ("1", "switches stepped over unlocated (singular corners)"),
    "sliding_segments": ("1", "sliding segments followed (Filippov: a vertex held on an edge ray, or s = r)"),
    "sliding_exits": ("1", "sliding segments left (Filippov, bang_bang)"),
    "ray_sliding_segments": ("1", "sliding segments on a vertex held on an edge ray (bang_bang)"),
    "sliding_time": ("time", "time spent sliding (Filippov, bang_bang)"),
    "sliding": ("1", "Filippov sliding at the state (0 no, 1 on s = r, 2 vertex on an edge ray)"),
    "x_final": ("length", "final x"),
    "y_final": ("length", "final y"),
    "theta_final": ("rad", "final heading, wrapped to (-pi, pi]"),
    "sec_k": ("1", "section line x = k*lambda"),
    "sec_t": ("time", "time of the section crossing"),
    "sec_y": ("length", "y at the section crossing"),
    "sec_theta": ("rad", "heading at the section crossing"),
    "sec_direction": ("1", "crossing direction (+1 forward, -1 backward)"),
    # sweep records (run_grid, sweep stores, poincare, regime_map, bifurcation)
    "point": ("1", "kept section point"),
    "wall": ("1", "wall"),
    "y_back": ("length", "y at backward section crossings"),
    "theta_back": ("rad", "heading at backward section crossings"),
    "t_back": ("time", "time of backward section crossings"),
    "n_forward": ("1", "forward section crossings in the whole run"),
    "n_backward": ("1", "backward section crossings in the whole run"),
    "regime": ("1", "regime code"),
    "period": ("1", "period on the section (0: none found)"),
    "zero_one": ("1", "K of the 0-1 test for chaos"),
    "progress": ("1", "section lines advanced over the post-transient crossings"),
    "late_drift": ("length/time", "mean x velocity after the transient time"),
    "group": ("1", "attractor group of the run"),
    "n_groups": ("1", "attractor groups in the column"),
    "section_y": ("length", "y at forward section crossings after the transient"),
    # bifurcation columns
    "n_kept": ("1", "forward section values after the transient"),
    "n_kept_back": ("1", "backward section values after the transient"),
    "motion": ("1", "motion code"),
    "n_distinct_run": ("1", "distinct section values of the run"),
    "spread_run": ("1", "spread of the run's section values"),
    "drift": ("length/time", "mean x velocity"),
    "settling": ("1", "settling ratio of the run's section values"),
    "jump_run": ("1", "jump of the run's section values"),
    "n_distinct": ("1", "distinct section values of the column"),
    "n_bands": ("1", "bands of the column's section values"),
    "spread": ("1", "spread of the column's section values"),
    "jump": ("1", "jump of the column's section values"),
    "n_backward_only": ("1", "runs with only backward crossings"),
    "n_drifting_back": ("1", "runs drifting in -x"),
    "n_no_crossing": ("1", "runs with no crossing"),
    "n_mixed": ("1", "runs with crossings both ways"),
    "n_periodic": ("1", "periodic runs"),
    "density": ("1", "section values per bin over the column's largest count"),
    "bin": ("1", "histogram bin"),
    "bin_edge": ("1", "histogram bin edge (units of the section value)"),
    "phi_edge": ("rad", "Phi cell edge"),
    # cobweb
    "n": ("1", "section value number"),
    "step": ("1", "return map step"),
    "stair": ("1", "staircase vertex"),
    "u": ("1", "section value u (y, theta or their log)"),
    "raw": ("1", "section value before the log"),
    "u_prev": ("1", "u_n"),
    "u_next": ("1", "u_(n+1)"),
    "stair_x": ("1", "staircase x"),
    "stair_y": ("1", "staircase y"),
    # paths: walls and late measures
    "vertex": ("1", "wall vertex"),
    "wall_vertex": ("1", "wall vertex"),
    "wall_period_vertex": ("1", "wall vertex of one period"),
    "wall_x": ("length", "wall vertex x"),
    "wall_y": ("length", "wall vertex y"),
    "wall_period_x": ("length", "wall vertex x over one period"),
    "wall_period_y": ("length", "wall vertex y over one period"),
    "late_x_speed": ("length/time", "mean dx/dt after the transient"),
    "late_turn_rate": ("rad/time", "mean dtheta/dt after the transient"),
    "late_heading_change": ("rad", "heading turned after the transient"),
    "late_extent": ("length", "largest side of the path's bounding box after the transient"),
    "late_mean_s": ("length", "mean sensor reading after the transient"),
    "late_near_r": ("1", "fraction of states with |s - r| < 0.05 after the transient"),
    "turn_max": ("rad/time", "largest dtheta/dt"),
    "turn_min": ("rad/time", "least dtheta/dt"),
    # basins
    "attractor": ("1", "attractor label (-1: left the wall)"),
    "attractor_id": ("1", "attractor label"),
    "attractor_regime": ("1", "regime code of the attractor"),
    "attractor_period": ("1", "period of the attractor"),
    "attractor_direction": ("1", "crossing direction of the attractor"),
    "attractor_fraction": ("1", "fraction of the states in the basin"),
    "attractor_y": ("length", "y of a point of the attractor"),
    "attractor_theta": ("rad", "heading of a point of the attractor"),
    "cloud_y": ("length", "y of the attractor's section cloud"),
    "cloud_theta": ("rad", "heading of the attractor's section cloud"),
    "state": ("1", "initial state number"),
    # bifurcation points
    "phi_lo": ("rad", "Phi below the change"),
    "phi_hi": ("rad", "Phi above the change"),
    "regime_lo": ("1", "regime below the change"),
    "regime_hi": ("1", "regime above the change"),
    "period_lo": ("1", "period below the change"),
    "period_hi": ("1", "period above the change"),
    "border_collision": ("1", "border collision (yes/no)"),
    "appeared": ("1", "sensor symbols that appeared"),
    "disappeared": ("1", "sensor symbols that disappeared"),
    # Lyapunov exponents
    "lyapunov": ("1/time", "largest Lyapunov exponent of the flow"),
    "lyapunov_transverse": ("1/time", "largest transverse Lyapunov exponent"),
    "lyapunov_map": ("1/crossing", "largest Lyapunov exponent of the section map"),
    "time": ("time", "measured time after the transient"),
    "intervals": ("1", "renormalisations"),
    "crossings_forward": ("1", "forward section crossings"),
    "crossings_backward": ("1", "backward section crossings"),
    "collapsed": ("1", "times a separation vanished"),
    "d0": ("1", "initial separation"),
    "renorm": ("time", "renormalisation interval"),
    "section_map": ("1/crossing", "largest Lyapunov exponent of the section map (iterated)"),
    "section_map_per_time": ("1/time", "section map exponent per unit time"),
    "transient": ("1", "fraction of the run discarded as transient"),
    "log_growth": ("1", "log growth of the separation over each renormalisation interval"),
    "estimate": ("1", "which exponent"),
    # swarms (wallchaos.swarm): (t, robot) states, per-robot values, crossings of all robots
    "robot": ("1", "robot number"),
    "radius": ("length", "robot body radius (rho)"),
    "seen": ("1", "what the reading came from (robot index, -2 wall, -1 nothing)"),
    "overlaps": ("1", "other robots' discs overlapping this robot's"),
    "crossings": ("1", "section crossings of the robot"),
    "crossing_robot": ("1", "robot of the crossing"),
    "crossing_k": ("1", "section line x = k*lambda"),
    "crossing_t": ("time", "time of the section crossing"),
    "crossing_y": ("length", "y at the section crossing"),
    "crossing_theta": ("rad", "heading at the section crossing"),
}

#: What ``y``, ``theta`` and ``t`` mean in a sweep's section record (section points, not states).
SECTION_RECORD = {
    "y": ("length", "y at forward section crossings"),
    "theta": ("rad", "heading at forward section crossings"),
    "t": ("time", "time of forward section crossings"),
}

#: Units of the run settings kept as Dataset attributes (each gets ``<name>_units``).
ATTRIBUTE_UNITS = {**{k: u for k, (u, _) in _RUN.items()}, "t_max": "time", "section_period": "length",
                   "t_transient": "time", "renorm": "time",
                   "amplitude": "length", "wavelength": "length", "wall_amplitude": "length",
                   "ring_length": "length", "repulsion": "1/time"}


def label(ds, **overrides):
    """Give every variable of ``ds`` its units and long name, and ``ds`` the version and parameter units.

    ``overrides`` maps a variable name to ``(units, long_name)`` where it means something
    more particular here (the time of a crossing rather than a state's). Attributes a
    variable already has are kept. Returns ``ds`` (changed in place).
    """
    for name, var in ds.variables.items():
        entry = overrides.get(name) or VARIABLES.get(name)
        if entry is not None:
            var.attrs.setdefault("units", entry[0])
            var.attrs.setdefault("long_name", entry[1])
    attrs = ds.attrs
    for key in [k for k in attrs if k.endswith("_units") and k[:-6] not in attrs]:
        del attrs[key]  # a parameter a producer dropped from the attributes takes its units along
    for key, units in ATTRIBUTE_UNITS.items():
        if isinstance(attrs.get(key), numbers.Real) and not isinstance(attrs.get(key), bool):
            attrs[f"{key}_units"] = units
    attrs["wallchaos_version"] = __version__
    return ds


def unlabelled(ds) -> list[str]:
    """Names of the variables and coordinates of ``ds`` lacking ``units`` or ``long_name``."""
    return [n for n, v in ds.variables.items() if not ("units" in v.attrs and "long_name" in v.attrs)]
