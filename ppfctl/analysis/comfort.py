"""Ride comfort: the ISO 2631-1 weighting and the comfort quantities of a run.

:math:`W_k` (vertical whole-body vibration) as the analog filter of ISO
2631-1:1997 Annex A / ISO 8041 (:func:`wk_filter`), its digital realisation at
a sample rate (:func:`wk_sos`), and the comfort quantities of a sampled
acceleration: the weighted RMS :math:`a_w` (:func:`weighted_rms`), the
vibration dose value (:func:`vdv`), the crest factor (:func:`crest_factor`)
and the comfort reaction of ISO 2631-1 Annex C (:func:`comfort_class`). The
spectra and the Bode models of the user guide's comfort page
(``docs/comfort.md``) are in :mod:`ppfctl.analysis.frequency`.
"""
from __future__ import annotations

import functools
import math
from typing import Any

import control
import numpy as np
from scipy import signal

from .signals import rms

__all__ = ["WK_PARAMETERS", "WK_TABLE3", "COMFORT_REACTIONS", "wk_filter", "wk_sos",
           "weighted_acceleration", "weighted_rms", "vdv", "crest_factor", "comfort_class"]

#: Parameters of :math:`W_k` (ISO 2631-1:1997 Table A.2; ISO 8041): band
#: limits f1, f2 [Hz] (Butterworth, Q = 1/sqrt 2), acceleration-velocity
#: transition f3, f4, Q4 and upward step f5, Q5, f6, Q6; gain K.
WK_PARAMETERS = {"f1": 0.4, "Q1": 1 / math.sqrt(2), "f2": 100.0, "Q2": 1 / math.sqrt(2),
                 "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91,
                 "f6": 3.35, "Q6": 0.91, "K": 1.0}

#: ISO 2631-1:1997 Table 3, :math:`W_k` at the nominal one-third-octave
#: centre frequencies 0.1-400 Hz: ``(f [Hz], factor)``. The standard prints
#: factor x 1000 to three significant figures (integers from 1000 up).
WK_TABLE3 = tuple(zip(
    (0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0,
     2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0,
     63.0, 80.0, 100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0),
    (x / 1000 for x in (
        31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477, 482, 484, 494, 531,
        631, 804, 967, 1039, 1054, 1036, 988, 902, 768, 636, 513, 405, 314, 246,
        186, 132, 88.7, 54.0, 28.5, 15.2, 7.90, 3.98, 1.95))))

#: Likely reactions to :math:`a_w` [m/s^2] in public transport, ISO 2631-1:1997
#: C.2.3: ``(from, below, reaction)``. The printed ranges overlap.
COMFORT_REACTIONS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


# --------------------------------------------------------------------------
# The weighting filter
# --------------------------------------------------------------------------
def _wk_sections() -> list[tuple[list, list, float]]:
    """``(num, den, f_pole)`` in s of the four second-order sections of :math:`W_k`.

    Every denominator is monic; ``f_pole`` [Hz] is the frequency of its poles
    (where :func:`wk_sos` prewarps).
    """
    p = WK_PARAMETERS
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5",
                                                            "f6"))
    return [
        ([1.0, 0.0, 0.0], [1.0, w1 / p["Q1"], w1 ** 2], p["f1"]),        # high pass
        ([w2 ** 2], [1.0, w2 / p["Q2"], w2 ** 2], p["f2"]),              # low pass
        # a-v transition (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2), times w4^2
        ([p["K"] * w4 ** 2 / w3, p["K"] * w4 ** 2], [1.0, w4 / p["Q4"], w4 ** 2],
         p["f4"]),
        # upward step; the (w5/w6)^2 of the standard cancels the monic scaling
        ([1.0, w5 / p["Q5"], w5 ** 2], [1.0, w6 / p["Q6"], w6 ** 2], p["f6"]),
    ]


def wk_filter() -> control.TransferFunction:
    """The analog :math:`W_k` weighting of ISO 2631-1:1997 Annex A (ISO 8041).

    :math:`W_k(s) = H_h H_l H_t H_s` with the band limits
    :math:`H_h = s^2/(s^2 + \\omega_1 s/Q_1 + \\omega_1^2)`,
    :math:`H_l = \\omega_2^2/(s^2 + \\omega_2 s/Q_2 + \\omega_2^2)`, the
    acceleration-velocity transition
    :math:`H_t = (1 + s/\\omega_3)/(1 + s/(Q_4\\omega_4) + s^2/\\omega_4^2)`
    and the upward step
    :math:`H_s = \\frac{1 + s/(Q_5\\omega_5) + s^2/\\omega_5^2}
    {1 + s/(Q_6\\omega_6) + s^2/\\omega_6^2}\\frac{\\omega_5^2}{\\omega_6^2}`,
    :math:`\\omega_i = 2\\pi f_i` (:data:`WK_PARAMETERS`).

    Returns
    -------
    control.TransferFunction
        Input ``a`` (unweighted acceleration), output ``a_w``; order 8.

    Notes
    -----
    Its magnitude matches every entry of ISO 2631-1 Table 3
    (:data:`WK_TABLE3`, 0.1-400 Hz) to the table's printed rounding; the
    largest relative difference is 0.28 % (80 Hz: 0.13237 vs 0.132).

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import wk_filter
    >>> wk = wk_filter()
    >>> [round(float(abs(wk(2j * np.pi * f))), 3) for f in (1.0, 4.0, 8.0)]
    [0.482, 0.967, 1.036]
    """
    out = control.tf([1.0], [1.0])
    for num, den, _ in _wk_sections():
        out = out * control.tf(num, den)
    return control.tf(out.num, out.den, inputs="a", outputs="a_w", name="Wk")


@functools.lru_cache(maxsize=32)
def _sos_at(fs: float) -> np.ndarray:
    rows = []
    for num, den, f_pole in _wk_sections():
        # prewarp: s = 2 fs' (z - 1)/(z + 1) with fs' chosen so that the
        # section's pole frequency maps onto itself; impossible at or above
        # Nyquist (the 100 Hz band limit at fs <= 200 Hz), plain bilinear there
        fs_w = (math.pi * f_pole / math.tan(math.pi * f_pole / fs) if f_pole < fs / 2
                else fs)
        b, a = signal.bilinear(num, den, fs=fs_w)
        rows.append(np.concatenate((b / a[0], a / a[0])))
    return np.array(rows)


def wk_sos(fs: float) -> np.ndarray:
    """:math:`W_k` as digital second-order sections at sample rate `fs` [Hz].

    Each analog section of :func:`wk_filter` is mapped by the bilinear
    transform, prewarped at the section's pole frequency (the realisation of
    ISO 8041 and Rimell & Mansfield, 2007). The result is cached per sample
    rate.

    Parameters
    ----------
    fs : float
        Sample rate [Hz], > 0.

    Returns
    -------
    ndarray, shape (4, 6)
        For :func:`scipy.signal.sosfilt`.

    Notes
    -----
    The bilinear map keeps the zero at DC (no offset leaks through) and has
    no aliasing, but squeezes the whole analog axis into ``[0, fs/2)``; the
    magnitude therefore falls short of the analog near Nyquist. At
    ``fs = 1000`` Hz (``output_dt = 1e-3``) the relative error at the
    Table 3 bands is below 0.01 % up to 12.5 Hz, -0.06 % at 20 Hz, -0.5 % at
    50 Hz, -1.4 % at 80 Hz, -3.3 % at 100 Hz and -17 % at 160 Hz (where
    :math:`W_k` = 0.0285). At ``fs = 200`` Hz it is -1.9 % at 20 Hz and
    -7.5 % at 31.5 Hz.

    Examples
    --------
    >>> from scipy import signal
    >>> from ppfctl.analysis.comfort import wk_sos
    >>> _, h = signal.sosfreqz(wk_sos(1000.0), worN=[4.0], fs=1000.0)
    >>> round(float(abs(h[0])), 3)
    0.967
    """
    if not (isinstance(fs, (int, float, np.floating)) and math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs = {fs!r} is invalid: must be a finite number > 0")
    return _sos_at(_rate_key(fs)).copy()  # the cached array stays untouched


def _rate_key(fs: float) -> float:
    # nine significant digits: the rates computed from the sample times of
    # one grid are one cache entry
    return float(f"{float(fs):.9g}")


# --------------------------------------------------------------------------
# Comfort quantities of a sampled acceleration
# --------------------------------------------------------------------------
def _samples(x: Any, t: Any, name: str = "a") -> tuple[np.ndarray, np.ndarray, float]:
    """`x` and `t` as float arrays and the sampling step; ValueError naming the rule.

    The samples must be 1-D, of equal length >= 2, finite, on a strictly
    increasing, uniform grid (a digital filter and Welch's method need one).
    """
    x = np.asarray(x, dtype=float)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise ValueError(f"{name} shape {x.shape} is invalid: must be 1-D and equal t's "
                         f"{t.shape}")
    if t.size < 2:
        raise ValueError(f"t has {t.size} sample(s): too short, needs >= 2")
    for label, v in ((name, x), ("t", t)):
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"{label}[{i}] = {v[i]} is invalid: must be finite")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0))
        raise ValueError(f"t[{i + 1}] = {t[i + 1]} is invalid: t must be strictly "
                         f"increasing (t[{i}] = {t[i]})")
    step = (t[-1] - t[0]) / (t.size - 1)
    dev = float(np.max(np.abs(dt - step)))
    if dev > 1e-6 * step:
        raise ValueError(f"t is invalid: the sampling must be uniform (mean step "
                         f"{step:.6g} s, an interval differs by {dev:.3g} s)")
    return x, t, float(step)


def _weight(a: np.ndarray, step: float) -> np.ndarray:
    # from rest: the acceleration before t[0] is taken as zero
    return signal.sosfilt(_sos_at(_rate_key(1.0 / step)), a)


def weighted_acceleration(a: Any, t: Any) -> np.ndarray:
    """The :math:`W_k`-weighted acceleration :math:`a_w(t)` of a sampled acceleration.

    Parameters
    ----------
    a : array_like
        Acceleration [m/s^2], e.g. the sprung-mass acceleration ``zs_ddot``.
    t : array_like
        Its times [s]: same length >= 2, strictly increasing, uniform.

    Returns
    -------
    ndarray
        :math:`a_w` at the times `t` [m/s^2], from :func:`wk_sos` at
        ``fs = 1/step`` applied with :func:`scipy.signal.sosfilt`, starting
        at rest.

    Raises
    ------
    ValueError
        Shapes differ, fewer than two samples, a NaN or infinity, or `t` not
        strictly increasing and uniform.

    Notes
    -----
    The high pass at 0.4 Hz settles within about 2 s; the weighted signal of
    a run that does not start at rest carries that transient.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import weighted_acceleration
    >>> t = np.arange(0, 20, 1e-3)
    >>> aw = weighted_acceleration(np.sin(2 * np.pi * 4 * t), t)
    >>> round(float(np.max(np.abs(aw[t > 10]))), 3)       # Table 3 at 4 Hz
    0.967
    """
    a, _, step = _samples(a, t)
    return _weight(a, step)


def weighted_rms(a: Any, t: Any) -> float:
    """Frequency-weighted RMS acceleration :math:`a_w` of ISO 2631-1 eq. (1).

    :math:`a_w = \\sqrt{\\frac{1}{T}\\int_0^T a_w^2(t)\\,dt}` of
    :func:`weighted_acceleration`, with the trapezoidal rule of
    :func:`ppfctl.analysis.signals.rms`.

    Parameters
    ----------
    a, t : array_like
        As :func:`weighted_acceleration`.

    Returns
    -------
    float
        :math:`a_w` [m/s^2].

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import weighted_rms
    >>> t = np.arange(0, 60, 1e-3)
    >>> round(weighted_rms(np.sqrt(2) * np.sin(2 * np.pi * 4 * t), t), 2)
    0.97
    """
    a, t, step = _samples(a, t)
    return rms(_weight(a, step), t)


def vdv(a: Any, t: Any, *, weighting: bool = True) -> float:
    """Fourth-power vibration dose value of ISO 2631-1 eq. (8) [m/s^1.75].

    :math:`VDV = \\left(\\int_0^T a_w^4(t)\\,dt\\right)^{1/4}` (trapezoidal
    rule).

    Parameters
    ----------
    a, t : array_like
        As :func:`weighted_acceleration`.
    weighting : bool
        Weight `a` with :math:`W_k` first (default); ``False`` takes `a` as
        already weighted.

    Returns
    -------
    float

    Examples
    --------
    A sine :math:`A\\sin\\omega t` over whole periods has
    :math:`VDV = A(3T/8)^{1/4}`:

    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import vdv
    >>> t = np.arange(0, 8.0 + 5e-4, 1e-3)
    >>> round(vdv(2 * np.sin(2 * np.pi * 4 * t), t, weighting=False), 4)
    2.6321
    >>> round(2 * (3 * 8.0 / 8) ** 0.25, 4)
    2.6321
    """
    a, t, step = _samples(a, t)
    aw = _weight(a, step) if weighting else a
    a2 = aw * aw  # not aw ** 4: np.power is ~30x slower here
    return float(np.trapezoid(a2 * a2, t) ** 0.25)


def crest_factor(a: Any, t: Any, *, weighting: bool = True) -> float:
    """Crest factor of ISO 2631-1 6.2.1: peak :math:`|a_w|` over the RMS :math:`a_w`.

    The basic RMS evaluation is adequate up to a crest factor of 9; above it,
    ISO 2631-1 6.3 asks for the VDV as well.

    Parameters
    ----------
    a, t : array_like
        As :func:`weighted_acceleration`.
    weighting : bool
        Weight `a` with :math:`W_k` first (default).

    Returns
    -------
    float
        NaN for a signal that is zero throughout.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import crest_factor
    >>> t = np.arange(0, 1.0 + 5e-4, 1e-3)
    >>> round(crest_factor(np.sin(2 * np.pi * 5 * t), t, weighting=False), 4)  # sqrt 2
    1.4142
    """
    a, t, step = _samples(a, t)
    aw = _weight(a, step) if weighting else a
    r = rms(aw, t)
    return float(np.max(np.abs(aw)) / r) if r > 0 else math.nan


def comfort_class(a_w: float) -> str:
    """The likely reaction to a weighted RMS acceleration, ISO 2631-1:1997 C.2.3.

    Parameters
    ----------
    a_w : float
        Weighted RMS acceleration [m/s^2] (:func:`weighted_rms`), >= 0.

    Returns
    -------
    str
        The reaction of :data:`COMFORT_REACTIONS` whose range
        ``[from, below)`` holds `a_w`; where the standard's ranges overlap,
        both, joined by ``" / "``.

    Examples
    --------
    >>> from ppfctl.analysis.comfort import comfort_class
    >>> comfort_class(0.2), comfort_class(0.55)
    ('not uncomfortable', 'a little uncomfortable / fairly uncomfortable')
    >>> comfort_class(3.0)
    'extremely uncomfortable'
    """
    if isinstance(a_w, bool) or not isinstance(a_w, (int, float, np.floating)) \
            or not math.isfinite(a_w) or a_w < 0:
        raise ValueError(f"a_w = {a_w!r} is invalid: must be a finite number >= 0")
    return " / ".join(r for lo, hi, r in COMFORT_REACTIONS if lo <= a_w < hi)
