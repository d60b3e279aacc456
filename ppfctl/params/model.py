"""Parameter sets of the paper's model, as validated frozen dataclasses.

Every number of Sec. 4 of Hu et al. that describes the car, the reference, the
funnels and the controllers lives here, with the reading of the paper that the
evidence supports (see the docs' errata page):

* :class:`SuspensionParams` -- Table 1 in the corrected row-pair reading
  (:doc:`reading 1 </readings>`); :meth:`SuspensionParams.printed_table1` gives the literal, unstable
  table.
* :class:`BioinspiredParams` -- Table 2, with :math:`\\theta_2` derived from
  :math:`L_1\\sin\\theta_1 = L_2\\sin\\theta_2` (:doc:`reading 4 </readings>`).
* :class:`PPF` and :class:`ControllerParams` -- eq. (13)-(18), Remark 1.
* :class:`FACParams` -- the fuzzy adaptive comparator (eq. 38-39).
* :class:`ActuatorParams` -- how the controller is realised: sampling with a
  zero-order hold, a first-order actuator lag and sensor noise (the paper's
  ideal continuous controller by default).

The roads are in :mod:`ppfctl.params.roads`; a whole test case, its dotted-key
overrides and the paper's three cases in :mod:`ppfctl.params.scenario`.
Validation happens at construction: a bad value raises :class:`ValueError`
naming the field and the rule it breaks (:mod:`ppfctl.params.validation`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .validation import _choice, _fail, _finite, _nonnegative, _positive

__all__ = ["SuspensionParams", "BioinspiredParams", "PPF", "ControllerParams", "FACParams",
           "ActuatorParams"]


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
        Actuator force limit [N]; None: none. The force of every built-in
        controller (eq. 18 of the proposed one, eq. 38 or 45 of the FACs,
        the baselines) and of a gain or ``StateSpace`` controller is
        saturated to :math:`[-u_{max}, u_{max}]`, continuous or sampled
        (:class:`ActuatorParams`); the FAC's adaptive law is not told. A
        user's own kernels get it as a designed parameter if they declare one
        (:mod:`ppfctl.loop.registry`).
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
    :data:`ppfctl.studies.reproduce.readings.FAC_GRID` on a tuning road (seed 1, not the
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

    # the best feasible candidate of ppfctl.studies.reproduce.readings.FAC_GRID (`ppfctl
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
# Realisation of the controller: sampling, actuator lag, sensor noise
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class ActuatorParams:
    """How the controller reaches the plant: sampling, actuator lag, sensor noise.

    The defaults are the paper's ideal controller: continuous in time, its
    force applied as computed, the states measured exactly. Setting `period`
    makes it a sampled-data controller (:mod:`ppfctl.simulation.sampled`): at each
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
    every built-in controller, gain and ``StateSpace``, continuous or sampled. Mismatch between the plant and
    what the controllers assume is a plant override with the controller's
    nominal mass pinned (:func:`~ppfctl.params.scenario.plant_mismatch`).

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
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
