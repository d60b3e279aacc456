"""Nonlinear quarter-car plant, eq. (1)-(3) with the forces of eq. (55).

States :math:`x = [z_s, \\dot z_s, z_u, \\dot z_u]` (the paper's
:math:`x_1..x_4`), inputs ``u`` (actuator force [N]), ``zr``, ``zr_dot`` (road)
and ``w`` (sprung-mass acceleration disturbance [m/s^2], :doc:`reading 3 </readings>`).

The dynamics are plain functions of ``(t, x, u, p)`` with ``p`` the packed
parameter vector of :func:`pack_plant`; :func:`plant_block` wraps them in a
:class:`control.NonlinearIOSystem`, and the fast engine calls the same
functions.
"""
from __future__ import annotations

from typing import Mapping

import control
import numpy as np

from ..jit import jit
from .nlsys import make_block
from .packing import PackedLayout
from ..params.model import SuspensionParams
from .signals import PLANT_INPUTS, PLANT_OUTPUTS, PLANT_STATES

__all__ = ["PLANT", "plant_params", "pack_plant", "plant_forces", "plant_accelerations", "plant_update",
           "plant_output", "plant_output_into", "plant_block"]


#: The plant's keys ``plant.<key>`` (the fields of
#: :class:`~ppfctl.params.model.SuspensionParams`), in packed order; ``damper``
#: packs as 1 for ``"symmetric"``, else 0.
PLANT = PackedLayout(("m_s", "m_u", "k_s1", "k_s2", "k_s3", "k_t", "c_s1", "c_s2", "c_t",
                      "damper", "g"))
M_S, M_U, K_S1, K_S2, K_S3, K_T, C_S1, C_S2, C_T, SYMMETRIC, G = (
    PLANT.offset(k) for k in PLANT.keys)
_CODES = {"damper": lambda v: 1.0 if v == "symmetric" else 0.0}


def plant_params(p: SuspensionParams, prefix: str = "plant") -> dict:
    """Block parameters of `p` as a python-control ``params`` dict."""
    return PLANT.keyed(prefix, {f: getattr(p, f) for f in PLANT.keys})


def pack_plant(params: Mapping, prefix: str = "plant") -> np.ndarray:
    """Packed parameter vector (:data:`PLANT`) read from a python-control ``params`` dict."""
    return PLANT.pack(params, prefix, codes=_CODES)


@jit
def plant_forces(x, zr, zr_dot, p):
    """Spring, damper and tyre forces ``(F_s, F_d, F_t, F_b)`` of eq. (1), (55).

    :math:`F_s = k_{s1}z_1 + k_{s2}z_1^2 + k_{s3}z_1^3`,
    :math:`F_d = c_{s1}z_2 + c_{s2}z_2^2` (or :math:`c_{s2}z_2|z_2|`),
    :math:`F_t = k_t(z_u - z_r)`, :math:`F_b = c_t(\\dot z_u - \\dot z_r)`.
    """
    z1 = x[0] - x[2]
    z2 = x[1] - x[3]
    fs = p[K_S1] * z1 + p[K_S2] * z1 * z1 + p[K_S3] * z1 * z1 * z1
    quad = z2 * abs(z2) if p[SYMMETRIC] != 0.0 else z2 * z2
    fd = p[C_S1] * z2 + p[C_S2] * quad
    ft = p[K_T] * (x[2] - zr)
    fb = p[C_T] * (x[3] - zr_dot)
    return fs, fd, ft, fb


@jit
def plant_accelerations(x, force, zr, zr_dot, w, p):
    """:math:`(\\ddot z_s, \\ddot z_u)` of eq. (1)-(2) with disturbance ``w`` on the sprung mass.

    :math:`m_s\\ddot z_s = -F_d - F_s + u + m_s w`,
    :math:`m_u\\ddot z_u = F_d + F_s - F_t - F_b - u`. The scalar kernel of
    :func:`plant_update`, called directly by the fast engine.
    """
    fs, fd, ft, fb = plant_forces(x, zr, zr_dot, p)
    return (-fd - fs + force) / p[M_S] + w, (fd + fs - ft - fb - force) / p[M_U]


@jit
def plant_update(t, x, u, p):
    """State derivative of eq. (2), plus the disturbance ``w`` on the sprung mass.

    Parameters
    ----------
    t : float
        Time [s] (unused: the plant is time-invariant).
    x : ndarray, shape (4,)
        :math:`[x_1, x_2, x_3, x_4]`.
    u : ndarray, shape (4,)
        ``[u, zr, zr_dot, w]``.
    p : ndarray
        Packed parameters (:func:`pack_plant`).
    """
    a_s, a_u = plant_accelerations(x, u[0], u[1], u[2], u[3], p)
    dx = np.empty(4)
    dx[0] = x[1]
    dx[1] = a_s
    dx[2] = x[3]
    dx[3] = a_u
    return dx


@jit
def plant_output_into(y, x, force, zr, zr_dot, w, p):
    """Write :data:`~ppfctl.blocks.signals.PLANT_OUTPUTS` into ``y[0:12]`` (kernel of :func:`plant_output`)."""
    fs, fd, ft, fb = plant_forces(x, zr, zr_dot, p)
    a_s, a_u = plant_accelerations(x, force, zr, zr_dot, w, p)
    for j in range(4):
        y[j] = x[j]
    y[4] = x[0] - x[2]
    y[5] = x[1] - x[3]
    y[6] = a_s
    y[7] = a_u
    y[8] = fs
    y[9] = fd
    y[10] = ft + fb
    y[11] = (ft + fb) / ((p[M_S] + p[M_U]) * p[G])


@jit
def plant_output(t, x, u, p):
    """Outputs :data:`~ppfctl.blocks.signals.PLANT_OUTPUTS` for inputs ``u = [u, zr, zr_dot, w]``."""
    y = np.empty(12)
    plant_output_into(y, x, u[0], u[1], u[2], u[3], p)
    return y


def plant_block(params: SuspensionParams | None = None, name: str = "plant"
                ) -> control.NonlinearIOSystem:
    """The quarter car as a :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    params : SuspensionParams, optional
        Default: Table 1 in the corrected reading.
    name : str
        System name; it also prefixes the parameter keys (``"plant.m_s"``)
        so that they stay unique when python-control merges the blocks'
        parameter dicts.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs :data:`~ppfctl.blocks.signals.PLANT_INPUTS`, states :data:`~ppfctl.blocks.signals.PLANT_STATES`, outputs
        :data:`~ppfctl.blocks.signals.PLANT_OUTPUTS`.

    Examples
    --------
    >>> import control
    >>> from ppfctl.blocks.plant import plant_block
    >>> car = plant_block()
    >>> lin = control.linearize(car, [0, 0, 0, 0], [0, 0, 0, 0])
    >>> round(float(lin.A[1, 0]), 2)        # -k_s1 / m_s
    -64.14
    """
    params = SuspensionParams() if params is None else params
    return make_block(plant_update, plant_output, lambda prm: pack_plant(prm, name),
                      name=name, inputs=PLANT_INPUTS, outputs=PLANT_OUTPUTS,
                      states=PLANT_STATES, params=plant_params(params, name))
