"""X-shaped bioinspired reference model, eq. (6)-(8) and Table 2.

:math:`M\\ddot y_r + h_1(y_r) + k_v y_r + \\mu_1\\dot y_r + \\mu_2 n_x h_2(y_r)\\dot y_r
= -M\\ddot z_u` with states :math:`y = [y_1, y_2] = [y_r, \\dot y_r]`, driven by
the base acceleration ``a_base`` (the unsprung-mass acceleration
:math:`\\ddot z_u` in the paper; ``base="road"`` wires the road acceleration
instead, a reading).

Eq. (7) is real only while :math:`|v(y_1)| < L_1`; outside that interval the
functions return NaN and the engines report the reference leaving its domain.
"""
from __future__ import annotations

import math
from typing import Mapping

import control
import numpy as np

from ..jit import jit
from .nlsys import make_block
from .packing import PackedLayout
from ..params.model import BioinspiredParams
from .signals import REFERENCE_INPUTS, REFERENCE_OUTPUTS, REFERENCE_STATES

__all__ = ["REFERENCE", "reference_params", "pack_reference", "reference_forces", "reference_acceleration",
           "reference_update", "reference_output", "reference_block"]


#: The reference's keys ``reference.<key>`` (the fields of
#: :class:`~ppfctl.params.model.BioinspiredParams`; ``base`` packs as 1 for
#: ``"road"``, else 0), then the geometry derived from them, ``v0`` and ``c0``
#: (so that a changed theta1 in a params dict cannot leave a stale theta2 behind).
REFERENCE = PackedLayout(("M", "k_v", "k_h", "L1", "L2", "theta1", "mu1", "mu2", "n_x", "base"),
                         derived=("v0", "c0"), optional=("base",))
R_M, R_KV, R_KH, R_L1, R_L2, R_TH1, R_MU1, R_MU2, R_NX, R_BASE, R_V0, R_C0 = (
    REFERENCE.offset(k) for k in REFERENCE.labels)
_CODES = {"base": lambda v: 1.0 if v == "road" else 0.0}


def reference_params(p: BioinspiredParams, prefix: str = "reference") -> dict:
    """Block parameters of `p` (:math:`\\theta_2` is derived when packing)."""
    return REFERENCE.keyed(prefix, {f: getattr(p, f) for f in REFERENCE.keys})


def pack_reference(params: Mapping, prefix: str = "reference") -> np.ndarray:
    """Packed parameter vector (:data:`REFERENCE`) read from a python-control ``params`` dict.

    The keys (``base``: 1 when the road drives the reference, else 0; absent,
    0), then :math:`v_0 = L_1\\sin\\theta_1` and
    :math:`L_1\\cos\\theta_1 + L_2\\cos\\theta_2` with
    :math:`\\theta_2 = \\arcsin(L_1\\sin\\theta_1/L_2)` (:doc:`reading 4 </readings>`).
    """
    L1, L2, th1 = (float(params[f"{prefix}.{k}"]) for k in ("L1", "L2", "theta1"))
    v0 = L1 * math.sin(th1)
    th2 = math.asin(v0 / L2)
    return REFERENCE.pack(params, prefix, codes=_CODES,
                          derived={"v0": v0, "c0": L1 * math.cos(th1) + L2 * math.cos(th2)})


@jit
def reference_forces(y1, y2, p):
    """``(f, g, h1, h2)`` of eq. (7)-(8): :math:`f = h_1 + k_v y_1`, :math:`g = \\mu_1 y_2 + \\mu_2 n_x h_2 y_2`.

    :math:`v = L_1\\sin\\theta_1 + y_1/2`, :math:`\\sigma_i = \\sqrt{L_i^2 - v^2}`,
    :math:`h_1 = \\tfrac{k_h}{2}(L_1\\cos\\theta_1 + L_2\\cos\\theta_2 - \\sigma_1 - \\sigma_2)(v/\\sigma_1 + v/\\sigma_2)`,
    :math:`h_2 = 1/(2\\sigma_1) + 1/(2\\sigma_2)`. NaN outside :math:`|v| < L_1`.
    """
    L1 = p[R_L1]
    L2 = p[R_L2]
    v = p[R_V0] + 0.5 * y1
    if not abs(v) < L1:
        return math.nan, math.nan, math.nan, math.nan
    s1 = math.sqrt(L1 * L1 - v * v)
    s2 = math.sqrt(L2 * L2 - v * v)
    h1 = 0.5 * p[R_KH] * (p[R_C0] - s1 - s2) * (v / s1 + v / s2)
    h2 = 0.5 / s1 + 0.5 / s2
    f = h1 + p[R_KV] * y1
    g = p[R_MU1] * y2 + p[R_MU2] * p[R_NX] * h2 * y2
    return f, g, h1, h2


@jit
def reference_acceleration(y1, y2, a_base, p):
    """:math:`\\dot y_2 = -(f(y_1) + g(y_1, y_2))/M - \\ddot z_u` of eq. (8)."""
    f, g, h1, h2 = reference_forces(y1, y2, p)
    return -(f + g) / p[R_M] - a_base


@jit
def reference_update(t, y, u, p):
    """State derivative of eq. (8); ``u = [a_base]``."""
    dy = np.empty(2)
    dy[0] = y[1]
    dy[1] = reference_acceleration(y[0], y[1], u[0], p)
    return dy


@jit
def reference_output(t, y, u, p):
    """Outputs ``[y1, y2]``."""
    out = np.empty(2)
    out[0] = y[0]
    out[1] = y[1]
    return out


def reference_block(params: BioinspiredParams | None = None,
                    name: str = "reference") -> control.NonlinearIOSystem:
    """The bioinspired reference model as a :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    params : BioinspiredParams, optional
        Default: Table 2 with :math:`\\theta_2 = \\arcsin(0.25)` and ``n_x = 3``.
    name : str
        System name and parameter-key prefix.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``a_base``, states and outputs ``y1, y2``.

    Examples
    --------
    >>> import control, numpy as np
    >>> from ppfctl.blocks.reference import reference_block
    >>> lin = control.linearize(reference_block(), [0, 0], [0])
    >>> f_hz = np.sqrt(-lin.A[1, 0]) / (2 * np.pi)
    >>> round(float(f_hz), 2)
    0.19
    """
    params = BioinspiredParams() if params is None else params
    return make_block(reference_update, reference_output,
                      lambda prm: pack_reference(prm, name), name=name,
                      inputs=REFERENCE_INPUTS, outputs=REFERENCE_OUTPUTS,
                      states=REFERENCE_STATES, params=reference_params(params, name))
