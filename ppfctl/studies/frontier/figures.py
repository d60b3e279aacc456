"""The figure of ``ppfctl frontier`` at one speed: RMS acceleration against the
peak and the RMS dynamic tyre-load ratio, the analytic frontier a line.
"""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from ...analysis.frontier import Front
from ...plotting.figure import figure_axes, finish_figure
from . import RMS_TYRE
from .table import _values

__all__ = ["plot_study"]

_MARKERS = "osD^vP*Xph<>"


def plot_study(rows: Sequence[dict], speed_kmh: float, front: Front | None = None,
               path: str | os.PathLike | None = None, *, title: str = "", ax=None) -> Figure:
    """RMS acceleration against the peak and the RMS dynamic tyre-load ratio at one speed.

    Parameters
    ----------
    rows : sequence of dict
        Run rows (``results.csv``); those at `speed_kmh` are drawn.
    speed_kmh : float
        The speed.
    front : Front, optional
        Drawn as a line on the RMS panel.
    path : path-like, optional
        PNG file to write.
    title : str
        Default: the speed and the seeds' count.
    ax : array of 2 Axes, optional
        Draw into these (peak panel, RMS panel).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Each controller is one marker at the mean over its seeds, with error bars
    from the smallest to the largest seed's value on both axes; the marker is
    hollow (face colour ``"none"``) when a run stopped early. The peak panel
    has the tyre-load limit of eq. (4), a ratio of 1, as a vertical line.

    Examples
    --------
    >>> from ppfctl.studies.frontier.figures import plot_study
    >>> run = dict(speed_kmh=100.0, seed=0, controller="passive", completed=True,
    ...            rms_acc=0.26, max_tyre_load_ratio=0.2, rms_tyre_load_ratio=0.04)
    >>> fig = plot_study([run], 100.0)
    >>> [a.get_xlabel() for a in fig.axes]
    ['peak tyre-load ratio', 'RMS dynamic tyre-load ratio']
    """
    at_v = [r for r in rows if float(r["speed_kmh"]) == float(speed_kmh)]
    fig, axes = figure_axes(ax, (1, 2), (11, 4.6), sharey=True)
    peak_ax, rms_ax = axes[0]
    colours = [f"C{i}" for i in range(10)]
    labels = list(dict.fromkeys(r["controller"] for r in at_v))
    for i, c in enumerate(labels):
        rs = [r for r in at_v if r["controller"] == c]
        hollow = not all(r["completed"] for r in rs)
        y = _values(rs, "rms_acc")
        colour, marker = colours[i % len(colours)], _MARKERS[i % len(_MARKERS)]
        for a, key in ((peak_ax, "max_tyre_load_ratio"), (rms_ax, RMS_TYRE)):
            x = _values(rs, key)
            if not (x.size and y.size):
                continue
            xm, ym = float(np.mean(x)), float(np.mean(y))
            a.errorbar([xm], [ym], xerr=[[xm - x.min()], [x.max() - xm]],
                       yerr=[[ym - y.min()], [y.max() - ym]], fmt="none", ecolor=colour,
                       elinewidth=0.8, capsize=2)
            a.plot([xm], [ym], linestyle="none", marker=marker, markersize=8,
                   markeredgecolor=colour, markerfacecolor="none" if hollow else colour,
                   label=c + (" (stopped early)" if hollow else ""))
    peak_ax.axvline(1.0, color="k", linestyle="--", linewidth=1.0,
                    label="tyre-load limit, eq. (4)")
    if front is not None:
        rms_ax.plot(front.rms_tyre, front.rms_acc, color="k", linewidth=1.2,
                    label=f"analytic frontier (LQR, {front.measured} states)")
    peak_ax.set_xlabel("peak tyre-load ratio")
    rms_ax.set_xlabel("RMS dynamic tyre-load ratio")
    peak_ax.set_ylabel("RMS sprung acceleration [m/s$^2$]")
    for a in (peak_ax, rms_ax):
        a.set_yscale("log")
        a.grid(True, which="both", alpha=0.3)
    rms_ax.legend(fontsize=7, loc="upper right")
    peak_ax.legend(handles=peak_ax.get_lines()[-1:], fontsize=7, loc="upper right")
    n = len({r["seed"] for r in at_v})
    return finish_figure(fig, ax, path, title or f"{speed_kmh:g} km/h, {n} seed{'s' * (n != 1)} "
                   "(marker: mean; bars: seeds' range; hollow: a run stopped early)")
