"""Baseline controllers: skyhook, groundhook, hybrid, and LQR/H2 with and without cancellation.

The laws a reviewer compares any new suspension controller with, registered
(:mod:`ppfctl.loop.builtins`) through
:func:`~ppfctl.loop.registry.register_controller` as a user's controller is, so that they run wherever the built-ins run (both engines, continuous and
sampled-data, sweeps, ``ppfctl simulate/verify/sweep``). Their parameters
are keys ``controller.<name>`` of ``overrides=`` and of ``--set``:

* ``skyhook``: :math:`u = -c_{sky}\\dot z_s` (``c_sky``);
* ``groundhook``: :math:`u = c_{gnd}\\dot z_u` (``c_gnd``);
* ``hybrid``: :math:`u = -(\\alpha c_{sky}\\dot z_s - (1-\\alpha)c_{gnd}\\dot z_u)`
  (``c_sky, c_gnd, alpha``);
* ``lqr``: :math:`u = -Kx` on :math:`x = [x_1..x_4]` (``q_acc, q_tyre,
  q_defl, r_force``, the weights :math:`K` is designed with);
* ``lqr-cancel``: :math:`u = -Kx + k_{s2}z_1^2 + k_{s3}z_1^3 + c_{s2}q(z_2)`
  (the same parameters).

Signs follow the plant of eq. (1)-(3): the force pushes the body up and the
wheel down, :math:`m_s\\ddot z_s = -F_s - F_d + u`, so a damper to the sky on
the body is :math:`u = -c_{sky}\\dot z_s` and a damper to the ground on the
wheel is :math:`-u = -c_{gnd}\\dot z_u`. The dampers are ideal active forces
(no semi-active clipping to the dissipative quadrant).

The LQR gain :math:`K` is designed when the loop is built, from the
scenario, by :func:`~ppfctl.blocks.controllers.lqr.lqr_design` (:func:`control.linearize`
of the plant block, :func:`control.lqr` with the acceleration's cross term;
the weights are its ``q_acc, q_tyre, q_defl, r_force``, with
``measured="plant"``: the four plant states are fed back). The design's car
is the scenario's plant with the controller's nominal sprung mass
``controller.m_s_nominal``; ``lqr-cancel`` also cancels the nonlinear spring
and damper terms of eq. (55) with that plant's coefficients
(:func:`~ppfctl.blocks.controllers.lqr.lqr_force`), which makes the loop exactly linear on
the nominal car. Every law is limited to ``controller.u_max`` (none by
default), as the built-in controllers are.

Defaults, and the evidence for them (:doc:`/user_guide/controllers`):

* ``c_sky`` = :data:`C_SKY` and ``c_gnd`` = :data:`C_GND`: see their notes;
* the LQR weights :data:`LQR_WEIGHTS`: the knee (:func:`~ppfctl.analysis.frontier.knee`)
  of the analytic front at 100 km/h of :func:`~ppfctl.analysis.frontier.frontier` with
  its default sweep.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Mapping

from ...params.scenario import Scenario

__all__ = ["C_SKY", "C_GND", "ALPHA", "LQR_WEIGHTS", "LQR_DESIGNED", "skyhook_output",
           "groundhook_output", "hybrid_output", "lqr_output", "lqr_gains", "check_skyhook",
           "check_groundhook", "check_hybrid", "check_weights", "limit_only"]

#: Default skyhook damping [N s/m]: of 1000, 1250, ..., 3000, the one that
#: minimises :math:`(a/a_p)^2 + (r/r_p)^2` -- RMS acceleration and RMS dynamic
#: tyre load, each relative to the passive car's, averaged over the training
#: seeds 10-12 (50 s, 100 km/h). Skyhook alone lowers the RMS acceleration
#: monotonically with ``c_sky`` (a sky damper works on the body mode only) while the
#: tyre load grows, so "the best RMS acceleration" needs the second term: there
#: it is 7.3 % below the passive car's at a 1.3 % higher RMS tyre load; the cost
#: is within 0.01 % of its minimum from 1750 to 2000.
C_SKY = 1750.0
#: Default groundhook damping [N s/m]: of 100, 150, ..., 600, the one with the
#: lowest RMS dynamic tyre load (groundhook's purpose), averaged over the
#: training seeds 10-12 (50 s, 100 km/h): 1.0 % below the passive car's, at a
#: 9.9 % higher RMS acceleration. The passive damper already damps the wheel
#: hop; a ground damper adds little.
C_GND = 300.0
#: Default share of the skyhook term in ``hybrid``, a stated choice (the
#: classical equal mix) rather than an optimum: on the cost of :data:`C_SKY`
#: the hybrid only gets better towards ``alpha = 1``, the skyhook.
ALPHA = 0.5
#: Default LQR weights (:func:`~ppfctl.blocks.controllers.lqr.lqr_design`): the knee of the
#: 100 km/h front, ``q_tyre`` = :math:`10^{-1/2}`.
LQR_WEIGHTS = {"q_acc": 1.0, "q_tyre": 10 ** -0.5, "q_defl": 0.1, "r_force": 0.1}

#: The LQR kernels' designed parameters: the gain on x1..x4, the cancelled
#: coefficients of eq. (55) (zero for ``lqr``), the damper's form and the force limit.
LQR_DESIGNED = ("K_x1", "K_x2", "K_x3", "K_x4", "k_s2", "k_s3", "c_s2", "symmetric",
                 "u_max")


# The kernels are plain functions, compiled by :mod:`ppfctl.loop.userkernels`
# when a run needs them (registering them loads no numba); the force limit is
# written out in each, as compiled code can call only compiled functions.
def skyhook_output(t, x, u, p):
    """``u = [x2]``, ``p = [c_sky, u_max]``: :math:`-c_{sky}\\dot z_s`."""
    f = -p[0] * u[0]
    return (f if p[1] <= 0.0 else min(max(f, -p[1]), p[1]),)


def groundhook_output(t, x, u, p):
    """``u = [x4]``, ``p = [c_gnd, u_max]``: :math:`c_{gnd}\\dot z_u`."""
    f = p[0] * u[0]
    return (f if p[1] <= 0.0 else min(max(f, -p[1]), p[1]),)


def hybrid_output(t, x, u, p):
    """``u = [x2, x4]``, ``p = [c_sky, c_gnd, alpha, u_max]``."""
    f = -(p[2] * p[0] * u[0] - (1.0 - p[2]) * p[1] * u[1])
    return (f if p[3] <= 0.0 else min(max(f, -p[3]), p[3]),)


def lqr_output(t, x, u, p):
    """``u = [x1..x4]``, ``p`` = the four weights, then the designed parameters
    of :func:`lqr_gains`.

    :math:`-Kx` plus :math:`k_{s2}z_1^2 + k_{s3}z_1^3 + c_{s2}q(z_2)`, with
    :math:`q(z_2) = z_2|z_2|` for a symmetric damper and :math:`z_2^2` otherwise
    (the terms of :func:`ppfctl.blocks.plant.plant_forces`).
    """
    force = -(p[4] * u[0] + p[5] * u[1] + p[6] * u[2] + p[7] * u[3])
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    quad = z2 * abs(z2) if p[11] != 0.0 else z2 * z2
    force += p[8] * z1 * z1 + p[9] * z1 * z1 * z1 + p[10] * quad
    return (force if p[12] <= 0.0 else min(max(force, -p[12]), p[12]),)


def _u_max(scenario: Scenario) -> float:
    return scenario.controller.u_max or 0.0


def _check_nonnegative(parameters: Mapping[str, float], names: tuple) -> None:
    for k in names:
        v = parameters[k]
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"controller.{k} = {v!r} is invalid: must be a finite number >= 0")


def check_skyhook(parameters: Mapping[str, float]) -> None:
    """``ValueError`` unless ``c_sky`` is finite and >= 0."""
    _check_nonnegative(parameters, ("c_sky",))


def check_groundhook(parameters: Mapping[str, float]) -> None:
    """``ValueError`` unless ``c_gnd`` is finite and >= 0."""
    _check_nonnegative(parameters, ("c_gnd",))


def check_hybrid(parameters: Mapping[str, float]) -> None:
    """``ValueError`` unless both dampings are finite and >= 0 and ``alpha`` in [0, 1]."""
    _check_nonnegative(parameters, ("c_sky", "c_gnd"))
    a = parameters["alpha"]
    if not 0.0 <= a <= 1.0:
        raise ValueError(f"controller.alpha = {a!r} is invalid: must be within [0, 1]")


def check_weights(parameters: Mapping[str, float]) -> None:
    """``ValueError`` unless the LQR weights are finite, >= 0, and the force weighted."""
    _check_nonnegative(parameters, tuple(LQR_WEIGHTS))
    if parameters["q_acc"] == 0 and parameters["r_force"] == 0:
        raise ValueError("controller.q_acc = 0 and controller.r_force = 0 is invalid: the "
                         "force must carry a weight (one of them must be > 0)")


def _design_scenario(scenario: Scenario) -> Scenario:
    """The car the LQR is designed on: the plant with the nominal sprung mass."""
    plant = dataclasses.replace(scenario.plant, m_s=1.0 / scenario.theta_nominal)
    return dataclasses.replace(scenario, plant=plant)


def lqr_gains(scenario: Scenario, parameters: Mapping[str, float], cancel: bool
              ) -> tuple:
    """The LQR kernels' designed parameters in `scenario`.

    Parameters
    ----------
    scenario : Scenario
        Its plant (with ``controller.m_s_nominal``) and force limit.
    parameters : mapping
        The weights ``q_acc, q_tyre, q_defl, r_force``.
    cancel : bool
        Cancel the nonlinear terms of eq. (55) (``lqr-cancel``).

    Returns
    -------
    tuple of float
        ``K_x1..K_x4`` [N/m, N s/m, N/m, N s/m], ``k_s2, k_s3, c_s2,
        symmetric`` (zeros without `cancel`) and ``u_max`` (0: no limit).

    Examples
    --------
    >>> from ppfctl.blocks.controllers.baselines import LQR_WEIGHTS, lqr_gains
    >>> from ppfctl.params.scenario import paper_scenario
    >>> g = lqr_gains(paper_scenario("random"), LQR_WEIGHTS, cancel=False)
    >>> len(g), g[4:]
    (9, (0.0, 0.0, 0.0, 0.0, 0.0))
    """
    from .lqr import lqr_design  # SciPy's solvers load only when a loop is built

    design = lqr_design(_design_scenario(scenario), cancel=cancel,
                        **{k: float(parameters[k]) for k in LQR_WEIGHTS})
    p = scenario.plant
    terms = ((p.k_s2, p.k_s3, p.c_s2, 1.0 if p.damper == "symmetric" else 0.0) if cancel
             else (0.0,) * 4)
    return (*(float(k) for k in design.K), *terms, _u_max(scenario))


def limit_only(scenario: Scenario, parameters: Mapping[str, float]) -> tuple:
    """The dampers' designed parameters: the scenario's force limit (0: none)."""
    return (_u_max(scenario),)
