"""What the controller families share: the packed layout of a funnel and the
force limit.
"""
from __future__ import annotations

from ...jit import jit

_PPF_LEN = 8  # rhoU0, rhoUinf, lU, rhoL0, rhoLinf, lL, delta_L, delta_U


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def _saturate(force, u_max):
    """``force`` limited to ``[-u_max, u_max]`` (``u_max = 0``: no limit); a NaN
    (a breached funnel) stays NaN so that the breach is still seen."""
    if u_max > 0.0 and force == force:
        return min(max(force, -u_max), u_max)
    return force
