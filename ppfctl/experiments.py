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
           "format_table", "write_report", "READINGS", "readings_table",
           "format_readings"]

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
                 readings: str, extra: list[str] = ()) -> str:
    """Write ``report.md`` and ``results.json`` into `out_dir`; return the report path.

    `extra` holds further Markdown sections (the readings grid).
    """
    out_dir = os.fspath(out_dir)
    parts = ["# ppfctl reproduction of Hu et al., Sec. 4", "", readings, ""]
    published = paper_values()
    for name, rows in tables.items():
        if name in published:
            parts.append(format_table(name, rows))
    parts.extend(extra)
    path = os.path.join(out_dir, "report.md")
    with open(path, "w") as fh:
        fh.write("\n".join(parts))
    with open(os.path.join(out_dir, "results.json"), "w") as fh:
        json.dump(tables, fh, indent=2)
    return path


#: The grid of readings for the proposed controller (one factor at a time from
#: the printed baseline): (name, description, parameter overrides, simulate options).
READINGS = (
    ("baseline", "as printed: u2 of eq. (16), eps of eq. (12), n_z = 1e-4, n_x = 3, Radau",
     {}, {}),
    ("u2-remark4", "u2 = -k2 eps2 (Remark 4, eq. 28)", {"controller.u2_form": "remark4"}, {}),
    ("eps-exact", "eps = exact inverse of eq. (11) (1/2 of eq. 12)",
     {"controller.transform": "exact"}, {}),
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


def readings_table(readings=READINGS, duration: float | None = None,
                   progress: Callable[[], None] | None = None) -> list[dict]:
    """Table 3's proposed column under each reading, with what each run does.

    Returns one row per reading and speed: ``reading, speed_kmh, paper, ours``
    (RMS acceleration over the simulated span), ``delta_pct, status, reason,
    completed, breach_signal, breach_time, min_funnel_margin`` (1 - max
    :math:`|\\xi_i|/\\delta`), ``max_force, max_tyre_load_ratio`` and the
    closed loop's linearised ``max_real_eig`` with its ``mode_hz``.
    """
    from .simulate import resolve_scenario
    from .verify import local_stability

    ref = paper_values()["table3"]
    rows = []
    for name, _, ov, kw in readings:
        stab = local_stability("proposed", resolve_scenario("random", overrides=ov))
        mode_hz = float(stab.detail.split("mode at ")[1].split(" Hz")[0])
        for v, paper in zip(ref["speeds_kmh"], ref["proposed"]):
            r = simulate("random", "proposed", speed_kmh=v, duration=duration,
                         overrides=ov, **kw)
            if progress:
                progress()
            fb = r.funnel_breach
            row = {"reading": name, "speed_kmh": v, "controller": "proposed"}
            if fb:
                row |= compare(paper, r.metrics["rms_acc"],
                               f"{fb['signal']} breached its funnel at t = {fb['time']:.3g} s;"
                               " RMS over the run before it")
            else:
                row |= compare(paper, r.metrics["rms_acc"])
                if not r.completed:  # a numerical failure explains nothing
                    row.update(status="unexplained", reason=r.message)
            row.update(completed=r.completed, breach_signal=fb["signal"] if fb else None,
                       breach_time=fb["time"] if fb else None,
                       min_funnel_margin=1.0 - r.worst_funnel_ratio,
                       max_force=r.metrics["max_force"],
                       max_tyre_load_ratio=r.metrics["max_tyre_load_ratio"],
                       max_real_eig=stab.worst, mode_hz=mode_hz)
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
