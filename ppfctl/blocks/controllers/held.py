"""The held command of a sampled-data controller, through an actuator lag.

Between two samples the force is the held command :math:`u_k`, or with a lag
the first-order response to it from the force at the sample
(:class:`~ppfctl.params.model.ActuatorParams`).
"""
from __future__ import annotations

import math
from typing import Mapping

import control
import numpy as np

from ...jit import jit
from ..nlsys import make_block
from ..packing import PackedLayout
from ..signals import HELD_OUTPUTS

__all__ = ["HELD", "held_params", "pack_held", "unpack_held", "held_force", "held_output",
           "held_block"]


# --------------------------------------------------------------------------
# Sampled-data controller: the held command through a first-order actuator
# --------------------------------------------------------------------------
#: The held command's keys ``controller.<key>``, in packed order: sample
#: instant t_k, held command u_k, force F_k at t_k, lag rate 2 pi f_a (0: no lag).
HELD = PackedLayout(("t0", "u_cmd", "f0", "lag_rate"))
H_T0, H_U, H_F0, H_RATE = (HELD.offset(k) for k in HELD.keys)


def held_params(t0: float = 0.0, u: float = 0.0, f0: float = 0.0,
                lag_hz: float | None = None, prefix: str = "controller") -> dict:
    """Block parameters of the held command of one sample interval.

    Parameters
    ----------
    t0 : float
        Sample instant :math:`t_k` [s].
    u : float
        Command :math:`u_k` computed at :math:`t_k` and held [N].
    f0 : float
        Applied force :math:`F(t_k)` [N] (the lag's state at the sample).
    lag_hz : float or None
        Actuator bandwidth :math:`f_a` [Hz]; None: the force is the command.
    prefix : str
        Key prefix (the block's name).
    """
    rate = 0.0 if lag_hz is None else 2.0 * math.pi * lag_hz
    return unpack_held(np.array([t0, u, f0, rate]), prefix)


def pack_held(params: Mapping, prefix: str = "controller") -> np.ndarray:
    """Packed vector ``[t_k, u_k, F_k, 2 pi f_a]`` of :func:`held_force`."""
    return HELD.pack(params, prefix)


def unpack_held(p: np.ndarray, prefix: str = "controller") -> dict:
    """Block parameters of a packed held command (inverse of :func:`pack_held`)."""
    return HELD.keyed(prefix, {k: float(p[HELD.offset(k)]) for k in HELD.keys})


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def held_force(t, p):
    """Applied force on a sample interval: the zero-order-held command through
    the first-order lag :math:`\\dot F = 2\\pi f_a (u_k - F)`.

    The lag is solved exactly,
    :math:`F(t) = u_k + (F_k - u_k) e^{-2\\pi f_a (t - t_k)}`, so it adds
    no state and no stiffness to the integrated loop; without a lag (rate 0)
    :math:`F = u_k`. ``p`` is :func:`pack_held`'s vector.
    """
    t0, u, f0, rate = p[H_T0], p[H_U], p[H_F0], p[H_RATE]  # read before the branch
    if rate <= 0.0:
        return u
    return u + (f0 - u) * math.exp(-rate * (t - t0))


@jit
def held_output(t, x, u, p):
    """Output ``u`` (the applied force) of the held-command block."""
    y = np.empty(1)
    y[0] = held_force(t, p)
    return y


def held_block(name: str = "controller", **held) -> control.NonlinearIOSystem:
    """The held command of a sampled-data controller as a static block of time.

    A sampled run changes its parameters (:func:`held_params`) at every
    sample; in between it is a known function of time, like a road block.

    Parameters
    ----------
    name : str
        System name and parameter-key prefix.
    **held
        Initial :func:`held_params` (``t0``, ``u``, ``f0``, ``lag_hz``).

    Returns
    -------
    control.NonlinearIOSystem
        No inputs or states; output :data:`~ppfctl.blocks.signals.HELD_OUTPUTS`.

    Examples
    --------
    >>> from ppfctl.blocks.controllers.held import held_block
    >>> b = held_block(u=100.0, lag_hz=10.0)
    >>> round(float(b.output(0.1, [], [])[0]), 3)        # 100 (1 - e^{-2 pi})
    99.813
    """
    return make_block(None, held_output, lambda prm: pack_held(prm, name), name=name,
                      inputs=0, outputs=HELD_OUTPUTS, params=held_params(prefix=name, **held))
