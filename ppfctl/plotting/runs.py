"""Figures of runs, sweeps and tunings: time histories, the mass sweep of Fig. 6,
reference tracking and the tuning's trade-off.

Every function draws into the axes it is given (``ax=``, as python-control's
plot functions) or into a new :class:`matplotlib.figure.Figure` made without
:mod:`matplotlib.pyplot`, writes a PNG when a ``path`` is given, and returns
the figure (:mod:`ppfctl.plotting.figure`).
"""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from .figure import figure_axes, finish_figure, run_label

__all__ = ["plot_run", "plot_runs", "plot_mass_sweep", "plot_tracking", "plot_tradeoff"]

_PANELS = (("zs_ddot", "sprung acc. [m/s$^2$]"), ("z1", "deflection $z_1$ [m]"),
           ("tyre_load_ratio", "tyre-load ratio"), ("u", "force $u$ [N]"))


def plot_runs(results: Sequence, labels: Sequence[str], path: str | os.PathLike | None = None,
              title: str = "", panels: Sequence[tuple[str, str]] = _PANELS, *,
              ax=None) -> Figure:
    """Time histories of several runs, one panel per signal.

    Parameters
    ----------
    results : sequence of SimulationResult
        Runs to overlay; a run that ended at a funnel breach is marked there.
    labels : sequence of str
        Legend entries.
    path : path-like, optional
        PNG file to write.
    title : str
        Figure title.
    panels : sequence of (signal, axis label)
        Default: acceleration, deflection, tyre-load ratio and force. The
        ride-safety limits (eq. 4-5) are drawn on deflection and tyre-load panels.
    ax : array of matplotlib Axes, optional
        One axes per panel; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.

    Examples
    --------
    >>> import ppfctl
    >>> from ppfctl.plotting.runs import plot_runs
    >>> r = ppfctl.simulate("random", "passive", duration=0.5)
    >>> fig = plot_runs([r], ["passive"])
    >>> len(fig.axes)
    4
    """
    fig, axes = figure_axes(ax, (len(panels), 1), (8, 2.2 * len(panels) + 0.6), sharex=True)
    axes = axes[:, 0]
    for i, (res, lab) in enumerate(zip(results, labels)):
        for ax, (sig, _) in zip(axes, panels):
            ax.plot(res.time, res.outputs[sig] if res.time.size else [], color=f"C{i}",
                    lw=0.7, label=run_label(res, lab))
            if res.funnel_breach and res.time.size:
                ax.axvline(res.funnel_breach["time"], color=f"C{i}", ls=":", lw=0.8)
    limits = {"z1": results[0].scenario.plant.z_max if results else None,
              "tyre_load_ratio": 1.0}
    for ax, (sig, ylabel) in zip(axes, panels):
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3)
        if limits.get(sig):
            for s in (1, -1):
                ax.axhline(s * limits[sig], color="k", ls="--", lw=0.6)
    axes[0].legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time [s]")
    return finish_figure(fig, ax, path, title)


def plot_mass_sweep(rows: Sequence[dict], path: str | os.PathLike | None = None,
                    controllers: Sequence[str] = ("passive", "fac", "proposed"), *,
                    reference: str = "passive", ax=None) -> Figure:
    """Fig. 6: RMS acceleration vs sprung mass, and each controller's rate to passive.

    Parameters
    ----------
    rows : sequence of dict
        :func:`ppfctl.studies.reproduce.figures.mass_sweep`'s rows (``m_s`` and one RMS per
        controller, with ``<controller>_completed``).
    path : path-like, optional
        PNG file to write.
    controllers : sequence of str
        Columns to draw; an incomplete run is drawn hollow.
    reference : str
        The column the rates divide by (drawn in the RMS panel only).
    ax : pair of matplotlib Axes, optional
        RMS and rate panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    m = np.array([r["m_s"] for r in rows], dtype=float)
    fig, axes = figure_axes(ax, (1, 2), (10, 3.8))
    ax1, ax2 = axes[0]
    for c in controllers:
        v = np.array([np.nan if r[c] is None else r[c] for r in rows], dtype=float)
        done = np.array([r[f"{c}_completed"] for r in rows])
        line, = ax1.plot(m, v, "-", lw=0.8, label=c)
        ax1.plot(m[done], v[done], "o", color=line.get_color(), ms=4)
        ax1.plot(m[~done], v[~done], "o", mfc="none", color=line.get_color(), ms=5)
        if c != reference:
            p = np.array([r[reference] for r in rows], dtype=float)
            ax2.plot(m, v / p, "o-", lw=0.8, ms=4, color=line.get_color(), label=f"{c} rate")
    ax1.set_xlabel("sprung mass $m_s$ [kg]")
    ax1.set_ylabel("RMS acceleration [m/s$^2$]")
    ax2.set_xlabel("sprung mass $m_s$ [kg]")
    ax2.set_ylabel("RMS / passive RMS")
    for ax in (ax1, ax2):
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
    return finish_figure(fig, ax, path, "Fig. 6: RMS vs sprung mass, 100 km/h (hollow: run "
                   "ended at a breach)")


def plot_tracking(results: Sequence, labels: Sequence[str],
                  path: str | os.PathLike | None = None, title: str = "", *,
                  funnels: Sequence[int] = (0,), ax=None) -> Figure:
    """Figs. 7-8: x1, x2 and the tracking error :math:`z_1 - y_1` with its funnel.

    The funnels are step 1's of the controller parameters of the runs
    `funnels` (:math:`-\\delta_L\\rho_L \\le e_1 \\le \\delta_U\\rho_U`,
    Remark 1), each in its run's colour; runs sharing a funnel draw it once.

    Parameters
    ----------
    results, labels, path, title
        As :func:`plot_runs`.
    funnels : sequence of int
        Indices into `results` whose step-1 funnel is drawn (default the first run's).
    ax : array of three matplotlib Axes, optional
        Default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    from ..blocks.ppf import PrescribedPerformance

    fig, axes = figure_axes(ax, (3, 1), (8, 7.5), sharex=True)
    axes = axes[:, 0]
    t_end = 0.0
    for i, (res, lab) in enumerate(zip(results, labels)):
        style = {"color": f"C{i}", "lw": 0.8}  # one colour per run on every panel
        axes[0].plot(res.time, res.outputs["x1"] if res.time.size else [],
                     label=run_label(res, lab), **style)
        if not res.time.size:
            continue
        axes[1].plot(res.time, res.outputs["x2"], **style)
        axes[2].plot(res.time, res.outputs["z1"] - res.outputs["y1"], **style)
        t_end = max(t_end, res.time[-1])
    drawn = []
    for i in funnels:
        ppf1 = results[i].scenario.controller.ppf1
        if ppf1 in drawn:
            continue
        drawn.append(ppf1)
        t = np.linspace(0.0, max(t_end, results[i].scenario.duration), 2000)
        lo, hi = PrescribedPerformance(ppf1).bounds(t)
        axes[2].plot(t, hi, ":", color=f"C{i}", lw=1.0,
                     label=f"PPF bounds (step 1), {labels[i]}")
        axes[2].plot(t, lo, ":", color=f"C{i}", lw=1.0)
    for ax, yl in zip(axes, ("$x_1$ [m]", "$x_2$ [m/s]", "$z_1 - y_1$ [m]")):
        ax.set_ylabel(yl)
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[2].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    return finish_figure(fig, ax, path, title)


def plot_run(result, path: str | os.PathLike | None = None, *, ax=None) -> Figure:
    """:func:`plot_runs` for one run, labelled by its controller."""
    return plot_runs([result], [result.controller], path, title=result.title, ax=ax)


def plot_tradeoff(candidates: Sequence, best, problem,
                  path: str | os.PathLike | None = None, title: str = "", *,
                  ax=None) -> Figure:
    """RMS acceleration against peak tyre-load ratio of a tuning's candidates.

    Parameters
    ----------
    candidates : sequence of ppfctl.studies.tune.objective.Candidate
        Every evaluated candidate; those filtered before simulation (unstable
        at rest) have no runs and are counted in the legend only.
    best : ppfctl.studies.tune.objective.Candidate
        The chosen set (star).
    problem : ppfctl.studies.tune.objective.TuneProblem
        For the limit line, the metric and the road shown (the fastest speed of
        the first road: the seed-mean metric there).
    path : path-like, optional
        PNG file to write.
    title : str
        Figure title.
    ax : matplotlib Axes, optional
        Default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    road = problem.scenarios[0]
    group = f"{road} {max(v for n, v, _ in problem.cases() if n == road):g}"
    simulated = [c for c in candidates if c.assessment.get("worst") and group in c.rms]
    fig, axes = figure_axes(ax, (1, 1), (7, 4.5))
    panel = axes[0, 0]
    for feasible, style in ((False, dict(c="0.6", marker="x", s=14, label="infeasible")),
                            (True, dict(c="tab:blue", marker="o", s=18, label="feasible"))):
        pts = [(c.assessment["worst"]["tyre_load"], c.rms[group]) for c in simulated
               if c.feasible == feasible and np.isfinite(c.rms[group])]
        if pts:
            panel.scatter(*zip(*pts), **style)
    if group in best.rms and best.assessment.get("worst"):
        panel.scatter([best.assessment["worst"]["tyre_load"]], [best.rms[group]],
                      marker="*", s=160, c="tab:red", zorder=5, label="chosen")
    panel.axvline(problem.limits.tyre_load, color="k", ls="--", lw=1,
                  label=f"tyre-load limit {problem.limits.tyre_load:g}")
    skipped = len(candidates) - len(simulated)
    if skipped:
        panel.plot([], [], " ", label=f"{skipped} not simulated (unstable at rest)")
    panel.set_yscale("log")
    panel.set_xlabel("peak tyre-load ratio over the tuning runs (eq. 4)")
    panel.set_ylabel(f"{problem.metric} at {group} km/h [m/s$^2$]")
    panel.grid(True, which="both", alpha=0.3)
    panel.legend(fontsize=8)
    return finish_figure(fig, ax, path, title or f"Tuning: {len(candidates)} candidates, "
                   f"{sum(c.feasible for c in candidates)} feasible")
