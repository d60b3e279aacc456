"""The runs of the reproduction, shared between its targets.

Runs shared between targets (Table 3's are Table 4's and Fig. 4's) are
simulated once (:class:`RunCache`), on worker processes, and only their
outcome and the signals a figure draws are kept (:class:`RunRecord`).
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping

import numpy as np

from ...analysis.metrics import METRIC_NAMES
from ...loop.registry import get_controller
from ...params.scenario import paper_scenario
from ...simulation.result import SimulationResult, TIMING_FIELDS
from ...simulation.simulate import simulate
from ..sweep import run_batch

__all__ = ["RunCache", "RunRecord"]


class RunRecord:
    """What the reproduction keeps of one run: its outcome, and the signals a figure draws.

    A full :class:`~ppfctl.simulation.result.SimulationResult` of a 50 s run holds
    about 20 MB of outputs and states; a record keeps the attributes the
    tables read (``controller, scenario, metrics, stats, completed, message,
    funnel_breach, worst_funnel_ratio, t_end``, ``n_states`` and ``n_samples``)
    and, for the signals named, ``time`` and ``record.outputs[name]`` at full
    resolution, read by name as a run's own outputs are (``time`` is empty
    when no signal is kept).

    Parameters
    ----------
    result : SimulationResult
        The run.
    signals : iterable of str
        Outputs or states to keep.
    """

    def __init__(self, result: SimulationResult, signals: Iterable[str] = ()) -> None:
        self.controller = result.controller
        self.scenario = result.scenario
        self.metrics = dict(result.metrics)
        self.stats = dict(result.stats)
        self.completed = result.completed
        self.message = result.message
        self.funnel_breach = result.funnel_breach
        self.worst_funnel_ratio = result.worst_funnel_ratio
        self.t_end = result.t_end
        self.n_states = len(result.state_labels)
        self.n_samples = int(result.time.size)
        self.outputs = _KeptSignals({name: np.array(result.outputs[name])
                                     for name in signals})
        self.time = np.array(result.time) if self.outputs else np.zeros(0)


class _KeptSignals(dict):
    """A record's signals by name; asking for one that was not kept says which were."""

    def __missing__(self, label: str):
        raise KeyError(f"signal {label!r} was not kept; kept: " + ", ".join(self))


class _Placeholder:
    """What :meth:`RunCache.get` answers while it only records the runs asked for."""

    controller, scenario, message, funnel_breach = "", None, "", None
    completed, worst_funnel_ratio, t_end, n_states, n_samples = True, 0.0, 1.0, 1, 1
    metrics = dict.fromkeys(METRIC_NAMES + TIMING_FIELDS, 1.0)
    stats = {"rhs_evaluations": 1}
    time = np.zeros(0)


#: Rough CPU cost of one simulated second per kernel of the engine (FAC with its
#: default 5 sets; a user's kernels as the FAC's).
_COST_PER_S = {"zero": 0.001, "proposed": 0.02, "fac": 0.05}


def _expected_cost(key: tuple) -> float:
    """A run's expected cost, only to order the runs (the FAC's grows with its rules)."""
    road, controller, _, _, _, ov, duration, _ = key
    n_sets = dict(ov).get("fac.n_sets", 5)
    horizon = duration or (50.0 if road == "random" else 10.0)
    kernel = get_controller(controller).kernel
    return horizon * _COST_PER_S.get(kernel, 0.05) * (
        (n_sets / 5) ** 2 if kernel == "fac" else 1.0)


def _reads(controller: str, params: Mapping[str, Any]) -> bool:
    """Whether `controller` takes every key of `params` as an override.

    A built-in takes its block's parameters, a dotted key naming one or a
    field of one (``controller.ppf1.rho0`` of ``controller.ppf1``); a user's
    spec its named parameters (its designed ones follow from them). The proposed
    controller's gains and funnels are its block's; the FAC with PPF reads
    its first funnel from the same :class:`~ppfctl.params.model.ControllerParams`
    but under its own keys (``fac.ppf``), so a ``--params`` set of the
    proposed controller leaves it at the printed set.
    """
    spec = get_controller(controller)
    keys = (spec.block_params(paper_scenario("random")) if spec.block_params is not None
            else {f"controller.{k}" for k in spec.parameters})
    return all(k in keys or k.rpartition(".")[0] in keys for k in params)


def _record_run(spec: dict) -> dict:
    """Simulate the run of a :class:`RunCache` key (a worker's task)."""
    road, controller, speed_kmh, seed, disturbance, ov, duration, options = spec["key"]
    r = simulate(road, controller, speed_kmh=speed_kmh, seed=seed, duration=duration,
                 disturbance=disturbance, overrides=dict(ov), **dict(options))
    return {"key": spec["key"], "record": RunRecord(r, spec["signals"])}


class RunCache:
    """Simulations shared between reproduction targets.

    Used in two passes by :func:`~ppfctl.studies.reproduce.report.reproduce`: after :meth:`start_plan`,
    :meth:`get` only records the runs asked for; :meth:`fetch_planned` then
    simulates them on `workers` processes, and the second pass reads them
    (the same calls, in the same order, whatever order the runs finished in).
    Runs asked for with ``timed=True`` (those whose time is reported) are
    simulated afterwards, in this process, one after another, while no other
    run of the cache proceeds. Without a plan, :meth:`get` simulates
    in-process on demand.

    Parameters
    ----------
    duration : float, optional
        Horizon of every run (default: each scenario's own, 50 s for the random
        road and 10 s for bump and sine).
    progress : callable, optional
        Called once per request (simulated or served from the cache), so a
        progress bar advances by the plan of :func:`~ppfctl.studies.reproduce.report.plan`; a planned run's
        step is taken when it finishes.
    params : mapping, optional
        Controller overrides of every run of a controller that reads them
        (``--params`` of the proposed controller, e.g.
        :func:`ppfctl.params.presets.preset`); default: the printed sets.
    workers : int, optional
        Processes of :meth:`fetch_planned` (:func:`ppfctl.studies.sweep.run_batch`;
        default 1: in-process).
    """

    def __init__(self, duration: float | None = None,
                 progress: Callable[[], None] | None = None,
                 params: Mapping[str, Any] | None = None, workers: int | None = 1) -> None:
        self.duration = duration
        self.progress = progress
        self.params = dict(params or {})
        self.workers = workers
        self._runs: dict = {}
        self._planned: dict | None = None
        self._timed: set = set()
        self._fetched: set = set()

    @property
    def planning(self) -> bool:
        """:meth:`get` records requests instead of answering them."""
        return self._planned is not None

    def start_plan(self) -> None:
        """Record the runs :meth:`get` is asked for, answering with placeholders."""
        self._planned = {}

    def fetch_planned(self) -> None:
        """Simulate the runs recorded since :meth:`start_plan` and end the plan.

        The timed runs come last, in this process, after the worker processes
        have finished (their times are not shared with other runs).
        """
        planned, self._planned = self._planned or {}, None
        specs = [{"key": k, "signals": tuple(sorted(sig))} for k, sig in planned.items()
                 if k not in self._runs or not sig <= set(self._runs[k].outputs)]
        # longest first, so that no long run is left alone at the end
        batch = sorted((s for s in specs if s["key"] not in self._timed),
                       key=lambda s: -_expected_cost(s["key"]))
        timed = [s for s in specs if s["key"] in self._timed]

        def take(row):
            self._runs[row["key"]] = row["record"]
            self._fetched.add(row["key"])
            if self.progress:
                self.progress()

        run_batch(batch, workers=self.workers, on_result=take, runner=_record_run)
        run_batch(timed, workers=1, on_result=take, runner=_record_run)

    def get(self, road: str, controller: str, speed_kmh: float | None = None,
            seed: int | None = None, disturbance: bool = False,
            overrides: Mapping[str, Any] | None = None, signals: Iterable[str] = (),
            duration: float | None = None, timed: bool = False, **options) -> RunRecord:
        """The :class:`RunRecord` of :func:`~ppfctl.simulation.simulate.simulate` with these arguments.

        The cache's `params` apply, under `overrides`, to a controller whose
        block parameters hold their keys (``_reads``: the proposed
        controller's for a ``--params`` set); `signals` are kept in the record; `duration` overrides
        the cache's; a `timed` run of a plan runs alone (:meth:`fetch_planned`).
        """
        ov = (self.params if self.params and _reads(controller, self.params) else {}) \
            | dict(overrides or {})
        key = (road, controller, speed_kmh, seed, disturbance, tuple(sorted(ov.items())),
               self.duration if duration is None else duration,
               tuple(sorted(options.items())))
        if self._planned is not None:
            self._planned.setdefault(key, set()).update(signals)
            if timed:
                self._timed.add(key)
            return _Placeholder()
        rec = self._runs.get(key)
        if rec is None or not set(signals) <= set(rec.outputs):
            keep = set(signals) | set(rec.outputs if rec else ())
            rec = _record_run({"key": key, "signals": tuple(sorted(keep))})["record"]
            self._runs[key] = rec
        elif key in self._fetched:  # its progress step was taken when it finished
            self._fetched.discard(key)
            return rec
        self.tick()
        return rec

    def tick(self) -> None:
        """Advance the progress by one step that is not a simulation (not while planning)."""
        if self.progress and self._planned is None:
            self.progress()
