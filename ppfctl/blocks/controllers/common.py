"""What the controller families share: the packed layout of a funnel and the
force limit.
"""
from __future__ import annotations

from ...jit import jit
from ..packing import PackedLayout

__all__ = ["FUNNEL", "saturate"]

#: The eight numbers of a funnel key (``controller.ppf1``, ...), in the order
#: of :class:`~ppfctl.params.model.PPF`'s ``upper() + lower() + (delta_L, delta_U)``.
FUNNEL = PackedLayout(("rhoU0", "rhoUinf", "lU", "rhoL0", "rhoLinf", "lL", "delta_L", "delta_U"))
_PPF_LEN = FUNNEL.size
# offsets inside a funnel's eight numbers
_RU0, _RUINF, _LU, _RL0, _RLINF, _LL, _DL, _DU = (FUNNEL.offset(k) for k in FUNNEL.keys)


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def saturate(force, u_max):
    """``force`` limited to ``[-u_max, u_max]`` (``u_max = 0``: no limit); a NaN
    (a breached funnel) stays NaN so that the breach is still seen."""
    if u_max > 0.0 and force == force:
        return min(max(force, -u_max), u_max)
    return force
