"""``ppf-h2``: prescribed-performance funnels around an H2 state feedback.

The paper's structure (eq. 13-18) makes the funnels carry the whole law:
the force is a function of the tracking errors only, and tracking the
lightly damped bioinspired reference takes the wheel's damping away
(:doc:`/tuning`). This controller separates the two jobs:

* a **nominal law** :math:`u_0(x) = -Kx + k_{s2}z_1^2 + k_{s3}z_1^3 + c_{s2}q(z_2)`,
  the LQR/H2 gain of :func:`ppfctl.blocks.controllers.lqr.lqr_design` on the linearised
  car plus the exact cancellation of the nonlinear spring and damper terms
  of eq. (55) (:func:`ppfctl.blocks.controllers.lqr.lqr_force`), which sets the comfort;
* the **funnels** of the paper's Steps 1-2 on the tracking errors of the
  bioinspired reference (eq. 8, driven by :math:`\\ddot z_u` as printed),
  :math:`e_1 = z_1 - y_1` and :math:`e_2 = z_2 - y_2 - u_1`, whose barrier
  terms are added to the force:

  .. math::

     u_1 = -k_{b1}\\beta(\\xi_1), \\qquad
     u = u_0(x) - \\hat m_s k_{b2}\\beta(\\xi_2), \\qquad
     \\beta(\\xi) = \\ln\\frac{1+\\xi}{1-\\xi} - 2\\xi,

  with :math:`\\xi_i = e_i/\\rho_i(t)` and :math:`\\rho_i` the performance
  function of Sec. 3.1 (:math:`\\delta_L = \\delta_U = 1`).

:math:`\\beta` is the printed transformation of eq. (12) without its linear
part: it is :math:`O(\\xi^3)` near zero, so wide funnels leave the nominal law
alone (the barrier is *idle*), and it is unbounded at the walls, so the
Lyapunov argument of Theorem 1 still keeps every :math:`\\xi_i` inside its
funnel. The force enters at Step 2, not at a Step 3 on the body velocity:
with the reference driven by :math:`\\ddot z_u`,
:math:`\\dot e_2 = \\theta(\\chi + u) + (f + g)/M - \\dot u_1` (eq. 20), so
the step-2 error has relative degree one in u with the known sign
:math:`\\theta > 0` (the theory page, :doc:`/theory`, says which steps of the
paper's proof carry over).

This module holds the law: its kernels are plain numba-compilable
functions, compiled as a user's kernels are (:mod:`ppfctl.loop.userkernels`).
The controller is registered as ``"ppf-h2"`` by :mod:`ppfctl.loop.builtins`
(:func:`~ppfctl.loop.builtins.ppfh2_spec` builds it for other weights or a
preset's parameters); :mod:`ppfctl.studies.ppfh2` reads the shipped preset
and runs the held-out evaluation, :mod:`ppfctl.analysis.verify` checks the
guarantee's conditions along a run.
"""
from __future__ import annotations

import math
from typing import Mapping

from ...jit import jit
from ...params.scenario import Scenario, paper_scenario
from ..ppf import performance, transform
from .lqr import lqr_design

__all__ = ["NAME", "MEASUREMENTS", "OUTPUTS", "DEFAULT_WEIGHTS", "PARAMETERS", "barrier",
           "ppfh2_law", "ppfh2_output", "ppfh2_parameters", "check_parameters",
           "P_K1", "P_K2", "P_K3", "P_K4", "P_KS2", "P_KS3", "P_CS2", "P_SYM", "P_M",
           "P_KB1", "P_KB2", "P_R10", "P_R1I", "P_L1", "P_R20", "P_R2I", "P_L2"]

NAME = "ppf-h2"
MEASUREMENTS = ("x1", "x2", "x3", "x4", "y1", "y2")
OUTPUTS = ("u", "u_nom", "u_ppf", "u1", "e1", "e2", "xi1", "xi2", "eps1", "eps2")
#: Weights of :func:`~ppfctl.blocks.controllers.lqr.lqr_design` for the nominal law (``q_acc = 1``).
DEFAULT_WEIGHTS = {"q_tyre": 0.0316, "q_defl": 0.1, "r_force": 0.01}
#: The kernel's parameters in the order of its vector (ControllerSpec.parameters
#: keeps it); ``P_*`` their indices.
PARAMETERS = ("K_x1", "K_x2", "K_x3", "K_x4", "cancel_ks2", "cancel_ks3", "cancel_cs2",
              "damper_symmetric", "m_nominal", "kb1", "kb2",
              "rho1_0", "rho1_inf", "rate1", "rho2_0", "rho2_inf", "rate2")
(P_K1, P_K2, P_K3, P_K4, P_KS2, P_KS3, P_CS2, P_SYM, P_M, P_KB1, P_KB2,
 P_R10, P_R1I, P_L1, P_R20, P_R2I, P_L2) = range(len(PARAMETERS))


@jit
def barrier(xi):
    """:math:`\\beta(\\xi) = \\ln((1+\\xi)/(1-\\xi)) - 2\\xi`; NaN outside (-1, 1).

    Eq. (12) as printed with :math:`\\delta_L = \\delta_U = 1`, less its
    slope at zero: odd, :math:`2\\xi^3/3 + O(\\xi^5)` near zero and
    :math:`\\pm\\infty` at the walls.
    """
    eps = transform(xi, 1.0, 1.0, False)
    return eps - 2.0 * xi


@jit
def ppfh2_law(t, u, p):
    """The law as a tuple of :data:`OUTPUTS` for ``u = [x1, x2, x3, x4, y1, y2]``.

    NaN from the first step whose :math:`\\xi` is outside its funnel.
    """
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    quad = z2 * abs(z2) if p[P_SYM] != 0.0 else z2 * z2
    u_nom = (-(p[P_K1] * u[0] + p[P_K2] * u[1] + p[P_K3] * u[2] + p[P_K4] * u[3])
             + p[P_KS2] * z1 * z1 + p[P_KS3] * z1 * z1 * z1 + p[P_CS2] * quad)
    e1 = z1 - u[4]
    xi1 = e1 / performance(t, p[P_R10], p[P_R1I], p[P_L1])
    u1 = -p[P_KB1] * barrier(xi1)
    e2 = z2 - u[5] - u1
    xi2 = e2 / performance(t, p[P_R20], p[P_R2I], p[P_L2])
    u_ppf = -p[P_M] * p[P_KB2] * barrier(xi2)
    eps1 = transform(xi1, 1.0, 1.0, False)
    eps2 = transform(xi2, 1.0, 1.0, False)
    return u_nom + u_ppf, u_nom, u_ppf, u1, e1, e2, xi1, xi2, eps1, eps2


def ppfh2_output(t, x, u, p):
    """Output kernel ``(t, x, u, params) -> OUTPUTS`` (static: ``x`` is empty)."""
    return ppfh2_law(t, u, p)


def ppfh2_parameters(scenario: Scenario | None = None, *, q_tyre: float | None = None,
                     q_defl: float | None = None, r_force: float | None = None,
                     kb1: float = 0.02, kb2: float = 20.0, rho1: float = 0.08,
                     rho2: float = 0.15) -> dict:
    """The controller's named parameters for a nominal car and LQR weights.

    Parameters
    ----------
    scenario : Scenario, optional
        The car the nominal law is designed for (its plant; default the
        paper's random-road scenario). The gain is the same at every speed
        (``measured="plant"``: the road is not fed back).
    q_tyre, q_defl, r_force : float, optional
        :func:`~ppfctl.blocks.controllers.lqr.lqr_design`'s weights (``q_acc = 1``); default
        :data:`DEFAULT_WEIGHTS`.
    kb1 : float
        Step-1 barrier gain [m/s].
    kb2 : float
        Step-2 barrier gain [m/s^2] (times the nominal sprung mass: a force).
    rho1, rho2 : float
        Constant funnel half-widths [m] and [m/s] (:math:`\\rho_0 = \\rho_\\infty`).

    Returns
    -------
    dict
        ``{name: value}`` in the kernel's order.

    Raises
    ------
    ValueError
        A gain or width that is not a finite number > 0.

    Examples
    --------
    >>> from ppfctl.blocks.controllers.ppfh2 import ppfh2_parameters
    >>> p = ppfh2_parameters()
    >>> p["m_nominal"], p["rho1_0"] == p["rho1_inf"]
    (240.0, True)
    """
    for name, v in (("kb1", kb1), ("kb2", kb2), ("rho1", rho1), ("rho2", rho2)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    scn = paper_scenario("random") if scenario is None else scenario
    w = dict(DEFAULT_WEIGHTS)
    w.update({k: v for k, v in (("q_tyre", q_tyre), ("q_defl", q_defl),
                                ("r_force", r_force)) if v is not None})
    d = lqr_design(scn, q_acc=1.0, cancel=True, **w)
    pl = scn.plant
    values = list(d.K) + [pl.k_s2, pl.k_s3, pl.c_s2, 1.0 if pl.damper == "symmetric" else 0.0,
                          pl.m_s, kb1, kb2, rho1, rho1, 1.0, rho2, rho2, 1.0]
    return {k: float(v) for k, v in zip(PARAMETERS, values)}


def check_parameters(values: Mapping[str, float]) -> None:
    """Refuse a kernel parameter set that the law cannot run with.

    Parameters
    ----------
    values : mapping
        ``{name: value}`` of every name of :data:`PARAMETERS`.

    Raises
    ------
    ValueError
        A mass, gain or width that is not > 0, a funnel rate < 0, or
        ``damper_symmetric`` other than 0 or 1.
    """
    positive = ("m_nominal", "kb1", "kb2", "rho1_0", "rho1_inf", "rho2_0", "rho2_inf")
    for k in positive:
        if not values[k] > 0:
            raise ValueError(f"controller.{k} = {values[k]!r} is invalid: must be > 0")
    for k in ("rate1", "rate2"):
        if not values[k] >= 0:
            raise ValueError(f"controller.{k} = {values[k]!r} is invalid: must be >= 0")
    if values["damper_symmetric"] not in (0.0, 1.0):
        raise ValueError(f"controller.damper_symmetric = {values['damper_symmetric']!r} is "
                         "invalid: must be 0 or 1")
