"""The runs of ``ppfctl frontier``: which controllers (``NAME[@PRESET]``), speeds
and seeds, the front's options, and one run's row of the log.
"""
from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ...loop.registry import controller_names, get_controller
from ...params.presets import CONTROLLER_PRESETS, controller_preset, load_params
from ..sweep import RESULT_METRICS, run_one
from . import DEFAULT_SEEDS, DEFAULT_SPEEDS

__all__ = ["FrontierStudy", "parse_controller", "COLUMNS"]

#: Columns of the log ``results.csv`` of a study.
COLUMNS = ("run_id", "controller", "speed_kmh", "seed") + RESULT_METRICS


def parse_controller(text: str) -> tuple[str, str, dict]:
    """``(label, registered name, overrides)`` of a controller ``NAME[@PRESET]``.

    Parameters
    ----------
    text : str
        A registered name or ``module:attr`` (loaded and registered), then
        optionally ``@`` and a parameter set (``paper``, ``tuned`` or a
        ``params.json``; :func:`ppfctl.params.presets.load_params`), or a
        shipped set of that controller
        (:data:`~ppfctl.params.presets.CONTROLLER_PRESETS`, e.g. ``ppf-h2@ppfh2``).

    Returns
    -------
    tuple
        The label (`text` stripped), the controller's registered name and the
        preset's dotted overrides (empty without a preset).

    Raises
    ------
    ValueError
        An unknown controller (the message lists the registered ones) or preset.

    Examples
    --------
    >>> from ppfctl.studies.frontier.plan import parse_controller
    >>> label, name, overrides = parse_controller("proposed@tuned")
    >>> label, name, round(overrides["controller.k3"], 3)
    ('proposed@tuned', 'proposed', 21.93)
    """
    from ...loop.registry import load_controller, register_controller

    label = str(text).strip()
    ref, at, preset = label.partition("@")
    if ":" in ref:
        spec = load_controller(ref)
        if spec.name not in controller_names():
            register_controller(spec)
        name = spec.name
    elif ref in controller_names():
        name = ref
    else:
        raise ValueError(f"controller = {ref!r} is invalid: must be one of "
                         + ", ".join(controller_names()) + " or module:attr, optionally "
                         "followed by @PRESET")
    if at and not preset:
        raise ValueError(f"controller = {label!r} is invalid: '@' must be followed by a "
                         "parameter set (paper, tuned or a params.json)")
    if at and preset in CONTROLLER_PRESETS:
        owner, overrides = controller_preset(preset)
        if owner != name:
            raise ValueError(f"controller = {label!r} is invalid: preset {preset!r} is "
                             f"{owner!r}'s")
        return label, name, overrides
    try:
        overrides = load_params(preset) if at else {}
    except ValueError as exc:
        raise ValueError(f"controller = {label!r} is invalid: {exc}") from None
    return label, name, dict(overrides)


def _check_options(front: Mapping[str, Any]) -> dict:
    """The front's options, checked before any run (the front is computed last)."""
    rules = {"n_points": (lambda v: isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                          and v >= 2, "an integer >= 2"),
             "deflection_limit": (lambda v: isinstance(v, (int, float)) and math.isfinite(v)
                                  and v > 0, "a finite number > 0 [m]"),
             "force_limit": (lambda v: isinstance(v, (int, float)) and math.isfinite(v)
                             and v > 0, "a finite number > 0 [N]"),
             "measured": (lambda v: v in ("plant", "full"), "'plant' or 'full'"),
             "noise": (lambda v: v in ("held", "white"), "'held' or 'white'")}
    for k, v in front.items():
        if k not in rules:
            raise ValueError(f"front option {k!r} is invalid: must be one of "
                             + ", ".join(rules))
        ok, rule = rules[k]
        if not ok(v):
            raise ValueError(f"front option {k} = {v!r} is invalid: must be {rule}")
    return dict(front)


@dataclass(frozen=True)
class FrontierStudy:
    """The runs of ``ppfctl frontier``: controllers x speeds x seeds on the random road.

    Parameters
    ----------
    controllers : tuple of str
        Controllers as :func:`parse_controller` reads them; ``"passive"`` is
        put first when missing.
    speeds_kmh : tuple of float
        Road speeds.
    seeds : tuple of int
        Random-road seeds, the same for every controller.
    duration : float
        Horizon of every run [s].
    output_dt : float
        Output sampling period of each run [s].
    front : dict
        Keyword arguments of :func:`ppfctl.analysis.frontier.frontier` (``n_points``,
        ``deflection_limit``, ``force_limit``, ``measured``, ``noise``); its
        defaults otherwise.

    Raises
    ------
    ValueError
        An empty or repeated list, an unknown controller or preset, a speed
        <= 0, a seed that is not an integer >= 0 or a bad horizon -- before
        any run.

    Examples
    --------
    >>> from ppfctl.studies.frontier.plan import FrontierStudy
    >>> s = FrontierStudy(controllers=("fac",), speeds_kmh=(100,), seeds=(0, 1), duration=2)
    >>> s.controllers, len(s.runs())
    (('passive', 'fac'), 4)
    """

    controllers: tuple = ("passive",)
    speeds_kmh: tuple = DEFAULT_SPEEDS
    seeds: tuple = DEFAULT_SEEDS
    duration: float = 50.0
    output_dt: float = 1e-3
    front: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("controllers", "speeds_kmh", "seeds"):
            if isinstance(getattr(self, name), (str, int, float)):
                object.__setattr__(self, name, (getattr(self, name),))
        for name in ("controllers", "speeds_kmh", "seeds"):
            if not tuple(getattr(self, name)):
                raise ValueError(f"{name} is empty: the study has no runs")
        speeds = []
        for v in self.speeds_kmh:
            try:
                v = float(v)
            except (TypeError, ValueError):
                v = math.nan
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"speed = {v!r} is invalid: must be a finite number > 0")
            speeds.append(v)
        if len(set(speeds)) != len(speeds):
            raise ValueError(f"speeds = {tuple(speeds)} is invalid: a speed is listed twice")
        object.__setattr__(self, "speeds_kmh", tuple(speeds))
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
                raise ValueError(f"seed = {s!r} is invalid: must be an integer >= 0")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds = {tuple(self.seeds)} is invalid: a seed is listed twice")
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        for name in ("duration", "output_dt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
        labels = tuple(str(c).strip() for c in self.controllers)
        for c in labels:
            if labels.count(c) > 1:
                raise ValueError(f"controller = {c!r} is invalid: it is listed twice")
        if "passive" not in labels:
            labels = ("passive",) + labels
        resolved = {c: parse_controller(c) for c in labels}
        object.__setattr__(self, "controllers", labels)
        object.__setattr__(self, "_resolved", resolved)
        object.__setattr__(self, "front", _check_options(self.front))

    def resolved(self, label: str) -> tuple[str, dict]:
        """``(registered name, overrides)`` of a controller label."""
        _, name, overrides = self._resolved[label]
        return name, overrides

    def runs(self) -> list[dict]:
        """Every run as a spec of :func:`ppfctl.studies.sweep.run_one` plus its ``label``.

        The stiff controllers' runs come first, so that the longest runs do
        not finish alone at the end of a parallel batch; ``run_id`` is the
        index in ``controllers x speeds x seeds``.
        """
        out = []
        for i, (c, v, s) in enumerate(itertools.product(self.controllers, self.speeds_kmh,
                                                        self.seeds)):
            name, overrides = self.resolved(c)
            out.append({"run_id": i, "label": c, "controller": name, "scenario": "random",
                        "speed_kmh": v, "seed": s, "params": overrides,
                        "duration": float(self.duration), "disturbance": False,
                        "output_dt": float(self.output_dt)})
        return sorted(out, key=lambda r: not get_controller(r["controller"]).stiff)

    def to_dict(self) -> dict:
        """JSON-ready description (the log's ``sweep.json``): labels, the overrides
        each stands for, speeds, seeds, horizon and output step."""
        d = {"study": "frontier", "controllers": list(self.controllers),
             "overrides": {c: self.resolved(c)[1] for c in self.controllers},
             "speeds_kmh": list(self.speeds_kmh), "seeds": list(self.seeds),
             "duration": float(self.duration), "output_dt": float(self.output_dt)}
        return json.loads(json.dumps(d))


def _study_run(spec: dict) -> dict:
    """One run's row of ``results.csv``: :func:`~ppfctl.studies.sweep.run_one`'s, labelled."""
    row = run_one(spec)
    out = {k: row[k] for k in RESULT_METRICS}
    out.update(run_id=spec["run_id"], controller=spec["label"], speed_kmh=spec["speed_kmh"],
               seed=spec["seed"])
    return out
