"""Parameter sets of the paper, as validated frozen dataclasses.

Every number of Sec. 4 of Hu et al. lives here, in one place, with the reading
of the paper that the evidence supports (see the docs' errata page):

* :class:`SuspensionParams` -- Table 1 in the corrected row-pair reading
  (:doc:`reading 1 </readings>`); :meth:`SuspensionParams.printed_table1` gives the literal, unstable
  table.
* :class:`BioinspiredParams` -- Table 2, with :math:`\\theta_2` derived from
  :math:`L_1\\sin\\theta_1 = L_2\\sin\\theta_2` (:doc:`reading 4 </readings>`).
* :class:`PPF` and :class:`ControllerParams` -- eq. (13)-(18), Remark 1.
* :class:`RandomRoad`, :class:`BumpRoad`, :class:`SineRoad`, :class:`FileRoad`
  and :class:`Disturbance` -- eq. (56), (58), Sec. 4.3, Table 5.
* :class:`ActuatorParams` -- how the controller is realised: sampling with a
  zero-order hold, a first-order actuator lag and sensor noise (the paper's
  ideal continuous controller by default); :func:`plant_mismatch` gives the
  overrides of a plant that differs from what the controllers assume.
* :class:`Scenario` -- one of the paper's three test cases (Sec. 4.1-4.3), each
  with its own controller parameters and initial state; any field can be
  overridden by a dotted key such as ``"plant.m_s"`` or
  ``"controller.ppf1.rho0"``.

Validation happens at construction: a bad value raises :class:`ValueError`
naming the field and the rule it breaks.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

__all__ = [
    "SuspensionParams", "BioinspiredParams", "PPF", "ControllerParams", "FACParams",
    "RandomRoad", "BumpRoad", "SineRoad", "FileRoad", "Disturbance", "ActuatorParams",
    "Scenario", "paper_scenario", "plant_mismatch", "SCENARIOS", "KMH", "PRESETS", "preset",
    "load_params",
]

#: One km/h in m/s (eq. 56 uses V in m/s, :doc:`reading 2 </readings>`).
KMH = 1.0 / 3.6


def _fail(owner: str, name: str, value: Any, rule: str) -> None:
    raise ValueError(f"{owner}.{name} = {value!r} is invalid: must be {rule}")


def _finite(owner: str, obj: Any) -> None:
    """Every float field of `obj` must be finite (NaN and inf are rejected)."""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not math.isfinite(v):
            _fail(owner, f.name, v, "a finite number")


def _positive(owner: str, obj: Any, *names: str) -> None:
    for n in names:
        if not getattr(obj, n) > 0:
            _fail(owner, n, getattr(obj, n), "> 0")


def _nonnegative(owner: str, obj: Any, *names: str) -> None:
    for n in names:
        if not getattr(obj, n) >= 0:
            _fail(owner, n, getattr(obj, n), ">= 0")


def _choice(owner: str, obj: Any, name: str, options: tuple[str, ...]) -> None:
    v = getattr(obj, name)
    if v not in options:
        _fail(owner, name, v, "one of " + ", ".join(repr(o) for o in options))


# --------------------------------------------------------------------------
# Plant (Table 1, eq. 55)
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class SuspensionParams:
    """Quarter-car parameters, Table 1 in the row-pair reading (:doc:`reading 1 </readings>`).

    Parameters
    ----------
    m_s, m_u : float
        Sprung and unsprung mass [kg].
    k_s1, k_s2, k_s3 : float
        Spring coefficients of eq. (55) [N/m, N/m^2, N/m^3].
    c_s1, c_s2 : float
        Damper coefficients of eq. (55) [N s/m, N s^2/m^2].
    k_t, c_t : float
        Tyre stiffness [N/m] and damping [N s/m], eq. (1).
    damper : {"printed", "symmetric"}
        ``"printed"`` uses :math:`c_{s2} z_2^2` exactly as eq. (55) prints it
        (one-sided); ``"symmetric"`` uses :math:`c_{s2} z_2 |z_2|`.
    g : float
        Gravity [m/s^2] for the tyre-load ratio of eq. (4).
    z_max : float
        Maximum suspension stroke of eq. (5) [m] (0.1 m, Sec. 4.1).

    Notes
    -----
    The printed Table 1 has its cells shifted (m_u in N/m, k_t in kg). With the
    row-pair reading used here the passive suspension reproduces the passive
    columns of Tables 3 and 5; :meth:`printed_table1` gives the literal table,
    whose negative linear stiffness makes the passive car unstable.
    """

    m_s: float = 240.0
    m_u: float = 23.61
    k_s1: float = 15394.0
    k_s2: float = -73696.0
    k_s3: float = 3170400.0
    k_t: float = 181818.88
    c_s1: float = 1385.4
    c_s2: float = 524.28
    c_t: float = 13.8
    damper: str = "printed"
    g: float = 9.81
    z_max: float = 0.1

    def __post_init__(self) -> None:
        o = "plant"
        _finite(o, self)
        _positive(o, self, "m_s", "m_u", "k_t", "g", "z_max")
        _nonnegative(o, self, "c_t")
        _choice(o, self, "damper", ("printed", "symmetric"))

    @classmethod
    def printed_table1(cls) -> "SuspensionParams":
        """Table 1 read literally, cell by cell (unstable: k_s1 < 0).

        Kept so that the misprint can be demonstrated; never a default.
        """
        return cls(m_s=240.0, m_u=15394.0, k_s1=-73696.0, k_s2=3170400.0,
                   k_s3=181818.88, k_t=23.61, c_t=1385.4, c_s1=524.28,
                   c_s2=13.8)

    @property
    def weight(self) -> float:
        """Static load of the whole quarter car, :math:`(m_s + m_u) g` [N]."""
        return (self.m_s + self.m_u) * self.g


# --------------------------------------------------------------------------
# Bioinspired reference (Table 2, eq. 6-8)
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class BioinspiredParams:
    """X-shaped bioinspired reference model, Table 2 and eq. (6)-(8).

    Parameters
    ----------
    M : float
        Isolated mass [kg].
    k_v, k_h : float
        Vertical and horizontal spring stiffness [N/m].
    L1, L2 : float
        Rod lengths [m], ``L1 < L2``.
    theta1 : float
        Angle of the short rod [rad]; :attr:`theta2` follows from the geometry.
    mu1, mu2 : float
        Air damping [N s/m] and rotational friction coefficient.
    n_x : float
        Number of joints (not given by the paper; 3 is the natural reading of
        Fig. 3, :doc:`reading 5 </readings>`). It only scales the friction term.
    base : {"unsprung", "road"}
        What drives the reference, :math:`\\ddot z_u` (eq. 6, 8: the unsprung
        mass, the default) or the road acceleration :math:`\\ddot z_r` (a
        reading of Sec. 4, for the study of the published numbers).
    """

    M: float = 240.0
    k_v: float = 250.0
    k_h: float = 500.0
    L1: float = 0.1
    L2: float = 0.2
    theta1: float = math.pi / 6
    mu1: float = 1.0
    mu2: float = 0.155
    n_x: float = 3.0
    base: str = "unsprung"

    def __post_init__(self) -> None:
        o = "reference"
        _finite(o, self)
        _choice(o, self, "base", ("unsprung", "road"))
        _positive(o, self, "M", "L1", "L2")
        _nonnegative(o, self, "k_v", "k_h", "mu1", "mu2", "n_x")
        if not self.L1 < self.L2:
            _fail(o, "L1", self.L1, f"< L2 = {self.L2}")
        if not 0 < self.theta1 < math.pi / 2:
            _fail(o, "theta1", self.theta1, "in (0, pi/2)")

    @property
    def theta2(self) -> float:
        """Long-rod angle from :math:`L_1\\sin\\theta_1 = L_2\\sin\\theta_2`.

        Table 2 omits it; this geometry makes :math:`h_1(0) = 0` (:doc:`reading 4 </readings>`).
        """
        return math.asin(self.L1 * math.sin(self.theta1) / self.L2)

    @property
    def y1_domain(self) -> tuple[float, float]:
        """Open interval of :math:`y_1` where eq. (7) is real (:math:`|v| < L_1`)."""
        v0 = self.L1 * math.sin(self.theta1)
        return (2.0 * (-self.L1 - v0), 2.0 * (self.L1 - v0))


# --------------------------------------------------------------------------
# Prescribed performance (Sec. 3.1, Remark 1) and the controller (eq. 13-18)
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class PPF:
    """A prescribed performance funnel for one step of the controller.

    The upper performance function is
    :math:`\\rho_U(t) = (\\rho_0 - \\rho_\\infty) e^{-l t} + \\rho_\\infty`.
    Without the ``lower_*`` fields the funnel is symmetric,
    :math:`\\xi = e/\\rho` (eq. 10-12). With them it is the asymmetric funnel of
    Remark 1, :math:`\\xi = (e - (\\rho_U - \\rho_L)/2) / ((\\rho_U + \\rho_L)/2)`.
    The error is confined to :math:`-\\delta_L < \\xi < \\delta_U`.

    Parameters
    ----------
    rho0, rho_inf, l : float
        Initial value, limit and rate of the (upper) performance function;
        ``rho0 >= rho_inf > 0`` (equality gives a constant function), ``l >= 0``.
    delta_L, delta_U : float
        Bounds of eq. (10)-(12), both > 0.
    lower_rho0, lower_rho_inf, lower_l : float or None
        Lower performance function of Remark 1; all three or none.
    """

    rho0: float
    rho_inf: float
    l: float
    delta_L: float = 1.0
    delta_U: float = 1.0
    lower_rho0: float | None = None
    lower_rho_inf: float | None = None
    lower_l: float | None = None
    owner: str = field(default="ppf", repr=False, compare=False)

    def __post_init__(self) -> None:
        o = self.owner
        _finite(o, self)
        _positive(o, self, "rho_inf", "delta_L", "delta_U")
        _nonnegative(o, self, "l")
        if not self.rho0 >= self.rho_inf:
            _fail(o, "rho0", self.rho0, f">= rho_inf = {self.rho_inf}")
        lower = (self.lower_rho0, self.lower_rho_inf, self.lower_l)
        if any(v is not None for v in lower):
            if any(v is None for v in lower):
                _fail(o, "lower_rho0", self.lower_rho0,
                      "given together with lower_rho_inf and lower_l")
            for n in ("lower_rho0", "lower_rho_inf", "lower_l"):
                v = getattr(self, n)
                if not math.isfinite(v):
                    _fail(o, n, v, "a finite number")
            if not self.lower_rho_inf > 0:
                _fail(o, "lower_rho_inf", self.lower_rho_inf, "> 0")
            if not self.lower_l >= 0:
                _fail(o, "lower_l", self.lower_l, ">= 0")
            if not self.lower_rho0 >= self.lower_rho_inf:
                _fail(o, "lower_rho0", self.lower_rho0,
                      f">= lower_rho_inf = {self.lower_rho_inf}")

    @property
    def asymmetric(self) -> bool:
        """True for the two-sided funnel of Remark 1."""
        return self.lower_rho0 is not None

    def lower(self) -> tuple[float, float, float]:
        """``(rho0, rho_inf, l)`` of the lower performance function."""
        if self.asymmetric:
            return (self.lower_rho0, self.lower_rho_inf, self.lower_l)
        return (self.rho0, self.rho_inf, self.l)

    def upper(self) -> tuple[float, float, float]:
        """``(rho0, rho_inf, l)`` of the upper performance function."""
        return (self.rho0, self.rho_inf, self.l)


@dataclass(frozen=True)
class ControllerParams:
    """Gains, funnels and readings of the approximation-free controller.

    Parameters
    ----------
    k1, k2, k3 : float
        Positive gains of eq. (14), (16) and (18).
    ppf1, ppf2, ppf3 : PPF
        Funnels of the three steps.
    u2_form : {"eq16", "remark4"}
        ``"eq16"``: :math:`u_2 = -k_2\\varepsilon_2/\\theta` as printed in
        eq. (16); ``"remark4"``: :math:`u_2 = -k_2\\varepsilon_2` as Remark 4
        and eq. (28) use it.
    transform : {"eq12", "exact"}
        ``"eq12"``: :math:`\\varepsilon = \\ln((\\delta_L+\\xi)/(\\delta_U-\\xi))`
        as printed; ``"exact"``: the true inverse of eq. (11), which is half of
        it.
    m_s_nominal : float or None
        Sprung mass the controller believes, :math:`\\theta = 1/m_s`; ``None``
        means the plant's own mass (no uncertainty). Set it to study mass
        uncertainty (Fig. 6: the controllers stay at 240 kg).
    on_breach : {"stop", "clip"}
        What to do when a :math:`\\xi_i` leaves its funnel: stop the run and
        report it, or clip :math:`\\xi_i` just inside the bound and flag the run.
    clip_margin : float
        Relative margin used by ``"clip"``: :math:`\\xi` is held within
        :math:`(1 - \\text{margin})` of the bound.
    u_max : float or None
        Actuator force limit [N]; None: none. The force of every controller
        (eq. 18 of the proposed one, eq. 38 or 45 of the FACs) is saturated to
        :math:`[-u_{max}, u_{max}]`, continuous or sampled
        (:class:`ActuatorParams`); the FAC's adaptive law is not told.
    """

    k1: float = 0.01
    k2: float = 0.083
    k3: float = 0.834
    ppf1: PPF = PPF(0.001, 0.0001, 17.0, owner="controller.ppf1")
    ppf2: PPF = PPF(0.55, 0.1, 15.0, owner="controller.ppf2")
    ppf3: PPF = PPF(1.1, 0.95, 12.0, owner="controller.ppf3")
    u2_form: str = "eq16"
    transform: str = "eq12"
    m_s_nominal: float | None = None
    on_breach: str = "stop"
    clip_margin: float = 1e-6
    u_max: float | None = None

    def __post_init__(self) -> None:
        o = "controller"
        _finite(o, self)
        _positive(o, self, "k1", "k2", "k3", "clip_margin")
        if self.clip_margin >= 1:
            _fail(o, "clip_margin", self.clip_margin, "< 1")
        _choice(o, self, "u2_form", ("eq16", "remark4"))
        _choice(o, self, "transform", ("eq12", "exact"))
        _choice(o, self, "on_breach", ("stop", "clip"))
        if self.m_s_nominal is not None and not (
                math.isfinite(self.m_s_nominal) and self.m_s_nominal > 0):
            _fail(o, "m_s_nominal", self.m_s_nominal, "a finite number > 0 or None")
        if self.u_max is not None and not (math.isfinite(self.u_max) and self.u_max > 0):
            _fail(o, "u_max", self.u_max, "a finite number > 0 or None")
        for i in (1, 2, 3):
            p = getattr(self, f"ppf{i}")
            if not isinstance(p, PPF):
                _fail(o, f"ppf{i}", p, "a PPF")

    def ppfs(self) -> tuple[PPF, PPF, PPF]:
        """The three funnels in step order."""
        return (self.ppf1, self.ppf2, self.ppf3)


@dataclass(frozen=True)
class FACParams:
    """Fuzzy adaptive comparator of ref. [31], eq. (38)-(39), with a standard FLS.

    The paper specifies only eq. (38)-(39) (:doc:`reading 11 </readings>`); every other choice is a
    parameter here. The FLS has Gaussian memberships on two inputs, the
    suspension's :math:`(z_1, z_2)` or the tracking states
    :math:`x_{s1} = z_1 - y_1`, :math:`x_{s2} = z_2 - y_2` (``fls_inputs``;
    ``n_sets`` evenly spaced centres on ``[-range, range]``, width ``width``
    times the spacing), product inference over all ``n_sets**2`` rules and
    centre-average defuzzification, so :math:`\\phi` is a partition of unity.
    The default gains are the best feasible candidate of the grid
    :data:`ppfctl.experiments.FAC_GRID` on a tuning road (seed 1, not the
    reported seed 0); ``ppfctl reproduce fac`` shows the grid and how the
    comparison moves with the rule count and the gains.
    The adaptive law uses the sign that makes :math:`\\dot V \\le 0` for eq. (40)
    (eq. 39 as printed has the opposite sign; see the errata):
    :math:`\\dot{\\hat w} = \\gamma (e_2\\phi - \\sigma\\hat w)`.

    Parameters
    ----------
    lambda1, lambda2 : float
        Gains of eq. (38), > 0.
    n_sets : int
        Membership functions per input (>= 2).
    range_z1, range_z2 : float
        Half-ranges of the centres on x_s1 [m] and x_s2 [m/s].
    width : float
        Gaussian width relative to the centre spacing.
    gamma : float
        Adaptation gain.
    sigma : float
        sigma-modification (0: none).
    fls_inputs : {"tracking", "suspension"}
        The FLS's inputs: the tracking states :math:`(x_{s1}, x_{s2})`, or the
        suspension's :math:`(z_1, z_2)`, on which the unknown suspension force
        :math:`\\chi` of eq. (41) depends.
    """

    # the best feasible candidate of ppfctl.experiments.FAC_GRID (`ppfctl
    # reproduce fac` reports it and checks these defaults against it)
    lambda1: float = 3.0
    lambda2: float = 1e4
    n_sets: int = 5
    range_z1: float = 0.02
    range_z2: float = 0.2
    width: float = 1.0
    gamma: float = 1e4
    sigma: float = 0.0
    fls_inputs: str = "suspension"

    def __post_init__(self) -> None:
        o = "fac"
        _choice(o, self, "fls_inputs", ("tracking", "suspension"))
        _finite(o, self)
        _positive(o, self, "lambda1", "lambda2", "range_z1", "range_z2", "width")
        _nonnegative(o, self, "gamma", "sigma")
        if isinstance(self.n_sets, bool) or not isinstance(self.n_sets, (int, np.integer)) \
                or self.n_sets < 2:
            _fail(o, "n_sets", self.n_sets, "an integer >= 2")


# --------------------------------------------------------------------------
# Roads and the disturbance
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class RandomRoad:
    """Filtered white-noise road of eq. (56).

    :math:`\\dot z_r = -2\\pi n_z V z_r + 2\\pi n_0\\sqrt{G_z(n_0) V}\\,\\omega(t)`
    with V in m/s.

    Parameters
    ----------
    speed_kmh : float
        Vehicle speed [km/h].
    n_z, n0, G_z_n0 : float
        Cut-off and reference spatial frequencies [1/m] and the road roughness
        :math:`G_z(n_0)` [m^3] of eq. (56).
    hold_time : float
        Each sample of :math:`\\omega` is held this long [s]; the paper's
        numbers follow unit-variance samples held 0.01 s (:doc:`reading 2 </readings>`).
    noise : {"held", "white"}
        ``"held"``: unit-variance samples (the paper's MATLAB ``randn``
        convention); ``"white"``: samples of variance ``1/hold_time``, the
        discretisation of unit-PSD white noise.
    seed : int
        Seed of the noise sequence; the same seed gives the same road at every
        speed (as the paper's tables evidently did).
    """

    speed_kmh: float = 100.0
    n_z: float = 1e-4
    n0: float = 0.1
    G_z_n0: float = 256e-6
    hold_time: float = 0.01
    noise: str = "held"
    seed: int = 0

    kind = "random"

    def __post_init__(self) -> None:
        o = "road"
        _finite(o, self)
        _positive(o, self, "speed_kmh", "n0", "G_z_n0", "hold_time")
        _nonnegative(o, self, "n_z")
        _choice(o, self, "noise", ("held", "white"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            _fail(o, "seed", self.seed, "an integer >= 0")

    @property
    def speed(self) -> float:
        """Speed in m/s."""
        return self.speed_kmh * KMH


@dataclass(frozen=True)
class BumpRoad:
    """Single bump of eq. (58).

    :math:`z_r = \\frac{\\alpha}{4}(1 - \\cos(2\\pi V t / l))` for
    :math:`0 \\le t \\le l/V`, zero after. ``amplitude_divisor`` is the 4 of
    eq. (58) as printed (many papers use 2, which makes ``height`` the peak).
    """

    speed_kmh: float = 40.0
    height: float = 0.1
    length: float = 5.0
    amplitude_divisor: float = 4.0

    kind = "bump"

    def __post_init__(self) -> None:
        o = "road"
        _finite(o, self)
        _positive(o, self, "speed_kmh", "length", "amplitude_divisor")

    @property
    def speed(self) -> float:
        """Speed in m/s."""
        return self.speed_kmh * KMH


@dataclass(frozen=True)
class SineRoad:
    """Sinusoidal road of Sec. 4.3, :math:`z_r = A\\sin(2\\pi f t)`."""

    amplitude: float = 0.025
    frequency: float = 1.0
    speed_kmh: float = 40.0

    kind = "sine"

    def __post_init__(self) -> None:
        o = "road"
        _finite(o, self)
        _positive(o, self, "frequency", "speed_kmh")


@dataclass(frozen=True, eq=False)
class FileRoad:
    """A measured road profile in time, :math:`z_r(t)` and :math:`\\dot z_r(t)`.

    Build it with :func:`ppfctl.roads.read_road_csv` or from arrays. Between
    samples the profile is interpolated linearly; ``zr_dot`` defaults to the
    finite-difference gradient of ``zr``. Beyond the last sample the road holds
    its last value.
    """

    t: np.ndarray
    zr: np.ndarray
    zr_dot: np.ndarray | None = None
    speed_kmh: float = 0.0
    source: str = "<arrays>"

    kind = "file"

    def __post_init__(self) -> None:
        o = "road"
        t = np.asarray(self.t, dtype=float)
        zr = np.asarray(self.zr, dtype=float)
        if t.ndim != 1 or zr.ndim != 1 or t.shape != zr.shape:
            _fail(o, "zr", f"shape {zr.shape}", f"1-D with the shape of t {t.shape}")
        if t.size < 2:
            _fail(o, "t", f"{t.size} rows", ">= 2 rows")
        for name, arr in (("t", t), ("zr", zr)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                _fail(o, name, f"{arr[bad[0]]} at row {bad[0]}", "finite")
        dec = np.flatnonzero(np.diff(t) <= 0)
        if dec.size:
            _fail(o, "t", f"t[{dec[0] + 1}] = {t[dec[0] + 1]} after {t[dec[0]]}",
                  "strictly increasing")
        if self.zr_dot is None:
            zd = np.gradient(zr, t)
        else:
            zd = np.asarray(self.zr_dot, dtype=float)
            if zd.shape != t.shape:
                _fail(o, "zr_dot", f"shape {zd.shape}", f"the shape of t {t.shape}")
            bad = np.flatnonzero(~np.isfinite(zd))
            if bad.size:
                _fail(o, "zr_dot", f"{zd[bad[0]]} at row {bad[0]}", "finite")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "zr", zr)
        object.__setattr__(self, "zr_dot", zd)


@dataclass(frozen=True)
class Disturbance:
    """Sprung-mass disturbance of Table 5: :math:`w = a_1\\sin 2\\pi f_1 t + a_2\\sin 2\\pi f_2 t`.

    The paper's :math:`w = \\sin 3\\pi t + 0.2\\sin 30\\pi t` is read as an
    acceleration [m/s^2] of the sprung mass, i.e. a force :math:`m_s w`
    (``kind="acceleration"``, :doc:`reading 3 </readings>`); ``kind="force"`` applies it as a force
    in newtons, which leaves the passive RMS unchanged to three digits.
    """

    enabled: bool = False
    a1: float = 1.0
    f1: float = 1.5
    a2: float = 0.2
    f2: float = 15.0
    kind: str = "acceleration"

    def __post_init__(self) -> None:
        o = "disturbance"
        _finite(o, self)
        _nonnegative(o, self, "f1", "f2")
        _choice(o, self, "kind", ("acceleration", "force"))
        if not isinstance(self.enabled, (bool, np.bool_)):
            _fail(o, "enabled", self.enabled, "True or False")


# --------------------------------------------------------------------------
# Realisation of the controller: sampling, actuator lag, sensor noise
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class ActuatorParams:
    """How the controller reaches the plant: sampling, actuator lag, sensor noise.

    The defaults are the paper's ideal controller: continuous in time, its
    force applied as computed, the states measured exactly. Setting `period`
    makes it a sampled-data controller (:mod:`ppfctl.sampled`): at each
    instant :math:`t_k = k T` it reads the (noisy) states, computes its
    command :math:`u_k`, and a zero-order hold keeps :math:`u_k` until
    :math:`t_{k+1}`; with `lag_hz` the applied force :math:`F` follows the
    held command through :math:`\\dot F = 2\\pi f_a (u_k - F)`, from rest
    (:math:`F(0) = 0`).

    Parameters
    ----------
    period : float or None
        Sampling period T [s]; None: continuous. :func:`ppfctl.simulate`
        requires it to be an integer multiple or an integer fraction of the
        output step, and at most the duration.
    lag_hz : float or None
        Bandwidth :math:`f_a` [Hz] of a first-order actuator; None: the force
        is the held command. Needs `period`.
    noise_std : tuple of 4 floats
        Standard deviations of zero-mean Gaussian noise added to the measured
        plant states :math:`x_1..x_4` [m, m/s, m, m/s], drawn once per sample
        (the reference states :math:`y_1, y_2` are the controller's own and
        exact). Non-zero values need `period`.
    noise_seed : int
        Seed of the sensor noise: the same seed gives the same numbers.

    Notes
    -----
    Force saturation is ``controller.u_max`` (:class:`ControllerParams`), for
    every controller, continuous or sampled. Mismatch between the plant and
    what the controllers assume is a plant override with the controller's
    nominal mass pinned (:func:`plant_mismatch`).

    Examples
    --------
    >>> from ppfctl.params import paper_scenario
    >>> scn = paper_scenario("random").with_overrides(
    ...     {"actuator.period": "2e-3", "actuator.lag_hz": 30.0})
    >>> scn.actuator.sampled, scn.actuator.lag_hz
    (True, 30.0)
    """

    period: float | None = None
    lag_hz: float | None = None
    noise_std: tuple = (0.0, 0.0, 0.0, 0.0)
    noise_seed: int = 0

    def __post_init__(self) -> None:
        o = "actuator"
        for name in ("period", "lag_hz"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool)
                                      and math.isfinite(v) and v > 0):
                _fail(o, name, v, "a finite number > 0 or None")
        try:
            std = np.asarray(self.noise_std, dtype=float)
        except (TypeError, ValueError):
            std = None
        if std is None or std.shape != (4,):
            _fail(o, "noise_std", self.noise_std, "4 numbers, one per state x1..x4")
        if not np.all(np.isfinite(std) & (std >= 0)):
            _fail(o, "noise_std", self.noise_std, "finite and >= 0")
        object.__setattr__(self, "noise_std", tuple(float(v) for v in std))
        if isinstance(self.noise_seed, bool) or not isinstance(
                self.noise_seed, (int, np.integer)) or self.noise_seed < 0:
            _fail(o, "noise_seed", self.noise_seed, "an integer >= 0")
        # lag and noise act on the held command and the samples: they need a
        # sampled controller (a short period approximates a continuous one)
        if self.period is None:
            if self.lag_hz is not None:
                _fail(o, "lag_hz", self.lag_hz, "None unless actuator.period is set")
            if any(self.noise_std):
                _fail(o, "noise_std", self.noise_std,
                      "zero unless actuator.period is set")

    @property
    def sampled(self) -> bool:
        """True for a sampled-data controller (``period`` set)."""
        return self.period is not None


Road = RandomRoad | BumpRoad | SineRoad | FileRoad


# --------------------------------------------------------------------------
# Scenarios (Sec. 4.1-4.3)
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Scenario:
    """A complete test case: plant, reference, controller, road and start.

    Use :func:`paper_scenario` for the paper's three cases and
    :meth:`with_overrides` to change any field by a dotted key.

    Parameters
    ----------
    name : str
        ``"random"``, ``"bump"``, ``"sine"`` or ``"file"`` for the paper's
        presets; free text otherwise.
    plant, reference, controller, fac, road, disturbance, actuator
        The parameter sets.
    x0 : tuple of 4 floats
        Plant initial state :math:`[z_s, \\dot z_s, z_u, \\dot z_u]`.
    y0 : tuple of 2 floats
        Reference initial state :math:`[y_1, y_2]`.
    duration : float
        Simulated time [s].
    """

    name: str
    plant: SuspensionParams = SuspensionParams()
    reference: BioinspiredParams = BioinspiredParams()
    controller: ControllerParams = ControllerParams()
    fac: FACParams = FACParams()
    road: Road = RandomRoad()
    disturbance: Disturbance = Disturbance()
    x0: tuple = (0.0, 0.0, 0.0, 0.0)
    y0: tuple = (0.0, 0.0)
    duration: float = 50.0
    actuator: ActuatorParams = ActuatorParams()

    def __post_init__(self) -> None:
        o = "scenario"
        for name, n in (("x0", 4), ("y0", 2)):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (n,):
                _fail(o, name, getattr(self, name), f"{n} numbers")
            if not np.all(np.isfinite(v)):
                _fail(o, name, getattr(self, name), "finite")
            object.__setattr__(self, name, tuple(float(a) for a in v))
        if not (math.isfinite(self.duration) and self.duration > 0):
            _fail(o, "duration", self.duration, "a finite number > 0")
        ref = self.reference
        # the test of eq. (7) itself, |v(y1)| < L1, free of round-off in y1_domain
        if not abs(ref.L1 * math.sin(ref.theta1) + 0.5 * self.y0[0]) < ref.L1:
            lo, hi = ref.y1_domain
            _fail(o, "y0", self.y0, f"y1 inside the reference domain ({lo:.4g}, {hi:.4g})")
        if ref.base == "road" and isinstance(self.road, FileRoad):
            _fail(o, "reference.base", ref.base,
                  "'unsprung' with a file road (a table has no second derivative to trust)")

    @property
    def theta_nominal(self) -> float:
        """:math:`\\theta = 1/m_s` the controller uses."""
        m = self.controller.m_s_nominal
        return 1.0 / (self.plant.m_s if m is None else m)

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Scenario":
        """Return a copy with fields replaced by dotted keys.

        Parameters
        ----------
        overrides : mapping
            ``{"plant.m_s": 250, "controller.ppf1.rho0": 2e-3, "road.n_z": 1e-3,
            "duration": 10, "x0": (0.06, 0, 0, 0)}``. String values (as typed on
            the command line) are converted to the field's type.

        Raises
        ------
        ValueError
            For an unknown key (the message lists the valid ones) or a value
            that breaks a field's rule.

        Examples
        --------
        >>> from ppfctl.params import paper_scenario
        >>> paper_scenario("random").with_overrides({"plant.m_s": "250"}).plant.m_s
        250.0
        """
        valid = self.keys()
        tree: dict = {}
        for key, value in overrides.items():
            if key not in valid:
                raise ValueError(f"unknown parameter {key!r}; valid keys: "
                                 + ", ".join(valid))
            *parents, leaf = key.split(".")
            node = tree
            for name in parents:
                node = node.setdefault(name, {})
            node[leaf] = (key, value)
        # all fields of one dataclass change together, so that e.g. rho0 and
        # rho_inf can be lowered in one call
        return _replace_tree(self, tree)

    def keys(self) -> list[str]:
        """All dotted keys that :meth:`with_overrides` accepts."""
        return _keys(self, "")


def _keys(obj: Any, prefix: str) -> list[str]:
    out = []
    for f in dataclasses.fields(obj):
        if f.name == "owner" or (isinstance(obj, Scenario) and f.name == "name"):
            continue
        if isinstance(obj, FileRoad) and f.name != "speed_kmh":
            continue  # arrays come from a file, not from a command line
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            out.extend(_keys(v, prefix + f.name + "."))
        else:
            out.append(prefix + f.name)
    return out


def _convert(value: Any, annotation: str, key: str) -> Any:
    """Convert a command-line string to a field's declared type.

    `annotation` is the field's type as written in the class (this module uses
    postponed annotations, so it is a string such as ``"float | None"``).
    """
    if not isinstance(value, str):
        return value
    text = value.strip()
    kinds = [a.strip() for a in annotation.split("|")]
    if "None" in kinds and text.lower() == "none":
        return None
    kind = kinds[0]
    try:
        if kind == "str":
            return text
        if kind == "bool":
            low = text.lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if kind == "tuple":
            return tuple(float(v) for v in text.split(","))
        if kind == "int":
            return int(text)
        return float(text)
    except ValueError:
        raise ValueError(f"{key} = {value!r} is invalid: must be of type "
                         f"{annotation}") from None


def _replace_tree(obj: Any, tree: dict) -> Any:
    changes = {}
    for name, sub in tree.items():
        current = getattr(obj, name)
        if isinstance(sub, dict):
            changes[name] = _replace_tree(current, sub)
        else:
            key, value = sub
            annotation = {f.name: f.type for f in dataclasses.fields(obj)}[name]
            changes[name] = _convert(value, str(annotation), key)
    return dataclasses.replace(obj, **changes)


# --------------------------------------------------------------------------
# The paper's presets
# --------------------------------------------------------------------------
def _ppf(i: int, *args: float, **kw: float) -> PPF:
    return PPF(*args, owner=f"controller.ppf{i}", **kw)


def _bump_sine_controller(l1: float) -> ControllerParams:
    """Sec. 4.2/4.3 controller; only the rate of rho_U1 differs (8 vs 7)."""
    return ControllerParams(
        k1=3.0, k2=0.033, k3=4.167,
        ppf1=_ppf(1, 0.1, 0.0001, l1, lower_rho0=0.0001, lower_rho_inf=0.0001,
                  lower_l=0.0),
        ppf2=_ppf(2, 1.0, 0.01, 5.0),
        ppf3=_ppf(3, 12.5, 0.5, 1.0),
    )


#: Names of the paper's scenarios.
SCENARIOS = ("random", "bump", "sine")


def paper_scenario(name: str = "random", speed_kmh: float | None = None,
                   **fields: Any) -> Scenario:
    """One of the paper's test cases, exactly as Sec. 4 gives it.

    Parameters
    ----------
    name : {"random", "bump", "sine"}
        Sec. 4.1 (random road, 50 s, zero initial state, controller of Sec. 4.1),
        Sec. 4.2 (bump at 40 km/h, :math:`x(0) = [0.06, 0, 0, 0]`) or Sec. 4.3
        (sine road, same start).
    speed_kmh : float, optional
        Road speed; default 100 km/h (random) or 40 km/h (bump).
    **fields
        Other :class:`Scenario` fields to set (``disturbance=...``, ...).

    Returns
    -------
    Scenario

    Notes
    -----
    The paper gives no horizon for the bump and sine cases; 10 s is used, long
    enough for every funnel to reach its limit (the slowest, rho_3, has l = 1).

    Examples
    --------
    >>> from ppfctl.params import paper_scenario
    >>> scn = paper_scenario("bump")
    >>> scn.x0, scn.controller.k1, scn.road.speed_kmh
    ((0.06, 0.0, 0.0, 0.0), 3.0, 40.0)
    """
    if name == "random":
        road = RandomRoad(speed_kmh=100.0 if speed_kmh is None else speed_kmh)
        base = Scenario("random", road=road, controller=ControllerParams(),
                        duration=50.0)
    elif name == "bump":
        road = BumpRoad(speed_kmh=40.0 if speed_kmh is None else speed_kmh)
        base = Scenario("bump", road=road, controller=_bump_sine_controller(8.0),
                        x0=(0.06, 0.0, 0.0, 0.0), duration=10.0)
    elif name == "sine":
        road = SineRoad() if speed_kmh is None else SineRoad(speed_kmh=speed_kmh)
        base = Scenario("sine", road=road, controller=_bump_sine_controller(7.0),
                        x0=(0.06, 0.0, 0.0, 0.0), duration=10.0)
    else:
        raise ValueError(f"scenario = {name!r} is invalid: must be one of "
                         + ", ".join(repr(s) for s in SCENARIOS))
    return dataclasses.replace(base, **fields) if fields else base


def plant_mismatch(scenario: Scenario, **relative: float) -> dict:
    """Overrides that make the true plant differ from what the controllers assume.

    The proposed controller uses only :math:`\\theta = 1/m_s`
    (``controller.m_s_nominal``) and the FACs learn the suspension force, so a
    mismatch is a change of the plant's parameters with the controller's
    nominal mass kept where it was. With ``m_s_nominal = None`` the
    controller follows ``plant.m_s``, and ``plant.m_s`` alone is no mismatch.

    Parameters
    ----------
    scenario : Scenario
        The nominal case.
    **relative : float
        Relative deviations of :class:`SuspensionParams` fields from their
        nominal values, e.g. ``m_s=0.2`` (the car is 20 % heavier than the
        controller believes) or ``k_s3=-0.5`` (half the cubic stiffness).

    Returns
    -------
    dict
        Dotted overrides for :meth:`Scenario.with_overrides`,
        :func:`ppfctl.simulate` or a sweep's ``params``: the changed plant
        fields and ``controller.m_s_nominal`` pinned to the nominal mass.
        On the command line the same is ``--set plant.m_s=288 --set
        controller.m_s_nominal=240``.

    Raises
    ------
    ValueError
        A key that is not a numeric plant field, or a deviation <= -1 of a
        field that must stay positive (the message names it).

    Examples
    --------
    >>> from ppfctl.params import paper_scenario, plant_mismatch
    >>> plant_mismatch(paper_scenario("random"), m_s=0.2, k_s3=-0.5)
    {'plant.m_s': 288.0, 'plant.k_s3': 1585200.0, 'controller.m_s_nominal': 240.0}
    """
    numeric = [f.name for f in dataclasses.fields(SuspensionParams)
               if f.type == "float"]
    out = {}
    for name, rel in relative.items():
        if name not in numeric:
            raise ValueError(f"mismatch key {name!r} is invalid: must be one of "
                             + ", ".join(numeric))
        if not (isinstance(rel, (int, float)) and math.isfinite(rel)):
            raise ValueError(f"mismatch {name} = {rel!r} is invalid: must be a finite "
                             "relative deviation")
        out[f"plant.{name}"] = getattr(scenario.plant, name) * (1.0 + rel)
    nominal = scenario.controller.m_s_nominal
    out["controller.m_s_nominal"] = scenario.plant.m_s if nominal is None else nominal
    scenario.with_overrides(out)  # a field's own rule (e.g. m_s > 0) is checked here
    return out


# --------------------------------------------------------------------------
# Controller parameter presets (``--params``)
# --------------------------------------------------------------------------
#: Named controller parameter sets of the proposed controller: ``"paper"``
#: (the printed sets, no overrides) and sets found by ``ppfctl tune``, package
#: data with the command that produced it: ``"tuned"`` (random road, searched
#: with a tyre-load limit of 0.9), ``"tuned95"`` (random road, 0.95) and
#: ``"tuned-bumpsine"`` (bump and sine roads from their initial state, where
#: Theorem 1's initial condition holds).
PRESETS = {"paper": None, "tuned": "data/tuned_random.json",
           "tuned95": "data/tuned95_random.json",
           "tuned-bumpsine": "data/tuned_bumpsine.json"}


def _params_record(text: str, source: str) -> dict:
    """The ``overrides`` of a parameter file's JSON text, checked."""
    try:
        record = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"params = {source!r} is invalid: not JSON ({exc.msg} at line "
                         f"{exc.lineno})") from None
    if not isinstance(record, dict) or not isinstance(record.get("overrides"), dict):
        raise ValueError(f"params = {source!r} is invalid: must be a JSON object with an "
                         "'overrides' object of dotted keys (as ppfctl tune writes)")
    overrides = record["overrides"]
    # every key and value must make a valid scenario before anything runs
    paper_scenario("random").with_overrides(overrides)
    return overrides


def preset(name: str = "tuned") -> dict:
    """The dotted overrides of a named controller parameter set.

    Parameters
    ----------
    name : {"paper", "tuned", "tuned95", "tuned-bumpsine"}
        ``"paper"``: the printed sets of Sec. 4 (no overrides; the default of
        every command). The others (:data:`PRESETS`) are sets found by
        ``ppfctl tune``, shipped in ``ppfctl/data/`` (each file records its
        command and the road it was tuned on): ``"tuned"`` and ``"tuned95"``
        for the random road, ``"tuned-bumpsine"`` for the bump and sine roads.

    Returns
    -------
    dict
        Dotted keys for :meth:`Scenario.with_overrides` (``controller.*``).

    Raises
    ------
    ValueError
        An unknown name.

    Examples
    --------
    >>> from ppfctl.params import paper_scenario, preset
    >>> preset("paper")
    {}
    >>> scn = paper_scenario("random").with_overrides(preset("tuned"))
    >>> scn.controller.k3 != paper_scenario("random").controller.k3
    True
    """
    if name not in PRESETS:
        raise ValueError(f"preset = {name!r} is invalid: must be one of "
                         + ", ".join(repr(p) for p in PRESETS))
    if PRESETS[name] is None:
        return {}
    from importlib import resources

    text = resources.files("ppfctl").joinpath(PRESETS[name]).read_text()
    return _params_record(text, name)


def load_params(spec: str) -> dict:
    """Overrides of ``--params``: a preset name or a ``params.json`` file.

    Parameters
    ----------
    spec : str
        A name of :data:`PRESETS` (:func:`preset`) or the path of a JSON file
        with an ``"overrides"`` object, such as ``DIR/params.json`` of
        ``ppfctl tune``.

    Raises
    ------
    ValueError
        A missing or unreadable file, bad JSON, or an override that is not a
        valid parameter (the message names the file and the rule).
    """
    if spec in PRESETS:
        return preset(spec)
    if not os.path.isfile(spec):
        raise ValueError(f"params = {spec!r} is invalid: must be "
                         + ", ".join(repr(p) for p in PRESETS) + " or an existing file")
    try:
        with open(spec) as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"params = {spec!r} is invalid: cannot read it ({exc})") from None
    return _params_record(text, spec)
