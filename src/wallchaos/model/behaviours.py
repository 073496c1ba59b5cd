"""The library of behaviours: built-in controllers written on the controller protocol.

Each entry of :data:`BEHAVIOURS` is a :class:`wallchaos.model.controllers.Controller`
written exactly as a user would write one (:mod:`wallchaos.model.controllers`), with its
formula or state diagram in its docstring and in ``docs/controllers.md``. The three laws
of :mod:`wallchaos.model.laws` (linear, bang-bang, saturated) stay numbered laws compiled
into the kernels; they are not repeated here.
"""

from __future__ import annotations

from wallchaos.model.controllers import Controller

__all__ = ["BEHAVIOURS"]

#: The built-in behaviours by name.
BEHAVIOURS: dict[str, Controller] = {}
