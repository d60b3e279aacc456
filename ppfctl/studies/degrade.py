"""How the paper's controllers degrade when realised digitally.

:func:`degradation` runs the random-road case of Sec. 4.1 (100 km/h, 50 s,
seed 0) for the proposed controller with the paper's parameter set, the tuned
preset when the project ships one (``ppfctl.params.presets.preset("tuned")``), and the
FAC, under each of :data:`CONDITIONS`: the continuous controller, zero-order
holds from 10 kHz down to 200 Hz, first-order actuator lags, a 1.5 kN force
limit, sensor noise, a plant that differs from the controllers' nominal one,
and all of them together at 1 kHz. :func:`format_degradation` makes the
Markdown tables of ``docs/actuator.md`` and :func:`plot_degradation` its
figure; ``ppfctl degrade`` runs the three.
"""
from __future__ import annotations

import math
import os
from typing import Any, Callable, Sequence

from ..params.presets import preset
from ..params.scenario import Scenario, paper_scenario, plant_mismatch
from ..plotting.figure import figure_axes, finish_figure
from ..loop.registry import get_controller
from ..simulation.simulate import simulate
from .sweep import run_batch

__all__ = ["RATES_HZ", "LAGS_HZ", "BASE_HZ", "OUTPUT_DT", "U_MAX", "SENSOR_NOISE", "MISMATCH",
           "CONDITIONS", "systems", "degradation", "format_degradation",
           "plot_degradation"]

#: Sampling rates of the zero-order-hold rows [Hz].
RATES_HZ = (10_000, 5_000, 2_000, 1_000, 500, 200)
#: Actuator bandwidths of the lag rows [Hz].
LAGS_HZ = (100.0, 30.0, 10.0)
#: Rate of the lag, saturation and noise rows: the fastest of :data:`RATES_HZ`.
#: The FAC's loop :math:`\dot x_{s2} \approx -\lambda_2 x_{s2}` (:math:`\lambda_2
#: = 10^4`/s) is lost beyond :math:`T = 2/\lambda_2` = 0.2 ms, so slower rates
#: would show nothing but that.
BASE_HZ = 10_000
#: Force limit of the saturation rows [N].
U_MAX = 1500.0
#: Sensor noise standard deviations on x1..x4: 0.1 mm and 1 mm/s (the noise
#: rows also take a tenth of it).
SENSOR_NOISE = (1e-4, 1e-3, 1e-4, 1e-3)
#: Plant mismatch of its row (:func:`~ppfctl.params.scenario.plant_mismatch`): the car
#: 20 % heavier than the controllers believe, the nonlinear spring and damper
#: coefficients 50 % larger.
MISMATCH = {"m_s": 0.2, "k_s2": 0.5, "k_s3": 0.5, "c_s2": 0.5}

_BASE = {"actuator.period": 1.0 / BASE_HZ}
_KHZ = f"{BASE_HZ / 1000:g} kHz"

#: ``(label, overrides, plant mismatch or None)``, in table order.
CONDITIONS: tuple = (
    ("continuous (ideal)", {}, None),
    *((f"ZOH {hz / 1000:g} kHz" if hz >= 1000 else f"ZOH {hz} Hz",
       {"actuator.period": 1.0 / hz}, None) for hz in RATES_HZ),
    *((f"{_KHZ}, lag {lag:g} Hz", _BASE | {"actuator.lag_hz": lag}, None)
      for lag in LAGS_HZ),
    (f"continuous, saturation {U_MAX / 1000:g} kN", {"controller.u_max": U_MAX}, None),
    (f"{_KHZ}, saturation {U_MAX / 1000:g} kN", _BASE | {"controller.u_max": U_MAX}, None),
    *((f"{_KHZ}, sensor noise {scale * SENSOR_NOISE[0] * 1e3:g} mm, "
       f"{scale * SENSOR_NOISE[1] * 1e3:g} mm/s",
       _BASE | {"actuator.noise_std": tuple(scale * v for v in SENSOR_NOISE)}, None)
      for scale in (0.1, 1.0)),
    ("continuous, plant mismatch", {}, MISMATCH),
    (f"1 kHz, lag 30 Hz, saturation {U_MAX / 1000:g} kN, noise, mismatch",
     {"actuator.period": 1e-3, "actuator.lag_hz": 30.0, "controller.u_max": U_MAX,
      "actuator.noise_std": SENSOR_NOISE}, MISMATCH),
)

def systems(controllers: Sequence[str] | None = None) -> list[tuple[str, str, Scenario]]:
    """The compared designs: ``(name, controller, scenario)``.

    The proposed controller with the Sec. 4.1 set, the tuned preset
    (:func:`~ppfctl.params.presets.preset`) if this install ships it, and the FAC with its
    defaults (:class:`~ppfctl.params.model.FACParams`), all on the random road;
    or, with `controllers`, those registered controllers with their
    defaults (``["skyhook", "lqr-cancel"]``).

    Examples
    --------
    >>> from ppfctl.studies.degrade import systems
    >>> [(name, c) for name, c, _ in systems()][0]
    ('proposed (Sec. 4.1)', 'proposed')
    """
    scn = paper_scenario("random")
    if controllers is not None:
        for c in controllers:
            get_controller(c)  # an unknown name fails here, before any run
        return [(c, c, scn) for c in controllers]
    out = [("proposed (Sec. 4.1)", "proposed", scn)]
    try:
        tuned = preset("tuned")
    except (ValueError, KeyError, OSError):  # no tuned data in this install
        tuned = None
    if tuned is not None:
        out.append(("proposed (tuned)", "proposed", scn.with_overrides(tuned)))
    out.append(("FAC", "fac", scn))
    return out


#: Output step of every run [s]: five outputs per hold at the fastest rate
#: of :data:`CONDITIONS` (a divisor of every period). The acceleration
#: jumps at each update and then moves fast, and an integral over the record
#: is a midpoint rule on each hold, which misses what the state does within
#: a hold when there is only one output per hold (see
#: :func:`~ppfctl.simulation.sampled.sample_instants`; the errors are measured on the
#: actuator page of the docs, docs/actuator.md).
OUTPUT_DT = 2e-5


def _run_condition(spec: dict) -> dict:
    """One row: a run of `spec` (see :func:`degradation`) and its figures."""
    r = simulate(spec["scenario"], spec["controller"], output_dt=spec["output_dt"])
    fb = r.funnel_breach
    if r.completed:
        stop = ""
    elif fb:
        stop = f"{fb['signal']} breach" if fb["signal"] != "y1" else "y1 left eq. (7)'s domain"
    else:
        stop = "integration failed"
    margin = None
    if get_controller(spec["controller"]).funnels:
        margin = 1.0 - r.worst_funnel_ratio
    m = r.metrics
    return {"id": spec["id"], "system": spec["system"], "condition": spec["condition"],
            "completed": r.completed, "t_end": r.t_end, "stop": stop,
            # a sampled breach can come before the next output instant
            "t_stop": fb["time"] if fb else r.t_end,
            "rms_acc": m["rms_acc"], "min_funnel_margin": margin,
            "max_tyre_load_ratio": m["max_tyre_load_ratio"], "max_force": m["max_force"],
            "samples": r.stats.get("samples"), "engine_time_s": m["engine_time_s"]}


def degradation(duration: float = 50.0, speed_kmh: float = 100.0, seed: int = 0,
                conditions: Sequence = CONDITIONS, output_dt: float = OUTPUT_DT,
                workers: int | None = None,
                on_result: Callable[[dict], None] | None = None,
                controllers: Sequence[str] | None = None) -> list[dict]:
    """Run every design of :func:`systems` under every condition.

    Parameters
    ----------
    duration, speed_kmh, seed : float, float, int
        The random road (default: Sec. 4.1's 50 s at 100 km/h, seed 0).
    conditions : sequence
        ``(label, overrides, mismatch)`` entries (default :data:`CONDITIONS`).
    output_dt : float
        Output step of every run [s] (default :data:`OUTPUT_DT`); an integer
        fraction or multiple of every period in `conditions`.
    workers : int, optional
        Processes (:func:`ppfctl.studies.sweep.run_batch`; default all cores).
    on_result : callable, optional
        Called with each row when its run ends (for a progress bar).
    controllers : sequence of str, optional
        Registered controllers compared instead of the paper's designs
        (:func:`systems`).

    Returns
    -------
    list of dict
        One row per design and condition, in table order: ``system``,
        ``condition``, ``completed``, ``t_end`` (last output), ``stop`` (why
        it ended early), ``t_stop`` (when: the breach time, or ``t_end``),
        ``rms_acc`` (over the simulated span), ``min_funnel_margin``
        (:math:`1 - \\max|\\xi_i|/\\delta_i`; None without funnels; negative
        at a breach), ``max_tyre_load_ratio``, ``max_force``, ``samples``,
        ``engine_time_s`` (the ``metrics`` of :class:`~ppfctl.simulation.result.SimulationResult`).

    Examples
    --------
    >>> from ppfctl.studies.degrade import CONDITIONS, degradation
    >>> rows = degradation(duration=0.05, conditions=CONDITIONS[:2], workers=1)
    >>> [(r["system"], r["condition"], r["completed"]) for r in rows][-1]
    ('FAC', 'ZOH 10 kHz', True)
    """
    specs = []
    for name, controller, scn in systems(controllers):
        base = scn.with_overrides({"duration": duration, "road.speed_kmh": speed_kmh,
                                   "road.seed": seed})
        for label, overrides, mismatch in conditions:
            over = dict(overrides) | (plant_mismatch(base, **mismatch) if mismatch else {})
            specs.append({"id": len(specs), "system": name, "controller": controller,
                          "condition": label, "scenario": base.with_overrides(over),
                          "output_dt": output_dt})
    rows = run_batch(specs, workers=workers, on_result=on_result, runner=_run_condition)
    return sorted(rows, key=lambda r: r["id"])


def _fmt(v: Any, spec: str = ".4g") -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def format_degradation(rows: Sequence[dict]) -> str:
    """Markdown tables of :func:`degradation`, one per design.

    Columns: RMS sprung acceleration over the simulated span, how the run
    ended, the smallest funnel margin :math:`1 - \\max|\\xi_i|/\\delta_i` of
    the proposed controller ("breach" when a funnel was left), the largest
    tyre-load ratio (eq. 4; > 1: the wheel would leave the road) and force.
    """
    out = []
    for name in dict.fromkeys(r["system"] for r in rows):
        out += [f"### {name}", "",
                "| condition | RMS acc. [m/s²] | ends | min. funnel margin "
                "| max. tyre-load ratio | max. \\|u\\| [N] |",
                "|---|---:|---|---:|---:|---:|"]
        for r in (r for r in rows if r["system"] == name):
            ends = "completes" if r["completed"] else f"{r['t_stop']:.3g} s: {r['stop']}"
            margin = r["min_funnel_margin"]
            breached = r["stop"].endswith("breach") or (margin is not None and margin <= 0)
            out.append(f"| {r['condition']} | {_fmt(r['rms_acc'])} | {ends} | "
                       f"{'breach' if breached else _fmt(margin, '.3f')} | "
                       f"{_fmt(r['max_tyre_load_ratio'], '.3f')} | "
                       f"{_fmt(r['max_force'], '.4g')} |")
        out.append("")
    return "\n".join(out)


def plot_degradation(rows: Sequence[dict], path: str | os.PathLike | None = None, *,
                     ax=None):
    """Figure of the zero-order-hold rows: metrics against the sampling rate.

    The continuous controller is drawn right of the fastest rate; a filled
    marker is a run that completed, an open one a run that stopped (its RMS is
    over the simulated span).

    Parameters
    ----------
    rows : sequence of dict
        :func:`degradation`'s rows.
    path : path-like, optional
        PNG file to write.
    ax : array of three matplotlib Axes, optional
        RMS, stopping-time and tyre-load panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into (see :mod:`ppfctl.plotting.runs`).
    """
    rates = {f"ZOH {hz / 1000:g} kHz" if hz >= 1000 else f"ZOH {hz} Hz": hz
             for hz in RATES_HZ}
    cont = 2.5 * max(RATES_HZ)
    rates[CONDITIONS[0][0]] = cont
    panels = (("rms_acc", "RMS sprung acc. [m/s$^2$]", True),
              ("t_stop", "run ends at [s]", True),
              ("max_tyre_load_ratio", "max. tyre-load ratio", True))
    fig, axes = figure_axes(ax, (1, 3), (12, 3.8))
    axes = axes[0]
    for i, name in enumerate(dict.fromkeys(r["system"] for r in rows)):
        pts = sorted((rates[r["condition"]], r) for r in rows
                     if r["system"] == name and r["condition"] in rates)
        if not pts:
            continue
        x = [p[0] for p in pts]
        colour = f"C{i}"
        for ax, (key, ylabel, logy) in zip(axes, panels):
            y = [p[1][key] for p in pts]
            ax.plot(x, y, "-", color=colour, label=name)
            for xi, (_, r) in zip(x, pts):
                ax.plot(xi, r[key], "o", color=colour,
                        mfc=colour if r["completed"] else "white")
            ax.set_ylabel(ylabel)
            if logy:
                ax.set_yscale("log")
    for ax in axes:
        ax.set_xscale("log")
        ticks = sorted(rates.values())
        ax.set_xticks(ticks)
        ax.set_xticklabels([("cont." if t == cont else f"{t / 1000:g}k") for t in ticks])
        ax.minorticks_off()
        ax.set_xlabel("sampling rate [Hz]")
        ax.grid(True, alpha=0.3)
    axes[1].axhline(max(r["t_stop"] for r in rows), color="grey", lw=0.8, ls=":")
    axes[2].axhline(1.0, color="grey", lw=0.8, ls=":")
    axes[0].legend(fontsize=8)
    return finish_figure(fig, ax, path,
                   "Random road: zero-order hold (open markers: the run stopped)")
