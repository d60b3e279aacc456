"""A complete test case, its dotted-key overrides, and the paper's three cases.

* :class:`Scenario` -- plant, reference, controller, road and start; any field
  can be overridden by a dotted key such as ``"plant.m_s"`` or
  ``"controller.ppf1.rho0"`` (:meth:`Scenario.with_overrides`);
* :func:`paper_scenario` -- Sec. 4.1-4.3, each with its own controller
  parameters and initial state;
* :func:`plant_mismatch` -- the overrides of a plant that differs from what the
  controllers assume.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .model import (ActuatorParams, BioinspiredParams, ControllerParams, FACParams, PPF,
                    SuspensionParams)
from .roads import BumpRoad, Disturbance, FileRoad, RandomRoad, Road, SineRoad
from .validation import _fail

__all__ = ["Scenario", "paper_scenario", "plant_mismatch", "SCENARIOS"]


# --------------------------------------------------------------------------
# Scenarios (Sec. 4.1-4.3)
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Scenario:
    """A complete test case: plant, reference, controller, road and start.

    Use :func:`paper_scenario` for the paper's three cases and
    :meth:`with_overrides` to change any field by a dotted key.

    Parameters
    ----------
    name : str
        ``"random"``, ``"bump"``, ``"sine"`` or ``"file"`` for the paper's
        presets; free text otherwise.
    plant, reference, controller, fac, road, disturbance, actuator
        The parameter sets.
    x0 : tuple of 4 floats
        Plant initial state :math:`[z_s, \\dot z_s, z_u, \\dot z_u]`.
    y0 : tuple of 2 floats
        Reference initial state :math:`[y_1, y_2]`.
    duration : float
        Simulated time [s].
    """

    name: str
    plant: SuspensionParams = SuspensionParams()
    reference: BioinspiredParams = BioinspiredParams()
    controller: ControllerParams = ControllerParams()
    fac: FACParams = FACParams()
    road: Road = RandomRoad()
    disturbance: Disturbance = Disturbance()
    x0: tuple = (0.0, 0.0, 0.0, 0.0)
    y0: tuple = (0.0, 0.0)
    duration: float = 50.0
    actuator: ActuatorParams = ActuatorParams()

    def __post_init__(self) -> None:
        o = "scenario"
        for name, n in (("x0", 4), ("y0", 2)):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (n,):
                _fail(o, name, getattr(self, name), f"{n} numbers")
            if not np.all(np.isfinite(v)):
                _fail(o, name, getattr(self, name), "finite")
            object.__setattr__(self, name, tuple(float(a) for a in v))
        if not (math.isfinite(self.duration) and self.duration > 0):
            _fail(o, "duration", self.duration, "a finite number > 0")
        ref = self.reference
        # the test of eq. (7) itself, |v(y1)| < L1, free of round-off in y1_domain
        if not abs(ref.L1 * math.sin(ref.theta1) + 0.5 * self.y0[0]) < ref.L1:
            lo, hi = ref.y1_domain
            _fail(o, "y0", self.y0, f"y1 inside the reference domain ({lo:.4g}, {hi:.4g})")
        if ref.base == "road" and isinstance(self.road, FileRoad):
            _fail(o, "reference.base", ref.base,
                  "'unsprung' with a file road (a table has no second derivative to trust)")

    @property
    def theta_nominal(self) -> float:
        """:math:`\\theta = 1/m_s` the controller uses."""
        m = self.controller.m_s_nominal
        return 1.0 / (self.plant.m_s if m is None else m)

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Scenario":
        """Return a copy with fields replaced by dotted keys.

        Parameters
        ----------
        overrides : mapping
            ``{"plant.m_s": 250, "controller.ppf1.rho0": 2e-3, "road.n_z": 1e-3,
            "duration": 10, "x0": (0.06, 0, 0, 0)}``. String values (as typed on
            the command line) are converted to the field's type.

        Raises
        ------
        ValueError
            For an unknown key (the message lists the valid ones) or a value
            that breaks a field's rule.

        Examples
        --------
        >>> from ppfctl.params.scenario import paper_scenario
        >>> paper_scenario("random").with_overrides({"plant.m_s": "250"}).plant.m_s
        250.0
        """
        valid = self.keys()
        tree: dict = {}
        for key, value in overrides.items():
            if key not in valid:
                raise ValueError(f"unknown parameter {key!r}; valid keys: "
                                 + ", ".join(valid))
            *parents, leaf = key.split(".")
            node = tree
            for name in parents:
                node = node.setdefault(name, {})
            node[leaf] = (key, value)
        # all fields of one dataclass change together, so that e.g. rho0 and
        # rho_inf can be lowered in one call
        return _replace_tree(self, tree)

    def keys(self) -> list[str]:
        """All dotted keys that :meth:`with_overrides` accepts."""
        return _keys(self, "")


def _keys(obj: Any, prefix: str) -> list[str]:
    out = []
    for f in dataclasses.fields(obj):
        if f.name == "owner" or (isinstance(obj, Scenario) and f.name == "name"):
            continue
        if isinstance(obj, FileRoad) and f.name != "speed_kmh":
            continue  # arrays come from a file, not from a command line
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            out.extend(_keys(v, prefix + f.name + "."))
        else:
            out.append(prefix + f.name)
    return out


def _convert(value: Any, annotation: str, key: str) -> Any:
    """Convert a command-line string to a field's declared type.

    `annotation` is the field's type as written in the class (this module uses
    postponed annotations, so it is a string such as ``"float | None"``).
    """
    if not isinstance(value, str):
        return value
    text = value.strip()
    kinds = [a.strip() for a in annotation.split("|")]
    if "None" in kinds and text.lower() == "none":
        return None
    kind = kinds[0]
    try:
        if kind == "str":
            return text
        if kind == "bool":
            low = text.lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if kind == "tuple":
            return tuple(float(v) for v in text.split(","))
        if kind == "int":
            return int(text)
        return float(text)
    except ValueError:
        raise ValueError(f"{key} = {value!r} is invalid: must be of type "
                         f"{annotation}") from None


def _replace_tree(obj: Any, tree: dict) -> Any:
    changes = {}
    for name, sub in tree.items():
        current = getattr(obj, name)
        if isinstance(sub, dict):
            changes[name] = _replace_tree(current, sub)
        else:
            key, value = sub
            annotation = {f.name: f.type for f in dataclasses.fields(obj)}[name]
            changes[name] = _convert(value, str(annotation), key)
    return dataclasses.replace(obj, **changes)


# --------------------------------------------------------------------------
# The paper's presets
# --------------------------------------------------------------------------
def _ppf(i: int, *args: float, **kw: float) -> PPF:
    return PPF(*args, owner=f"controller.ppf{i}", **kw)


def _bump_sine_controller(l1: float) -> ControllerParams:
    """Sec. 4.2/4.3 controller; only the rate of rho_U1 differs (8 vs 7)."""
    return ControllerParams(
        k1=3.0, k2=0.033, k3=4.167,
        ppf1=_ppf(1, 0.1, 0.0001, l1, lower_rho0=0.0001, lower_rho_inf=0.0001,
                  lower_l=0.0),
        ppf2=_ppf(2, 1.0, 0.01, 5.0),
        ppf3=_ppf(3, 12.5, 0.5, 1.0),
    )


#: Names of the paper's scenarios.
SCENARIOS = ("random", "bump", "sine")


def paper_scenario(name: str = "random", speed_kmh: float | None = None,
                   **fields: Any) -> Scenario:
    """One of the paper's test cases, exactly as Sec. 4 gives it.

    Parameters
    ----------
    name : {"random", "bump", "sine"}
        Sec. 4.1 (random road, 50 s, zero initial state, controller of Sec. 4.1),
        Sec. 4.2 (bump at 40 km/h, :math:`x(0) = [0.06, 0, 0, 0]`) or Sec. 4.3
        (sine road, same start).
    speed_kmh : float, optional
        Road speed; default 100 km/h (random) or 40 km/h (bump).
    **fields
        Other :class:`Scenario` fields to set (``disturbance=...``, ...).

    Returns
    -------
    Scenario

    Notes
    -----
    The paper gives no horizon for the bump and sine cases; 10 s is used, long
    enough for every funnel to reach its limit (the slowest, rho_3, has l = 1).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("bump")
    >>> scn.x0, scn.controller.k1, scn.road.speed_kmh
    ((0.06, 0.0, 0.0, 0.0), 3.0, 40.0)
    """
    if name == "random":
        road = RandomRoad(speed_kmh=100.0 if speed_kmh is None else speed_kmh)
        base = Scenario("random", road=road, controller=ControllerParams(),
                        duration=50.0)
    elif name == "bump":
        road = BumpRoad(speed_kmh=40.0 if speed_kmh is None else speed_kmh)
        base = Scenario("bump", road=road, controller=_bump_sine_controller(8.0),
                        x0=(0.06, 0.0, 0.0, 0.0), duration=10.0)
    elif name == "sine":
        road = SineRoad() if speed_kmh is None else SineRoad(speed_kmh=speed_kmh)
        base = Scenario("sine", road=road, controller=_bump_sine_controller(7.0),
                        x0=(0.06, 0.0, 0.0, 0.0), duration=10.0)
    else:
        raise ValueError(f"scenario = {name!r} is invalid: must be one of "
                         + ", ".join(repr(s) for s in SCENARIOS))
    return dataclasses.replace(base, **fields) if fields else base


def plant_mismatch(scenario: Scenario, **relative: float) -> dict:
    """Overrides that make the true plant differ from what the controllers assume.

    The proposed controller uses only :math:`\\theta = 1/m_s`
    (``controller.m_s_nominal``) and the FACs learn the suspension force, so a
    mismatch is a change of the plant's parameters with the controller's
    nominal mass kept where it was. With ``m_s_nominal = None`` the
    controller follows ``plant.m_s``, and ``plant.m_s`` alone is no mismatch.

    Parameters
    ----------
    scenario : Scenario
        The nominal case.
    **relative : float
        Relative deviations of :class:`~ppfctl.params.model.SuspensionParams` fields from their
        nominal values, e.g. ``m_s=0.2`` (the car is 20 % heavier than the
        controller believes) or ``k_s3=-0.5`` (half the cubic stiffness).

    Returns
    -------
    dict
        Dotted overrides for :meth:`Scenario.with_overrides`,
        :func:`ppfctl.simulate` or a sweep's ``params``: the changed plant
        fields and ``controller.m_s_nominal`` pinned to the nominal mass.
        On the command line the same is ``--set plant.m_s=288 --set
        controller.m_s_nominal=240``.

    Raises
    ------
    ValueError
        A key that is not a numeric plant field, or a deviation <= -1 of a
        field that must stay positive (the message names it).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario, plant_mismatch
    >>> plant_mismatch(paper_scenario("random"), m_s=0.2, k_s3=-0.5)
    {'plant.m_s': 288.0, 'plant.k_s3': 1585200.0, 'controller.m_s_nominal': 240.0}
    """
    numeric = [f.name for f in dataclasses.fields(SuspensionParams)
               if f.type == "float"]
    out = {}
    for name, rel in relative.items():
        if name not in numeric:
            raise ValueError(f"mismatch key {name!r} is invalid: must be one of "
                             + ", ".join(numeric))
        if not (isinstance(rel, (int, float)) and math.isfinite(rel)):
            raise ValueError(f"mismatch {name} = {rel!r} is invalid: must be a finite "
                             "relative deviation")
        out[f"plant.{name}"] = getattr(scenario.plant, name) * (1.0 + rel)
    nominal = scenario.controller.m_s_nominal
    out["controller.m_s_nominal"] = scenario.plant.m_s if nominal is None else nominal
    scenario.with_overrides(out)  # a field's own rule (e.g. m_s > 0) is checked here
    return out
