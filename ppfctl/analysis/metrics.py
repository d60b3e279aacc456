"""Performance metrics of Sec. 4: the RMS values of eq. (57)
(:func:`~ppfctl.analysis.signals.rms`), the ride-safety limits of eq. (4)-(5)
and ISO 2631-1 comfort (:mod:`ppfctl.analysis.comfort`)."""
from __future__ import annotations

import math

import numpy as np

from .comfort import vdv, weighted_acceleration
from .signals import rms

__all__ = ["METRIC_NAMES", "run_metrics"]

#: Keys of :func:`run_metrics`, in report order.
METRIC_NAMES = ("rms_acc", "max_deflection", "max_tyre_load_ratio", "rms_force",
                "max_force", "rms_acc_wk", "vdv", "rms_tyre_load_ratio")


def run_metrics(t: np.ndarray, zs_ddot: np.ndarray, z1: np.ndarray,
                tyre_load_ratio: np.ndarray, u: np.ndarray) -> dict:
    """The metrics of one run.

    Returns
    -------
    dict
        ``rms_acc`` (RMS sprung acceleration [m/s^2], eq. 57), ``max_deflection``
        (max :math:`|z_s - z_u|` [m], eq. 5), ``max_tyre_load_ratio`` (max
        :math:`|F_t + F_b|/((m_s+m_u)g)`, eq. 4), ``rms_force`` and ``max_force``
        (actuator force [N]), ``rms_acc_wk`` (the ISO 2631-1 weighted RMS
        :math:`a_w` of the sprung acceleration [m/s^2]) and ``vdv`` (its
        vibration dose value [m/s^1.75]); these two are None for fewer
        than two samples. ``rms_tyre_load_ratio``: RMS of the dynamic tyre
        load as a ratio of the static one, :math:`(F_t + F_b)/((m_s+m_u)g)`
        (the normalisation of ``max_tyre_load_ratio``), which
        :func:`ppfctl.analysis.covariance.covariance_metrics` predicts for a linear loop.

    Notes
    -----
    The :math:`W_k` filter needs a uniform grid. When the duration is not a
    multiple of the output step, the simulated grid ends in one shorter
    interval; ``rms_acc_wk`` and ``vdv`` leave that interval out.
    """
    out = {
        "rms_acc": rms(zs_ddot, t),
        "max_deflection": float(np.max(np.abs(z1))),
        "max_tyre_load_ratio": float(np.max(np.abs(tyre_load_ratio))),
        "rms_force": rms(u, t),
        "max_force": float(np.max(np.abs(u))),
        "rms_acc_wk": None,
        "vdv": None,
        "rms_tyre_load_ratio": rms(tyre_load_ratio, t),
    }
    n = t.size
    if n > 2 and not math.isclose(t[-1] - t[-2], t[1] - t[0], rel_tol=1e-6):
        n -= 1
    if n >= 2:
        aw = weighted_acceleration(zs_ddot[:n], t[:n])
        out["rms_acc_wk"] = rms(aw, t[:n])
        out["vdv"] = vdv(aw, t[:n], weighting=False)
    return out
