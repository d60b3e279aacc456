"""Reproduction of Sec. 4: runs, side-by-side tables against the paper, figures,
the readings grid and the report.

The paper's numbers come from ``ppfctl/data/paper_values.json`` and are used
only in :func:`compare`; every "ours" value is computed by a simulation.
:func:`reproduce` runs any subset of :data:`TARGETS` and writes ``report.md``,
``results.json`` and the figures; runs shared between targets (Table 3's are
Table 4's and Fig. 4's) are simulated once (:class:`RunCache`), on worker
processes, and only their outcome and the signals a figure draws are kept
(:class:`RunRecord`).
"""
from __future__ import annotations

import functools
import json
import math
import os
import shutil
from importlib import resources
from itertools import product
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from .metrics import METRIC_NAMES
from .registry import get_controller
from .simulate import TIMING_FIELDS, SimulationResult, resolve_scenario, simulate, warm_up
from .sweep import run_batch

__all__ = ["paper_values", "compare", "MATCH_TOLERANCE_PCT", "TARGETS", "RunCache",
           "RunRecord",
           "passive_table", "controller_table", "timing_table", "format_table",
           "READINGS", "readings_table", "format_readings", "GAIN_SCALES",
           "gain_sweep", "FAC_GRID", "FAC_LIMITS", "fac_tuning", "fac_sensitivity",
           "tracking_limit",
           "mass_sweep", "conclusion", "plan", "reproduce", "write_report"]

#: A computed value within this many percent of the paper's is a ``match``.
MATCH_TOLERANCE_PCT = 2.0

#: What ``ppfctl reproduce`` can regenerate (``all`` is every one, in this order).
TARGETS = ("table3", "table4", "table5", "table6", "fig4", "fig5", "fig6", "fig7",
           "fig8", "readings", "fac")

_SPEEDS_KEY = "speeds_kmh"
_RMS_TABLES = {"table3": False, "table5": True}        # value: disturbance on
_TIME_TABLES = {"table4": "table3", "table6": "table5"}  # timing of which runs


def paper_values() -> dict:
    """The published numbers of Tables 3-6 (for comparison only)."""
    text = resources.files("ppfctl").joinpath("data/paper_values.json").read_text()
    return json.loads(text)


def compare(paper: float, ours: float | None, reason: str = "") -> dict:
    """One side-by-side cell: paper | ours | delta % | status.

    ``status`` is ``"match"`` within :data:`MATCH_TOLERANCE_PCT`, otherwise
    ``"explained"`` when a `reason` is given, else ``"unexplained"``.

    Examples
    --------
    >>> from ppfctl.experiments import compare
    >>> compare(0.116, 0.1155)["status"]
    'match'
    >>> compare(0.024, 0.2, "xi3 breached its funnel")["status"]
    'explained'
    """
    if ours is None or not np.isfinite(ours):
        delta = None
    else:
        delta = 100.0 * (ours - paper) / paper
    if delta is not None and abs(delta) <= MATCH_TOLERANCE_PCT:
        status, reason = "match", ""
    else:
        status = "explained" if reason else "unexplained"
    return {"paper": paper, "ours": ours, "delta_pct": delta, "status": status,
            "reason": reason}


class RunRecord:
    """What the reproduction keeps of one run: its outcome, and the signals a figure draws.

    A full :class:`~ppfctl.simulate.SimulationResult` of a 50 s run holds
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


#: Rough CPU cost of one simulated second per controller (FAC with its default 5 sets).
_COST_PER_S = {"passive": 0.001, "proposed": 0.02, "fac": 0.05, "fac-ppf": 0.05}


def _expected_cost(key: tuple) -> float:
    """A run's expected cost, only to order the runs (the FAC's grows with its rules)."""
    road, controller, _, _, _, ov, duration, _ = key
    n_sets = dict(ov).get("fac.n_sets", 5)
    horizon = duration or (50.0 if road == "random" else 10.0)
    return horizon * _COST_PER_S.get(controller, 0.05) * (
        (n_sets / 5) ** 2 if get_controller(controller).kernel == "fac" else 1.0)


def _record_run(spec: dict) -> dict:
    """Simulate the run of a :class:`RunCache` key (a worker's task)."""
    road, controller, speed_kmh, seed, disturbance, ov, duration, options = spec["key"]
    r = simulate(road, controller, speed_kmh=speed_kmh, seed=seed, duration=duration,
                 disturbance=disturbance, overrides=dict(ov), **dict(options))
    return {"key": spec["key"], "record": RunRecord(r, spec["signals"])}


class RunCache:
    """Simulations shared between reproduction targets.

    Used in two passes by :func:`reproduce`: after :meth:`start_plan`,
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
        progress bar advances by the plan of :func:`plan`; a planned run's
        step is taken when it finishes.
    params : mapping, optional
        Controller overrides of every proposed run (``--params``, e.g.
        :func:`ppfctl.params.preset`); default: the printed sets.
    workers : int, optional
        Processes of :meth:`fetch_planned` (:func:`ppfctl.sweep.run_batch`;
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
        """The :class:`RunRecord` of :func:`~ppfctl.simulate.simulate` with these arguments.

        The cache's `params` apply to the proposed controller, under
        `overrides`; `signals` are kept in the record; `duration` overrides
        the cache's; a `timed` run of a plan runs alone (:meth:`fetch_planned`).
        """
        ov = (self.params if controller == "proposed" else {}) | dict(overrides or {})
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


def _breach_reason(r: RunRecord) -> str:
    fb = r.funnel_breach
    if fb and fb["time"] == 0.0 and not r.n_samples:
        return f"{fb['signal']}(0) violates Theorem 1's initial condition: nothing simulated"
    if fb:
        return (f"{fb['signal']} breached its funnel at t = {fb['time']:.3g} s; "
                "RMS over the run before it")
    return "" if r.completed else r.message


def _reason(controller: str, r: RunRecord) -> str:
    """Why a FAC or proposed value differs from the paper (report sections)."""
    if not r.completed:
        return _breach_reason(r) + " (§ Readings)"
    if get_controller(controller).kernel == "fac":
        return ("ref. [31]'s FLS and gains are unspecified (docs/readings.md, reading 11): a standard FLS "
                "with the best gains of a grid tracks the reference almost perfectly "
                "(§ FAC: tracking limit)")
    return "the printed controller completes but differs: see § Readings"


def passive_table(table: str, seeds: Iterable[int] = range(10), seed: int = 0,
                  duration: float | None = None,
                  progress: Callable[[], None] | None = None,
                  runs: RunCache | None = None) -> list[dict]:
    """The passive column of Table 3 (``"table3"``) or Table 5 (``"table5"``).

    Parameters
    ----------
    table : {"table3", "table5"}
        Table 5 adds the sprung-mass disturbance (read as an acceleration).
    seeds : iterable of int
        Extra seeds for the seed-to-seed spread (mean and standard deviation
        reported beside the main value); empty to skip.
    seed : int
        The seed of the reported value (the same noise at every speed).
    duration : float, optional
        Horizon; default the paper's 50 s (ignored when `runs` is given).
    progress : callable, optional
        Called once per finished run (ignored when `runs` is given).
    runs : RunCache, optional
        Shared runs.

    Returns
    -------
    list of dict
        One row per speed: ``speed_kmh, controller, paper, ours, delta_pct,
        status, reason, seed, seed_mean, seed_std, n_seeds``.
    """
    if table not in _RMS_TABLES:
        raise ValueError(f"table = {table!r} is invalid: must be 'table3' or 'table5'")
    runs = runs or RunCache(duration, progress)
    ref = paper_values()[table]
    seeds = [s for s in seeds if s != seed]
    rows = []
    for v, paper in zip(ref[_SPEEDS_KEY], ref["passive"]):
        def rms(s):
            return runs.get("random", "passive", v, s, _RMS_TABLES[table]).metrics["rms_acc"]
        ours = rms(seed)
        spread = [ours] + [rms(s) for s in seeds]
        row = {"speed_kmh": v, "controller": "passive"} | compare(paper, ours)
        row.update(seed=seed, seed_mean=float(np.mean(spread)),
                   seed_std=float(np.std(spread, ddof=1)) if len(spread) > 1 else 0.0,
                   n_seeds=len(spread))
        rows.append(row)
    return rows


def _run_record(r: RunRecord) -> dict:
    """What a row says about a run besides its value."""
    fb = r.funnel_breach
    return {"completed": r.completed, "t_end": r.t_end,
            "breach_signal": fb["signal"] if fb else None,
            "breach_time": fb["time"] if fb else None,
            "max_force": r.metrics["max_force"],
            "max_tyre_load_ratio": r.metrics["max_tyre_load_ratio"]}


def controller_table(table: str, runs: RunCache, seeds: Iterable[int] = range(10),
                     seed: int = 0) -> list[dict]:
    """Table 3 or 5 with all three columns: passive, FAC and proposed.

    The FAC and proposed rows carry the run's outcome (``completed``,
    ``breach_signal``, ``breach_time``, ``max_force``, ``max_tyre_load_ratio``)
    and, when they differ from the paper, the reason.
    """
    rows = passive_table(table, seeds, seed, runs=runs)
    ref = paper_values()[table]
    for ctrl in ("fac", "proposed"):
        for v, paper in zip(ref[_SPEEDS_KEY], ref[ctrl]):
            r = runs.get("random", ctrl, v, seed, _RMS_TABLES[table])
            row = {"speed_kmh": v, "controller": ctrl}
            row |= compare(paper, r.metrics["rms_acc"], _reason(ctrl, r))
            row |= _run_record(r) | {"seed": seed}
            rows.append(row)
    return rows


def timing_table(table: str, runs: RunCache, seed: int = 0) -> list[dict]:
    """Table 4 or 6: time per run of the FAC and the proposed controller.

    ``ours`` is the run's ``engine_cpu_time_s``: the CPU time of the
    integration alone, with numba's compiled code already loaded (its
    compilation or cache load is reported apart, ``compile_time_s`` of
    :func:`reproduce`). These runs are asked for as ``timed``: in
    :func:`reproduce` they run one after another in the main process once
    the worker processes are done (on a two-core machine, two runs at once
    were measured 5-30 % slower each, in CPU time too). CPU time rather than wall time, which
    would count whatever else shares the cores; the wall time of the
    integration is in ``engine_time_s``. Our times (compiled engine, this
    machine) are not the paper's MATLAB times, so each row is ``explained``;
    the comparable figure is the FAC/proposed ratio, per simulated second
    and per right-hand-side evaluation (a proposed run that breaches ends
    early), in the ``fac/proposed`` rows beside the paper's ratio.
    """
    if table not in _TIME_TABLES:
        raise ValueError(f"table = {table!r} is invalid: must be 'table4' or 'table6'")
    ref = paper_values()[table]
    dist = _RMS_TABLES[_TIME_TABLES[table]]
    rows = []
    why = ("CPU time of the compiled engine (numba, loaded beforehand) on this machine "
           "vs the paper's MATLAB; compare the FAC/proposed ratio")
    for i, v in enumerate(ref[_SPEEDS_KEY]):
        cost = {}
        for ctrl in ("fac", "proposed"):
            r = runs.get("random", ctrl, v, seed, dist, timed=True)
            cpu = r.metrics["engine_cpu_time_s"]
            span = max(r.t_end, 1e-12)
            nfev = r.stats.get("rhs_evaluations") or 0
            cost[ctrl] = (cpu / span, cpu / nfev if nfev else math.nan, r.n_states)
            rows.append({"speed_kmh": v, "controller": ctrl}
                        | compare(ref[ctrl][i], cpu, why)
                        | {"simulated_s": r.t_end, "s_per_simulated_s": cpu / span,
                           "rhs_evaluations": nfev, "completed": r.completed,
                           "engine_time_s": r.metrics["engine_time_s"]})
        paper_ratio = ref["fac"][i] / ref["proposed"][i]
        ratio = cost["fac"][0] / cost["proposed"][0]
        rows.append({"speed_kmh": v, "controller": "fac/proposed"}
                    | compare(paper_ratio, ratio,
                              "per simulated second; both loops are stiff and run with "
                              "Radau, whose cost per evaluation grows with the state "
                              f"({cost['fac'][2]} FAC states, {cost['proposed'][2]} "
                              "proposed: the per-evaluation ratio); the control laws "
                              "alone differ by about 4x (benchmarks/)")
                    | {"per_evaluation_ratio": cost["fac"][1] / cost["proposed"][1]})
    return rows


def _fmt(v, spec=".4g"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def format_table(name: str, rows: list[dict]) -> str:
    """A Markdown table of side-by-side rows."""
    title = paper_values()[name]["title"]
    lines = [f"### {name}: {title}", "",
             "| V [km/h] | controller | paper | ours | Δ % | status | seeds mean ± std (n) | reason |",
             "|---:|---|---:|---:|---:|---|---|---|"]
    for r in rows:
        spread = (f"{r['seed_mean']:.4g} ± {r['seed_std']:.2g} ({r['n_seeds']})"
                  if r.get("n_seeds", 0) > 1 else "-")
        lines.append(f"| {r['speed_kmh']} | {r['controller']} | {_fmt(r['paper'])} | "
                     f"{_fmt(r['ours'])} | {_fmt(r['delta_pct'], '+.2f')} | {r['status']} | "
                     f"{spread} | {r['reason']} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# The readings grid of the proposed controller
# --------------------------------------------------------------------------
#: The grid of readings for the proposed controller (one factor at a time from
#: the printed baseline): (name, description, parameter overrides, simulate options).
READINGS = (
    ("baseline", "as printed: u2 of eq. (16), eps of eq. (12), n_z = 1e-4, n_x = 3, Radau",
     {}, {}),
    ("u2-remark4", "u2 = -k2 eps2 (Remark 4, eq. 28)", {"controller.u2_form": "remark4"}, {}),
    ("eps-exact", "eps = exact inverse of eq. (11) (1/2 of eq. 12)",
     {"controller.transform": "exact"}, {}),
    ("reference-road", "the road acceleration, not the unsprung mass's, drives the "
     "reference (eq. 8)", {"reference.base": "road"}, {}),
    ("n_z-iso", "n_z = 0.011 1/m (the usual ISO 8608 cut-off)", {"road.n_z": 0.011}, {}),
    ("n_x-1", "n_x = 1 joint", {"reference.n_x": 1.0}, {}),
    ("rk4-1ms", "fixed-step RK4, h = 1 ms (a Simulink user's run)", {},
     {"method": "rk4", "h": 1e-3}),
    ("euler-1ms", "fixed-step Euler, h = 1 ms", {}, {"method": "euler", "h": 1e-3}),
    ("ode23s-default", "Rosenbrock 2(3) at MATLAB's default tolerances (1e-3, 1e-6)", {},
     {"method": "ros23", "rtol": 1e-3, "atol": 1e-6}),
    ("saturation-1.5kN", "actuator force limited to 1.5 kN",
     {"controller.u_max": 1500.0}, {}),
)


def _stability(overrides: Mapping[str, Any], controller: str = "proposed") -> tuple:
    """``(max Re lambda, its frequency [Hz], damping ratio)`` of the loop linearised at rest."""
    return _stability_of(tuple(sorted(overrides.items())), controller)


@functools.lru_cache(maxsize=None)  # reproduce's planning pass asks for them too
def _stability_of(overrides: tuple, controller: str) -> tuple:
    from .verify import least_stable_mode

    ev, _ = least_stable_mode(controller, resolve_scenario("random", overrides=dict(overrides)))
    return ev.real, abs(ev.imag) / (2 * math.pi), (-ev.real / abs(ev) if ev else math.nan)


def readings_table(readings=READINGS, duration: float | None = None,
                   progress: Callable[[], None] | None = None,
                   runs: RunCache | None = None) -> list[dict]:
    """Table 3's proposed column under each reading, with what each run does.

    Returns one row per reading and speed: ``reading, speed_kmh, paper, ours``
    (RMS acceleration over the simulated span), ``delta_pct, status, reason,
    completed, breach_signal, breach_time, min_funnel_margin`` (1 - max
    :math:`|\\xi_i|/\\delta`), ``max_force, max_tyre_load_ratio`` and the
    closed loop's linearised ``max_real_eig`` with its ``mode_hz``.
    """
    runs = runs or RunCache(duration, progress)
    ref = paper_values()["table3"]
    rows = []
    for name, _, ov, kw in readings:
        worst, hz, _ = _stability(ov)
        for v, paper in zip(ref[_SPEEDS_KEY], ref["proposed"]):
            r = runs.get("random", "proposed", v, None, False, ov, **kw)
            row = {"reading": name, "speed_kmh": v, "controller": "proposed"}
            row |= compare(paper, r.metrics["rms_acc"], _breach_reason(r))
            if r.completed and row["status"] != "match":
                # evidence against this reading: it runs, and gives other numbers
                row["status"] = "explained"
                row["reason"] = "completes, but the RMS differs: not the paper's reading"
            row |= _run_record(r)
            row.update(min_funnel_margin=1.0 - r.worst_funnel_ratio, max_real_eig=worst,
                       mode_hz=hz)
            rows.append(row)
    return rows


def format_readings(rows: list[dict], readings=READINGS) -> str:
    """Markdown of :func:`readings_table`."""
    desc = {n: d for n, d, _, _ in readings}
    lines = ["### readings: the proposed controller of Table 3 under each reading", "",
             "| reading | V [km/h] | paper | ours | Δ % | status | completes | breach "
             "| min funnel margin | max force [N] | max tyre-load ratio | max Re λ [1/s] "
             "(mode) |",
             "|---|---:|---:|---:|---:|---|---|---|---:|---:|---:|---|"]
    for r in rows:
        breach = f"{r['breach_signal']} at {r['breach_time']:.3f} s" if r["breach_signal"] \
            else "-"
        lines.append(
            f"| {r['reading']} | {r['speed_kmh']} | {_fmt(r['paper'])} | {_fmt(r['ours'])} | "
            f"{_fmt(r['delta_pct'], '+.1f')} | {r['status']} | {r['completed']} | {breach} | "
            f"{r['min_funnel_margin']:.2e} | {_fmt(r['max_force'])} | "
            f"{_fmt(r['max_tyre_load_ratio'])} | {r['max_real_eig']:+.3f} "
            f"({r['mode_hz']:.3g} Hz) |")
    lines += ["", "Readings:"] + [f"- `{n}`: {d}" for n, d in desc.items()]
    return "\n".join(lines) + "\n"


#: Scale factors of each gain in :func:`gain_sweep`.
GAIN_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)


def gain_sweep(scales: Iterable[float] = GAIN_SCALES,
               progress: Callable[[], None] | None = None) -> list[dict]:
    """How the least stable mode of the linearised proposed loop moves with each gain.

    One gain of the random-road set (k1, k2, k3) scaled at a time; each row:
    ``gain, scale, value, max_real_eig, mode_hz, damping``.
    """
    base = resolve_scenario("random").controller
    rows = []
    for gain, s in product(("k1", "k2", "k3"), scales):
        value = getattr(base, gain) * s
        worst, hz, zeta = _stability({f"controller.{gain}": value})
        rows.append({"gain": gain, "scale": s, "value": value, "max_real_eig": worst,
                     "mode_hz": hz, "damping": zeta})
        if progress:
            progress()
    return rows


def _format_gain_sweep(rows: list[dict]) -> str:
    lines = ["### readings: the least stable mode vs each gain (random-road set, "
             "linearised at rest)", "",
             "| gain | × | value | max Re λ [1/s] | mode [Hz] | damping ratio |",
             "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['gain']} | {r['scale']:g} | {r['value']:.4g} | "
                     f"{r['max_real_eig']:+.4g} | {r['mode_hz']:.3g} | {r['damping']:+.3g} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# The FAC comparator: its tuning grid and sensitivity
# --------------------------------------------------------------------------
#: The grid from which :class:`~ppfctl.params.FACParams`' defaults were chosen.
FAC_GRID = {"fac.lambda1": (0.3, 1.0, 3.0), "fac.lambda2": (100.0, 1000.0, 3000.0, 1e4),
            "fac.gamma": (1e2, 1e3, 1e4), "fac.fls_inputs": ("tracking", "suspension")}
#: Ride-safety margins a tuned candidate must keep (stated with the grid on the reproducibility page, § FAC).
FAC_LIMITS = {"max_tyre_load_ratio": 0.95, "max_deflection": 0.08}
_FAC_TUNE = {"speed_kmh": 100.0, "seed": 1, "duration": 20.0}


def fac_tuning(grid: Mapping[str, Iterable] = FAC_GRID,
               progress: Callable[[], None] | None = None,
               duration: float = _FAC_TUNE["duration"],
               runs: RunCache | None = None) -> list[dict]:
    """Every FAC candidate of `grid` on the tuning road, best first.

    The tuning road is the random road at 100 km/h with seed 1 (not the
    reported seed 0) over `duration` (20 s). A candidate is ``feasible`` when
    the run completes within :data:`FAC_LIMITS`; rows are sorted feasible
    first, then by RMS acceleration. `progress` is called once per candidate
    (ignored when the runs come from `runs`).
    """
    runs = runs or RunCache(progress=progress)
    keys = list(grid)
    rows = []
    for values in product(*(grid[k] for k in keys)):
        ov = dict(zip(keys, values))
        r = runs.get("random", "fac", _FAC_TUNE["speed_kmh"], _FAC_TUNE["seed"], False, ov,
                     duration=duration)
        m = r.metrics
        feasible = r.completed and all(m[k] <= lim for k, lim in FAC_LIMITS.items())
        rows.append(ov | {"rms_acc": m["rms_acc"], "feasible": bool(feasible),
                          "max_tyre_load_ratio": m["max_tyre_load_ratio"],
                          "max_deflection": m["max_deflection"], "max_force": m["max_force"]})
    return sorted(rows, key=lambda r: (not r["feasible"], r["rms_acc"]))


#: One factor at a time around the defaults in :func:`fac_sensitivity`.
FAC_SENSITIVITY = {"fac.n_sets": (3, 5, 7, 9), "fac.gamma": (1e2, 1e3, 1e4),
                   "fac.lambda2": (100.0, 1000.0, 3000.0, 1e4)}


def fac_sensitivity(runs: RunCache, speed_kmh: float = 100.0, seed: int = 0,
                    factors: Mapping[str, Iterable] = FAC_SENSITIVITY) -> list[dict]:
    """How the FAC/passive and FAC/proposed comparison moves with rules and gains.

    Each row: ``key, value, rms_acc, rate_passive`` (FAC RMS / passive RMS),
    ``rate_proposed`` (FAC RMS / proposed RMS over the proposed run's span),
    ``completed, max_tyre_load_ratio``.
    """
    passive = runs.get("random", "passive", speed_kmh, seed).metrics["rms_acc"]
    proposed = runs.get("random", "proposed", speed_kmh, seed).metrics["rms_acc"]
    rows = []
    for key, values in factors.items():
        for v in values:
            r = runs.get("random", "fac", speed_kmh, seed, False, {key: v})
            rms = r.metrics["rms_acc"]
            rows.append({"key": key, "value": v, "rms_acc": rms,
                         "rate_passive": rms / passive, "rate_proposed": rms / proposed,
                         "completed": r.completed,
                         "max_tyre_load_ratio": r.metrics["max_tyre_load_ratio"]})
    return rows


def tracking_limit(result: SimulationResult | RunRecord) -> float:
    """RMS of the reference model's absolute acceleration :math:`-(f+g)/M` along a run.

    `result` has the signals ``y1`` and ``y2``.

    A controller that tracked the reference perfectly (:math:`z_1 = y_1`)
    would give the sprung mass exactly this acceleration (eq. 8 with
    :math:`\\ddot z_s = \\ddot z_u + \\ddot y_1`): the floor of every tracking
    controller on that road.
    """
    from .closedloop import loop_params
    from .metrics import rms
    from .reference import R_M, pack_reference, reference_forces

    p = pack_reference(loop_params(result.controller, result.scenario))
    acc = np.array([-sum(reference_forces(a, b, p)[:2]) / p[R_M]
                    for a, b in zip(result.outputs["y1"], result.outputs["y2"])])
    return rms(acc, result.time)


def _format_fac(tuning: list[dict], sensitivity: list[dict], limit: dict) -> str:
    from .params import FACParams

    d = FACParams()
    best = tuning[0]
    default = {"fac.lambda1": d.lambda1, "fac.lambda2": d.lambda2, "fac.gamma": d.gamma,
               "fac.fls_inputs": d.fls_inputs}
    same = all(best[k] == v for k, v in default.items())
    n_feasible = sum(r["feasible"] for r in tuning)
    lines = ["### FAC: the comparator's tuning grid and sensitivity", "",
             "Grid " + ", ".join(f"`{k}` ∈ {{{', '.join(map(str, v))}}}"
                                 for k, v in FAC_GRID.items()) +
             f" on the random road at {_FAC_TUNE['speed_kmh']:g} km/h, seed "
             f"{_FAC_TUNE['seed']}, {_FAC_TUNE['duration']:g} s; feasible: completes with "
             + ", ".join(f"{k} ≤ {v}" for k, v in FAC_LIMITS.items())
             + f" ({n_feasible} of {len(tuning)}). The best feasible candidate is "
             + ", ".join(f"`{k}={best[k]}`" for k in default)
             + f" (RMS {best['rms_acc']:.4g} m/s²); the defaults of `FACParams` are "
             + ("this candidate." if same else "NOT this candidate: update them."),
             "", "| λ1 | λ2 | γ | FLS inputs | RMS [m/s²] | feasible | tyre-load | "
             "deflection [m] | max force [N] |", "|---:|---:|---:|---|---:|---|---:|---:|---:|"]
    for r in tuning[:10]:
        lines.append(f"| {r['fac.lambda1']:g} | {r['fac.lambda2']:g} | {r['fac.gamma']:g} | "
                     f"{r['fac.fls_inputs']} | {r['rms_acc']:.4g} | {r['feasible']} | "
                     f"{r['max_tyre_load_ratio']:.3f} | {r['max_deflection']:.4f} | "
                     f"{r['max_force']:.4g} |")
    lines += ["", f"(best 10 of {len(tuning)}; all in `results.json`)", "",
              f"Perfect tracking would give the sprung mass the reference's own "
              f"acceleration: its RMS along the default FAC's run (100 km/h, seed 0) is "
              f"{limit['reference_rms']:.4g} m/s², the FAC's {limit['fac_rms']:.4g}.", "",
              "Sensitivity at 100 km/h, seed 0, one factor at a time around the defaults "
              "(rates: FAC RMS over passive RMS and over the proposed run's RMS):", "",
              "| parameter | value | RMS [m/s²] | FAC/passive | FAC/proposed | completes "
              "| tyre-load |", "|---|---:|---:|---:|---:|---|---:|"]
    for r in sensitivity:
        lines.append(f"| `{r['key']}` | {r['value']:g} | {_fmt(r['rms_acc'])} | "
                     f"{_fmt(r['rate_passive'], '.3f')} | {_fmt(r['rate_proposed'], '.3f')} | "
                     f"{r['completed']} | {_fmt(r['max_tyre_load_ratio'], '.3f')} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------
#: Sprung masses of Fig. 6 [kg] (controllers keep the nominal 240 kg).
FIG6_MASSES = tuple(range(210, 271, 10))
_CONTROLLERS3 = ("passive", "fac", "proposed")


def mass_sweep(runs: RunCache, masses: Iterable[float] = FIG6_MASSES,
               speed_kmh: float = 100.0, seed: int = 0) -> list[dict]:
    """Fig. 6: RMS acceleration vs the plant's sprung mass, controllers at 240 kg."""
    rows = []
    for m in masses:
        row = {"m_s": m}
        for ctrl in _CONTROLLERS3:
            ov = {"plant.m_s": float(m), "controller.m_s_nominal": 240.0}
            r = runs.get("random", ctrl, speed_kmh, seed, False, ov)
            row[ctrl] = r.metrics["rms_acc"]
            row[f"{ctrl}_completed"] = r.completed
        rows.append(row)
    return rows


#: The signals each figure draws (kept in its runs' records).
_FIGURE_SIGNALS = {"fig4": ("zs_ddot",), "fig5": ("tyre_load_ratio", "z1"),
                   "fig7": ("x1", "x2", "y1", "z1"), "fig8": ("x1", "x2", "y1", "z1")}


def _figures(target: str, runs: RunCache, out_dir: str, seed: int
             ) -> tuple[str, Any, Callable[[], Any]]:
    """One figure target: the PNG's name, its data for the JSON and the call
    that draws it (a picklable partial, for a worker process)."""
    from . import plotting

    path = os.path.join(out_dir, f"{target}.png")
    signals = _FIGURE_SIGNALS.get(target, ())
    if target in ("fig4", "fig5"):
        res = [runs.get("random", c, 100.0, seed, signals=signals) for c in _CONTROLLERS3]
        panels = (("zs_ddot", "sprung acc. [m/s$^2$]"),) if target == "fig4" else \
            (("tyre_load_ratio", "tyre-load ratio"), ("z1", "deflection $z_1$ [m]"))
        title = ("Fig. 4: sprung-mass acceleration, 100 km/h" if target == "fig4" else
                 "Fig. 5: tyre-load ratio and suspension deflection, 100 km/h")
        data = [{"controller": r.controller} | _run_record(r) for r in res]
        draw = functools.partial(plotting.plot_runs, res, list(_CONTROLLERS3), path,
                                 title=title, panels=panels)
    elif target == "fig6":
        data = mass_sweep(runs, seed=seed)
        draw = functools.partial(plotting.plot_mass_sweep, data, path)
    else:
        road = "bump" if target == "fig7" else "sine"
        cases = [("passive", {}, "passive"), ("fac", {}, "FAC"),
                 ("proposed", {}, "proposed (printed set)"),
                 ("proposed", {"controller.ppf2.rho0": 2.0}, "proposed, ρ20 = 2 (IC holds)")]
        res = [runs.get(road, c, overrides=ov, signals=signals) for c, ov, _ in cases]
        data = [{"case": lab} | _run_record(r) for (_, _, lab), r in zip(cases, res)]
        draw = functools.partial(plotting.plot_tracking, res, [lab for _, _, lab in cases],
                                 path, title=f"Fig. {target[-1]}: {road} road")
    return path, data, draw


def _draw(spec: dict) -> dict:
    """Draw one figure of :func:`_figures` (a worker's task)."""
    spec["draw"]()
    return {}


# --------------------------------------------------------------------------
# The whole reproduction
# --------------------------------------------------------------------------
def plan(targets: Iterable[str], seeds: int) -> int:
    """Number of progress steps :func:`reproduce` takes for `targets`."""
    n_fac = int(np.prod([len(v) for v in FAC_GRID.values()]))
    steps = {"table3": 4 * (seeds + 2), "table5": 4 * (seeds + 2), "table4": 8,
             "table6": 8, "fig4": 3, "fig5": 3, "fig6": 3 * len(FIG6_MASSES),
             "fig7": 4, "fig8": 4,
             "readings": 4 * len(READINGS) + 3 * len(GAIN_SCALES),
             "fac": n_fac + 3 + sum(len(v) for v in FAC_SENSITIVITY.values())}
    return sum(steps[t] for t in targets)


def _check_targets(targets: Iterable[str]) -> list[str]:
    targets = list(targets) or ["all"]
    for t in targets:
        if t not in TARGETS + ("all",):
            raise ValueError(f"target {t!r} is invalid: must be one of "
                             + ", ".join(TARGETS + ("all",)))
    return list(TARGETS) if "all" in targets else [t for t in TARGETS if t in targets]


def reproduce(targets: Iterable[str] = ("all",), out_dir: str | os.PathLike = "ppfctl-reproduction",
              seeds: int = 10, duration: float | None = None,
              progress: Callable[[], None] | None = None,
              docs_dir: str | os.PathLike | None = None,
              params: Mapping[str, Any] | None = None, workers: int | None = None) -> dict:
    """Regenerate Sec. 4: tables, figures, readings, FAC study, report.

    Parameters
    ----------
    targets : iterable of str
        Any of :data:`TARGETS`, or ``"all"``.
    out_dir : path-like
        Folder for ``report.md``, ``results.json`` and the figures (created).
    seeds : int
        Seeds of the passive seed-to-seed spread (>= 1).
    duration : float, optional
        Horizon of every run (default: the paper's).
    progress : callable, optional
        Called once per step of :func:`plan`.
    docs_dir : path-like, optional
        Also write the report as ``reproducibility.md`` there, its figures
        under ``reproduction/``.
    params : mapping, optional
        Controller overrides for the proposed runs of the tables and figures
        (``ppfctl reproduce --params tuned``); the readings grid and the gain
        sweep always study the printed set.
    workers : int, optional
        Processes the runs are simulated on (default: the usable cores; 1
        runs them in this process, one after another). The results are the
        same, bit for bit, but for the measured times.

    Returns
    -------
    dict
        The JSON-ready results: per table a list of rows (``speed_kmh,
        controller, paper, ours, delta_pct, status, reason, ...``), per
        figure its data, ``readings``, ``gain_sweep``, ``fac_tuning``,
        ``fac_sensitivity``, ``conclusion`` and ``compile_time_s`` (per
        controller, numba's compilation or cache load of its engine, paid
        once in this process before any run; the worker processes are forked
        after it and time warm code).

    Notes
    -----
    Two passes over the targets: the first only collects the runs they ask
    for (and the linearisations, computed then), which are simulated on
    `workers` processes (:func:`ppfctl.sweep.run_batch`), but for the runs
    of Tables 4 and 6, which run afterwards in this process, alone (their
    times are reported); the second pass builds the tables and figures from
    them in target order. Only each run's :class:`RunRecord` is kept.
    """
    targets = _check_targets(targets)
    if not (isinstance(seeds, (int, np.integer)) and seeds >= 1):
        raise ValueError(f"seeds = {seeds!r} is invalid: must be an integer >= 1")
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    compile_s = warm_up()
    runs = RunCache(duration, progress, params, workers)
    # readings are one-factor changes of the printed set, whatever --params says
    printed = RunCache(duration, progress, workers=workers) if params else runs
    caches = [runs] if printed is runs else [runs, printed]
    for cache in caches:
        cache.start_plan()
    _build(targets, runs, printed, seeds, out_dir, duration)
    for cache in caches:
        cache.fetch_planned()
    results, figures, draws = _build(targets, runs, printed, seeds, out_dir, duration)
    run_batch([{"draw": d} for d in draws], workers=workers, runner=_draw)
    results["compile_time_s"] = compile_s
    if params:
        results["params"] = dict(params)
    results["conclusion"] = conclusion(results)
    write_report(out_dir, results, figures)
    if docs_dir is not None:
        write_report(docs_dir, results, figures, name="reproducibility.md",
                     fig_dir="reproduction", write_json=False, frontier_link="frontier.md")
    return results


def _build(targets: list[str], runs: RunCache, printed: RunCache, seeds: int, out_dir: str,
           duration: float | None, seed: int = 0) -> tuple[dict, dict, list]:
    """The results, figure paths and figure-drawing calls of `targets` from `runs`
    (`printed`: the readings')."""
    results: dict = {}
    figures: dict = {}
    draws: list = []
    for t in targets:
        if t in _RMS_TABLES:
            results[t] = controller_table(t, runs, range(seeds), seed)
        elif t in _TIME_TABLES:
            results[t] = timing_table(t, runs, seed)
        elif t.startswith("fig"):
            figures[t], results[t], draw = _figures(t, runs, out_dir, seed)
            draws.append(draw)
        elif t == "readings":
            results["readings"] = readings_table(runs=printed)
            results["gain_sweep"] = gain_sweep(progress=runs.tick)
        elif t == "fac":
            results["fac_tuning"] = fac_tuning(
                runs=runs, duration=min(duration or math.inf, _FAC_TUNE["duration"]))
            results["fac_sensitivity"] = fac_sensitivity(runs)
            fac = runs.get("random", "fac", 100.0, seed, signals=("y1", "y2"))
            if not runs.planning:
                results["fac_limit"] = {"reference_rms": tracking_limit(fac),
                                        "fac_rms": fac.metrics["rms_acc"]}
    return results, figures, draws


def conclusion(results: Mapping[str, Any]) -> list[str]:
    """The findings, as sentences computed from `results` (whatever targets ran)."""
    out = []
    t3 = results.get("table3")
    if t3:
        p = [r for r in t3 if r["controller"] == "passive"]
        out.append("Passive Table 3: " + ", ".join(
            f"{r['ours']:.4g} vs {r['paper']:.4g} ({r['delta_pct']:+.2f} %)" for r in p)
            + f"; {sum(r['status'] == 'match' for r in p)} of {len(p)} rows match.")
        pr = [r for r in t3 if r["controller"] == "proposed"]
        breaches = [f"{r['breach_signal']} at {r['breach_time']:.3g} s ({r['speed_kmh']} km/h)"
                    for r in pr if r["breach_signal"]]
        if breaches:
            out.append("The printed proposed controller does not complete a 50 s run on the "
                       "random road: " + ", ".join(breaches) + "; the RMS before the breach "
                       "is " + ", ".join(f"{r['ours']:.3g}" for r in pr)
                       + " m/s² against the paper's " + ", ".join(f"{r['paper']:.3g}" for r in pr)
                       + ".")
        fac = [r for r in t3 if r["controller"] == "fac"]
        red = [100 * (1 - f["ours"] / q["ours"]) for f, q in zip(fac, p)]
        red_paper = [100 * (1 - f["paper"] / q["paper"]) for f, q in zip(fac, p)]
        out.append("The FAC (standard FLS, tuned on another seed) reduces the passive RMS by "
                   + ", ".join(f"{x:.0f} %" for x in red) + " (paper: "
                   + ", ".join(f"{x:.0f} %" for x in red_paper) + ").")
    lim = results.get("fac_limit")
    if lim:
        out.append(f"Perfect tracking of the bioinspired reference would give "
                   f"{lim['reference_rms']:.3g} m/s² at 100 km/h (seed 0); the tuned FAC "
                   f"reaches {lim['fac_rms']:.3g}: the reference model is a far better "
                   "isolator than either published column shows.")
    rd = results.get("readings")
    if rd:
        names = sorted({r["reading"] for r in rd})
        full = [n for n in names if all(r["status"] == "match" for r in rd if r["reading"] == n)]
        done = [n for n in names if all(r["completed"] for r in rd if r["reading"] == n)]
        base = [r for r in rd if r["reading"] == "baseline"][0]
        out.append(f"Linearised at rest, the printed loop's least stable mode is "
                   f"{base['max_real_eig']:+.3g} 1/s at {base['mode_hz']:.3g} Hz"
                   + (" (unstable)." if base["max_real_eig"] > 0 else "."))
        out.append("Readings that reproduce the Proposed column at every speed: "
                   + (", ".join(full) if full else "none") + "; readings whose runs all "
                   "complete: " + (", ".join(done) if done else "none") + ".")
    for fig in ("fig7", "fig8"):
        rows = results.get(fig)
        if rows:
            printed = rows[2]
            if printed["breach_time"] == 0.0 and not printed["completed"]:
                out.append(f"{'Bump' if fig == 'fig7' else 'Sine'} road: the printed set "
                           f"violates Theorem 1's initial condition ({printed['breach_signal']}"
                           "(0) outside its funnel); with ρ20 = 2 the run "
                           + (f"breaches {rows[3]['breach_signal']} at "
                              f"{rows[3]['breach_time']:.3g} s." if rows[3]["breach_signal"]
                              else "completes."))
    if t3 or rd:
        out.append("Unexplained: the published Proposed and FAC columns; no reading of the "
                   "grid gives them (see docs/readings.md and docs/errata.md).")
    return out


def _format_timing(name: str, rows: list[dict]) -> str:
    title = paper_values()[name]["title"]
    lines = [f"### {name}: {title}", "",
             "| V [km/h] | controller | paper | ours | Δ % | status | simulated [s] | "
             "per simulated s | per-evaluation ratio | reason |",
             "|---:|---|---:|---:|---:|---|---:|---:|---:|---|"]
    for r in rows:
        lines.append(
            f"| {r['speed_kmh']} | {r['controller']} | {_fmt(r['paper'])} | {_fmt(r['ours'])} "
            f"| {_fmt(r['delta_pct'], '+.1f')} | {r['status']} | {_fmt(r.get('simulated_s'))} "
            f"| {_fmt(r.get('s_per_simulated_s'))} | {_fmt(r.get('per_evaluation_ratio'))} "
            f"| {r['reason']} |")
    return "\n".join(lines) + "\n"


def _format_fig6(rows: list[dict]) -> str:
    lines = ["| m_s [kg] | passive | FAC | proposed | FAC rate | proposed rate |",
             "|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['m_s']} | {r['passive']:.4g} | {r['fac']:.4g} | "
                     f"{_fmt(r['proposed'])} | {r['fac'] / r['passive']:.3f} | "
                     f"{_fmt((r['proposed'] or math.nan) / r['passive'], '.3f')}"
                     f"{'' if r['proposed_completed'] else ' (breach)'} |")
    return "\n".join(lines) + "\n"


_FIG_TEXT = {
    "fig4": "Fig. 4: sprung-mass acceleration at 100 km/h (a run that breaches ends there, "
            "marked).",
    "fig5": "Fig. 5: tyre-load ratio and suspension deflection at 100 km/h.",
    "fig6": "Fig. 6: RMS acceleration vs sprung mass at 100 km/h (controllers at the "
            "nominal 240 kg) and the rates relative to passive.",
    "fig7": "Fig. 7: bump road: x1, x2 and the tracking error z1 - y1 with the funnel of "
            "step 1.",
    "fig8": "Fig. 8: sinusoidal road: x1, x2 and the tracking error with the funnel.",
}


def write_report(out_dir: str | os.PathLike, results: Mapping[str, Any],
                 figures: Mapping[str, str] | None = None, name: str = "report.md",
                 fig_dir: str = "", write_json: bool = True,
                 frontier_link: str = "docs/frontier.md") -> str:
    """Write the Markdown report (and ``results.json``) into `out_dir`.

    Parameters
    ----------
    out_dir : path-like
        Destination folder (created).
    results : mapping
        What :func:`reproduce` returns.
    figures : mapping, optional
        Target -> PNG path; copied into ``out_dir/fig_dir`` when that differs.
    name : str
        File name of the report.
    fig_dir : str
        Sub-folder of the figures, relative to the report.
    write_json : bool
        Also write ``results.json``.
    frontier_link : str
        Link to the docs page *How good is it?* (``ppfctl frontier``), relative
        to the report.

    Returns
    -------
    str
        The report's path.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(os.path.join(out_dir, fig_dir), exist_ok=True)
    published = paper_values()
    parts = ["# Reproduction of Hu et al., Sec. 4", "",
             "Generated by `ppfctl reproduce`; every number below is computed, the "
             "paper's come from `ppfctl/data/paper_values.json`. Readings: Table 1 in "
             "the row-pair reading; eq. (56) with V in m/s and unit-variance noise held "
             "0.01 s, the same sequence (seed 0) at every speed; Table 5's disturbance as "
             "a sprung-mass acceleration; the FAC with the FLS of `FACParams`.", ""]
    if results.get("params"):
        parts += ["The proposed controller's runs of the tables and figures use the "
                  "parameter overrides `" + json.dumps(results["params"]) + "` (--params), "
                  "not the printed sets; the readings and the gain sweep use the printed "
                  "set.", ""]
    if results.get("conclusion"):
        parts += ["## Conclusion", ""] + [f"- {c}" for c in results["conclusion"]] + [""]
    parts += [f"How far each controller is from the best that any active suspension can do "
              f"on this car and road, beside skyhook, groundhook and LQR baselines: "
              f"[How good is it?]({frontier_link}) (`ppfctl frontier`).", ""]
    parts += ["## Tables", ""]
    for t in ("table3", "table4", "table5", "table6"):
        if t in results and t in published:
            parts.append(format_table(t, results[t]) if t in _RMS_TABLES
                         else _format_timing(t, results[t]))
    if any(t in results for t in _TIME_TABLES) and results.get("compile_time_s"):
        parts += ["Times of Tables 4 and 6: CPU time of the integration alone, numba's "
                  "code already loaded, each run alone after the parallel runs (the wall "
                  "time, `engine_time_s` in `results.json`, would count whatever else "
                  "shares the cores). Compilation or cache load, "
                  "once per process before any run: " + ", ".join(
                      f"{c} {v:.3g} s" for c, v in results["compile_time_s"].items())
                  + " (a controller sharing an earlier one's compiled engine takes ~0 s).",
                  ""]
    figures = figures or {}
    if figures:
        parts += ["## Figures", ""]
    for t, src in figures.items():
        dst = os.path.join(out_dir, fig_dir, os.path.basename(src))
        if os.path.abspath(src) != os.path.abspath(dst):
            shutil.copyfile(src, dst)
        rel = "/".join(p for p in (fig_dir, os.path.basename(src)) if p)
        parts += [f"### {t}", "", _FIG_TEXT[t], "", f"![{t}]({rel})", ""]
        if t == "fig6":
            parts.append(_format_fig6(results[t]))
    if "readings" in results:
        parts += ["## Readings", "", format_readings(results["readings"]),
                  _format_gain_sweep(results["gain_sweep"])]
    if "fac_tuning" in results:
        parts += ["## FAC", "", _format_fac(results["fac_tuning"], results["fac_sensitivity"],
                                            results["fac_limit"])]
    path = os.path.join(out_dir, name)
    with open(path, "w") as fh:
        fh.write("\n".join(parts))
    if write_json:
        with open(os.path.join(out_dir, "results.json"), "w") as fh:
            json.dump(results, fh, indent=2, default=_json_default)
    return path


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.bool_):
        return bool(v)
    raise TypeError(f"{type(v).__name__} is not JSON serialisable")
