"""The passive car: no actuator force.
"""
from __future__ import annotations

import control
import numpy as np

from ...jit import jit
from ..signals import PASSIVE_OUTPUTS

__all__ = ["passive_output", "passive_block"]


@jit
def passive_output(t, x, u, p):
    """Passive suspension: no actuator force, ``u = 0``."""
    y = np.zeros(1)
    return y


def passive_block(name: str = "controller") -> control.NonlinearIOSystem:
    """The passive suspension (u = 0) as a static block with output ``u``."""
    def outfcn(t, x, u, prm):
        return passive_output(float(t), np.zeros(0), np.zeros(0), np.zeros(0))

    return control.NonlinearIOSystem(None, outfcn, inputs=0, outputs=PASSIVE_OUTPUTS, name=name)
