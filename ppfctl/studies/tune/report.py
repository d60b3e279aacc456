"""The verification and comparison of the best candidate of ``ppfctl tune``, and
the report files that record them.

The comparison puts the tuned set beside the tuned controller's own set
before tuning (keyed ``"paper"``: the printed set for the proposed
controller, the spec's defaults for another), the reference the objective
divides by (:data:`~ppfctl.studies.tune.objective.REFERENCE`) and the paper's
comparator (``COMPARED``).
"""
from __future__ import annotations

import csv
import math
from typing import Any, Mapping, Sequence

import numpy as np

from .objective import (CONSTRAINTS, REFERENCE, Candidate, Limits, STANDARD, _Evaluator,
                        _group, _spec, assess)

#: The paper's comparator, run beside every tuned set on the held-out roads.
COMPARED = "fac"


def _verification(ev: _Evaluator, overrides: Mapping, duration: float,
                  speeds: Sequence[float]) -> list[dict]:
    """:func:`~ppfctl.analysis.verify.verify` of the best set on each road and speed (first seed)."""
    from ...simulation.simulate import simulate
    from ...analysis.verify import verify

    out = []
    seed = ev.problem.seeds[0]
    ctrl = ev.problem.controller_name
    seen = set()
    for road, speed, s in ev.problem.cases(speeds=speeds):
        if (road, speed) in seen:
            continue
        seen.add((road, speed))
        spec = _spec(ctrl, (road, speed, seed if road == "random" else 0), duration,
                     overrides) | {"kind": "verify"}
        rec = ev.log.get(spec)
        if rec is None:
            r = simulate(road, ctrl, speed_kmh=speed, duration=duration,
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
    """Passive, untuned, tuned and FAC on held-out roads: RMS, reductions, margins."""
    p = ev.problem
    cases = p.cases(holdout, speeds)
    ctrl = p.controller_name
    sets = {"passive": (REFERENCE, {}), "paper": (ctrl, {}), "tuned": (ctrl, overrides),
            "fac": (COMPARED, {})}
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
            if sets[name][0] != REFERENCE:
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
            "controller": ctrl, "untuned": list(p.space.untuned),
            "aim_reduction": aim, "aim_met": met, "binding": binding,
            "limits": p.to_dict()["limits"], "rows": table}


def _fmt(v: Any, spec: str = ".4f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def _comparison_md(cmp: dict) -> str:
    m = cmp["metric"]
    label, described = cmp["untuned"]
    lines = [f"# Tuned controller against {described}, passive and FAC", "",
             f"{m} [m/s^2] over {cmp['duration']:g} s, mean over the held-out seeds "
             f"{cmp['holdout_seeds']} (not tuned on; the bump and sine roads are "
             "deterministic, so theirs is the tuning road). Reduction = mean over seeds "
             "of 1 - run / passive on the same road; min = the worst seed.", "",
             f"| road | speed [km/h] | passive | {label} | tuned | FAC | {label} red. | "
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
    lines += ["", f"## {label.capitalize()} set and FAC on the same roads (the aim's limits)",
              ""]
    for r in cmp["rows"]:
        for name, shown in (("paper", label), ("fac", "fac")):
            status = "keeps every limit" if r[f"{name}_feasible"] else r[f"{name}_reason"]
            lines.append(f"- {shown}, {r['road']} {r['speed_kmh']:g} km/h: {status}")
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
    names = list(cands[0].values) if cands else []
    cols = (["index"] + names + ["objective", "feasible", "reason"]
            + [f"rms {g}" for g in groups] + [f"worst {k}" for k in worst])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for c in cands:
            w.writerow([c.index] + [f"{c.values[n]:.6g}" for n in names]
                       + [f"{c.objective:.6g}", c.feasible, c.assessment.get("reason", "")]
                       + [_fmt(c.rms.get(g), ".6g") for g in groups]
                       + [_fmt(c.assessment.get("worst", {}).get(k), ".6g") for k in worst])
