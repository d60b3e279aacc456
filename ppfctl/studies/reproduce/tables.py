"""The paper's tables of Sec. 4 side by side with ours: Tables 3 and 5 (RMS
values, passive and controlled) and Tables 4 and 6 (timing).

The paper's numbers come from ``ppfctl/data/paper_values.json`` and are used
only in :func:`compare`; every "ours" value is computed by a simulation (the
runs of :mod:`ppfctl.studies.reproduce.runs`).
"""
from __future__ import annotations

import json
import math
from importlib import resources
from typing import Callable, Iterable

import numpy as np

from ...loop.registry import get_controller
from . import PAPER_CONTROLLERS
from .runs import RunCache, RunRecord

__all__ = ["paper_values", "compare", "MATCH_TOLERANCE_PCT", "passive_table",
           "controller_table", "timing_table", "format_table"]

#: A computed value within this many percent of the paper's is a ``match``.
MATCH_TOLERANCE_PCT = 2.0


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
    >>> from ppfctl.studies.reproduce.tables import compare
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
    for ctrl in PAPER_CONTROLLERS:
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
    :func:`~ppfctl.studies.reproduce.report.reproduce`). These runs are asked for as ``timed``: in
    :func:`~ppfctl.studies.reproduce.report.reproduce` they run one after another in the main process once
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
        for ctrl in PAPER_CONTROLLERS:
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
