"""Reproduction of Sec. 4: runs, side-by-side tables against the paper, report.

The paper's numbers come from ``ppfctl/data/paper_values.json`` and are used
only in :func:`compare`; every "ours" value is computed by a simulation.
"""
from __future__ import annotations

import json
import os
from importlib import resources
from typing import Callable, Iterable

import numpy as np

from .simulate import simulate

__all__ = ["paper_values", "compare", "passive_table", "MATCH_TOLERANCE_PCT",
           "format_table", "write_report"]

#: A computed value within this many percent of the paper's is a ``match``.
MATCH_TOLERANCE_PCT = 2.0


def paper_values() -> dict:
    """The published numbers of Tables 3-6 (for comparison only)."""
    text = resources.files("ppfctl").joinpath("data/paper_values.json").read_text()
    return json.loads(text)


def compare(paper: float, ours: float | None, reason: str = "") -> dict:
    """One side-by-side cell: paper | ours | delta % | status.

    ``status`` is ``"match"`` within :data:`MATCH_TOLERANCE_PCT`, otherwise
    ``"explained"`` when a `reason` is given, else ``"unexplained"``.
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


def passive_table(table: str, seeds: Iterable[int] = range(10), seed: int = 0,
                  duration: float | None = None,
                  progress: Callable[[], None] | None = None) -> list[dict]:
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
        Horizon; default the paper's 50 s.
    progress : callable, optional
        Called once per finished run.

    Returns
    -------
    list of dict
        One row per speed: ``speed_kmh, controller, paper, ours, delta_pct,
        status, reason, seed, seed_mean, seed_std, n_seeds``.
    """
    if table not in ("table3", "table5"):
        raise ValueError(f"table = {table!r} is invalid: must be 'table3' or 'table5'")
    ref = paper_values()[table]
    seeds = [s for s in seeds if s != seed]
    rows = []
    for v, paper in zip(ref["speeds_kmh"], ref["passive"]):
        def run(s):
            r = simulate("random", "passive", speed_kmh=v, seed=s, duration=duration,
                         disturbance=(table == "table5"))
            if progress:
                progress()
            return r.metrics["rms_acc"]
        ours = run(seed)
        spread = [ours] + [run(s) for s in seeds]
        row = {"speed_kmh": v, "controller": "passive"} | compare(paper, ours)
        row.update(seed=seed, seed_mean=float(np.mean(spread)),
                   seed_std=float(np.std(spread, ddof=1)) if len(spread) > 1 else 0.0,
                   n_seeds=len(spread))
        rows.append(row)
    return rows


def _fmt(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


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


def write_report(out_dir: str | os.PathLike, tables: dict[str, list[dict]],
                 readings: str) -> str:
    """Write ``report.md`` and ``results.json`` into `out_dir`; return the report path."""
    out_dir = os.fspath(out_dir)
    parts = ["# ppfctl reproduction of Hu et al., Sec. 4", "", readings, ""]
    for name, rows in tables.items():
        parts.append(format_table(name, rows))
    path = os.path.join(out_dir, "report.md")
    with open(path, "w") as fh:
        fh.write("\n".join(parts))
    with open(os.path.join(out_dir, "results.json"), "w") as fh:
        json.dump(tables, fh, indent=2)
    return path
