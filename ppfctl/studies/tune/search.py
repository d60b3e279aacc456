"""Search of the approximation-free controller's gains and funnels (``ppfctl tune``).

:func:`tune` minimises the RMS sprung acceleration of the proposed controller
(eq. 13-18) over a set of roads with :func:`scipy.optimize.differential_evolution`
and writes the best set as dotted overrides that ``--params`` accepts.

Parametrisation
---------------
Near zero error the transformation of eq. (12) is linear,
:math:`\\varepsilon_i \\approx c\\,\\xi_i/\\delta = c\\,e_i/(\\delta\\rho_i)` with
:math:`c = 2` (:math:`c = 1` for ``transform="exact"``), so each step is a
linear gain on its error inside a barrier at :math:`|e_i| = \\delta\\rho_i`.
The search therefore works in the quantities that act on the loop
(:data:`SPACE`, every one on a log10 scale):

* ``K1, K2, K3`` -- the linear gains :math:`u_1 \\approx -K_1 e_1`,
  :math:`u_2 \\approx -K_2 e_2`, :math:`u \\approx -K_3 e_3` at the funnel
  limits (``k1 = K1 w1 / c``, ``k2 = K2 w2 theta / c`` with eq. 16's
  :math:`1/\\theta`, ``k3 = K3 w3 theta / c``);
* ``w1, w2, w3`` -- the funnel half-widths :math:`\\delta\\rho_{i\\infty}`. The
  funnels are symmetric with :math:`\\delta_L = \\delta_U = 1`: for a symmetric
  funnel :math:`\\varepsilon` depends on :math:`e/(\\delta\\rho)` only, so
  :math:`\\delta` is redundant with :math:`\\rho` and is not searched;
* ``r`` -- :math:`\\rho_{i0}/\\rho_{i\\infty}` and ``l`` -- the rate
  :math:`l_i`, shared by the three funnels (from rest on a random road the
  errors start at zero and the transient matters little; two numbers instead
  of six keep the search small). Where Theorem 1's initial condition needs a
  wider start, :math:`\\rho_{i0}` is raised to :math:`|e_i(0)|/\\xi_0` with
  :data:`XI0` = 0.5, step by step (:math:`e_{i+1}(0)` depends on
  :math:`\\rho_{i0}`), so every candidate satisfies it by construction.

Objective and constraints
-------------------------
The objective is the worst, over roads and speeds, of the seed-mean ratio of
the candidate's RMS acceleration (or ISO 2631 :math:`a_w`) to the passive
car's on the same road: a fraction of passive that weighs every speed alike.
A candidate is feasible when Theorem 1's initial conditions hold
(:func:`~ppfctl.analysis.verify.initial_conditions`), its loop linearised at rest is
stable (:func:`~ppfctl.analysis.verify.least_stable_mode`; checked before simulating,
as a cheap filter), every run completes the horizon (no funnel breach), and
over every run the tyre-load ratio of eq. (4), the deflection of eq. (5), the
funnel ratio :math:`\\max|\\xi_i|/\\delta` and the force stay within
:class:`Limits`. An infeasible candidate scores :data:`PENALTY` plus its
summed relative violations, so that the search is led back to feasibility.

Resuming
--------
Every finished run is appended to ``DIR/runs.jsonl`` (flushed and synced),
keyed by everything that determines it. The search is deterministic for a
seed, so the same command run again retraces the same candidates and takes
every run from the log: nothing is simulated twice.
"""
from __future__ import annotations

import csv
import inspect
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..reproduce.tables import _json_default
from ...params.scenario import SCENARIOS, Scenario, paper_scenario
from ...params.model import ControllerParams
from ..sweep import _repair, run_batch

__all__ = ["Dimension", "SPACE", "XI0", "PENALTY", "METRICS", "STEPS_PER_SECOND", "SearchSpace", "Limits",
           "STANDARD", "CONSTRAINTS", "TuneProblem", "decode", "encode", "prescreen",
           "assess", "RunLog", "Candidate", "TuneResult", "check_tune_args", "tune"]


@dataclass(frozen=True)
class Dimension:
    """One searched quantity, on a log10 scale between `low` and `high`."""

    name: str
    low: float
    high: float
    unit: str
    doc: str


#: The searched quantities and their default bounds (see the module docstring).
SPACE = (
    Dimension("K1", 1e-2, 1e3, "1/s", "linear gain of step 1, u1 = -K1 e1"),
    Dimension("K2", 1e-1, 1e4, "1", "linear gain of step 2, u2 = -K2 e2"),
    Dimension("K3", 1e2, 1e6, "N s/m", "linear gain of step 3, u = -K3 e3"),
    Dimension("w1", 1e-5, 0.08, "m", "half-width of funnel 1 (at most the stroke limit)"),
    Dimension("w2", 1e-4, 10.0, "m/s", "half-width of funnel 2"),
    Dimension("w3", 1e-3, 100.0, "m/s", "half-width of funnel 3"),
    Dimension("r", 1.0, 100.0, "1", "rho_i0 / rho_i_inf of all funnels"),
    Dimension("l", 0.1, 30.0, "1/s", "rate l_i of all funnels"),
)
_DIMS = {d.name: d for d in SPACE}

#: Largest :math:`|\\xi_i(0)|/\\delta` a decoded candidate starts with.
XI0 = 0.5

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


def _fail(name: str, value: Any, rule: str) -> None:
    raise ValueError(f"{name} = {value!r} is invalid: must be {rule}")


# --------------------------------------------------------------------------
# Search space, encoding and decoding
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class SearchSpace:
    """The searched dimensions of :data:`SPACE`, some fixed or re-bounded.

    Parameters
    ----------
    fixed : mapping of str to float
        Quantities held at a value (``{"r": 1.0, "l": 1.0}``).
    bounds : mapping of str to (low, high)
        Other bounds for searched quantities (both > 0, low < high).

    Examples
    --------
    >>> from ppfctl.studies.tune.search import SearchSpace
    >>> s = SearchSpace(fixed={"r": 1.0, "l": 1.0})
    >>> s.names
    ('K1', 'K2', 'K3', 'w1', 'w2', 'w3')
    >>> s.values(s.x_of({"K1": 10, "K2": 1e3, "K3": 1e4, "w1": 0.1, "w2": 10,
    ...                  "w3": 100}))["K3"]
    10000.0
    """

    fixed: Mapping[str, float] = field(default_factory=dict)
    bounds: Mapping[str, tuple] = field(default_factory=dict)

    def __post_init__(self) -> None:
        fixed = {str(k): float(v) for k, v in dict(self.fixed).items()}
        bounds = {str(k): (float(v[0]), float(v[1])) for k, v in dict(self.bounds).items()}
        for k, v in fixed.items():
            if k not in _DIMS:
                _fail("fix", k, "one of " + ", ".join(_DIMS))
            if not (math.isfinite(v) and v > 0):
                _fail(f"fix {k}", v, "a finite number > 0 (the scale is logarithmic)")
        for k, (lo, hi) in bounds.items():
            if k not in _DIMS:
                _fail("bound", k, "one of " + ", ".join(_DIMS))
            if k in fixed:
                _fail(f"bound {k}", (lo, hi), "left out: the quantity is fixed")
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                _fail(f"bound {k}", (lo, hi), "finite with 0 < low < high")
        if len(fixed) == len(SPACE):
            _fail("fix", sorted(fixed), "leaving at least one quantity to search")
        object.__setattr__(self, "fixed", dict(sorted(fixed.items())))
        object.__setattr__(self, "bounds", dict(sorted(bounds.items())))

    @property
    def names(self) -> tuple[str, ...]:
        """Searched quantities, in :data:`SPACE` order."""
        return tuple(d.name for d in SPACE if d.name not in self.fixed)

    def log_bounds(self) -> list[tuple[float, float]]:
        """log10 bounds of the searched quantities (differential evolution's box)."""
        out = []
        for n in self.names:
            lo, hi = self.bounds.get(n, (_DIMS[n].low, _DIMS[n].high))
            out.append((math.log10(lo), math.log10(hi)))
        return out

    def values(self, x: Sequence[float]) -> dict:
        """All quantities by name from a point `x` (log10 of the searched ones)."""
        if len(x) != len(self.names):
            _fail("x", list(x), f"{len(self.names)} numbers ({', '.join(self.names)})")
        out = dict(self.fixed)
        out.update({n: float(10.0 ** float(v)) for n, v in zip(self.names, x)})
        return {d.name: out[d.name] for d in SPACE}

    def x_of(self, values: Mapping[str, float]) -> np.ndarray:
        """The point of `values` (inverse of :meth:`values`)."""
        return np.array([math.log10(values[n]) for n in self.names])

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"fixed": dict(self.fixed),
                "bounds": {n: list(self.bounds.get(n, (_DIMS[n].low, _DIMS[n].high)))
                           for n in self.names}}


def _slope(c: ControllerParams) -> float:
    """:math:`d\\varepsilon/d\\xi` at zero for :math:`\\delta = 1`: 2 for eq. (12), 1 exact."""
    return 1.0 if c.transform == "exact" else 2.0


def _readings(scenarios: Sequence[Scenario]) -> tuple[float, float, float]:
    """``(c, theta, step-2 factor)``, which every scenario of a set must share."""
    first = scenarios[0]
    for scn in scenarios[1:]:
        a, b = first.controller, scn.controller
        if (a.transform, a.u2_form) != (b.transform, b.u2_form) or \
                scn.theta_nominal != first.theta_nominal:
            _fail("scenarios", [s.name for s in scenarios], "alike in controller.transform, "
                  "controller.u2_form and the nominal mass (one controller serves them all)")
    c = first.controller
    theta = first.theta_nominal
    return _slope(c), theta, (theta if c.u2_form == "eq16" else 1.0)


def decode(values: Mapping[str, float], scenarios: Sequence[Scenario]) -> dict:
    """Controller overrides of a candidate; Theorem 1's initial condition holds by construction.

    Parameters
    ----------
    values : mapping
        ``K1, K2, K3, w1, w2, w3, r, l`` (:data:`SPACE`).
    scenarios : sequence of Scenario
        The roads the controller must serve; their initial states decide where
        :math:`\\rho_{i0}` has to be raised above ``r * w_i`` (to
        :math:`\\max|e_i(0)|/\\xi_0`, :data:`XI0`).

    Returns
    -------
    dict
        ``controller.k1..k3`` and ``controller.ppf{i}.*`` (symmetric, delta 1).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.studies.tune.search import decode
    >>> v = dict(K1=10.0, K2=1e3, K3=1e4, w1=0.1, w2=10.0, w3=100.0, r=1.0, l=1.0)
    >>> ov = decode(v, [paper_scenario("random")])
    >>> ov["controller.k1"], ov["controller.ppf1.rho_inf"]
    (0.5, 0.1)
    >>> decode(v, [paper_scenario("bump")])["controller.ppf1.rho0"]   # |e1(0)| = 0.06
    0.12
    """
    from ...analysis.verify import initial_conditions

    c, theta, s2 = _readings(scenarios)
    w = (values["w1"], values["w2"], values["w3"])
    ov: dict = {"controller.k1": values["K1"] * w[0] / c,
                "controller.k2": values["K2"] * w[1] * s2 / c,
                "controller.k3": values["K3"] * w[2] * theta / c}
    for i, wi in enumerate(w, start=1):
        p = f"controller.ppf{i}."
        ov.update({p + "rho0": values["r"] * wi, p + "rho_inf": wi, p + "l": values["l"],
                   p + "delta_L": 1.0, p + "delta_U": 1.0, p + "lower_rho0": None,
                   p + "lower_rho_inf": None, p + "lower_l": None})
    # e_i(0) depends on the funnels before step i only, so fixing rho_i0 in step
    # order settles every step
    for i in range(3):
        rows = [initial_conditions(s.with_overrides(ov))[i] for s in scenarios]
        e0 = max(r["rhs"] for r in rows)
        key = f"controller.ppf{i + 1}.rho0"
        ov[key] = max(ov[key], e0 / XI0)
    return ov


def encode(controller: ControllerParams, theta: float) -> dict:
    """The :data:`SPACE` values of a controller (inverse of :func:`decode`).

    Parameters
    ----------
    controller : ControllerParams
        Symmetric funnels (:math:`\\delta_L = \\delta_U`) sharing one rate.
    theta : float
        :math:`1/m_s` the controller uses (``Scenario.theta_nominal``).

    Returns
    -------
    dict
        ``K1..K3, w1..w3, r`` (the smallest :math:`\\rho_{i0}/\\rho_{i\\infty}`:
        :func:`decode` only ever raises a start) and ``l``.

    Raises
    ------
    ValueError
        A funnel the parametrisation cannot represent (asymmetric, or rates
        that differ between steps).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.studies.tune.search import decode, encode
    >>> scn = paper_scenario("random")
    >>> v = dict(K1=10.0, K2=1e3, K3=1e4, w1=0.1, w2=10.0, w3=100.0, r=2.0, l=1.0)
    >>> tuned = scn.with_overrides(decode(v, [scn]))
    >>> encode(tuned.controller, scn.theta_nominal) == v
    True
    >>> encode(paper_scenario("bump").controller, 1 / 240)
    Traceback (most recent call last):
    ...
    ValueError: controller.ppf1 = 'lower funnel (0.0001, 0.0001, 0.0)' is invalid: must be symmetric (no lower funnel, delta_L == delta_U)
    """
    fs = controller.ppfs()
    for i, f in enumerate(fs, start=1):
        if f.asymmetric or f.delta_L != f.delta_U:
            what = (f"lower funnel {f.lower()}" if f.asymmetric else
                    f"delta_L {f.delta_L} != delta_U {f.delta_U}")
            _fail(f"controller.ppf{i}", what, "symmetric (no lower funnel, delta_L == delta_U)")
    if len({f.l for f in fs}) != 1:
        _fail("controller.ppf*.l", tuple(f.l for f in fs), "one rate shared by the three "
              "funnels")
    c = _slope(controller)
    s2 = theta if controller.u2_form == "eq16" else 1.0
    w = [f.delta_U * f.rho_inf for f in fs]
    return {"K1": controller.k1 * c / w[0], "K2": controller.k2 * c / (w[1] * s2),
            "K3": controller.k3 * c / (w[2] * theta), "w1": w[0], "w2": w[1], "w3": w[2],
            "r": min(f.rho0 / f.rho_inf for f in fs), "l": fs[0].l}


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
    >>> from ppfctl.studies.tune.search import Limits, assess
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
    """What :func:`tune` searches: roads, horizon, metric, limits and space.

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
    space : SearchSpace

    Raises
    ------
    ValueError
        An unknown road or metric, or a bad speed, seed or horizon.
    """

    scenarios: tuple = ("random",)
    speeds_kmh: tuple | None = None
    seeds: tuple = (0, 1, 2, 3)
    duration: float = 10.0
    metric: str = "rms_acc"
    limits: Limits = Limits()
    space: SearchSpace = SearchSpace()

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
        _readings(self.base_scenarios())

    def base_scenarios(self) -> list[Scenario]:
        """The paper's scenario of each road (their initial states matter to :func:`decode`)."""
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
        return {"scenarios": list(self.scenarios), "speeds_kmh": list(self.speeds_kmh),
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
            _repair(self.path)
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
        line = json.dumps({"key": key, "row": row}, default=_json_default)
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
        :data:`SPACE` quantities.
    overrides : dict
        Dotted controller overrides (:func:`decode`).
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


def prescreen(overrides: Mapping, scenarios: Sequence[Scenario]) -> str:
    """Why a candidate need not be simulated, or "" if it must be.

    Theorem 1's initial conditions (:func:`~ppfctl.analysis.verify.initial_conditions`)
    on every scenario, then the loop linearised at rest on the first
    (:func:`~ppfctl.analysis.verify.least_stable_mode`): an unstable loop cannot keep
    its errors inside the funnels, and finding that out costs no simulation.

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.studies.tune.search import prescreen
    >>> prescreen({}, [paper_scenario("random")])            # the printed set
    'unstable at rest: eigenvalue +0.87... + 87j 1/s (13.8 Hz)'
    >>> prescreen({}, [paper_scenario("bump")])
    "Theorem 1's initial condition fails at step 2 (bump road)"
    """
    from ...analysis.verify import initial_conditions, least_stable_mode

    for scn in scenarios:
        for row in initial_conditions(scn.with_overrides(overrides)):
            if not row["holds"]:
                return (f"Theorem 1's initial condition fails at step {row['step']} "
                        f"({scn.name} road)")
    ev, _ = least_stable_mode("proposed", scenarios[0].with_overrides(overrides))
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
        """Candidates of :data:`SPACE` values over `duration`, all runs in one batch.

        `record`: count them among the search's candidates.
        """
        p = self.problem
        cases = p.cases()
        passive = self.reference("passive", duration, cases)
        new, specs, cands = [], [], []
        for values in points:
            ov = decode(values, self._bases)
            key = (json.dumps(ov, sort_keys=True), duration)
            if key in self._seen:
                cands.append(self._seen[key])
                continue
            index = len(self.candidates) if record else -1
            why = prescreen(ov, self._bases)
            if why:
                a = {"feasible": False, "completed": False, "worst": {}, "margin": {},
                     "violation": 1.0, "reason": why}
                c = Candidate(dict(values), ov, PENALTY + 1.0, False, a, index=index)
                if self.bar is not None:
                    self.bar.update(len(cases))
            else:
                c = Candidate(dict(values), ov, math.nan, False, {}, index=index)
                new.append(c)
                specs.extend(_spec("proposed", cs, duration, ov) for cs in cases)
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


# --------------------------------------------------------------------------
# The search and its reports
# --------------------------------------------------------------------------
@dataclass
class TuneResult:
    """What :func:`tune` found and wrote.

    Attributes
    ----------
    best : Candidate
        The set written to ``params.json`` (verified over the full horizon).
    verified : bool
        `best` kept every constraint over the full horizon on the tuning roads.
    candidates : list of Candidate
        Every candidate of the search, in evaluation order.
    comparison : dict
        Held-out comparison (``comparison.json``).
    verification : list of dict
        Verification reports of the best set, one per road and speed.
    n_simulated, n_reused : int
        Runs simulated by this call, and runs taken from the log.
    wall_time_s : float
    files : dict
        Name -> path of everything written.
    """

    best: Candidate
    verified: bool
    candidates: list
    comparison: dict
    verification: list
    n_simulated: int
    n_reused: int
    wall_time_s: float
    files: dict


def _check_out(out_dir: str, problem: TuneProblem) -> None:
    """Refuse an unusable folder or one holding another problem, before writing."""
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        _fail("out", out_dir, "a folder (it exists and is not one)")
    spec_path = os.path.join(out_dir, "tune.json")
    if os.path.exists(spec_path):
        with open(spec_path) as fh:
            old = json.load(fh)
        new = json.loads(json.dumps(problem.to_dict()))
        if old != new:
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            _fail("out", out_dir, "a new folder: it holds a tuning of another problem "
                  f"(differs in {', '.join(diff)})")
    parent = os.path.dirname(os.path.abspath(out_dir))
    target = out_dir if os.path.isdir(out_dir) else parent
    if not os.path.isdir(target) or not os.access(target, os.W_OK):
        _fail("out", out_dir, "a writable folder (or one that can be created)")


def check_tune_args(problem: TuneProblem, out_dir: str | os.PathLike, *,
                    holdout: Sequence[int] = (100, 101, 102, 103, 104),
                    verify_duration: float | None = None) -> tuple[tuple, float]:
    """Check the folder, held-out seeds and verification horizon of :func:`tune`.

    Returns
    -------
    (holdout, verify_duration)
        As :func:`tune` uses them: ``(0,)`` without a random road, and the
        paper's horizon by default.

    Raises
    ------
    ValueError
        Seeds that overlap the tuning seeds, a bad horizon, a file where the
        folder should be, an unwritable place, or a folder of another problem.
    """
    holdout = tuple(holdout)
    if "random" in problem.scenarios:
        if not holdout or any(isinstance(s, bool) or not isinstance(s, (int, np.integer))
                              or s < 0 for s in holdout):
            _fail("holdout", holdout, "integers >= 0")
        if set(holdout) & set(problem.seeds):
            _fail("holdout", holdout, f"disjoint from the tuning seeds {problem.seeds}")
    else:
        holdout = (0,)
    if verify_duration is None:
        verify_duration = max(paper_scenario(n).duration for n in problem.scenarios)
    if not (isinstance(verify_duration, (int, float)) and math.isfinite(verify_duration)
            and verify_duration > 0):
        _fail("verify_duration", verify_duration, "a finite number > 0")
    _check_out(os.fspath(out_dir), problem)
    return holdout, float(verify_duration)


def _de_kwargs(seed: int) -> dict:
    """The seed argument of differential_evolution (``rng`` since SciPy 1.15)."""
    from scipy.optimize import differential_evolution

    name = "rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"
    return {name: seed}


def _search(ev: _Evaluator, budget: int, seed: int, popsize: int) -> None:
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    bounds = ev.problem.space.log_bounds()
    d = len(bounds)
    pop = max(5, min(budget, popsize * d))
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    init = lo + qmc.LatinHypercube(d=d, seed=seed).random(pop) * (hi - lo)

    def objective(X):  # X has shape (d, S): the whole population at once
        return np.array([c.objective for c in ev.evaluate(X.T)])

    differential_evolution(objective, bounds, maxiter=max(0, budget // pop - 1), init=init,
                           polish=False, vectorized=True, updating="deferred",
                           **_de_kwargs(seed))


def _finalists(cands: Iterable[Candidate], n: int) -> list[Candidate]:
    feasible = sorted((c for c in cands if c.feasible), key=lambda c: c.objective)
    if feasible:
        return feasible[:n]
    ranked = sorted((c for c in cands if c.assessment.get("worst")),
                    key=lambda c: c.objective)
    return ranked[:1] or sorted(cands, key=lambda c: c.objective)[:1]


def _verify_best(ev: _Evaluator, finalists: list[Candidate], duration: float
                 ) -> tuple[Candidate, Candidate, bool]:
    """The first finalist feasible over the full horizon (else the least violating).

    Returns ``(search candidate, full-horizon candidate, verified)``.
    """
    full = ev.evaluate_values([c.values for c in finalists], duration)
    for c, f in zip(finalists, full):
        if f.feasible:
            return c, f, True
    k = int(np.argmin([f.objective for f in full]))
    return finalists[k], full[k], False


def _verification(ev: _Evaluator, overrides: Mapping, duration: float,
                  speeds: Sequence[float]) -> list[dict]:
    """:func:`~ppfctl.analysis.verify.verify` of the best set on each road and speed (first seed)."""
    from ...simulation.simulate import simulate
    from ...analysis.verify import verify

    out = []
    seed = ev.problem.seeds[0]
    seen = set()
    for road, speed, s in ev.problem.cases(speeds=speeds):
        if (road, speed) in seen:
            continue
        seen.add((road, speed))
        spec = _spec("proposed", (road, speed, seed if road == "random" else 0), duration,
                     overrides) | {"kind": "verify"}
        rec = ev.log.get(spec)
        if rec is None:
            r = simulate(road, "proposed", speed_kmh=speed, duration=duration,
                         seed=spec["seed"] if road == "random" else None,
                         overrides=dict(overrides), **spec["options"])
            rep = verify(r)
            rec = ev.log.add(spec, {"road": road, "speed_kmh": speed, "seed": spec["seed"],
                                    "holds": rep.holds, "summary": r.summary(),
                                    "worst_funnel_ratio": r.worst_funnel_ratio,
                                    **rep.as_dict()})
            ev.n_simulated += 1
        else:
            ev.n_reused += 1
        out.append(rec)
    return out


def _mean_std(v: Sequence[float]) -> tuple[float, float]:
    a = np.array([math.nan if x is None else x for x in v], dtype=float)
    return float(np.mean(a)), float(np.std(a))


def _comparison(ev: _Evaluator, overrides: Mapping, duration: float,
                holdout: Sequence[int], speeds: Sequence[float], aim: float) -> dict:
    """Passive, paper, tuned and FAC on held-out roads: RMS, reductions, margins."""
    p = ev.problem
    cases = p.cases(holdout, speeds)
    sets = {"passive": ("passive", {}), "paper": ("proposed", {}),
            "tuned": ("proposed", overrides), "fac": ("fac", {})}
    specs = [_spec(ctrl, c, duration, ov) for ctrl, ov in sets.values() for c in cases]
    rows = ev.rows(specs)
    n = len(cases)
    by = {name: rows[i * n:(i + 1) * n] for i, name in enumerate(sets)}
    m = p.metric
    groups: dict = {}
    for i, c in enumerate(cases):
        groups.setdefault(_group(c), []).append(i)
    table = []
    for g, idx in groups.items():
        road, speed = g.split(" ")
        row = {"road": road, "speed_kmh": float(speed), "seeds": [cases[i][2] for i in idx]}
        base = [by["passive"][i][m] for i in idx]
        for name in sets:
            vals = [by[name][i].get(m) for i in idx]
            row[name] = _mean_std(vals)[0]
            row[f"{name}_std"] = _mean_std(vals)[1]
            if name != "passive":
                red = [math.nan if v is None else 1.0 - v / b for v, b in zip(vals, base)]
                row[f"{name}_reduction"] = float(np.mean(red))
                row[f"{name}_min_reduction"] = float(np.min(red))
                # the tuned set against its search limits too; every set against the aim's
                a = assess([by[name][i] for i in idx],
                           p.limits if name == "tuned" else STANDARD, duration)
                row[f"{name}_feasible"] = a["feasible"]
                row[f"{name}_completed"] = a["completed"]
                row[f"{name}_reason"] = a["reason"]
                if name == "tuned":
                    std = assess([by[name][i] for i in idx], STANDARD, duration)
                    row.update(tuned_worst=a["worst"], tuned_margin=a["margin"],
                               tuned_feasible_standard=std["feasible"],
                               tuned_reason_standard=std["reason"],
                               tuned_margin_standard=std["margin"])
        table.append(row)
    met = all(r["tuned_feasible_standard"] and r["tuned_min_reduction"] >= aim
              for r in table)
    binding = None
    if not met:  # the constraint closest to (or past) its limit stops the reduction
        margins: dict = {}
        for r in table:
            for k, v in r["tuned_margin_standard"].items():
                margins[k] = min(margins.get(k, math.inf), v)
        binding = min(margins, key=margins.get)
    return {"metric": m, "duration": duration, "holdout_seeds": list(holdout),
            "aim_reduction": aim, "aim_met": met, "binding": binding,
            "limits": p.to_dict()["limits"], "rows": table}


def _fmt(v: Any, spec: str = ".4f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def _comparison_md(cmp: dict) -> str:
    m = cmp["metric"]
    lines = [f"# Tuned controller against the paper's set, passive and FAC", "",
             f"{m} [m/s^2] over {cmp['duration']:g} s, mean over the held-out seeds "
             f"{cmp['holdout_seeds']} (not tuned on; the bump and sine roads are "
             "deterministic, so theirs is the tuning road). Reduction = mean over seeds "
             "of 1 - run / passive on the same road; min = the worst seed.", "",
             "| road | speed [km/h] | passive | paper | tuned | FAC | paper red. | "
             "tuned red. (min) | FAC red. |",
             "|---|---|---|---|---|---|---|---|---|"]
    def cell(r, name, text):  # a run that stopped early counts its simulated part only
        return text + ("" if r[f"{name}_completed"] else "*")

    def pct(v):
        return _fmt(100 * v, ".1f") + " %"

    for r in cmp["rows"]:
        lines.append(
            f"| {r['road']} | {r['speed_kmh']:g} | {_fmt(r['passive'])} | "
            f"{cell(r, 'paper', _fmt(r['paper']))} | {cell(r, 'tuned', _fmt(r['tuned']))} | "
            f"{cell(r, 'fac', _fmt(r['fac']))} | {cell(r, 'paper', pct(r['paper_reduction']))}"
            f" | {cell(r, 'tuned', pct(r['tuned_reduction']))} "
            f"({pct(r['tuned_min_reduction'])}) | {cell(r, 'fac', pct(r['fac_reduction']))} |")
    if not all(r[f"{n}_completed"] for r in cmp["rows"] for n in ("paper", "tuned", "fac")):
        lines += ["", "\\* some runs stopped before the horizon (a funnel breach, or Theorem "
                  "1's initial condition failed and nothing was simulated): the value covers "
                  "the simulated part only."]
    lim = cmp["limits"]
    names = list(cmp["rows"][0]["tuned_margin_standard"])
    lines += ["", "## Constraints of the tuned set on the held-out roads", "",
              "Worst value over the seeds, margin = 1 - worst / limit against the limits of "
              "the aim (tyre-load ratio 0.95, eq. 4; deflection 0.08 m, eq. 5; funnel ratio "
              "0.95; force 3000 N) and, in brackets, against the search's limits (tyre-load "
              f"{lim['tyre_load']:g}, deflection {lim['deflection']:g} m, funnel "
              f"{lim['funnel']:g}, force "
              f"{'none' if lim['force'] is None else format(lim['force'], 'g') + ' N'}).", "",
              "| road | speed [km/h] | " + " | ".join(names) + " | within the aim's limits |",
              "|---|---|" + "---|" * (len(names) + 1)]
    for r in cmp["rows"]:
        cells = [f"{_fmt(r['tuned_worst'].get(k, math.nan), '.4g')}: "
                 f"{_fmt(100 * r['tuned_margin_standard'][k], '.0f')} % "
                 f"({_fmt(100 * r['tuned_margin'].get(k, math.nan), '.0f')} %)" for k in names]
        ok = r["tuned_feasible_standard"]
        lines.append(f"| {r['road']} | {r['speed_kmh']:g} | " + " | ".join(cells) + " | "
                     + ("yes" if ok else f"no: {r['tuned_reason_standard']}") + " |")
    lines += ["", "## Paper set and FAC on the same roads (the aim's limits)", ""]
    for r in cmp["rows"]:
        for name in ("paper", "fac"):
            status = "keeps every limit" if r[f"{name}_feasible"] else r[f"{name}_reason"]
            lines.append(f"- {name}, {r['road']} {r['speed_kmh']:g} km/h: {status}")
    aim = 100 * cmp["aim_reduction"]
    lines += ["", "## Aim", ""]
    if cmp["aim_met"]:
        lines.append(f"Met: at least {aim:.0f} % reduction against passive on every held-out "
                     "seed at every speed, with every constraint within its limit.")
    else:
        lines.append(f"Not met: {aim:.0f} % reduction on every held-out seed with every "
                     f"constraint held. Binding constraint (smallest margin): "
                     f"{cmp['binding']}.")
    return "\n".join(lines) + "\n"


def _verification_md(reports: Sequence[dict], limits: Limits, duration: float) -> str:
    lines = ["# Verification of the tuned set", "",
             "`ppfctl.analysis.verify.verify` of one full-horizon run per road and speed (the first "
             "tuning seed): Theorem 1's initial conditions, the funnels, ride safety "
             "(eq. 4-5 against their physical limits 1 and z_max), Lemma 1 and local "
             "stability; then the tuning limits. Two checks of the paper's proof fail for "
             "every controller and are not tuning constraints: `lemma1` (Lemma 1's bound "
             "on the unsprung acceleration is of the order of 1e-4 m/s^2) and "
             "`u_dominates` (eq. 28 compares a force with a velocity).", ""]
    for rep in reports:
        s = rep["summary"]
        failed = [c["id"] for c in rep["conditions"] if not c["holds"]] + \
            [f"initial condition {c['step']}" for c in rep["initial_conditions"]
             if not c["holds"]]
        lines += [f"## {rep['road']} road, {rep['speed_kmh']:g} km/h, seed {rep['seed']}", "",
                  ("Every condition holds" if not failed else
                   "Fails: " + ", ".join(failed)) +
                  f"; {s['message']}; RMS acceleration {_fmt(s['rms_acc'])} m/s^2.", "",
                  "| condition | holds | worst | limit | margin | detail |",
                  "|---|---|---|---|---|---|"]
        for ic in rep["initial_conditions"]:
            lines.append(f"| initial condition {ic['step']} | {ic['holds']} | "
                         f"{_fmt(ic['rhs'], '.4g')} | {_fmt(ic['lhs'], '.4g')} | "
                         f"{_fmt(None if ic['rhs'] is None else ic['lhs'] - ic['rhs'], '.4g')}"
                         " | min(delta) rho0 > \\|e(0)\\| |")
        for c in rep["conditions"]:
            detail = c["detail"].replace("|", "\\|")  # a bar would split the table cell
            lines.append(f"| {c['id']} | {c['holds']} | {_fmt(c['worst'], '.4g')} | "
                         f"{_fmt(c['limit'], '.4g')} | {_fmt(c['margin'], '.4g')} | "
                         f"{detail} |")
        row = dict(s, worst_funnel_ratio=rep["worst_funnel_ratio"], scenario=rep["road"],
                   speed_kmh=rep["speed_kmh"], seed=rep["seed"])
        a = assess([row], limits, duration)
        lines += ["", "Tuning limits: " + ", ".join(
            f"{k} {_fmt(a['worst'][k], '.4g')} (margin {_fmt(100 * a['margin'][k], '.0f')} %)"
            for k in a["worst"]) + ".", ""]
    return "\n".join(lines)


def _write_candidates(path: str, cands: Sequence[Candidate]) -> None:
    groups = sorted({g for c in cands for g in c.rms})
    worst = CONSTRAINTS
    cols = (["index"] + [d.name for d in SPACE] + ["objective", "feasible", "reason"]
            + [f"rms {g}" for g in groups] + [f"worst {k}" for k in worst])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for c in cands:
            w.writerow([c.index] + [f"{c.values[d.name]:.6g}" for d in SPACE]
                       + [f"{c.objective:.6g}", c.feasible, c.assessment.get("reason", "")]
                       + [_fmt(c.rms.get(g), ".6g") for g in groups]
                       + [_fmt(c.assessment.get("worst", {}).get(k), ".6g") for k in worst])


def tune(problem: TuneProblem, out_dir: str | os.PathLike, *, budget: int = 200,
         seed: int = 0, popsize: int = 5, holdout: Sequence[int] = (100, 101, 102, 103, 104),
         verify_duration: float | None = None, verify_top: int = 3,
         compare_speeds: Sequence[float] | None = None, aim: float = 0.8,
         workers: int | None = None, scheduler: Any = None, progress: bool = True,
         command: str | None = None) -> TuneResult:
    """Search the proposed controller's gains and funnels; verify, compare and write the best.

    Parameters
    ----------
    problem : TuneProblem
        Roads, search horizon, metric, limits and search space.
    out_dir : path-like
        Results folder (created). Holds ``tune.json`` (the problem; a folder
        of another problem is refused), ``runs.jsonl`` (the resumable log),
        ``params.json``, ``verification.md``/``.json``, ``comparison.md``/
        ``.json``, ``candidates.csv`` and ``tradeoff.png``.
    budget : int
        Candidates to evaluate (>= 1): differential evolution with a
        population of ``min(budget, popsize * dimensions)`` (at least 5) for
        ``budget // population`` generations.
    seed : int
        Seed of the initial Latin hypercube and of differential evolution.
    popsize : int
        Population per searched dimension.
    holdout : sequence of int
        Random-road seeds of the comparison, disjoint from ``problem.seeds``.
    verify_duration : float, optional
        Horizon of the verification and comparison (default: the paper's, 50 s
        for the random road, 10 s for bump and sine).
    verify_top : int
        Feasible search candidates tried, best first, over the full horizon;
        the first that keeps every constraint there is the result.
    compare_speeds : sequence of float, optional
        Speeds of the verification and the comparison (default: the tuning
        speeds). Tuning on the extreme speeds and comparing on all saves
        time: the fraction of passive hardly depends on the speed, and the
        constraints bind at the highest.
    aim : float
        Reduction against passive (0.8 = 80 %) the comparison checks on every
        held-out seed and speed.
    workers, scheduler
        Local processes or a Dask scheduler (:func:`ppfctl.run_batch`).
    progress : bool
        Show a progress bar (tqdm, stderr).
    command : str, optional
        The command line, recorded in ``params.json``.

    Returns
    -------
    TuneResult

    Raises
    ------
    ValueError
        Bad arguments or an unusable folder -- before anything is written.

    Examples
    --------
    >>> import tempfile
    >>> from ppfctl.studies.tune.search import SearchSpace, TuneProblem, tune
    >>> prob = TuneProblem(speeds_kmh=(100,), seeds=(0,), duration=0.5,
    ...                    space=SearchSpace(fixed={"r": 1, "l": 1, "w1": 0.08,
    ...                                             "w2": 10, "w3": 100}))
    >>> res = tune(prob, tempfile.mkdtemp(), budget=5, holdout=(9,),
    ...            verify_duration=0.5, workers=1, progress=False)   # doctest: +SKIP
    >>> res.n_simulated > 0                                          # doctest: +SKIP
    True
    """
    t0 = time.perf_counter()
    out_dir = os.fspath(out_dir)
    for name, v, low in (("budget", budget, 1), ("popsize", popsize, 1),
                         ("verify_top", verify_top, 1), ("seed", seed, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            _fail(name, v, f"an integer >= {low}")
    if not (isinstance(aim, (int, float)) and 0 < aim < 1):
        _fail("aim", aim, "a fraction in (0, 1)")
    holdout, verify_duration = check_tune_args(problem, out_dir, holdout=holdout,
                                               verify_duration=verify_duration)
    compare_speeds = problem.speeds_kmh if compare_speeds is None else \
        TuneProblem(speeds_kmh=compare_speeds).speeds_kmh

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "tune.json"), "w") as fh:
        json.dump(problem.to_dict(), fh, indent=2)
    log = RunLog(os.path.join(out_dir, "runs.jsonl"))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=budget * len(problem.cases()), desc="tune", unit="run")
    ev = _Evaluator(problem, log, workers, scheduler, bar)
    _warm_up()
    try:
        _search(ev, budget, seed, popsize)
    finally:
        if bar is not None:
            bar.close()
    search_s = time.perf_counter() - t0
    ev.bar = None
    cands = list(ev.candidates)
    best, best_full, verified = _verify_best(ev, _finalists(cands, verify_top),
                                             verify_duration)
    reports = _verification(ev, best.overrides, verify_duration, compare_speeds)
    cmp = _comparison(ev, best.overrides, verify_duration, holdout, compare_speeds, aim)

    files = {n: os.path.join(out_dir, n) for n in (
        "params.json", "verification.md", "verification.json", "comparison.md",
        "comparison.json", "candidates.csv", "tradeoff.png", "runs.jsonl", "tune.json")}
    record = {"name": "tuned", "scenario": ",".join(problem.scenarios), "command": command,
              "overrides": best.overrides, "values": best.values,
              "objective_search": best.objective, "ratios_search": best.ratios,
              "full_horizon": {"duration": verify_duration, "feasible": best_full.feasible,
                               "ratios": best_full.ratios, "worst": best_full.assessment["worst"],
                               "reason": best_full.assessment["reason"]},
              "verified": verified, "problem": problem.to_dict(), "budget": budget,
              "holdout": list(holdout), "compare_speeds": list(compare_speeds),
              "seed": seed, "popsize": popsize, "candidates": len(cands),
              "feasible_candidates": sum(c.feasible for c in cands),
              "search_wall_time_s": search_s,
              "runs_simulated": ev.n_simulated, "runs_reused": ev.n_reused}
    with open(files["params.json"], "w") as fh:
        json.dump(record, fh, indent=2, default=_json_default)
    with open(files["verification.json"], "w") as fh:
        json.dump(reports, fh, indent=2, default=_json_default)
    with open(files["verification.md"], "w") as fh:
        fh.write(_verification_md(reports, problem.limits, verify_duration))
    with open(files["comparison.json"], "w") as fh:
        json.dump(cmp, fh, indent=2, default=_json_default)
    with open(files["comparison.md"], "w") as fh:
        fh.write(_comparison_md(cmp))
    _write_candidates(files["candidates.csv"], cands)
    from ...plotting.runs import plot_tradeoff

    plot_tradeoff(cands, best, problem, files["tradeoff.png"])
    return TuneResult(best, verified, cands, cmp, reports, ev.n_simulated, ev.n_reused,
                      time.perf_counter() - t0, files)


def _warm_up() -> None:
    """Load the compiled engine in this process, so forked workers inherit it."""
    from ...simulation.simulate import simulate

    simulate("random", "proposed", duration=1e-3)
