"""Figures of runs (matplotlib, file output only)."""
from __future__ import annotations

import os
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_run", "plot_runs", "plot_mass_sweep", "plot_tracking"]

_PANELS = (("zs_ddot", "sprung acc. [m/s$^2$]"), ("z1", "deflection $z_1$ [m]"),
           ("tyre_load_ratio", "tyre-load ratio"), ("u", "force $u$ [N]"))


def _label(res, lab: str) -> str:
    """Legend entry; a run that stopped says where."""
    fb = res.funnel_breach
    if fb and not res.time.size:
        return f"{lab} (not simulated: {fb['signal']}(0) outside its funnel)"
    return f"{lab} ({fb['signal']} breach at {fb['time']:.3g} s)" if fb else lab


def _save(fig, path, title: str) -> str:
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = os.fspath(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_runs(results: Sequence, labels: Sequence[str], path: str | os.PathLike,
              title: str = "", panels: Sequence[tuple[str, str]] = _PANELS) -> str:
    """Time histories of several runs, one panel per signal.

    Parameters
    ----------
    results : sequence of SimulationResult
        Runs to overlay; a run that ended at a funnel breach is marked there.
    labels : sequence of str
        Legend entries.
    path : path-like
        PNG file to write.
    title : str
        Figure title.
    panels : sequence of (signal, axis label)
        Default: acceleration, deflection, tyre-load ratio and force. The
        ride-safety limits (eq. 4-5) are drawn on deflection and tyre-load panels.

    Returns
    -------
    str
        The path written.
    """
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.2 * len(panels) + 0.6),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    for res, lab in zip(results, labels):
        for ax, (sig, _) in zip(axes, panels):
            line, = ax.plot(res.time, res[sig], lw=0.7, label=_label(res, lab))
            if res.funnel_breach and res.time.size:
                ax.axvline(res.funnel_breach["time"], color=line.get_color(), ls=":", lw=0.8)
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
    return _save(fig, path, title)


def plot_mass_sweep(rows: Sequence[dict], path: str | os.PathLike,
                    controllers: Sequence[str] = ("passive", "fac", "proposed")) -> str:
    """Fig. 6: RMS acceleration vs sprung mass, and each controller's rate to passive.

    Parameters
    ----------
    rows : sequence of dict
        :func:`ppfctl.experiments.mass_sweep`'s rows (``m_s`` and one RMS per
        controller, with ``<controller>_completed``).
    path : path-like
        PNG file to write.
    controllers : sequence of str
        Columns to draw; an incomplete run is drawn hollow.
    """
    import numpy as np

    m = np.array([r["m_s"] for r in rows], dtype=float)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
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
    return _save(fig, path, "Fig. 6: RMS vs sprung mass, 100 km/h (hollow: run ended "
                 "at a breach)")


def plot_tracking(results: Sequence, labels: Sequence[str], path: str | os.PathLike,
                  title: str = "") -> str:
    """Figs. 7-8: x1, x2 and the tracking error :math:`z_1 - y_1` with its funnel.

    The funnel is step 1's of the first run's controller parameters
    (:math:`-\\delta_L\\rho_L \\le e_1 \\le \\delta_U\\rho_U`, Remark 1).
    """
    import numpy as np

    from .ppf import PrescribedPerformance

    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    t_end = 0.0
    for res, lab in zip(results, labels):
        lab = _label(res, lab)
        if not res.time.size:
            axes[0].plot([], [], label=lab)
            continue
        axes[0].plot(res.time, res["x1"], lw=0.8, label=lab)
        axes[1].plot(res.time, res["x2"], lw=0.8)
        axes[2].plot(res.time, res["z1"] - res["y1"], lw=0.8)
        t_end = max(t_end, res.time[-1])
    if results:
        t = np.linspace(0.0, max(t_end, results[0].scenario.duration), 2000)
        lo, hi = PrescribedPerformance(results[0].scenario.controller.ppf1).bounds(t)
        axes[2].plot(t, hi, "g:", lw=1.0, label="PPF bounds (step 1)")
        axes[2].plot(t, lo, "g:", lw=1.0)
    for ax, yl in zip(axes, ("$x_1$ [m]", "$x_2$ [m/s]", "$z_1 - y_1$ [m]")):
        ax.set_ylabel(yl)
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[2].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path, title)


def plot_run(result, path: str | os.PathLike) -> str:
    """:func:`plot_runs` for one run, labelled by its controller."""
    return plot_runs([result], [result.controller], path, title=result.title)
