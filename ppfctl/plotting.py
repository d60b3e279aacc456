"""Figures of runs (matplotlib, file output only)."""
from __future__ import annotations

import os
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_run", "plot_runs"]

_PANELS = (("zs_ddot", "sprung acc. [m/s$^2$]"), ("z1", "deflection $z_1$ [m]"),
           ("tyre_load_ratio", "tyre-load ratio"), ("u", "force $u$ [N]"))


def plot_runs(results: Sequence, labels: Sequence[str], path: str | os.PathLike,
              title: str = "") -> str:
    """Acceleration, deflection, tyre-load ratio and force of several runs.

    Parameters
    ----------
    results : sequence of SimulationResult
        Runs to overlay.
    labels : sequence of str
        Legend entries.
    path : path-like
        PNG file to write.
    title : str
        Figure title.

    Returns
    -------
    str
        The path written.
    """
    fig, axes = plt.subplots(len(_PANELS), 1, figsize=(8, 9), sharex=True)
    for res, lab in zip(results, labels):
        for ax, (sig, _) in zip(axes, _PANELS):
            ax.plot(res.time, res[sig], lw=0.7, label=lab)
    for ax, (sig, ylabel) in zip(axes, _PANELS):
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3)
    if results and results[0].time.size:
        z_max = results[0].scenario.plant.z_max
        axes[1].axhline(z_max, color="k", ls="--", lw=0.6)
        axes[1].axhline(-z_max, color="k", ls="--", lw=0.6)
        axes[2].axhline(1.0, color="k", ls="--", lw=0.6)
        axes[2].axhline(-1.0, color="k", ls="--", lw=0.6)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = os.fspath(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_run(result, path: str | os.PathLike) -> str:
    """:func:`plot_runs` for one run, labelled by its controller."""
    return plot_runs([result], [result.controller], path, title=result.title)
