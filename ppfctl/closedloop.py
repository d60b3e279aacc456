"""The closed loop as a python-control block diagram (Fig. 1).

:func:`closed_loop` wires the blocks with :func:`control.interconnect` by
signal name::

    noise --omega--> road --zr, zr_dot--> plant --zu_ddot--> reference
    disturbance --w--> plant           plant --x1..x4--> controller
    reference --y1, y2--> controller --u--> plant

State order: plant ``x1..x4``, reference ``y1, y2``, controller states (the
FACs' rule weights ``w0..``; none for the proposed and passive controllers),
road ``zr`` (random road only, always last).
"""
from __future__ import annotations

import control

from .controllers import (CONTROLLER_INPUTS, FAC_OUTPUTS, FAC_PPF_OUTPUTS,
                          PASSIVE_OUTPUTS, PROPOSED_OUTPUTS, fac_block, fac_nstates,
                          fac_params, passive_block, proposed_block)
from .params import RandomRoad, Scenario, paper_scenario
from .controllers import proposed_params
from .plant import PLANT_OUTPUTS, PLANT_STATES, plant_block, plant_params
from .reference import (REFERENCE_OUTPUTS, REFERENCE_STATES, reference_block,
                        reference_params)
from .roads import (ROAD_OUTPUTS, disturbance_block, disturbance_params,
                    road_acceleration_block, road_blocks, road_params)

__all__ = ["CONTROLLERS", "closed_loop", "loop_params", "output_labels", "state_labels"]

#: Controllers that :func:`closed_loop` knows.
CONTROLLERS = ("passive", "proposed", "fac", "fac-ppf")
_CTRL_OUTPUTS = {"passive": PASSIVE_OUTPUTS, "proposed": PROPOSED_OUTPUTS, "fac": FAC_OUTPUTS,
                 "fac-ppf": FAC_PPF_OUTPUTS}


def _check_controller(controller: str) -> None:
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r} is invalid: must be one of "
                         + ", ".join(repr(c) for c in CONTROLLERS))


def _fac_options(controller: str, scenario: Scenario) -> dict:
    """The FACs' options held in ``controller``: the force limit, and for the
    FAC with PPF the proposed controller's first funnel (its step-1 error is the
    same :math:`x_{s1} = z_1 - y_1`) and breach option."""
    c = scenario.controller
    if controller != "fac-ppf":
        return {"u_max": c.u_max}
    return {"u_max": c.u_max, "ppf": c.ppf1, "on_breach": c.on_breach,
            "clip_margin": c.clip_margin}


def output_labels(controller: str, scenario: Scenario) -> tuple[str, ...]:
    """Names of the closed loop's outputs, in order."""
    _check_controller(controller)
    ctrl = _CTRL_OUTPUTS[controller]
    noise = ("omega",) if isinstance(scenario.road, RandomRoad) else ()
    return PLANT_OUTPUTS + REFERENCE_OUTPUTS + ctrl + ROAD_OUTPUTS + ("w",) + noise


def state_labels(controller: str, scenario: Scenario) -> tuple[str, ...]:
    """Names of the closed loop's states, in order."""
    _check_controller(controller)
    road = ("zr",) if isinstance(scenario.road, RandomRoad) else ()
    ctrl = tuple(f"w{k}" for k in range(fac_nstates(scenario.fac.n_sets))) \
        if controller in ("fac", "fac-ppf") else ()
    return PLANT_STATES + REFERENCE_STATES + ctrl + road


def loop_params(controller: str, scenario: Scenario) -> dict:
    """The parameter dict that the blocks of :func:`closed_loop` carry.

    Built by the same functions as the blocks' own ``params``; the default
    engine packs its parameter vectors from it.
    """
    _check_controller(controller)
    out = plant_params(scenario.plant) | reference_params(scenario.reference)
    if controller == "proposed":
        out |= proposed_params(scenario.controller, scenario.theta_nominal)
    elif controller in ("fac", "fac-ppf"):
        out |= fac_params(scenario.fac, scenario.theta_nominal,
                          **_fac_options(controller, scenario))
    out |= road_params(scenario.road, scenario.duration)
    out |= disturbance_params(scenario.disturbance, scenario.plant.m_s)
    return out


def closed_loop(controller: str = "proposed", scenario: Scenario | str | None = None,
                name: str = "closed_loop") -> control.InterconnectedSystem:
    """Build the paper's closed loop with :func:`control.interconnect`.

    Parameters
    ----------
    controller : {"proposed", "passive", "fac", "fac-ppf"}
        The approximation-free controller of eq. (13)-(18), no actuator, the
        fuzzy adaptive comparator of eq. (38)-(39) (:class:`~ppfctl.params.FACParams`),
        or the FAC with PPF of eq. (42)-(46) (FACParams' gains as
        :math:`\\gamma_1, \\gamma_2`, the funnel ``controller.ppf1``).
    scenario : Scenario or str, optional
        Parameters, road and disturbance; a name is passed to
        :func:`~ppfctl.params.paper_scenario`. Default: the random road.
    name : str
        Name of the interconnected system.

    Returns
    -------
    control.InterconnectedSystem
        No external inputs (the road and the disturbance are blocks); outputs
        :func:`output_labels`, states :func:`state_labels`. Its ``params``
        hold every block's parameters under block-prefixed keys
        (``"plant.m_s"``, ``"controller.k1"``, ...).

    Examples
    --------
    >>> import ppfctl
    >>> sys = ppfctl.closed_loop("passive", "random")
    >>> sys.nstates, sys.ninputs
    (7, 0)
    >>> sys.state_labels
    ['x1', 'x2', 'x3', 'x4', 'y1', 'y2', 'zr']
    """
    _check_controller(controller)
    if scenario is None or isinstance(scenario, str):
        scenario = paper_scenario(scenario or "random")
    if controller == "proposed":
        ctrl = proposed_block(scenario.controller, scenario.theta_nominal)
    elif controller in ("fac", "fac-ppf"):
        ctrl = fac_block(scenario.fac, scenario.theta_nominal,
                         **_fac_options(controller, scenario))
    else:
        ctrl = passive_block()
    return _interconnect(ctrl, controller, scenario, name)


def _interconnect(ctrl: control.NonlinearIOSystem, controller: str, scenario: Scenario,
                  name: str) -> control.InterconnectedSystem:
    """Wire the controller block `ctrl` (named ``controller``, with the outputs
    and the inputs of `controller`'s block) into the loop of :func:`closed_loop`.

    A sampled run wires its held-command block like the passive one: a block
    of time alone (:func:`ppfctl.sampled.held_loop`).
    """
    ctrl_out = _CTRL_OUTPUTS[controller]
    plant = plant_block(scenario.plant)
    reference = reference_block(scenario.reference)
    roads = road_blocks(scenario.road, scenario.duration)
    dist = disturbance_block(scenario.disturbance, scenario.plant.m_s)
    connections = [
        ["plant.u", "controller.u"],
        ["plant.zr", "road.zr"],
        ["plant.zr_dot", "road.zr_dot"],
        ["plant.w", "disturbance.w"],
    ]
    # eq. (6), (8): the unsprung mass drives the reference; base="road" is a reading
    if scenario.reference.base == "road":
        roads.append(road_acceleration_block(scenario.road, scenario.duration))
        connections += [["road_acc.zr_dot", "road.zr_dot"],
                        ["reference.a_base", "road_acc.zr_ddot"]]
    else:
        connections.append(["reference.a_base", "plant.zu_ddot"])
    if controller != "passive":
        src = {s: "plant" for s in PLANT_STATES} | {s: "reference" for s in REFERENCE_OUTPUTS}
        connections += [[f"controller.{s}", f"{src[s]}.{s}"] for s in CONTROLLER_INPUTS]
    if isinstance(scenario.road, RandomRoad):
        connections.append(["road.omega", "noise.omega"])
    outlist = ([f"plant.{s}" for s in PLANT_OUTPUTS]
               + [f"reference.{s}" for s in REFERENCE_OUTPUTS]
               + [f"controller.{s}" for s in ctrl_out]
               + [f"road.{s}" for s in ROAD_OUTPUTS] + ["disturbance.w"]
               + (["noise.omega"] if isinstance(scenario.road, RandomRoad) else []))
    syslist = [plant, reference, ctrl] + roads + [dist]
    return control.interconnect(
        syslist, connections=connections, inplist=[], outlist=outlist,
        outputs=list(output_labels(controller, scenario)),
        states=list(state_labels(controller, scenario)), name=name)
