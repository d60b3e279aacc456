"""The built-in controllers, registered with
:func:`~ppfctl.loop.registry.register_controller` exactly as a user's are.

Importing :mod:`ppfctl.loop` registers them (its ``__init__`` imports this
module), so every look-up in the registry sees them. Each spec reaches its
family's kernels (:mod:`ppfctl.blocks.controllers`) only when a run needs
them, so listing the controllers (the command line's help) loads no numba.
The baselines (:mod:`ppfctl.blocks.controllers.baselines`) are plain
kernels, compiled by :mod:`ppfctl.loop.userkernels` on a run's first use.
``ppf-h2`` (:mod:`ppfctl.blocks.controllers.ppfh2`) runs as a user's kernels
do, and its defaults need an LQR design: its spec is built on its first
look-up (:func:`~ppfctl.loop.registry.register_factory`).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from ..blocks.controllers import baselines as _bl
from ..blocks.signals import (CONTROLLER_INPUTS, FAC_OUTPUTS, FAC_PPF_OUTPUTS, HELD_OUTPUTS,
                              PASSIVE_OUTPUTS, PLANT_STATES, PROPOSED_OUTPUTS)
from ..params.scenario import Scenario
from .registry import ControllerSpec, register_controller, register_factory

__all__ = ["BASELINES", "ppfh2_spec"]


def _family(name: str):
    """The block module of a built-in controller family, imported when a run
    needs it: it compiles its kernels with numba, which listing, checking or
    describing the controllers (the command line's help) does not need."""
    from ..blocks.controllers import fac, held, passive, ppfh2, proposed

    return {"fac": fac, "held": held, "passive": passive, "ppfh2": ppfh2,
            "proposed": proposed}[name]


def _fac_options(scenario: Scenario, ppf: bool) -> dict:
    """The FACs' options held in ``controller``: the force limit, and for the
    FAC with PPF the proposed controller's first funnel (its step-1 error is the
    same :math:`x_{s1} = z_1 - y_1`) and breach option."""
    c = scenario.controller
    if not ppf:
        return {"u_max": c.u_max}
    return {"u_max": c.u_max, "ppf": c.ppf1, "on_breach": c.on_breach,
            "clip_margin": c.clip_margin}


def _fac_states(scenario: Scenario) -> tuple:
    return tuple(f"w{k}" for k in range(_family("fac").fac_nstates(scenario.fac.n_sets)))


def _proposed_sampled(scenario: Scenario, pc: np.ndarray):
    from ..jit import load

    law = _family("proposed").proposed_law
    return (len(PROPOSED_OUTPUTS), lambda t, m, w, dw: law(t, m, pc),
            lambda t, m, w, dw: load(law, t, m, pc))


def _fac_sampled(n_out: int):
    def sampled(scenario: Scenario, pc: np.ndarray):
        from ..jit import load

        fac = _family("fac")
        phi = np.empty(fac.fac_nstates(scenario.fac.n_sets))

        def law(t, m, w, dw):
            fac.fac_update_into(dw, t, w, m, pc, phi)
            return fac.fac_law(t, m, w, pc, phi)[:n_out]

        def load_law(t, m, w, dw):
            return (load(fac.fac_update_into, dw, t, w, m, pc, phi)
                    + load(fac.fac_law, t, m, w, pc, phi))
        return n_out, law, load_law
    return sampled


def _zero_sampled(scenario: Scenario, pc: np.ndarray):
    return 1, lambda t, m, w, dw: (0.0,), lambda t, m, w, dw: 0.0


def _fac_spec(name: str, ppf: bool) -> ControllerSpec:
    outputs = FAC_PPF_OUTPUTS if ppf else FAC_OUTPUTS
    return ControllerSpec(
        name, outputs, CONTROLLER_INPUTS, states=_fac_states, kernel="fac", stiff=True,
        funnels=("xi1",) if ppf else (), clips=ppf,
        block_params=lambda s: _family("fac").fac_params(s.fac, s.theta_nominal,
                                                         **_fac_options(s, ppf)),
        pack=lambda prm: _family("fac").pack_fac(prm),
        block=lambda s: _family("fac").fac_block(s.fac, s.theta_nominal,
                                                 **_fac_options(s, ppf)),
        sampled_law=_fac_sampled(len(outputs)))


def ppfh2_spec(parameters: Mapping[str, float] | None = None, name: str = "ppf-h2"
               ) -> ControllerSpec:
    """The :class:`~ppfctl.loop.registry.ControllerSpec` of ``ppf-h2``.

    Parameters
    ----------
    parameters : mapping, optional
        Values of some or all of its parameters, with or without the
        ``controller.`` prefix
        (:func:`~ppfctl.blocks.controllers.ppfh2.ppfh2_parameters` gives all
        of them; missing ones take its defaults).
    name : str
        Registry name.

    Returns
    -------
    ControllerSpec
        A user-kernel spec watching the funnels ``xi1``, ``xi2``, verified by
        ``"ppfh2"`` (:func:`ppfctl.analysis.verify.ppfh2_conditions`).

    Raises
    ------
    ValueError
        An unknown parameter, or a gain, width or mass that is not > 0.

    Examples
    --------
    >>> from ppfctl.loop.builtins import ppfh2_spec
    >>> ppfh2_spec().funnels
    ('xi1', 'xi2')
    """
    h2 = _family("ppfh2")
    values = h2.ppfh2_parameters()
    for k, v in (parameters or {}).items():
        key = k[len("controller."):] if k.startswith("controller.") else k
        if key not in values:
            raise ValueError(f"parameter {k!r} is invalid: must be one of "
                             + ", ".join(h2.PARAMETERS))
        values[key] = float(v)
    h2.check_parameters(values)
    return ControllerSpec(name, h2.OUTPUTS, h2.MEASUREMENTS, output=h2.ppfh2_output,
                          parameters=values, funnels=("xi1", "xi2"),
                          verifications=("ppfh2",))


for _spec in (
        ControllerSpec("passive", PASSIVE_OUTPUTS, kernel="zero",
                       block=lambda s: _family("passive").passive_block(),
                       sampled_law=_zero_sampled),
        ControllerSpec("proposed", PROPOSED_OUTPUTS, CONTROLLER_INPUTS,
                       kernel="proposed", stiff=True, funnels=("xi1", "xi2", "xi3"),
                       clips=True, verifications=("theorem1",),
                       block_params=lambda s: _family("proposed").proposed_params(
                           s.controller, s.theta_nominal),
                       pack=lambda prm: _family("proposed").pack_proposed(prm),
                       block=lambda s: _family("proposed").proposed_block(s.controller,
                                                                          s.theta_nominal),
                       sampled_law=_proposed_sampled),
        _fac_spec("fac", ppf=False),
        _fac_spec("fac-ppf", ppf=True),
        ControllerSpec("held", HELD_OUTPUTS, kernel="held",
                       pack=lambda prm: _family("held").pack_held(prm),
                       block_params=lambda s: _family("held").held_params(),
                       block=lambda s: _family("held").held_block())):
    register_controller(_spec)


def _lqr_spec(name: str, cancel: bool) -> ControllerSpec:
    return ControllerSpec(name, ("u",), PLANT_STATES, output=_bl.lqr_output,
                          parameters=_bl.LQR_WEIGHTS, check=_bl.check_weights,
                          designed=_bl.LQR_DESIGNED,
                          design=lambda s, prm: _bl.lqr_gains(s, prm, cancel))


#: The baselines (:mod:`ppfctl.blocks.controllers.baselines`), registered
#: through the user's path (plain kernels compiled on first use), by name.
BASELINES: dict = {spec.name: register_controller(spec) for spec in (
    ControllerSpec("skyhook", ("u",), ("x2",), output=_bl.skyhook_output,
                   parameters={"c_sky": _bl.C_SKY}, check=_bl.check_skyhook,
                   designed=("u_max",), design=_bl.limit_only),
    ControllerSpec("groundhook", ("u",), ("x4",), output=_bl.groundhook_output,
                   parameters={"c_gnd": _bl.C_GND}, check=_bl.check_groundhook,
                   designed=("u_max",), design=_bl.limit_only),
    ControllerSpec("hybrid", ("u",), ("x2", "x4"), output=_bl.hybrid_output,
                   parameters={"c_sky": _bl.C_SKY, "c_gnd": _bl.C_GND, "alpha": _bl.ALPHA},
                   check=_bl.check_hybrid, designed=("u_max",), design=_bl.limit_only),
    _lqr_spec("lqr", cancel=False),
    _lqr_spec("lqr-cancel", cancel=True),
)}


register_factory("ppf-h2", ppfh2_spec)
