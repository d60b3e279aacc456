"""Frequency-domain analysis: spectra of runs and linearised models for Bode plots.

* **Spectra of runs**: Welch power spectral density (:func:`acceleration_psd`)
  and the H1 estimate of the transmissibility :math:`Z_s/Z_r`
  (:func:`transmissibility`).
* **Linearised models**: the passive quarter car driven by the road velocity
  (:func:`linear_quarter_car`) and the bioinspired reference model driven by
  the base acceleration (:func:`linear_reference`).
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

import control
import numpy as np
from scipy import signal

from ..blocks.signals import PLANT_OUTPUTS, PLANT_STATES
from ..blocks.plant import plant_block
from ..blocks.signals import REFERENCE_STATES
from ..blocks.reference import reference_block
from ..params.scenario import Scenario, paper_scenario
from .comfort import _samples, _weight

__all__ = ["acceleration_psd", "Transmissibility", "transmissibility", "QUARTER_CAR_OUTPUTS",
           "linear_quarter_car", "linear_reference"]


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
        As :func:`~ppfctl.analysis.comfort.weighted_acceleration`.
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
    >>> from ppfctl.analysis.frequency import acceleration_psd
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
        As :func:`~ppfctl.analysis.comfort.weighted_acceleration`, for either signal.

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
    >>> from ppfctl.analysis.frequency import transmissibility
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
    >>> from ppfctl.analysis.frequency import linear_quarter_car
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
    >>> from ppfctl.analysis.frequency import linear_reference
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
