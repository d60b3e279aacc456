"""The closed loop as a python-control block diagram (Fig. 1).

:func:`closed_loop` wires the blocks with :func:`control.interconnect` by
signal name::

    noise --omega--> road --zr, zr_dot--> plant --zu_ddot--> reference
    disturbance --w--> plant           plant --x1..x4--> controller
    reference --y1, y2--> controller --u--> plant

State order: plant ``x1..x4``, reference ``y1, y2``, controller states (the
FACs' rule weights ``w0..``; none for the proposed and passive controllers),
road ``zr`` (random road only, always last); output order: plant, reference,
controller (``u`` first), road, disturbance, noise. The compiled engine
(:mod:`ppfctl.engine.driver`) takes its offsets from the same labels, and a
controller's measurements are wired from the blocks :data:`MEASURABLE` names
(a controller's spec, :mod:`ppfctl.loop.registry`, lists them).
"""
from __future__ import annotations

from typing import Any

import control

from ..params.roads import RandomRoad
from ..params.scenario import Scenario, paper_scenario
from ..blocks.signals import PLANT_OUTPUTS, PLANT_STATES
from ..blocks.plant import plant_block, plant_params
from ..blocks.signals import REFERENCE_OUTPUTS, REFERENCE_STATES
from ..blocks.reference import reference_block, reference_params
from .registry import MEASURABLE, ControllerSpec, controller_names, resolve_controller
from ..blocks.signals import ROAD_OUTPUTS
from ..blocks.roads import (disturbance_block, disturbance_params, road_acceleration_block,
                            road_blocks, road_params)

__all__ = ["CONTROLLERS", "MEASURABLE", "closed_loop", "loop_params", "output_labels",
           "state_labels"]

#: The built-in controllers (:func:`ppfctl.loop.registry.controller_names` lists
#: the registered ones, a user's too).
CONTROLLERS = controller_names()


def output_labels(controller: Any, scenario: Scenario) -> tuple[str, ...]:
    """Names of the closed loop's outputs, in order."""
    spec = resolve_controller(controller)
    noise = ("omega",) if isinstance(scenario.road, RandomRoad) else ()
    return PLANT_OUTPUTS + REFERENCE_OUTPUTS + spec.outputs + ROAD_OUTPUTS + ("w",) + noise


def state_labels(controller: Any, scenario: Scenario) -> tuple[str, ...]:
    """Names of the closed loop's states, in order."""
    spec = resolve_controller(controller)
    road = ("zr",) if isinstance(scenario.road, RandomRoad) else ()
    return PLANT_STATES + REFERENCE_STATES + spec.state_names(scenario) + road


def loop_params(controller: Any, scenario: Scenario) -> dict:
    """The parameter dict that the blocks of :func:`closed_loop` carry.

    Built by the same functions as the blocks' own ``params``; the default
    engine packs its parameter vectors from it.
    """
    spec = resolve_controller(controller)
    out = plant_params(scenario.plant) | reference_params(scenario.reference)
    out |= spec.loop_params(scenario)
    out |= road_params(scenario.road, scenario.duration)
    out |= disturbance_params(scenario.disturbance, scenario.plant.m_s)
    return out


def closed_loop(controller: Any = "proposed", scenario: Scenario | str | None = None,
                name: str = "closed_loop") -> control.InterconnectedSystem:
    """Build the paper's closed loop with :func:`control.interconnect`.

    Parameters
    ----------
    controller : str, ControllerSpec, control.StateSpace or (K, measurements)
        A registered name -- ``"proposed"`` (the approximation-free controller
        of eq. (13)-(18), no actuator), ``"passive"``, ``"fac"`` (the fuzzy
        adaptive comparator of eq. (38)-(39), :class:`~ppfctl.params.model.FACParams`),
        ``"fac-ppf"`` (the FAC with PPF of eq. (42)-(46), FACParams' gains as
        :math:`\\gamma_1, \\gamma_2`, the funnel ``controller.ppf1``) or a
        user's -- or a user's controller (:mod:`ppfctl.loop.registry`).
    scenario : Scenario or str, optional
        Parameters, road and disturbance; a name is passed to
        :func:`~ppfctl.params.scenario.paper_scenario`. Default: the random road.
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
    spec = resolve_controller(controller)
    if scenario is None or isinstance(scenario, str):
        scenario = paper_scenario(scenario or "random")
    return wire(spec.make_block(scenario), spec, scenario, name)


def wire(ctrl: control.NonlinearIOSystem, spec: ControllerSpec, scenario: Scenario,
         name: str) -> control.InterconnectedSystem:
    """Wire the controller block `ctrl` (named ``controller``, with the outputs
    and measurements of `spec`) into the loop of :func:`closed_loop`.

    The measurements come from the blocks :data:`MEASURABLE` names; a sampled
    run wires its held-command block, a block of time alone
    (:func:`ppfctl.simulation.sampled.held_loop`).
    """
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
    connections += [[f"controller.{s}", f"{MEASURABLE[s]}.{s}"] for s in spec.measurements]
    if isinstance(scenario.road, RandomRoad):
        connections.append(["road.omega", "noise.omega"])
    outlist = ([f"plant.{s}" for s in PLANT_OUTPUTS]
               + [f"reference.{s}" for s in REFERENCE_OUTPUTS]
               + [f"controller.{s}" for s in spec.outputs]
               + [f"road.{s}" for s in ROAD_OUTPUTS] + ["disturbance.w"]
               + (["noise.omega"] if isinstance(scenario.road, RandomRoad) else []))
    syslist = [plant, reference, ctrl] + roads + [dist]
    return control.interconnect(
        syslist, connections=connections, inplist=[], outlist=outlist,
        outputs=list(output_labels(spec, scenario)),
        states=list(state_labels(spec, scenario)), name=name)
