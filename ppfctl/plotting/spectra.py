"""Figures of comfort and frequency-domain analyses: spectra, transmissibility,
Bode plots of the linearised models and the ISO 2631-1 weighting.

Drawn as :mod:`ppfctl.plotting.runs`'s are (``ax=``, no pyplot).
"""
from __future__ import annotations

import os
from typing import Sequence

import control
import numpy as np
from matplotlib.figure import Figure
from scipy import signal

from ..analysis.comfort import WK_TABLE3, wk_filter, wk_sos
from ..analysis.frequency import (acceleration_psd, linear_quarter_car, linear_reference,
                                  transmissibility)
from .figure import figure_axes, finish_figure, run_label

__all__ = ["plot_psd", "plot_transmissibility", "plot_bode", "plot_weighting"]


# --------------------------------------------------------------------------
# Ride comfort and frequency-domain figures (ppfctl.analysis.comfort)
# --------------------------------------------------------------------------
def _spectral_runs(results: Sequence, labels: Sequence[str]) -> list:
    if len(labels) != len(results):
        raise ValueError(f"labels has {len(labels)} entries: must match the "
                         f"{len(results)} results")
    for i, res in enumerate(results):
        if res.time.size < 2:
            raise ValueError(f"results[{i}] ({labels[i]!r}) has {res.time.size} "
                             "sample(s): too short for a spectrum")
    return [(res, run_label(res, lab)) for res, lab in zip(results, labels)]


def _finish_spectra(fig, axes, ylabels: Sequence[str], ax, path, title: str) -> Figure:
    """Label, grid and finish a column of frequency-axis panels (legend on the first)."""
    for ax, ylabel in zip(axes, ylabels):
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", lw=0.3)
    axes[-1].set_xlabel("frequency [Hz]")
    axes[0].legend(fontsize=8)
    return finish_figure(fig, ax, path, title)


def plot_psd(results: Sequence, labels: Sequence[str], path: str | os.PathLike | None = None,
             *, segment_s: float = 8.0, title: str = "", ax=None) -> Figure:
    """Power spectral density of the sprung acceleration, plain and :math:`W_k`-weighted.

    Parameters
    ----------
    results, labels, path, title
        As :func:`~ppfctl.plotting.runs.plot_runs` (e.g. passive, FAC, proposed); a run that
        stopped early is labelled with its stopping time.
    segment_s : float
        Welch segment length (:func:`ppfctl.analysis.frequency.acceleration_psd`).
    ax : array of two matplotlib Axes, optional
        Plain and weighted PSD panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    runs = _spectral_runs(results, labels)
    fig, axes = figure_axes(ax, (2, 1), (8, 7), sharex=True)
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
        As :func:`plot_psd` (:func:`ppfctl.analysis.frequency.transmissibility`).
    linear : bool
        Overlay :math:`|Z_s/Z_r|` of the passive quarter car linearised at
        rest (:func:`ppfctl.analysis.frequency.linear_quarter_car`) with the first run's
        plant parameters.
    ax : array of two matplotlib Axes, optional
        Magnitude and coherence panels; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn into.
    """
    runs = _spectral_runs(results, labels)
    fig, axes = figure_axes(ax, (2, 1), (8, 6), sharex=True,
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
    (:func:`ppfctl.analysis.frequency.linear_quarter_car`); right: base acceleration to
    the reference mass's absolute acceleration
    (:func:`ppfctl.analysis.frequency.linear_reference`), what a perfect tracker would
    give the sprung mass. Drawn by :func:`control.bode_plot`.

    Parameters
    ----------
    path, title
        As :func:`~ppfctl.plotting.runs.plot_runs`.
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
    fig, axes = figure_axes(ax, (2, 2), (11, 6), sharex=True)
    control.bode_plot(car[car.output_labels.index("zs_ddot"), 0], omega, ax=axes[:, :1],
                      Hz=True, initial_phase=90, title="", label="passive quarter car")
    control.bode_plot(ref[ref.output_labels.index("a_abs"), 0], omega, ax=axes[:, 1:],
                      Hz=True, title="", label="reference model")
    axes[0, 0].set_title("road velocity $\\dot z_r$ → sprung acc. $\\ddot z_s$ [1/s]",
                         fontsize=10)
    axes[0, 1].set_title("base acc. $\\ddot z_u$ → absolute acc. $\\ddot y_1 + \\ddot z_u$",
                         fontsize=10)
    return finish_figure(fig, ax, path, title)


def plot_weighting(path: str | os.PathLike | None = None, fs: float = 1000.0, *,
                   title: str = "", ax=None) -> Figure:
    """The :math:`W_k` weighting: analog, digital at `fs`, and ISO 2631-1 Table 3.

    Parameters
    ----------
    path, title
        As :func:`~ppfctl.plotting.runs.plot_runs`.
    fs : float
        Sample rate of the digital realisation (:func:`ppfctl.analysis.comfort.wk_sos`).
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
    fig, axes = figure_axes(ax, (2, 1), (8, 6), sharex=True,
                        gridspec_kw={"height_ratios": (3, 1)})
    axes = axes[:, 0]
    axes[0].loglog(f, analog, lw=1.0, label="analog (ISO 2631-1 Annex A)")
    axes[0].loglog(f, np.abs(h), "--", lw=1.0, label=f"digital, fs = {fs:g} Hz")
    axes[0].loglog(tab_f, tab_w, "k.", label="ISO 2631-1 Table 3")
    axes[1].semilogx(f, 100 * (np.abs(h) / analog - 1), lw=1.0)
    return _finish_spectra(fig, axes, ("$|W_k|$", "digital error [%]"), ax, path, title)
