"""Chaos control: OGY and Pyragas delayed feedback on the section map and in time.

``control_experiment`` runs many random starts and reports, per start, the capture, the
crossings until it, the effort |δp| per crossing, the controlled orbit and λ⊥ of the
controlled run; ``find_fixed_point`` finds the period-1 orbit and its linearisation from
measured section data; ``ogy_design`` and ``delayed_design`` turn it into gains.
"""

from wallchaos.control.design import Design, delayed_design, delayed_matrix, odd_number_limited, ogy_design
from wallchaos.control.orbit import (FixedPoint, close_returns, find_fixed_point, jacobian, newton_fixed_point)
from wallchaos.control.run import ControlSpec, control_experiment, section_jitter, summarise

__all__ = ["Design", "delayed_design", "delayed_matrix", "odd_number_limited", "ogy_design", "FixedPoint",
           "close_returns", "find_fixed_point", "jacobian", "newton_fixed_point", "ControlSpec",
           "control_experiment", "section_jitter", "summarise"]
