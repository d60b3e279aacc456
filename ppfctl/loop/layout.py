"""The loop's layout: the codes of its controller kernels, where each
block's states and outputs sit in the loop's vectors, and the codes of the
signals a user's controller may measure.

:func:`ppfctl.closed_loop` stacks the states plant, reference, controller,
road and the outputs plant, reference, controller, road, disturbance, noise;
the compiled engine (:mod:`ppfctl.engine.rhs`) takes its offsets from here
(numba freezes them as constants), and the registry packs a user's
measurements with :data:`SIGNAL_CODES`. Plain values, no numba.
"""
from __future__ import annotations

from ..blocks.signals import PLANT_OUTPUTS, PLANT_STATES, REFERENCE_OUTPUTS, REFERENCE_STATES

__all__ = ["KERNELS", "X_REFERENCE", "X_CONTROLLER", "Y_REFERENCE",
           "Y_CONTROLLER", "SIGNAL_CODES"]

#: The controller kernels compiled into the engine, by the name a
#: :class:`~ppfctl.loop.registry.ControllerSpec` gives as its ``kernel``: no force,
#: the proposed controller's, the FACs' (the FAC with PPF is the FAC's kernel
#: with its funnel switched on in the packed vector), a sampled-data
#: controller's held command (:mod:`ppfctl.simulation.sampled`), and a user's kernels
#: called through C callbacks (:mod:`ppfctl.loop.userkernels`).
KERNELS = {"zero": 0, "proposed": 1, "fac": 2, "held": 3, "user": 4}

#: Index of the first reference state in the loop's state vector.
X_REFERENCE = len(PLANT_STATES)
#: Index of the first controller state (the road's follow the controller's).
X_CONTROLLER = X_REFERENCE + len(REFERENCE_STATES)
#: Index of the first reference output in the loop's output vector.
Y_REFERENCE = len(PLANT_OUTPUTS)
#: Index of the first controller output (``"u"``).
Y_CONTROLLER = Y_REFERENCE + len(REFERENCE_OUTPUTS)

#: Codes of the loop's signals a user's controller may measure
#: (:data:`ppfctl.loop.registry.MEASURABLE`): a plant or reference state is its
#: index in the state vector, the road and the disturbance follow.
SIGNAL_CODES = {s: i for i, s in enumerate(PLANT_STATES + REFERENCE_STATES)}
SIGNAL_CODES |= {"zr": X_CONTROLLER, "zr_dot": X_CONTROLLER + 1, "w": X_CONTROLLER + 2}
