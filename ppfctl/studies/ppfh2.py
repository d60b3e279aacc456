"""The ``ppf-h2`` design as a study: its shipped preset and the held-out evaluation.

The design's law is :mod:`ppfctl.blocks.controllers.ppfh2`, its spec
:func:`ppfctl.loop.builtins.ppfh2_spec`. Here: the preset
(:data:`PRESET_FILE`, with the command that wrote it), the figures the aim
judges a run by (:func:`run_metrics`, against :data:`LIMITS`) and the runs of
the design and the passive car on held-out roads with the analytic frontier
at each run's RMS tyre load (:func:`holdout`; ``benchmarks/ppfh2_holdout.py``
prints the table of :doc:`/ppfh2`).
"""
from __future__ import annotations

import json
import math
from importlib import resources
from typing import Mapping

import numpy as np

from ..analysis.frontier import frontier, frontier_at
from ..analysis.signals import rms
from ..loop.builtins import ppfh2_spec
from ..loop.registry import ControllerSpec
from ..params.scenario import paper_scenario
from ..simulation.simulate import simulate

__all__ = ["LIMITS", "PRESET_FILE", "load_preset", "preset_spec", "run_metrics", "holdout"]

#: The aim's limits on every run: peak tyre-load ratio (eq. 4), deflection [m]
#: (eq. 5 has 0.1), funnel ratio :math:`\max_i|\xi_i|/\delta`, force [N].
LIMITS = {"tyre_load": 0.95, "deflection": 0.08, "funnel": 0.95, "force": 3000.0}
#: The shipped preset (its command in the file), read by :func:`load_preset`.
PRESET_FILE = "data/ppfh2_random.json"


def load_preset() -> dict:
    """The shipped preset: ``{"controller", "scenario", "command", "parameters", ...}``.

    ``parameters`` are the controller's (``controller.<name>`` keys of
    ``overrides=``); ``overrides`` the scenario's (may be empty).
    """
    return json.loads(resources.files("ppfctl").joinpath(PRESET_FILE).read_text())


def preset_spec() -> tuple[ControllerSpec, dict]:
    """The shipped preset as ``(spec, scenario overrides)``.

    Examples
    --------
    >>> from ppfctl.studies.ppfh2 import preset_spec
    >>> spec, overrides = preset_spec()
    >>> spec.name, overrides
    ('ppf-h2', {'reference.mu1': 300.0})
    """
    rec = load_preset()
    return ppfh2_spec(rec["parameters"]), dict(rec.get("overrides", {}))


def run_metrics(result, funnels: tuple = ("xi1", "xi2")) -> dict:
    """The figures the aim judges a run by.

    Parameters
    ----------
    result : SimulationResult
        A run of any controller (``funnels`` its normalised-error outputs;
        empty for a controller without funnels).
    funnels : tuple of str
        Output names of the funnel signals.

    Returns
    -------
    dict
        ``rms_acc`` [m/s^2], ``rms_tyre_ratio`` (RMS of the dynamic tyre
        load over the static load, :math:`(F_t + F_b)/((m_s + m_u)g)`),
        the worst values ``tyre_load``, ``deflection`` [m], ``funnel``
        (:math:`\\max_i|\\xi_i|`, NaN without funnels), ``force`` [N],
        ``xi0`` (:math:`\\max_i|\\xi_i(0)|`: Theorem 1's initial condition
        holds when < 1) and ``completed``.
    """
    t, o = np.asarray(result.time), result.outputs
    fun = [np.asarray(o[f]) for f in funnels]
    return {"rms_acc": result.metrics["rms_acc"],
            "rms_tyre_ratio": rms(o["tyre_load_ratio"], t),
            "tyre_load": result.metrics["max_tyre_load_ratio"],
            "deflection": result.metrics["max_deflection"],
            "funnel": float(max(np.max(np.abs(f)) for f in fun)) if fun else math.nan,
            "force": result.metrics["max_force"],
            "xi0": float(max(abs(f[0]) for f in fun)) if fun else math.nan,
            "completed": bool(result.completed)}


def holdout(spec: ControllerSpec | None = None, overrides: Mapping | None = None, *,
            speeds=(20.0, 40.0, 60.0, 100.0), seeds=range(100, 105),
            duration: float = 50.0, scenario: str = "random", fronts: dict | None = None
            ) -> list[dict]:
    """Runs of `spec` and of the passive car on held-out roads, with the frontier.

    Parameters
    ----------
    spec : ControllerSpec, optional
        Default: the shipped preset (:func:`preset_spec`, with its overrides).
    overrides : mapping, optional
        Scenario overrides of every run (default: the preset's with the
        default `spec`, else none).
    speeds, seeds, duration :
        The roads (km/h, seeds never used in tuning, seconds).
    scenario : str
        Scenario name.
    fronts : dict, optional
        ``{speed: Front}`` of :func:`ppfctl.analysis.frontier.frontier`; computed
        (default sweep) when not given.

    Returns
    -------
    list of dict
        One row per run: ``speed, seed``, :func:`run_metrics`, the passive
        car's ``passive_rms_acc``, ``reduction`` (fraction below passive),
        ``frontier_acc`` (:func:`~ppfctl.analysis.frontier.frontier_at` at the run's
        RMS tyre ratio; NaN outside the front's range) and ``to_frontier``
        (``rms_acc / frontier_acc - 1``).
    """
    if spec is None:
        spec, preset_overrides = preset_spec()
        overrides = preset_overrides if overrides is None else overrides
    overrides = dict(overrides or {})
    if fronts is None:
        scn = paper_scenario(scenario).with_overrides(
            {k: v for k, v in overrides.items() if not k.startswith("controller.")})
        fronts = frontier(scn, speeds=tuple(float(v) for v in speeds))
    rows = []
    for v in speeds:
        for seed in seeds:
            kw = dict(speed_kmh=float(v), seed=int(seed), duration=duration,
                      overrides=overrides)
            r = simulate(scenario, spec, **kw)
            passive = simulate(scenario, "passive", **kw).metrics["rms_acc"]
            row = {"speed": float(v), "seed": int(seed), **run_metrics(r, spec.funnels),
                   "passive_rms_acc": passive}
            row["reduction"] = 1.0 - row["rms_acc"] / passive
            try:
                row["frontier_acc"] = frontier_at(fronts[float(v)], row["rms_tyre_ratio"])
            except ValueError:  # outside the front's range of tyre loads
                row["frontier_acc"] = math.nan
            row["to_frontier"] = row["rms_acc"] / row["frontier_acc"] - 1.0
            rows.append(row)
    return rows
