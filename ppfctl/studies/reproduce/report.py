"""The whole reproduction: :func:`reproduce` runs any subset of
:data:`~ppfctl.studies.reproduce.TARGETS` and :func:`write_report` writes
``report.md``, ``results.json`` and the figures.
"""
from __future__ import annotations

import json
import math
import os
import shutil
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from . import FAC, PASSIVE, PROPOSED, TARGETS
from ...simulation.simulate import warm_up
from ..records import json_default
from ..sweep import run_batch
from .figures import FIG6_MASSES, _draw, _figures, _road_figure_cases
from .readings import (FAC_GRID, FAC_SENSITIVITY, GAIN_SCALES, READINGS, _FAC_TUNE,
                       _format_fac, _format_gain_sweep, fac_sensitivity, fac_tuning,
                       format_readings, gain_sweep, readings_table, tracking_limit)
from .runs import RunCache
from .tables import (_RMS_TABLES, _TIME_TABLES, _fmt, controller_table, format_table,
                     paper_values, timing_table)

__all__ = ["conclusion", "plan", "reproduce", "write_report"]


# --------------------------------------------------------------------------
# The whole reproduction
# --------------------------------------------------------------------------
def plan(targets: Iterable[str], seeds: int, params: bool = False) -> int:
    """Number of progress steps :func:`reproduce` takes for `targets` (`params`:
    with ``--params``)."""
    n_fac = int(np.prod([len(v) for v in FAC_GRID.values()]))
    n_road = len(_road_figure_cases(params))
    steps = {"table3": 4 * (seeds + 2), "table5": 4 * (seeds + 2), "table4": 8,
             "table6": 8, "fig4": 3, "fig5": 3, "fig6": 3 * len(FIG6_MASSES),
             "fig7": n_road, "fig8": n_road,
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
        Any of :data:`~ppfctl.studies.reproduce.TARGETS`, or ``"all"``.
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
    `workers` processes (:func:`ppfctl.studies.sweep.run_batch`), but for the runs
    of Tables 4 and 6, which run afterwards in this process, alone (their
    times are reported); the second pass builds the tables and figures from
    them in target order. Only each run's :class:`~ppfctl.studies.reproduce.runs.RunRecord` is kept.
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
            figures[t], results[t], draw = _figures(t, runs, printed, out_dir, seed)
            draws.append(draw)
        elif t == "readings":
            results["readings"] = readings_table(runs=printed)
            results["gain_sweep"] = gain_sweep(progress=runs.tick)
        elif t == FAC:  # the FAC's own section, a target named after it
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
        p = [r for r in t3 if r["controller"] == PASSIVE]
        out.append("Passive Table 3: " + ", ".join(
            f"{r['ours']:.4g} vs {r['paper']:.4g} ({r['delta_pct']:+.2f} %)" for r in p)
            + f"; {sum(r['status'] == 'match' for r in p)} of {len(p)} rows match.")
        pr = [r for r in t3 if r["controller"] == PROPOSED]
        breaches = [f"{r['breach_signal']} at {r['breach_time']:.3g} s ({r['speed_kmh']} km/h)"
                    for r in pr if r["breach_signal"]]
        if breaches:
            out.append("The printed proposed controller does not complete a 50 s run on the "
                       "random road: " + ", ".join(breaches) + "; the RMS before the breach "
                       "is " + ", ".join(f"{r['ours']:.3g}" for r in pr)
                       + " m/s² against the paper's " + ", ".join(f"{r['paper']:.3g}" for r in pr)
                       + ".")
        fac = [r for r in t3 if r["controller"] == FAC]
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
            out.append(f"{'Bump' if fig == 'fig7' else 'Sine'} road: "
                       + _road_outcomes(rows) + ".")
    if t3 or rd:
        out.append("Unexplained: the published Proposed and FAC columns; no reading of the "
                   "grid gives them (see docs/readings.md and docs/errata.md).")
    return out


def _road_outcomes(rows: list[dict]) -> str:
    """What each case of a Fig. 7-8 row list did, against the passive car."""
    passive = next((r for r in rows if r["controller"] == PASSIVE), None)
    parts = []
    for r in rows:
        if r is passive:
            continue
        if not r["completed"] and r["breach_time"] == 0.0:
            what = (f"violates Theorem 1's initial condition ({r['breach_signal']}(0) outside "
                    "its funnel)")
        elif r["breach_signal"]:
            what = f"breaches {r['breach_signal']} at {r['breach_time']:.3g} s"
        elif not r["completed"]:
            what = f"stops at {r['t_end']:.3g} s"
        else:
            what = f"completes, RMS acceleration {r['rms_acc']:.3g} m/s²"
            if passive and passive["completed"]:
                ratio = r["rms_acc"] / passive["rms_acc"]
                what += (f" ({100 * (1 - ratio):.0f} % below passive)" if ratio < 1 else
                         f" ({ratio:.3g} times passive)")
            what += f", peak tyre-load ratio {r['max_tyre_load_ratio']:.3g}"
        parts.append(f"{r['case']} {what}")
    return "; ".join(parts)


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
    "fig7": "Fig. 7: bump road: x1, x2 and the tracking error z1 - y1 with the step-1 "
            "funnel of each proposed set that ran.",
    "fig8": "Fig. 8: sinusoidal road: x1, x2 and the tracking error with the step-1 funnel "
            "of each proposed set that ran.",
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
            json.dump(results, fh, indent=2, default=json_default)
    return path
