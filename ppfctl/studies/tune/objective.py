"""The objective of ``ppfctl tune``: the problem, its constraints, the run log
and the evaluation of candidates.

Objective and constraints
-------------------------
The objective is the worst, over roads and speeds, of the seed-mean ratio of
the candidate's RMS acceleration (or ISO 2631 :math:`a_w`) to the passive
car's (:data:`REFERENCE`) on the same road: a fraction of passive that weighs
every speed alike. A candidate is feasible when Theorem 1's initial
conditions hold (:func:`~ppfctl.analysis.verify.initial_conditions`; for a
controller whose spec lists the ``"theorem1"`` verification), its loop linearised at rest is
stable (:func:`~ppfctl.analysis.verify.least_stable_mode`; checked before simulating,
as a cheap filter), every run completes the horizon (no funnel breach), and
over every run the tyre-load ratio of eq. (4), the deflection of eq. (5), the
funnel ratio :math:`\\max|\\xi_i|/\\delta` (0 without funnels) and the force stay within
:class:`Limits`. An infeasible candidate scores :data:`PENALTY` plus its
summed relative violations, so that the search is led back to feasibility.

Resuming
--------
Every finished run is appended to ``DIR/runs.jsonl`` (flushed and synced),
keyed by everything that determines it (:class:`RunLog`). The search is
deterministic for a seed, so the same command run again retraces the same
candidates and takes every run from the log: nothing is simulated twice.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ...loop.registry import ControllerSpec, resolve_controller
from ...params.scenario import SCENARIOS, Scenario, paper_scenario
from ..records import drop_partial_line, json_default
from ..sweep import run_batch
from .space import ParameterSpace, SearchSpace, _fail, as_space

__all__ = ["PENALTY", "METRICS", "STEPS_PER_SECOND", "Limits", "STANDARD", "CONSTRAINTS",
           "DEFAULT_CONTROLLER", "REFERENCE", "TuneProblem", "prescreen", "assess", "RunLog",
           "Candidate"]

#: The controller :class:`TuneProblem` tunes unless told otherwise.
DEFAULT_CONTROLLER = "proposed"

#: The controller every candidate's metric is a fraction of.
REFERENCE = "passive"


#: Score offset of an infeasible candidate (feasible scores are fractions of passive).
PENALTY = 100.0

#: Metrics the search can minimise: RMS acceleration (eq. 57) or ISO 2631 a_w.
METRICS = ("rms_acc", "rms_acc_wk")

_ATTRIBUTES = ("worst_funnel_ratio",)

#: Integrator steps (accepted and rejected) allowed per simulated second: a
#: run normally takes about 1000 (ten per 0.01 s hold of the road noise); one
#: pressed against a funnel wall can take millions, and is stopped instead.
STEPS_PER_SECOND = 5000

#: Constraint names of :class:`Limits` (the force limit may be switched off).
CONSTRAINTS = ("tyre_load", "deflection", "funnel", "force")


# --------------------------------------------------------------------------
# Constraints
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Limits:
    """Limits a feasible candidate keeps on every run.

    Parameters
    ----------
    tyre_load : float
        Largest tyre-load ratio of eq. (4) (1 is lift-off; 0.95 keeps a margin).
    deflection : float
        Largest :math:`|z_1|` [m] (eq. 5; the stroke is 0.1 m).
    funnel : float
        Largest :math:`|\\xi_i|/\\delta` (1 is the funnel wall).
    force : float or None
        Largest actuator force [N]; None: no limit.
    """

    tyre_load: float = 0.95
    deflection: float = 0.08
    funnel: float = 0.95
    force: float | None = 3000.0

    def __post_init__(self) -> None:
        for name in ("tyre_load", "deflection", "funnel", "force"):
            v = getattr(self, name)
            if name == "force" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or \
                    not (math.isfinite(v) and v > 0):
                _fail(f"limits.{name}", v, "a finite number > 0")
        if self.funnel > 1:
            _fail("limits.funnel", self.funnel, "<= 1 (1 is the funnel wall)")

    def items(self) -> list[tuple[str, str, float]]:
        """``(constraint, metric of a run row, limit)`` of the active limits."""
        out = [("tyre_load", "max_tyre_load_ratio", self.tyre_load),
               ("deflection", "max_deflection", self.deflection),
               ("funnel", "worst_funnel_ratio", self.funnel)]
        if self.force is not None:
            out.append(("force", "max_force", self.force))
        return out


#: The limits of the aim (eq. 4 and 5 with margins, funnel 0.95, 3 kN): the
#: comparison judges every tuned set by them, whatever limits it was searched with.
STANDARD = Limits()


def _run_label(row: Mapping) -> str:
    road = row["scenario"]
    if road == "random":
        return f"{road} {row['speed_kmh']:g} km/h seed {row['seed']}"
    return f"{road} {row['speed_kmh']:g} km/h"


def assess(rows: Sequence[Mapping], limits: Limits, duration: float) -> dict:
    """Whether runs keep the constraints, with the worst values and margins.

    Parameters
    ----------
    rows : sequence of dict
        Run rows of :func:`ppfctl.studies.sweep.run_one` with ``worst_funnel_ratio``.
    limits : Limits
    duration : float
        Horizon the runs were asked for [s].

    Returns
    -------
    dict
        ``feasible``; ``worst`` and ``margin`` (``1 - worst/limit``, negative
        when violated) per constraint; ``completed``; ``violation`` (summed
        relative excesses plus the mean unsimulated fraction of the horizon,
        0 when feasible) and ``reason`` (the first failure, "" when feasible).

    Examples
    --------
    >>> from ppfctl.studies.tune.objective import Limits, assess
    >>> row = dict(scenario="random", speed_kmh=100.0, seed=0, completed=False,
    ...            t_end=4.6, breach_signal="xi3", breach_time=4.6,
    ...            max_tyre_load_ratio=0.8, max_deflection=0.04,
    ...            worst_funnel_ratio=1.0, max_force=2216.0)
    >>> a = assess([row], Limits(), 10.0)
    >>> a["feasible"], a["reason"]
    (False, 'xi3 breached its funnel at t = 4.6 s (random 100 km/h seed 0)')
    """
    worst: dict = {}
    margin: dict = {}
    violation = 0.0
    reasons = []
    for r in rows:
        if not r["completed"]:
            if r.get("breach_signal"):
                reasons.append(f"{r['breach_signal']} breached its funnel at "
                               f"t = {float(r['breach_time']):.3g} s ({_run_label(r)})")
            else:  # the step budget (STEPS_PER_SECOND) or a failed step
                reasons.append(f"stopped at t = {float(r['t_end']):.3g} s, |xi|/delta = "
                               f"{float(r.get('worst_funnel_ratio', math.nan)):.4g} "
                               f"({_run_label(r)})")
    for name, key, lim in limits.items():
        vals = [math.inf if r.get(key) is None else float(r[key]) for r in rows]
        k = int(np.argmax(vals)) if vals else -1
        w = vals[k] if vals else math.nan
        worst[name] = w
        margin[name] = 1.0 - w / lim
        if w > lim:
            violation += min(w / lim - 1.0, 10.0)  # an unbounded excess would swamp the rest
            reasons.append(f"{name} {w:.4g} > {lim:g} ({_run_label(rows[k])})")
    completed = all(r["completed"] for r in rows)
    if rows:
        violation += float(np.mean([1.0 - min(float(r["t_end"]) / duration, 1.0)
                                    for r in rows]))
    feasible = bool(rows) and completed and violation == 0.0
    return {"feasible": feasible, "completed": completed, "worst": worst,
            "margin": margin, "violation": violation,
            "reason": "" if feasible else (reasons[0] if reasons else "no runs")}


# --------------------------------------------------------------------------
# The problem and the run log
# --------------------------------------------------------------------------
_DEFAULT_SPEEDS = {"random": (20.0, 40.0, 60.0, 100.0), "bump": (40.0,), "sine": (40.0,)}


@dataclass(frozen=True)
class TuneProblem:
    """What :func:`~ppfctl.studies.tune.search.tune` searches: roads, horizon, metric, limits, space and controller.

    Parameters
    ----------
    scenarios : tuple of str
        Roads of :data:`~ppfctl.params.scenario.SCENARIOS` tuned on together.
    speeds_kmh : tuple of float, optional
        Speeds of the random and bump roads (default: 20, 40, 60, 100 km/h
        with a random road, else 40); the sine road runs once.
    seeds : tuple of int
        Random-road seeds tuned on.
    duration : float
        Horizon of each search run [s] (shorter than the verification's).
    metric : {"rms_acc", "rms_acc_wk"}
        RMS sprung acceleration (eq. 57) or ISO 2631 weighted :math:`a_w`.
    limits : Limits
    space : ppfctl.studies.tune.space.SearchSpace, ppfctl.studies.tune.space.ParameterSpace or mapping
        The proposed controller's gains and funnels (:class:`~ppfctl.studies.tune.space.SearchSpace`,
        the default), or bounds on the named parameters of `controller`'s
        spec (:class:`~ppfctl.studies.tune.space.ParameterSpace`, or a mapping ``name -> (low, high[,
        scale])`` made into one).
    controller : str or ControllerSpec
        A registered name or a spec (default :data:`DEFAULT_CONTROLLER`).

    Raises
    ------
    ValueError
        An unknown road, metric or controller, a bad speed, seed or horizon,
        or a space that does not fit the controller (a parameter it does not
        have, naming the ones it has).

    Examples
    --------
    >>> from ppfctl.studies.tune.objective import TuneProblem
    >>> p = TuneProblem(controller="skyhook", space={"c_sky": (500, 5000, "log")})
    >>> p.controller_name, p.space.names
    ('skyhook', ('controller.c_sky',))
    """

    scenarios: tuple = ("random",)
    speeds_kmh: tuple | None = None
    seeds: tuple = (0, 1, 2, 3)
    duration: float = 10.0
    metric: str = "rms_acc"
    limits: Limits = Limits()
    space: SearchSpace | ParameterSpace = SearchSpace()
    controller: str | ControllerSpec = DEFAULT_CONTROLLER

    def __post_init__(self) -> None:
        names = (self.scenarios,) if isinstance(self.scenarios, str) else self.scenarios
        names = tuple(names)
        if not names or len(set(names)) != len(names):
            _fail("scenario", ",".join(names), "one or more distinct roads")
        for n in names:
            if n not in SCENARIOS:
                _fail("scenario", n, "one of " + ", ".join(SCENARIOS))
        object.__setattr__(self, "scenarios", names)
        speeds = self.speeds_kmh
        if speeds is None:
            speeds = _DEFAULT_SPEEDS["random" if "random" in names else names[0]]
        speeds = tuple(float(v) for v in speeds)
        if not speeds or not all(math.isfinite(v) and v > 0 for v in speeds):
            _fail("speeds", speeds, "finite numbers > 0")
        object.__setattr__(self, "speeds_kmh", speeds)
        seeds = tuple(self.seeds)
        if not seeds or any(isinstance(s, bool) or not isinstance(s, (int, np.integer))
                            or s < 0 for s in seeds):
            _fail("seeds", seeds, "integers >= 0")
        if "random" not in names and seeds != (0,):
            _fail("seeds", seeds, "(0,): only a random road takes seeds")
        object.__setattr__(self, "seeds", tuple(int(s) for s in seeds))
        if isinstance(self.duration, bool) or not isinstance(self.duration, (int, float)) \
                or not (math.isfinite(self.duration) and self.duration > 0):
            _fail("duration", self.duration, "a finite number > 0")
        if self.metric not in METRICS:
            _fail("metric", self.metric, "one of " + ", ".join(METRICS))
        object.__setattr__(self, "space", as_space(self.space))
        self.space.check(self.spec, self.base_scenarios())

    @property
    def spec(self) -> ControllerSpec:
        """The tuned controller's spec."""
        return resolve_controller(self.controller)

    @property
    def controller_name(self) -> str:
        """The tuned controller's registry name (its runs' ``controller``)."""
        return self.spec.name

    def base_scenarios(self) -> list[Scenario]:
        """The paper's scenario of each road (their initial states matter to :func:`~ppfctl.studies.tune.space.decode`)."""
        return [paper_scenario(n) for n in self.scenarios]

    def cases(self, seeds: Sequence[int] | None = None,
              speeds: Sequence[float] | None = None) -> list[tuple[str, float, int]]:
        """``(road, speed, seed)`` of every run of a candidate.

        `seeds` and `speeds` replace the tuning seeds and speeds (held-out runs).
        """
        seeds = self.seeds if seeds is None else tuple(seeds)
        speeds_kmh = self.speeds_kmh if speeds is None else tuple(float(v) for v in speeds)
        out = []
        for n in self.scenarios:
            speeds = (paper_scenario(n).road.speed_kmh,) if n == "sine" else speeds_kmh
            for v in speeds:
                out.extend((n, v, s) for s in (seeds if n == "random" else (0,)))
        return out

    def to_dict(self) -> dict:
        """JSON-ready form (stored as ``DIR/tune.json``)."""
        return {"controller": self.controller_name, "scenarios": list(self.scenarios), "speeds_kmh": list(self.speeds_kmh),
                "seeds": list(self.seeds), "duration": self.duration, "metric": self.metric,
                "limits": {"tyre_load": self.limits.tyre_load,
                           "deflection": self.limits.deflection,
                           "funnel": self.limits.funnel, "force": self.limits.force},
                "space": self.space.to_dict()}


def _spec(controller: str, case: tuple, duration: float, overrides: Mapping) -> dict:
    road, speed, seed = case
    return {"run_id": 0, "controller": controller, "scenario": road, "speed_kmh": speed,
            "seed": seed, "params": dict(overrides), "duration": float(duration),
            "disturbance": False, "output_dt": 1e-3, "attributes": _ATTRIBUTES,
            "options": {"max_steps": max(1000, int(STEPS_PER_SECOND * duration))}}


class RunLog:
    """Append-only JSON-lines record of finished runs, the tuner's memory.

    One line per run, ``{"key": ..., "row": ...}``, written whole, flushed and
    synced before the run counts as done; a partial last line left by a killed
    writer is dropped on opening. The key is everything that decides a run
    (controller, road, speed, seed, horizon, overrides, output step), so a run
    is found again whichever search asked for it.

    Parameters
    ----------
    path : path-like
        The ``.jsonl`` file (created on the first :meth:`add`).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = os.fspath(path)
        self._rows: dict = {}
        if os.path.exists(self.path):
            drop_partial_line(self.path)
            with open(self.path) as fh:
                for line in fh:
                    rec = json.loads(line)
                    self._rows[rec["key"]] = rec["row"]

    @staticmethod
    def key(spec: Mapping) -> str:
        """The identity of a run (or a verification, ``kind="verify"``)."""
        k = {n: spec[n] for n in ("controller", "scenario", "speed_kmh", "seed",
                                  "duration", "params", "output_dt", "disturbance")}
        k["options"] = spec.get("options", {})
        k["kind"] = spec.get("kind", "run")
        return json.dumps(k, sort_keys=True)

    def __len__(self) -> int:
        return len(self._rows)

    def get(self, spec: Mapping) -> dict | None:
        """The logged row of `spec`, or None."""
        return self._rows.get(self.key(spec))

    def add(self, spec: Mapping, row: Mapping) -> dict:
        """Append a finished run; returns the row as read back (JSON round trip)."""
        key = self.key(spec)
        line = json.dumps({"key": key, "row": row}, default=json_default)
        with open(self.path, "a") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        # the row a resumed search reads must equal the one used now, to the bit
        self._rows[key] = json.loads(line)["row"]
        return self._rows[key]


# --------------------------------------------------------------------------
# Evaluation of candidates
# --------------------------------------------------------------------------
@dataclass
class Candidate:
    """One evaluated parameter set.

    Attributes
    ----------
    values : dict
        The space's quantities (:data:`~ppfctl.studies.tune.space.SPACE`, or
        the ``controller.<name>`` of a :class:`~ppfctl.studies.tune.space.ParameterSpace`).
    overrides : dict
        Dotted controller overrides (the space's ``overrides``).
    objective : float
        Worst seed-mean fraction of passive if feasible, else
        :data:`PENALTY` + violation.
    feasible : bool
    assessment : dict
        :func:`assess` of its runs (plus the pre-checks).
    ratios : dict
        ``"road speed"`` -> seed-mean fraction of passive.
    rms : dict
        ``"road speed"`` -> seed-mean metric [m/s^2].
    index : int
        Order of evaluation.
    """

    values: dict
    overrides: dict
    objective: float
    feasible: bool
    assessment: dict
    ratios: dict = field(default_factory=dict)
    rms: dict = field(default_factory=dict)
    index: int = 0


def prescreen(overrides: Mapping, scenarios: Sequence[Scenario],
              controller: str | ControllerSpec = DEFAULT_CONTROLLER) -> str:
    """Why a candidate need not be simulated, or "" if it must be.

    Theorem 1's initial conditions (:func:`~ppfctl.analysis.verify.initial_conditions`)
    on every scenario when `controller`'s spec lists that verification, then
    the loop linearised at rest on the first
    (:func:`~ppfctl.analysis.verify.least_stable_mode`): an unstable loop cannot keep
    its errors inside the funnels, and finding that out costs no simulation.
    `overrides` may hold the spec's own parameters (``controller.c_sky``).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.studies.tune.objective import prescreen
    >>> prescreen({}, [paper_scenario("random")])            # the printed set
    'unstable at rest: eigenvalue +0.87... + 87j 1/s (13.8 Hz)'
    >>> prescreen({}, [paper_scenario("bump")])
    "Theorem 1's initial condition fails at step 2 (bump road)"
    """
    from ...analysis.verify import initial_conditions, least_stable_mode

    spec, rest = resolve_controller(controller).split_overrides(overrides)
    if "theorem1" in spec.verifications:
        for scn in scenarios:
            for row in initial_conditions(scn.with_overrides(rest)):
                if not row["holds"]:
                    return (f"Theorem 1's initial condition fails at step {row['step']} "
                            f"({scn.name} road)")
    ev, _ = least_stable_mode(spec, scenarios[0].with_overrides(rest))
    if ev.real >= 0:
        return (f"unstable at rest: eigenvalue {ev.real:+.3g} "
                f"{'+' if ev.imag >= 0 else '-'} {abs(ev.imag):.3g}j 1/s "
                f"({abs(ev.imag) / (2 * math.pi):.3g} Hz)")
    return ""


def _group(case: tuple) -> str:
    return f"{case[0]} {case[1]:g}"


class _Evaluator:
    """Runs through the log and :func:`~ppfctl.studies.sweep.run_batch`; scores candidates."""

    def __init__(self, problem: TuneProblem, log: RunLog, workers, scheduler, bar):
        self.problem = problem
        self.log = log
        self.workers = workers
        self.scheduler = scheduler
        self.bar = bar
        self.n_simulated = 0
        self.n_reused = 0
        self.candidates: list[Candidate] = []
        self._seen: dict = {}
        self._bases = problem.base_scenarios()

    def rows(self, specs: Sequence[dict], progress: bool = True) -> list[dict]:
        """Rows of `specs` in order: logged ones reused, the rest run in one batch.

        `progress`: advance the bar (by the candidates' runs, not the references').
        """
        bar = self.bar if progress else None
        out: list = [self.log.get(s) for s in specs]
        pending = {}
        for s, row in zip(specs, out):
            if row is None:
                pending.setdefault(self.log.key(s), s)
            else:
                self.n_reused += 1
        if bar is not None:
            bar.update(len(specs) - len(pending))
        todo = list(pending.values())
        for i, s in enumerate(todo):
            s["run_id"] = i
        done = {}

        def take(row):
            spec = todo[row["run_id"]]
            done[self.log.key(spec)] = self.log.add(spec, row)
            self.n_simulated += 1
            if bar is not None:
                bar.update(1)

        run_batch(todo, workers=self.workers, scheduler=self.scheduler, on_result=take)
        return [row if row is not None else done[self.log.key(s)]
                for s, row in zip(specs, out)]

    def reference(self, controller: str, duration: float, cases: Sequence[tuple],
                  overrides: Mapping | None = None) -> list[dict]:
        """Rows of a fixed controller (passive, FAC, paper set) on `cases`."""
        return self.rows([_spec(controller, c, duration, overrides or {}) for c in cases],
                         progress=False)

    def score(self, rows: Sequence[dict], passive: Sequence[dict], cases: Sequence[tuple]
              ) -> tuple[dict, dict]:
        """Seed-mean metric and fraction of passive per road and speed."""
        metric = self.problem.metric
        acc: dict = {}
        for c, r, p in zip(cases, rows, passive):
            v = r.get(metric)
            ratio = math.inf if v is None else v / p[metric]
            acc.setdefault(_group(c), []).append((math.inf if v is None else v, ratio))
        rms = {g: float(np.mean([a for a, _ in v])) for g, v in acc.items()}
        ratios = {g: float(np.mean([b for _, b in v])) for g, v in acc.items()}
        return rms, ratios

    def evaluate(self, X: np.ndarray) -> list[Candidate]:
        """Search candidates of the points `X` (rows: log10 of the searched quantities)."""
        return self.evaluate_values([self.problem.space.values(x) for x in np.atleast_2d(X)],
                                    self.problem.duration, record=True)

    def evaluate_values(self, points: Sequence[Mapping], duration: float,
                        record: bool = False) -> list[Candidate]:
        """Candidates of the space's values over `duration`, all runs in one batch.

        `record`: count them among the search's candidates.
        """
        p = self.problem
        cases = p.cases()
        passive = self.reference(REFERENCE, duration, cases)
        new, specs, cands = [], [], []
        for values in points:
            ov = p.space.overrides(values, self._bases)
            key = (json.dumps(ov, sort_keys=True), duration)
            if key in self._seen:
                cands.append(self._seen[key])
                continue
            index = len(self.candidates) if record else -1
            why = prescreen(ov, self._bases, p.spec)
            if why:
                a = {"feasible": False, "completed": False, "worst": {}, "margin": {},
                     "violation": 1.0, "reason": why}
                c = Candidate(dict(values), ov, PENALTY + 1.0, False, a, index=index)
                if self.bar is not None:
                    self.bar.update(len(cases))
            else:
                c = Candidate(dict(values), ov, math.nan, False, {}, index=index)
                new.append(c)
                specs.extend(_spec(p.controller_name, cs, duration, ov) for cs in cases)
            self._seen[key] = c
            if record:
                self.candidates.append(c)
            cands.append(c)
        rows = self.rows(specs)
        n = len(cases)
        for i, c in enumerate(new):
            own = rows[i * n:(i + 1) * n]
            c.assessment = assess(own, p.limits, duration)
            c.rms, c.ratios = self.score(own, passive, cases)
            c.feasible = c.assessment["feasible"]
            c.objective = (max(c.ratios.values()) if c.feasible
                           else PENALTY + c.assessment["violation"])
        return cands
