"""Figures of runs, comfort analyses and tunings.

Every function draws into the axes it is given (``ax=``, as python-control's
plot functions) or into a new :class:`matplotlib.figure.Figure` made without
:mod:`matplotlib.pyplot`, writes a PNG when a ``path`` is given, and returns
the figure. Nothing here changes matplotlib's backend, its ``rcParams`` or
pyplot's list of open figures, so the functions are safe in a notebook, a GUI
and a headless batch job alike.
"""
from __future__ import annotations

import math
import os
from typing import Sequence

import control
import numpy as np
from matplotlib.figure import Figure
from scipy import signal

from .comfort import (WK_TABLE3, acceleration_psd, linear_quarter_car,
                      linear_reference, transmissibility, wk_filter, wk_sos)

__all__ = ["plot_run", "plot_runs", "plot_mass_sweep", "plot_tracking", "plot_psd",
           "plot_transmissibility", "plot_bode", "plot_weighting", "plot_tradeoff"]

_PANELS = (("zs_ddot", "sprung acc. [m/s$^2$]"), ("z1", "deflection $z_1$ [m]"),
           ("tyre_load_ratio", "tyre-load ratio"), ("u", "force $u$ [N]"))


def _label(res, lab: str) -> str:
    """Legend entry; a run that stopped early says where (a breach is shown, not hidden)."""
    fb = res.funnel_breach
    if fb and not res.time.size:
        return f"{lab} (not simulated: {fb['signal']}(0) outside its funnel)"
    if fb:
        return f"{lab} ({fb['signal']} breach at {fb['time']:.3g} s)"
    return lab if res.completed else f"{lab} (stopped at {res.t_end:.2f} s)"


def _figure(ax, shape: tuple[int, int], figsize: tuple[float, float], **kw):
    """``(figure, axes as a `shape` array)``: the caller's axes, or a new figure's.

    A new figure is a plain :class:`~matplotlib.figure.Figure` (pyplot does not
    hold it); `kw` goes to its ``subplots``.
    """
    if ax is None:
        fig = Figure(figsize=figsize)
        return fig, np.asarray(fig.subplots(*shape, squeeze=False, **kw))
    axes = np.asarray(ax, dtype=object)
    if axes.size != math.prod(shape):
        raise ValueError(f"ax holds {axes.size} axes: this figure draws {shape[0]} x "
                         f"{shape[1]} = {math.prod(shape)} panels")
    return axes.flat[0].figure, axes.reshape(shape)


def _finish(fig, ax, path, title: str) -> Figure:
    """Title the figure, lay out a figure made here, write `path` if given."""
    if title:
        fig.suptitle(title)
    if ax is None:
        fig.tight_layout()
    if path is not None:
        fig.savefig(os.fspath(path), dpi=120)
    return fig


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
    >>> from ppfctl.plotting import plot_runs
    >>> r = ppfctl.simulate("random", "passive", duration=0.5)
    >>> fig = plot_runs([r], ["passive"])
    >>> len(fig.axes)
    4
    """
    fig, axes = _figure(ax, (len(panels), 1), (8, 2.2 * len(panels) + 0.6), sharex=True)
    axes = axes[:, 0]
    for i, (res, lab) in enumerate(zip(results, labels)):
        for ax, (sig, _) in zip(axes, panels):
            ax.plot(res.time, res.outputs[sig] if res.time.size else [], color=f"C{i}",
                    lw=0.7, label=_label(res, lab))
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
    return _finish(fig, ax, path, title)


def plot_mass_sweep(rows: Sequence[dict], path: str | os.PathLike | None = None,
                    controllers: Sequence[str] = ("passive", "fac", "proposed"), *,
                    ax=None) -> Figure:
    """Fig. 6: RMS acceleration vs sprung mass, and each controller's rate to passive.

    Parameters
    ----------
    rows : sequence of dict
        :func:`ppfctl.experiments.mass_sweep`'s rows (``m_s`` and one RMS per
        controller, with ``<controller>_completed``).
    path : path-like, optional
        PNG file to write.
    controllers : sequence of str
        Columns to draw; an incomplete run is drawn hollow.
    ax : pair of matplotlib Axes, optional
        RMS and rate panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    m = np.array([r["m_s"] for r in rows], dtype=float)
    fig, axes = _figure(ax, (1, 2), (10, 3.8))
    ax1, ax2 = axes[0]
    for c in controllers:
        v = np.array([np.nan if r[c] is None else r[c] for r in rows], dtype=float)
        done = np.array([r[f"{c}_completed"] for r in rows])
        line, = ax1.plot(m, v, "-", lw=0.8, label=c)
        ax1.plot(m[done], v[done], "o", color=line.get_color(), ms=4)
        ax1.plot(m[~done], v[~done], "o", mfc="none", color=line.get_color(), ms=5)
        if c != "passive":
            p = np.array([r["passive"] for r in rows], dtype=float)
            ax2.plot(m, v / p, "o-", lw=0.8, ms=4, color=line.get_color(), label=f"{c} rate")
    ax1.set_xlabel("sprung mass $m_s$ [kg]")
    ax1.set_ylabel("RMS acceleration [m/s$^2$]")
    ax2.set_xlabel("sprung mass $m_s$ [kg]")
    ax2.set_ylabel("RMS / passive RMS")
    for ax in (ax1, ax2):
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
    return _finish(fig, ax, path, "Fig. 6: RMS vs sprung mass, 100 km/h (hollow: run "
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
    from .ppf import PrescribedPerformance

    fig, axes = _figure(ax, (3, 1), (8, 7.5), sharex=True)
    axes = axes[:, 0]
    t_end = 0.0
    for i, (res, lab) in enumerate(zip(results, labels)):
        style = {"color": f"C{i}", "lw": 0.8}  # one colour per run on every panel
        axes[0].plot(res.time, res.outputs["x1"] if res.time.size else [],
                     label=_label(res, lab), **style)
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
    return _finish(fig, ax, path, title)


def plot_run(result, path: str | os.PathLike | None = None, *, ax=None) -> Figure:
    """:func:`plot_runs` for one run, labelled by its controller."""
    return plot_runs([result], [result.controller], path, title=result.title, ax=ax)


# --------------------------------------------------------------------------
# Ride comfort and frequency-domain figures (ppfctl.comfort)
# --------------------------------------------------------------------------
def _spectral_runs(results: Sequence, labels: Sequence[str]) -> list:
    if len(labels) != len(results):
        raise ValueError(f"labels has {len(labels)} entries: must match the "
                         f"{len(results)} results")
    for i, res in enumerate(results):
        if res.time.size < 2:
            raise ValueError(f"results[{i}] ({labels[i]!r}) has {res.time.size} "
                             "sample(s): too short for a spectrum")
    return [(res, _label(res, lab)) for res, lab in zip(results, labels)]


def _finish_spectra(fig, axes, ylabels: Sequence[str], ax, path, title: str) -> Figure:
    """Label, grid and finish a column of frequency-axis panels (legend on the first)."""
    for ax, ylabel in zip(axes, ylabels):
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", lw=0.3)
    axes[-1].set_xlabel("frequency [Hz]")
    axes[0].legend(fontsize=8)
    return _finish(fig, ax, path, title)


def plot_psd(results: Sequence, labels: Sequence[str], path: str | os.PathLike | None = None,
             *, segment_s: float = 8.0, title: str = "", ax=None) -> Figure:
    """Power spectral density of the sprung acceleration, plain and :math:`W_k`-weighted.

    Parameters
    ----------
    results, labels, path, title
        As :func:`plot_runs` (e.g. passive, FAC, proposed); a run that
        stopped early is labelled with its stopping time.
    segment_s : float
        Welch segment length (:func:`ppfctl.comfort.acceleration_psd`).
    ax : array of two matplotlib Axes, optional
        Plain and weighted PSD panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    runs = _spectral_runs(results, labels)
    fig, axes = _figure(ax, (2, 1), (8, 7), sharex=True)
    axes = axes[:, 0]
    for res, lab in runs:
        for ax, weighting in zip(axes, (False, True)):
            f, p = acceleration_psd(res.outputs["zs_ddot"], res.time, segment_s=segment_s,
                                    weighting=weighting)
            ax.loglog(f[1:], p[1:], lw=0.8, label=lab)
    return _finish_spectra(fig, axes, ("PSD of $\\ddot z_s$ [(m/s$^2$)$^2$/Hz]",
                                       "PSD of $W_k$-weighted $\\ddot z_s$"), ax, path, title)


def plot_transmissibility(results: Sequence, labels: Sequence[str],
                          path: str | os.PathLike | None = None, *, linear: bool = True,
                          segment_s: float = 8.0, title: str = "", ax=None) -> Figure:
    """H1 transmissibility :math:`|Z_s/Z_r|` of runs and its coherence.

    Parameters
    ----------
    results, labels, path, segment_s, title
        As :func:`plot_psd` (:func:`ppfctl.comfort.transmissibility`).
    linear : bool
        Overlay :math:`|Z_s/Z_r|` of the passive quarter car linearised at
        rest (:func:`ppfctl.comfort.linear_quarter_car`) with the first run's
        plant parameters.
    ax : array of two matplotlib Axes, optional
        Magnitude and coherence panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    runs = _spectral_runs(results, labels)
    fig, axes = _figure(ax, (2, 1), (8, 6), sharex=True,
                        gridspec_kw={"height_ratios": (3, 1)})
    axes = axes[:, 0]
    for res, lab in runs:
        est = transmissibility(res, segment_s=segment_s)
        axes[0].loglog(est.f, est.magnitude, lw=0.8, label=lab)
        axes[1].semilogx(est.f, est.coherence, lw=0.8)
    if linear and runs:
        first = runs[0][0]
        car = linear_quarter_car(first.scenario)
        f = np.logspace(-1, np.log10(0.5 / (first.time[1] - first.time[0])), 400)
        g = car(2j * np.pi * f)
        zs, zr = (car.output_labels.index(s) for s in ("x1", "zr"))
        axes[0].loglog(f, np.abs(g[zs, 0] / g[zr, 0]), "k--", lw=0.8,
                       label="passive, linearised at rest")
    axes[1].set_ylim(0, 1.05)
    return _finish_spectra(fig, axes, ("$|Z_s/Z_r|$", "coherence"), ax, path, title)


def plot_bode(path: str | os.PathLike | None = None, scenario=None, *, title: str = "",
              ax=None) -> Figure:
    """Bode plots of the linearised passive quarter car and reference model.

    Left: road velocity to sprung acceleration of the passive car
    (:func:`ppfctl.comfort.linear_quarter_car`); right: base acceleration to
    the reference mass's absolute acceleration
    (:func:`ppfctl.comfort.linear_reference`), what a perfect tracker would
    give the sprung mass. Drawn by :func:`control.bode_plot`.

    Parameters
    ----------
    path, title
        As :func:`plot_runs`.
    scenario : Scenario or str, optional
        Parameters (default: the random-road scenario).
    ax : 2 x 2 array of matplotlib Axes, optional
        Magnitude (top) and phase (bottom) of each model; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    car = linear_quarter_car(scenario)
    ref = linear_reference(scenario)
    omega = 2 * np.pi * np.logspace(-2, 2, 500)
    fig, axes = _figure(ax, (2, 2), (11, 6), sharex=True)
    control.bode_plot(car[car.output_labels.index("zs_ddot"), 0], omega, ax=axes[:, :1],
                      Hz=True, initial_phase=90, title="", label="passive quarter car")
    control.bode_plot(ref[ref.output_labels.index("a_abs"), 0], omega, ax=axes[:, 1:],
                      Hz=True, title="", label="reference model")
    axes[0, 0].set_title("road velocity $\\dot z_r$ → sprung acc. $\\ddot z_s$ [1/s]",
                         fontsize=10)
    axes[0, 1].set_title("base acc. $\\ddot z_u$ → absolute acc. $\\ddot y_1 + \\ddot z_u$",
                         fontsize=10)
    return _finish(fig, ax, path, title)


def plot_weighting(path: str | os.PathLike | None = None, fs: float = 1000.0, *,
                   title: str = "", ax=None) -> Figure:
    """The :math:`W_k` weighting: analog, digital at `fs`, and ISO 2631-1 Table 3.

    Parameters
    ----------
    path, title
        As :func:`plot_runs`.
    fs : float
        Sample rate of the digital realisation (:func:`ppfctl.comfort.wk_sos`).
    ax : array of two matplotlib Axes, optional
        Magnitude and error panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    f = np.logspace(-1, np.log10(min(400.0, 0.499 * fs)), 600)
    analog = np.abs(wk_filter()(2j * np.pi * f))
    _, h = signal.sosfreqz(wk_sos(fs), worN=f, fs=fs)
    tab_f, tab_w = np.array(WK_TABLE3).T
    fig, axes = _figure(ax, (2, 1), (8, 6), sharex=True,
                        gridspec_kw={"height_ratios": (3, 1)})
    axes = axes[:, 0]
    axes[0].loglog(f, analog, lw=1.0, label="analog (ISO 2631-1 Annex A)")
    axes[0].loglog(f, np.abs(h), "--", lw=1.0, label=f"digital, fs = {fs:g} Hz")
    axes[0].loglog(tab_f, tab_w, "k.", label="ISO 2631-1 Table 3")
    axes[1].semilogx(f, 100 * (np.abs(h) / analog - 1), lw=1.0)
    return _finish_spectra(fig, axes, ("$|W_k|$", "digital error [%]"), ax, path, title)


def plot_tradeoff(candidates: Sequence, best, problem,
                  path: str | os.PathLike | None = None, title: str = "", *,
                  ax=None) -> Figure:
    """RMS acceleration against peak tyre-load ratio of a tuning's candidates.

    Parameters
    ----------
    candidates : sequence of ppfctl.tune.Candidate
        Every evaluated candidate; those filtered before simulation (unstable
        at rest) have no runs and are counted in the legend only.
    best : ppfctl.tune.Candidate
        The chosen set (star).
    problem : ppfctl.tune.TuneProblem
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
    fig, axes = _figure(ax, (1, 1), (7, 4.5))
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
    return _finish(fig, ax, path, title or f"Tuning: {len(candidates)} candidates, "
                   f"{sum(c.feasible for c in candidates)} feasible")
