"""Ride comfort and frequency-domain analysis: ISO 2631-1 weighting, spectra, Bode models.

Three parts (user guide: ``docs/comfort.md``):

* **ISO 2631-1 weighting** :math:`W_k` (vertical whole-body vibration) as the
  analog filter of ISO 2631-1:1997 Annex A / ISO 8041 (:func:`wk_filter`), its
  digital realisation at a sample rate (:func:`wk_sos`), and the comfort
  quantities of a sampled acceleration: the weighted RMS :math:`a_w`
  (:func:`weighted_rms`), the vibration dose value (:func:`vdv`), the crest
  factor (:func:`crest_factor`) and the comfort reaction of ISO 2631-1
  Annex C (:func:`comfort_class`).
* **Spectra of runs**: Welch power spectral density (:func:`acceleration_psd`)
  and the H1 estimate of the transmissibility :math:`Z_s/Z_r`
  (:func:`transmissibility`).
* **Linearised models** for Bode plots: the passive quarter car driven by the
  road velocity (:func:`linear_quarter_car`) and the bioinspired reference
  model driven by the base acceleration (:func:`linear_reference`).
"""
from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple, Sequence

import control
import numpy as np
from scipy import signal

from .signals import rms
from ..params.scenario import Scenario, paper_scenario
from ..blocks.plant import PLANT_OUTPUTS, PLANT_STATES, plant_block
from ..blocks.reference import REFERENCE_STATES, reference_block

__all__ = [
    "WK_PARAMETERS", "WK_TABLE3", "COMFORT_REACTIONS", "wk_filter", "wk_sos",
    "weighted_acceleration", "weighted_rms", "vdv", "crest_factor", "comfort_class",
    "acceleration_psd", "Transmissibility", "transmissibility", "QUARTER_CAR_OUTPUTS",
    "linear_quarter_car", "linear_reference",
]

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


# --------------------------------------------------------------------------
# Spectra of runs
# --------------------------------------------------------------------------
def _welch_kw(n: int, step: float, segment_s: float) -> dict:
    """Welch settings: Hann segments of `segment_s` (at most the record), 50 % overlap."""
    if not (isinstance(segment_s, (int, float)) and math.isfinite(segment_s)
            and segment_s > 0):
        raise ValueError(f"segment_s = {segment_s!r} is invalid: must be a finite "
                         "number > 0")
    nper = min(n, int(round(segment_s / step)))
    if nper < 2:
        raise ValueError(f"segment_s = {segment_s!r} is invalid: a segment must hold "
                         f">= 2 samples (step {step:.6g} s)")
    return {"fs": 1.0 / step, "window": "hann", "nperseg": nper, "noverlap": nper // 2,
            "detrend": "constant"}


def acceleration_psd(a: Any, t: Any, *, segment_s: float = 8.0,
                     weighting: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of an acceleration (Welch's method).

    Parameters
    ----------
    a, t : array_like
        As :func:`weighted_acceleration`.
    segment_s : float
        Segment length [s] (shortened to the record if longer). The default
        8 s gives 0.125 Hz bins (Hann noise bandwidth 0.19 Hz), a quarter of
        the half-power bandwidth of the passive body mode
        (:math:`2\\zeta f_n \\approx 0.76` Hz at 1.18 Hz): shorter segments
        flatten that peak (with 4 s, :func:`transmissibility` reads about
        10 % low there). A 50 s run then averages 11 segments, a 30 s run 6.
    weighting : bool
        The PSD of :math:`a_w` instead of `a`.

    Returns
    -------
    f : ndarray
        Frequencies [Hz], 0 to Nyquist.
    psd : ndarray
        [(m/s^2)^2/Hz]; its integral over `f` is the mean square.

    Notes
    -----
    Hann window, 50 % overlap, mean removed per segment
    (:func:`scipy.signal.welch`).

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import acceleration_psd
    >>> t = np.arange(0, 20, 1e-3)
    >>> f, p = acceleration_psd(np.sin(2 * np.pi * 5 * t), t)
    >>> float(f[np.argmax(p)]), round(float(np.trapezoid(p, f)), 3)
    (5.0, 0.5)
    """
    a, _, step = _samples(a, t)
    if weighting:
        a = _weight(a, step)
    return signal.welch(a, **_welch_kw(a.size, step, segment_s))


class Transmissibility(NamedTuple):
    """H1 estimate of a frequency response from a record (:func:`transmissibility`)."""

    #: Frequencies [Hz], from the first nonzero bin to Nyquist.
    f: np.ndarray
    #: Complex response :math:`H_1 = S_{xy}/S_{xx}`.
    H: np.ndarray
    #: Magnitude-squared coherence :math:`|S_{xy}|^2/(S_{xx}S_{yy})` in [0, 1].
    coherence: np.ndarray

    @property
    def magnitude(self) -> np.ndarray:
        """:math:`|H_1|`."""
        return np.abs(self.H)


def transmissibility(data: Any, *, input_label: str = "zr", output_label: str = "x1",
                     segment_s: float = 8.0) -> Transmissibility:
    """The transmissibility :math:`|Z_s/Z_r|` of a run by the H1 estimator.

    Parameters
    ----------
    data : SimulationResult or (x, y, t)
        A run (its signals `input_label` and `output_label` and its
        ``time``), or input samples, output samples and times.
    input_label, output_label : str
        Signals of a run: road height ``zr`` and sprung-mass height ``x1``
        (:math:`z_s`) by default.
    segment_s : float
        Welch segment length [s], as :func:`acceleration_psd`. With 8 s the
        estimate from a 30 s passive run at 100 km/h deviates from
        :func:`linear_quarter_car` by 0.6 % (median over the bins of
        0.5-40 Hz; at most 7 %, the scatter of six averages) without bias.

    Returns
    -------
    Transmissibility
        ``f``, ``H``, ``coherence`` (and ``magnitude``).

    Raises
    ------
    ValueError
        As :func:`weighted_acceleration`, for either signal.

    Notes
    -----
    :math:`H_1(f) = S_{xy}(f)/S_{xx}(f)` from Welch cross and auto spectra;
    output noise (here: the nonlinearity and the controller's own dynamics)
    averages out of :math:`S_{xy}`, and the coherence says how linear the
    path is. A record of a single segment has coherence 1 by construction
    and says nothing about linearity.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import transmissibility
    >>> t = np.arange(0, 40, 1e-3)
    >>> x = np.random.default_rng(0).standard_normal(t.size)
    >>> est = transmissibility((x, 0.5 * x, t))
    >>> bool(np.allclose(est.magnitude, 0.5)), bool(np.allclose(est.coherence, 1))
    (True, True)
    """
    if isinstance(data, (tuple, list)):
        if len(data) != 3:
            raise ValueError(f"data has {len(data)} items: must be a SimulationResult "
                             "or (x, y, t)")
        x, y, t = data
    else:
        x, y, t = data.outputs[input_label], data.outputs[output_label], data.time
    x, t, step = _samples(x, t, input_label)
    y, _, _ = _samples(y, t, output_label)
    kw = _welch_kw(x.size, step, segment_s)
    f, sxx = signal.welch(x, **kw)
    _, syy = signal.welch(y, **kw)
    _, sxy = signal.csd(x, y, **kw)  # conj(X) Y
    keep = f > 0  # the mean is removed per segment: nothing at DC
    with np.errstate(invalid="ignore", divide="ignore"):
        coh = np.abs(sxy) ** 2 / (sxx * syy)
    return Transmissibility(f[keep], sxy[keep] / sxx[keep], coh[keep])


# --------------------------------------------------------------------------
# Linearised models for Bode plots
# --------------------------------------------------------------------------
def _scenario(scenario: Scenario | str | None) -> Scenario:
    if scenario is None or isinstance(scenario, str):
        return paper_scenario(scenario or "random")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario = {scenario!r} is invalid: must be a Scenario or a name")
    return scenario


#: Outputs of :func:`linear_quarter_car`.
QUARTER_CAR_OUTPUTS = ("zs_ddot", "x1", "z1", "tyre_load_ratio", "zr")

# a 1e-10 step: the forward difference of control.linearize then carries no
# visible trace of the k_s2 z1^2 and c_s2 z2^2 terms (1e-6 shifts k_s1/m_s by 5e-4)
_LIN_EPS = 1e-10


def linear_quarter_car(scenario: Scenario | str | None = None) -> control.StateSpace:
    """The passive quarter car linearised at rest, driven by the road velocity.

    :func:`control.linearize` of :func:`~ppfctl.blocks.plant.plant_block` at zero
    state and input, with ``u = 0`` (passive) and ``w = 0``, in series with
    the road :math:`\\dot z_r \\mapsto z_r = \\int \\dot z_r\\,dt`. The road
    velocity is the natural input: it is what eq. (56)'s noise drives (almost
    white), and a road-displacement input would make the tyre-damper path
    improper.

    Parameters
    ----------
    scenario : Scenario or str, optional
        Its plant parameters are used; default the random-road scenario.

    Returns
    -------
    control.StateSpace
        Input ``zr_dot``; outputs :data:`QUARTER_CAR_OUTPUTS`
        (``zs_ddot / zr_dot`` is the sprung acceleration per road velocity,
        ``x1 / zr`` the displacement transmissibility); states
        ``x1..x4, zr``.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import linear_quarter_car
    >>> car = linear_quarter_car()
    >>> modes = np.linalg.eigvals(car.A)
    >>> sorted(round(float(abs(m.imag)) / (2 * np.pi), 2) for m in modes if m.imag > 0)
    [1.18, 13.46]
    """
    scn = _scenario(scenario)
    car = control.linearize(plant_block(scn.plant), np.zeros(4), np.zeros(4), name="plant",
                            copy_names=True, eps=_LIN_EPS)
    road = control.ss(0.0, 1.0, [[1.0], [0.0]], [[0.0], [1.0]], inputs="zr_dot",
                      outputs=["zr", "zr_dot"], states="zr", name="road")
    return control.interconnect(
        [car, road], connections=[["plant.zr", "road.zr"], ["plant.zr_dot", "road.zr_dot"]],
        inplist=["road.zr_dot"], inputs="zr_dot",
        outlist=[f"plant.{s}" for s in QUARTER_CAR_OUTPUTS[:-1]] + ["road.zr"],
        outputs=list(QUARTER_CAR_OUTPUTS), states=list(PLANT_STATES) + ["zr"],
        ignore_inputs=["plant.u", "plant.w"],
        ignore_outputs=[f"plant.{s}" for s in PLANT_OUTPUTS if s not in QUARTER_CAR_OUTPUTS],
        name="quarter_car")


def linear_reference(scenario: Scenario | str | None = None) -> control.StateSpace:
    """The bioinspired reference model (eq. 6-8) linearised at rest.

    Parameters
    ----------
    scenario : Scenario or str, optional
        Its reference parameters are used; default the random-road scenario.

    Returns
    -------
    control.StateSpace
        Input ``a_base`` (:math:`\\ddot z_u`, or the road acceleration with
        ``reference.base = "road"``); outputs ``y1`` (the reference
        deflection that :math:`z_1` tracks) and ``a_abs``
        :math:`= \\ddot y_1 + \\ddot z_u`, the absolute acceleration of the
        reference mass: the sprung acceleration of a perfect tracker.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.comfort import linear_reference
    >>> ref = linear_reference()
    >>> g = ref(2j * np.pi * 2.0)          # 2 Hz, an order above its 0.19 Hz mode
    >>> round(float(abs(g[1, 0])), 4)
    0.0091
    """
    scn = _scenario(scenario)
    lin = control.linearize(reference_block(scn.reference), np.zeros(2), np.zeros(1),
                            eps=_LIN_EPS)
    # y2' = A[1] y + B[1] a_base is the relative acceleration; add the base's
    C = np.vstack((lin.C[0], lin.A[1]))
    D = np.vstack((lin.D[0], lin.B[1] + 1.0))
    return control.ss(lin.A, lin.B, C, D, inputs="a_base", outputs=["y1", "a_abs"],
                      states=list(REFERENCE_STATES), name="reference")

