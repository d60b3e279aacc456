"""The approximation-free controller of eq. (13)-(18).

The controller is static (no states): at time t it maps the measured plant
state and the reference state to the force ``u`` through three
funnel-transformed errors,

* Step 1: :math:`e_1 = z_1 - y_1`, :math:`u_1 = -k_1\\varepsilon_1` (eq. 13-14);
* Step 2: :math:`e_2 = z_2 - y_2 - u_1`, :math:`u_2 = -k_2\\varepsilon_2/\\theta`
  (eq. 15-16; ``u2_form="remark4"`` drops the :math:`1/\\theta`);
* Step 3: :math:`e_3 = x_2 - u_2`, :math:`u = -k_3\\varepsilon_3/\\theta` (eq. 17-18),

with :math:`\\xi_i` the normalised error of funnel i (Remark 1) and
:math:`\\varepsilon_i` its transformation (eq. 12).
"""
from __future__ import annotations

import math
from typing import Mapping

import control
import numpy as np

from ...jit import jit
from ..nlsys import make_block
from ...params.model import ControllerParams
from ..ppf import normalized_error, performance, transform
from ..signals import CONTROLLER_INPUTS
from ..packing import PackedLayout
from .common import _DL, _DU, _LL, _LU, _PPF_LEN, _RL0, _RLINF, _RU0, _RUINF, saturate
from ..signals import PROPOSED_OUTPUTS

__all__ = ["PROPOSED", "proposed_params", "pack_proposed", "proposed_law", "proposed_output",
           "proposed_xi", "proposed_block"]

#: The controller's keys ``controller.<key>``, in packed order: gains and
#: options (``u2_form``: 1 for ``"eq16"``; ``transform``: 1 for ``"exact"``;
#: ``on_breach``: 1 for ``"clip"``), the three funnels (eight numbers each,
#: in a row) and the actuator limit (None: 0, none).
PROPOSED = PackedLayout(("k1", "k2", "k3", "theta", "u2_form", "transform", "on_breach",
                         "clip_margin", "ppf1", "ppf2", "ppf3", "u_max"),
                        widths={"ppf1": _PPF_LEN, "ppf2": _PPF_LEN, "ppf3": _PPF_LEN})
C_K1, C_K2, C_K3, C_THETA, C_U2_EQ16, C_EXACT, C_CLIP, C_MARGIN = (
    PROPOSED.offset(k) for k in PROPOSED.keys[:8])
C_PPF = PROPOSED.offset("ppf1")  # funnel i (0-based) at C_PPF + 8 i
C_UMAX = PROPOSED.offset("u_max")
_CODES = {"u2_form": lambda v: 1.0 if v == "eq16" else 0.0,
          "transform": lambda v: 1.0 if v == "exact" else 0.0,
          "on_breach": lambda v: 1.0 if v == "clip" else 0.0,
          "u_max": lambda v: v or 0.0}


def proposed_params(p: ControllerParams, theta: float,
                    prefix: str = "controller") -> dict:
    """Block parameters of the approximation-free controller.

    Parameters
    ----------
    p : ControllerParams
        Gains, funnels and readings.
    theta : float
        :math:`1/m_s` the controller uses (nominal mass, not necessarily the
        plant's).
    """
    values = {"k1": p.k1, "k2": p.k2, "k3": p.k3, "theta": theta, "u2_form": p.u2_form,
              "transform": p.transform, "on_breach": p.on_breach,
              "clip_margin": p.clip_margin, "u_max": p.u_max}
    for i, f in enumerate(p.ppfs(), start=1):
        values[f"ppf{i}"] = f.upper() + f.lower() + (f.delta_L, f.delta_U)
    return PROPOSED.keyed(prefix, values)


def pack_proposed(params: Mapping, prefix: str = "controller") -> np.ndarray:
    """Packed parameter vector (:data:`PROPOSED`) read from a python-control ``params`` dict."""
    return PROPOSED.pack(params, prefix, codes=_CODES)


@jit
def _funnel_xi(t, e, p, i):
    """Normalised error of funnel ``i`` (0-based) and its bounds."""
    b = C_PPF + _PPF_LEN * i
    ru = performance(t, p[b + _RU0], p[b + _RUINF], p[b + _LU])
    rl = performance(t, p[b + _RL0], p[b + _RLINF], p[b + _LL])
    return normalized_error(e, ru, rl), p[b + _DL], p[b + _DU]


@jit
def _step(t, e, p, i):
    """``(xi, eps)`` of step ``i``; clipped inside the funnel if asked to."""
    xi, dl, du = _funnel_xi(t, e, p, i)
    if p[C_CLIP] != 0.0:
        m = 1.0 - p[C_MARGIN]
        xi = min(max(xi, -dl * m), du * m)
    return xi, transform(xi, dl, du, p[C_EXACT] != 0.0)


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def proposed_law(t, u, p):
    """Eq. (13)-(18) as a tuple of scalars (the kernel of :func:`proposed_output`).

    Returns ``(u, u1, u2, e1, e2, e3, xi1, xi2, xi3, eps1, eps2, eps3)`` for
    the measurements ``u = [x1, x2, x3, x4, y1, y2]``.
    """
    theta = p[C_THETA]
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    e1 = z1 - u[4]
    xi1, eps1 = _step(t, e1, p, 0)
    u1 = -p[C_K1] * eps1
    e2 = z2 - u[5] - u1
    xi2, eps2 = _step(t, e2, p, 1)
    u2 = -p[C_K2] * eps2
    if p[C_U2_EQ16] != 0.0:
        u2 = u2 / theta
    e3 = u[1] - u2
    xi3, eps3 = _step(t, e3, p, 2)
    force = saturate(-p[C_K3] * eps3 / theta, p[C_UMAX])
    return force, u1, u2, e1, e2, e3, xi1, xi2, xi3, eps1, eps2, eps3


@jit
def proposed_output(t, x, u, p):
    """Control force and intermediate signals of eq. (13)-(18).

    Parameters
    ----------
    t : float
        Time [s] (the funnels depend on it).
    x : ndarray, shape (0,)
        No states.
    u : ndarray, shape (6,)
        ``[x1, x2, x3, x4, y1, y2]``.
    p : ndarray
        Packed parameters (:func:`pack_proposed`).

    Returns
    -------
    ndarray, shape (12,)
        :data:`~ppfctl.blocks.signals.PROPOSED_OUTPUTS`; NaN from the first step whose
        :math:`\\xi` is outside its funnel (unless clipping).
    """
    r = proposed_law(t, u, p)
    y = np.empty(12)
    for i in range(12):
        y[i] = r[i]
    return y


@jit
def _wall_ratio(xi, dl, du):
    """:math:`\\xi/\\delta_U` for positive and :math:`-\\xi/\\delta_L` for negative
    :math:`\\xi` (a breach is >= 1); NaN (a step after a breached one) is inf."""
    r = xi / du if xi >= 0 else -xi / dl
    return math.inf if math.isnan(r) else r


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def proposed_xi(t, u, p):
    """Unclipped ``(xi1, xi2, xi3)`` relative to their bounds, for breach checks.

    Returns the tuple ``(r_1, r_2, r_3)`` with ``r_i = xi_i / delta_U`` for
    positive and ``xi_i / delta_L`` for negative :math:`\\xi_i`, so that a
    breach is ``r_i >= 1``; a step after a breached one is inf.
    """
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    exact = p[C_EXACT] != 0.0
    xi1, dl, du = _funnel_xi(t, z1 - u[4], p, 0)
    r1 = _wall_ratio(xi1, dl, du)
    u1 = -p[C_K1] * transform(xi1, dl, du, exact)
    xi2, dl, du = _funnel_xi(t, z2 - u[5] - u1, p, 1)
    r2 = _wall_ratio(xi2, dl, du)
    u2 = -p[C_K2] * transform(xi2, dl, du, exact)
    if p[C_U2_EQ16] != 0.0:
        u2 = u2 / p[C_THETA]
    xi3, dl, du = _funnel_xi(t, u[1] - u2, p, 2)
    return r1, r2, _wall_ratio(xi3, dl, du)


def proposed_block(params: ControllerParams | None = None, theta: float = 1 / 240.0,
                   name: str = "controller") -> control.NonlinearIOSystem:
    """The approximation-free controller as a static :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    params : ControllerParams, optional
        Default: the random-road set of Sec. 4.1.
    theta : float
        :math:`\\theta = 1/m_s` used by eq. (16) and (18).
    name : str
        System name and parameter-key prefix.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs :data:`~ppfctl.blocks.signals.CONTROLLER_INPUTS`, outputs :data:`~ppfctl.blocks.signals.PROPOSED_OUTPUTS`,
        no states.

    Examples
    --------
    >>> from ppfctl.blocks.controllers.proposed import proposed_block
    >>> c = proposed_block()
    >>> abs(float(c.output(0.0, [], [0, 0, 0, 0, 0, 0])[0]))   # zero error, zero force
    0.0
    """
    params = ControllerParams() if params is None else params

    return make_block(None, proposed_output, lambda prm: pack_proposed(prm, name),
                      name=name, inputs=CONTROLLER_INPUTS, outputs=PROPOSED_OUTPUTS,
                      params=proposed_params(params, theta, name))
