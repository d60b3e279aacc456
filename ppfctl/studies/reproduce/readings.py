"""What the paper leaves open, measured: the readings grid of the proposed
controller (one run per reading of the paper), its gain sweep, and the FAC
comparator's tuning and sensitivity.
"""
from __future__ import annotations

import functools
import math
from itertools import product
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from ...simulation.result import SimulationResult
from ...simulation.simulate import resolve_scenario
from .runs import RunCache, RunRecord
from .tables import _SPEEDS_KEY, _breach_reason, _fmt, _run_record, compare, paper_values

__all__ = ["READINGS", "readings_table", "format_readings", "GAIN_SCALES", "gain_sweep",
           "FAC_GRID", "FAC_LIMITS", "fac_tuning", "fac_sensitivity", "tracking_limit"]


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
    from ...analysis.verify import least_stable_mode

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
#: The grid from which :class:`~ppfctl.params.model.FACParams`' defaults were chosen.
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
    from ...loop.closedloop import loop_params
    from ...analysis.signals import rms
    from ...blocks.reference import R_M, pack_reference, reference_forces

    p = pack_reference(loop_params(result.controller, result.scenario))
    acc = np.array([-sum(reference_forces(a, b, p)[:2]) / p[R_M]
                    for a, b in zip(result.outputs["y1"], result.outputs["y2"])])
    return rms(acc, result.time)


def _format_fac(tuning: list[dict], sensitivity: list[dict], limit: dict) -> str:
    from ...params.model import FACParams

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
