"""How every figure of the package is made: into the caller's axes or a new
figure, titled, laid out and written.

A new figure is a plain :class:`matplotlib.figure.Figure`: nothing here changes
matplotlib's backend, its ``rcParams`` or pyplot's list of open figures, so
the figures are safe in a notebook, a GUI and a headless batch job alike. The
studies draw their own figures with the same two steps
(:func:`figure_axes`, :func:`finish_figure`).
"""
from __future__ import annotations

import math
import os

import numpy as np
from matplotlib.figure import Figure

__all__ = ["figure_axes", "finish_figure", "run_label"]


def run_label(res, lab: str) -> str:
    """The legend entry of a run: a run that stopped early says where (a breach
    is shown, not hidden).

    Parameters
    ----------
    res : SimulationResult
        The run.
    lab : str
        Its label.

    Returns
    -------
    str
        `lab`, with the breach or the stop time when the run did not complete.
    """
    fb = res.funnel_breach
    if fb and not res.time.size:
        return f"{lab} (not simulated: {fb['signal']}(0) outside its funnel)"
    if fb:
        return f"{lab} ({fb['signal']} breach at {fb['time']:.3g} s)"
    return lab if res.completed else f"{lab} (stopped at {res.t_end:.2f} s)"


def figure_axes(ax, shape: tuple[int, int], figsize: tuple[float, float],
                **kw) -> tuple[Figure, np.ndarray]:
    """The figure and the axes to draw a ``shape`` grid of panels into.

    Parameters
    ----------
    ax : matplotlib axes, array of them, or None
        The caller's axes (as many as the panels), or None for a new figure,
        a plain :class:`~matplotlib.figure.Figure` that pyplot does not hold.
    shape : tuple of int
        Rows and columns of panels.
    figsize : tuple of float
        Size of a new figure [in].
    **kw
        Passed to a new figure's ``subplots`` (``sharex=True``, ...).

    Returns
    -------
    fig : Figure
    axes : ndarray of axes, of `shape`

    Raises
    ------
    ValueError
        `ax` does not hold one axes per panel.
    """
    if ax is None:
        fig = Figure(figsize=figsize)
        return fig, np.asarray(fig.subplots(*shape, squeeze=False, **kw))
    axes = np.asarray(ax, dtype=object)
    if axes.size != math.prod(shape):
        raise ValueError(f"ax holds {axes.size} axes: this figure draws {shape[0]} x "
                         f"{shape[1]} = {math.prod(shape)} panels")
    return axes.flat[0].figure, axes.reshape(shape)


def finish_figure(fig: Figure, ax, path: str | os.PathLike | None, title: str) -> Figure:
    """Title the figure, lay out a figure made by :func:`figure_axes`, and write
    `path` (PNG) if given.

    Parameters
    ----------
    fig : Figure
    ax : matplotlib axes or None
        As given to :func:`figure_axes` (None: the figure is laid out here).
    path : path-like, optional
        Where to write the figure.
    title : str
        Its title (none if empty).

    Returns
    -------
    Figure
        `fig`.
    """
    if title:
        fig.suptitle(title)
    if ax is None:
        fig.tight_layout()
    if path is not None:
        fig.savefig(os.fspath(path), dpi=120)
    return fig
