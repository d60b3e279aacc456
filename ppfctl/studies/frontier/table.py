"""The table of ``ppfctl frontier``: per speed and controller the seeds' summary
and the distance to the frontier, written as CSV, JSON and Markdown.
"""
from __future__ import annotations

import csv
import json
import math
import os
from typing import Mapping, Sequence

import numpy as np

from ...analysis.frontier import Front, frontier_at
from . import RMS_TYRE

__all__ = ["TABLE_COLUMNS", "frontier_distance", "study_table", "write_table", "format_table"]

#: Columns of :func:`study_table`.
TABLE_COLUMNS = ("speed_kmh", "controller", "runs", "completed", "rms_acc", "rms_acc_min",
                 "rms_acc_max", "reduction_pct", "peak_tyre_ratio", "rms_tyre_ratio",
                 "peak_deflection_m", "peak_force_n", "frontier_rms_acc", "frontier_ratio",
                 "frontier_position")


def frontier_distance(front: Front, rms_acc: float, rms_tyre: float
                      ) -> tuple[float | None, float | None, str]:
    """A controller's distance to the frontier at its own RMS tyre load.

    Parameters
    ----------
    front : Front
        The speed's front.
    rms_acc, rms_tyre : float
        The controller's RMS acceleration [m/s^2] and RMS dynamic tyre-load ratio.

    Returns
    -------
    tuple
        ``(frontier RMS acceleration, ratio rms_acc / it, position)``.
        ``position`` is ``"within"`` the front's range of tyre loads
        (:func:`ppfctl.analysis.frontier.frontier_at`); ``"above"`` it: no design of
        the sweep needs that much tyre load, the front's last point (its
        lowest acceleration) is the reference and the ratio a lower bound of
        the distance; or ``"below"`` it: no design of the sweep holds the
        tyre load that low within its limits, and there is no ratio (None).

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import Front
    >>> from ppfctl.studies.frontier.table import frontier_distance
    >>> f = Front(100.0, np.array([0.1, 0.2]), np.array([0.2, 0.1]), np.zeros(2),
    ...           np.zeros(2), ({}, {}), {"rms_acc": 0.26}, "plant")
    >>> ref, ratio, where = frontier_distance(f, 0.3, 0.15)
    >>> round(ref, 12), round(ratio, 12), where
    (0.15, 2.0, 'within')
    >>> frontier_distance(f, 0.3, 0.05)
    (None, None, 'below')
    """
    lo, hi = float(front.rms_tyre[0]), float(front.rms_tyre[-1])
    if not math.isfinite(rms_tyre) or rms_tyre < lo:
        return None, None, "below"
    if rms_tyre > hi:
        ref, where = float(front.rms_acc[-1]), "above"
    else:
        ref, where = frontier_at(front, rms_tyre), "within"
    return ref, rms_acc / ref, where


def _values(rows: Sequence[dict], key: str) -> np.ndarray:
    return np.array([r[key] for r in rows if r[key] is not None], dtype=float)


def study_table(rows: Sequence[dict], fronts: Mapping[float, Front],
                controllers: Sequence[str] | None = None) -> list[dict]:
    """Per speed and controller: the seeds' summary and the distance to the frontier.

    Parameters
    ----------
    rows : sequence of dict
        Run rows (``results.csv``: ``controller`` is the label).
    fronts : mapping
        ``{speed_kmh: Front}``.
    controllers : sequence of str, optional
        Order of the controllers (default: as they first appear in `rows`).

    Returns
    -------
    list of dict
        :data:`TABLE_COLUMNS`: ``runs`` and ``completed`` counts; ``rms_acc``
        mean (and the seeds' min and max) [m/s^2]; ``reduction_pct``
        :math:`100(1 - \\overline{a}/\\overline{a}_{passive})` (None without
        passive runs); ``peak_tyre_ratio``, ``peak_deflection_m`` and
        ``peak_force_n`` the largest over the seeds; ``rms_tyre_ratio`` the
        mean; ``frontier_rms_acc``, ``frontier_ratio`` and
        ``frontier_position`` of :func:`frontier_distance`.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import Front
    >>> from ppfctl.studies.frontier.table import study_table
    >>> f = Front(100.0, np.array([0.1, 0.2]), np.array([0.2, 0.1]), np.zeros(2),
    ...           np.zeros(2), ({}, {}), {"rms_acc": 0.26}, "plant")
    >>> run = dict(speed_kmh=100.0, completed=True, max_tyre_load_ratio=0.5,
    ...            max_deflection=0.01, max_force=100.0)
    >>> rows = [dict(run, controller="passive", rms_acc=0.4, rms_tyre_load_ratio=0.25),
    ...         dict(run, controller="x", rms_acc=0.3, rms_tyre_load_ratio=0.15)]
    >>> t = study_table(rows, {100.0: f})
    >>> round(t[1]["reduction_pct"], 9), round(t[1]["frontier_ratio"], 9)
    (25.0, 2.0)
    >>> t[0]["frontier_position"]
    'above'
    """
    order = list(dict.fromkeys(controllers or [r["controller"] for r in rows]))
    out = []
    for v in sorted({float(r["speed_kmh"]) for r in rows}):
        at_v = [r for r in rows if float(r["speed_kmh"]) == v]
        passive = _values([r for r in at_v if r["controller"] == "passive"], "rms_acc")
        for c in order:
            rs = [r for r in at_v if r["controller"] == c]
            if not rs:
                continue
            acc, tyre = _values(rs, "rms_acc"), _values(rs, RMS_TYRE)
            mean_acc = float(np.mean(acc)) if acc.size else math.nan
            mean_tyre = float(np.mean(tyre)) if tyre.size else math.nan
            ref, ratio, where = frontier_distance(fronts[v], mean_acc, mean_tyre)

            def peak(key):
                x = _values(rs, key)
                return float(np.max(x)) if x.size else None

            out.append({
                "speed_kmh": v, "controller": c, "runs": len(rs),
                "completed": sum(bool(r["completed"]) for r in rs),
                "rms_acc": mean_acc,
                "rms_acc_min": float(np.min(acc)) if acc.size else None,
                "rms_acc_max": float(np.max(acc)) if acc.size else None,
                "reduction_pct": (100.0 * (1.0 - mean_acc / float(np.mean(passive)))
                                  if passive.size else None),
                "peak_tyre_ratio": peak("max_tyre_load_ratio"), "rms_tyre_ratio": mean_tyre,
                "peak_deflection_m": peak("max_deflection"), "peak_force_n": peak("max_force"),
                "frontier_rms_acc": ref, "frontier_ratio": ratio, "frontier_position": where})
    return out


def write_table(table: Sequence[dict], out_dir: str | os.PathLike) -> dict:
    """Write `table` as ``table.csv``, ``table.json`` and ``table.md``; their paths."""
    out_dir = os.fspath(out_dir)
    files = {n: os.path.join(out_dir, n) for n in ("table.csv", "table.json", "table.md")}
    with open(files["table.csv"], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TABLE_COLUMNS)
        w.writeheader()
        w.writerows(table)
    with open(files["table.json"], "w") as fh:
        json.dump(list(table), fh, indent=1)
    with open(files["table.md"], "w") as fh:
        fh.write(format_table(table))
    return files


def _f(v, spec: str) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def format_table(table: Sequence[dict], speed_kmh: float | None = None) -> str:
    """Markdown of :func:`study_table` (one speed, or every speed with a column for it).

    Examples
    --------
    >>> from ppfctl.studies.frontier.table import format_table
    >>> row = dict(speed_kmh=100.0, controller="x", runs=2, completed=1, rms_acc=0.1,
    ...            reduction_pct=60.0, peak_tyre_ratio=0.7, rms_tyre_ratio=0.2,
    ...            peak_deflection_m=0.03, peak_force_n=1500.0, frontier_rms_acc=0.05,
    ...            frontier_ratio=2.0, frontier_position="above")
    >>> format_table([row], 100.0).splitlines()[2]
    '| x | 1 / 2 | 0.1 | 60.0 % | 0.700 | 0.200 | 30.0 | 1500 | 0.05 | ≥ 2.00 |'
    """
    rows = [r for r in table if speed_kmh is None or r["speed_kmh"] == float(speed_kmh)]
    lead = "" if speed_kmh is not None else "| V [km/h] "
    lines = [lead + "| controller | completed / runs | RMS acc. [m/s²] | reduction vs passive "
             "| peak tyre-load ratio | RMS tyre-load ratio | peak deflection [mm] "
             "| peak force [N] | frontier RMS acc. [m/s²] | distance to frontier |",
             ("" if speed_kmh is not None else "|---:") + "|---|---:|---:|---:|---:|---:|---:"
             "|---:|---:|---:|"]
    for r in rows:
        ratio = {"within": _f(r["frontier_ratio"], ".2f"),
                 "above": "≥ " + _f(r["frontier_ratio"], ".2f"),
                 "below": "below the front"}[r["frontier_position"]]
        defl = None if r["peak_deflection_m"] is None else 1e3 * r["peak_deflection_m"]
        lines.append(
            ("" if speed_kmh is not None else f"| {r['speed_kmh']:g} ")
            + f"| {r['controller']} | {r['completed']} / {r['runs']} | {_f(r['rms_acc'], '.4g')} "
            f"| {_f(r['reduction_pct'], '.1f')} % | {_f(r['peak_tyre_ratio'], '.3f')} "
            f"| {_f(r['rms_tyre_ratio'], '.3f')} | {_f(defl, '.1f')} "
            f"| {_f(r['peak_force_n'], '.0f')} | {_f(r['frontier_rms_acc'], '.4g')} | {ratio} |")
    return "\n".join(lines) + "\n"
