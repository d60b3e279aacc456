"""Quantities of one sampled signal: the RMS of eq. (57).

Its own module because the comfort quantities (:mod:`ppfctl.analysis.comfort`)
and a run's metrics (:mod:`ppfctl.analysis.metrics`) both build on it, and the
metrics build on comfort.
"""
from __future__ import annotations

import numpy as np

__all__ = ["rms"]


def rms(signal: np.ndarray, t: np.ndarray) -> float:
    """Root mean square of eq. (57), :math:`\\sqrt{\\frac{1}{T}\\int_0^T \\chi^2 dt}`.

    The integral is the trapezoidal rule on the samples; ``T`` is the span of
    ``t``.

    Parameters
    ----------
    signal, t : array_like
        Samples and their (increasing) times, same length >= 2.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.signals import rms
    >>> t = np.linspace(0, 1, 10001)
    >>> round(rms(np.sin(2 * np.pi * t), t), 6)      # 1/sqrt(2)
    0.707107
    """
    signal = np.asarray(signal, dtype=float)
    t = np.asarray(t, dtype=float)
    if signal.shape != t.shape or t.ndim != 1:
        raise ValueError(f"signal shape {signal.shape} is invalid: must equal t's {t.shape}")
    if t.size < 2:
        return float(abs(signal[0])) if t.size else float("nan")
    span = t[-1] - t[0]
    return float(np.sqrt(np.trapezoid(signal ** 2, t) / span))
