"""LQR/H2 baselines and the analytic comfort/road-holding frontier.

The paper compares its controllers with the passive car only. This module
gives the comparison that says how far any controller is from the best a
force between the masses can do on the paper's random road:

* :func:`lqr_design` -- an LQR designed from the plant block itself
  (:func:`control.linearize` of :func:`ppfctl.blocks.plant.plant_block`, then
  :func:`control.lqr` with the cross term that the body acceleration's direct
  dependence on the force requires), in two forms: the gain on the
  linearised car alone, or the gain plus exact cancellation of the nonlinear
  spring and damper terms of eq. (55), which makes the loop exactly linear on
  the nominal car (:func:`lqr_force`).
* :func:`covariance_metrics` -- the closed loop's stationary RMS body
  acceleration, dynamic tyre-load ratio, deflection and force on the road of
  eq. (56) driven by the *held* noise of :doc:`reading 2 </readings>`
  (exactly: the loop is linear and the noise piecewise constant), or by its
  white-noise approximation (:func:`control.lyap`).
* :func:`frontier` -- the Pareto front of RMS acceleration against RMS
  dynamic tyre load over a sweep of LQR weights, deflection and force held
  within limits; :func:`frontier_at` and :func:`knee` read it.
* :func:`lqr_block` and :func:`lqr_response` -- the law as a
  :class:`control.NonlinearIOSystem` and a python-control simulation of it on
  the nonlinear car (the cross-check of the analysis).

Which states are fed back
-------------------------
``measured="plant"`` (the default) feeds back the four plant states
:math:`x_1..x_4 = [z_s, \\dot z_s, z_u, \\dot z_u]` only; the road state of
eq. (56) is a disturbance model, not measured, so the LQR cost can only see
the tyre force the states give with the road at rest,
:math:`k_t z_u + c_t \\dot z_u`. ``measured="full"`` also feeds back
:math:`z_r` (the full-information H2 controller, optimal for white noise):
not realisable from the plant's sensors, it is a bound, labelled as such.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.linalg import expm
from scipy.special import roots_legendre

from ..params.roads import RandomRoad
from ..params.scenario import Scenario
from ..params.model import SuspensionParams
from ..blocks.plant import PLANT_INPUTS, PLANT_OUTPUTS, PLANT_STATES, plant_block

__all__ = ["LQRDesign", "Front", "RiccatiError", "linearised_plant", "lqr_design",
           "passive_design", "covariance_metrics", "output_psd", "road_to_acceleration",
           "frontier", "frontier_at", "knee", "lqr_force", "lqr_block", "lqr_response",
           "METRICS"]

#: Keys of :func:`covariance_metrics`: RMS body acceleration [m/s^2], RMS
#: dynamic tyre-load ratio [-], RMS deflection z1 [m], RMS actuator force [N].
METRICS = ("rms_acc", "rms_tyre_load_ratio", "rms_deflection", "rms_force")

_ROW = {name: PLANT_OUTPUTS.index(name) for name in ("zs_ddot", "tyre_load_ratio", "z1")}
_IN = {name: PLANT_INPUTS.index(name) for name in PLANT_INPUTS}


@functools.lru_cache(maxsize=64)
def _linear_matrices(plant: SuspensionParams) -> tuple:
    car = plant_block(plant)
    # control.linearize differences one-sidedly, which biases the slopes by the
    # quadratic terms of eq. (55) (k_s2 eps); the mean of both sides is exact for them
    plus, minus = (control.linearize(car, np.zeros(4), np.zeros(4), eps=e)
                   for e in (1e-6, -1e-6))
    out = tuple(0.5 * (np.asarray(getattr(plus, m)) + np.asarray(getattr(minus, m)))
                for m in "ABCD")
    for m in out:
        m.setflags(write=False)
    return out


def linearised_plant(plant: SuspensionParams) -> control.StateSpace:
    """The plant block linearised at rest, :func:`control.linearize` (central differences).

    Parameters
    ----------
    plant : SuspensionParams
        The car.

    Returns
    -------
    control.StateSpace
        States :data:`~ppfctl.blocks.plant.PLANT_STATES`, inputs
        :data:`~ppfctl.blocks.plant.PLANT_INPUTS`, outputs
        :data:`~ppfctl.blocks.plant.PLANT_OUTPUTS` (the block's signal names).

    Examples
    --------
    >>> from ppfctl.analysis.frontier import linearised_plant
    >>> from ppfctl.params.model import SuspensionParams
    >>> lin = linearised_plant(SuspensionParams())
    >>> round(float(lin.D[6, 0]) * 240, 6)     # d zs_ddot / d u = 1 / m_s
    1.0
    """
    return control.ss(*(np.array(m) for m in _linear_matrices(plant)),
                      states=PLANT_STATES, inputs=PLANT_INPUTS, outputs=PLANT_OUTPUTS,
                      name="plant_lin")


@dataclass(frozen=True)
class LQRDesign:
    """An LQR state feedback :math:`u = -K x` (plus cancellation, see `cancel`).

    Attributes
    ----------
    K : ndarray, shape (n,)
        Gain over ``states`` [N/m, N s/m, N/m, N s/m (, N/m)].
    states : tuple of str
        ``("x1", "x2", "x3", "x4")``, and ``"zr"`` for ``measured="full"``.
    weights : dict
        ``q_acc, q_tyre, q_defl, r_force, force_scale`` as designed.
    A, B : ndarray
        The linearised plant (4x4) and its force column (4,).
    cancel : bool
        Whether :func:`lqr_force` adds the nonlinear spring and damper terms of
        eq. (55), :math:`k_{s2}z_1^2 + k_{s3}z_1^3 + c_{s2}z_2^2`, to the force.
    measured : {"plant", "full"}
        The fed-back states (module notes).
    """

    K: np.ndarray
    states: tuple
    weights: dict
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    cancel: bool = False
    measured: str = "plant"

    @property
    def gains(self) -> dict:
        """``{state: gain}``."""
        return dict(zip(self.states, (float(k) for k in self.K)))


class RiccatiError(ValueError):
    """Weights for which :func:`control.lqr` cannot solve the Riccati equation
    (e.g. almost no weight on the deflection with ``measured="full"``, whose
    road mode is nearly uncontrollable)."""


def _check_weight(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} = {value!r} is invalid: must be a finite number >= 0")
    return v


def _road_coefficients(road) -> tuple[float, float, float, float]:
    """``(a, b, hold_time, sample variance)`` of eq. (56)."""
    if not isinstance(road, RandomRoad):
        raise ValueError(f"scenario.road = {road!r} is invalid: must be a RandomRoad "
                         "(the frontier is a stationary analysis of eq. 56)")
    v = road.speed
    a = 2.0 * math.pi * road.n_z * v
    b = 2.0 * math.pi * road.n0 * math.sqrt(road.G_z_n0 * v)
    var = 1.0 if road.noise == "held" else 1.0 / road.hold_time
    return a, b, road.hold_time, var


def lqr_design(scenario: Scenario, *, q_acc: float = 1.0, q_tyre: float = 1.0,
               q_defl: float = 0.0, r_force: float = 0.0, cancel: bool = True,
               measured: str = "plant", force_scale: float | None = None) -> LQRDesign:
    """LQR on the linearised plant block, with the acceleration's cross term.

    Minimises :math:`\\int q_{acc}\\ddot z_s^2 + q_{tyre}\\,r_t^2 +
    q_{defl}(z_1/z_{max})^2 + r_{force}(u/F_0)^2\\,dt`, where
    :math:`\\ddot z_s = (-F_s - F_d + u)/m_s` depends on u directly, so the
    weight on it adds :math:`q_{acc}/m_s^2` to R and a cross term N
    (``control.lqr(A, B, Q, R, N)``).

    Parameters
    ----------
    scenario : Scenario
        Its plant (and, for ``measured="full"``, its random road).
    q_acc : float
        Weight on the body acceleration [(m/s^2)^-2].
    q_tyre : float
        Weight on the dynamic tyre-load ratio :math:`r_t = (F_t + F_b)/((m_s+m_u)g)`
        (the plant's ``tyre_load_ratio`` output) [-]. With
        ``measured="plant"`` the cost sees :math:`r_t` with the road at rest.
    q_defl : float
        Weight on the deflection normalised by the stroke, :math:`z_1/z_{max}` [-].
    r_force : float
        Weight on the force normalised by `force_scale`, :math:`u/F_0` [-].
    cancel : bool
        Whether the law cancels the nonlinear terms of eq. (55) (:func:`lqr_force`);
        the gain is the same.
    measured : {"plant", "full"}
        Feed back :math:`x_1..x_4`, or also the road state :math:`z_r` (a bound).
    force_scale : float, optional
        :math:`F_0` [N]; default the sprung weight :math:`m_s g`.

    Returns
    -------
    LQRDesign

    Raises
    ------
    ValueError
        A negative or non-finite weight, ``q_acc = r_force = 0`` (no weight on
        the force: R = 0), or an unknown `measured`.

    Examples
    --------
    >>> from ppfctl.analysis.frontier import lqr_design
    >>> from ppfctl.params.scenario import paper_scenario
    >>> d = lqr_design(paper_scenario("random"), q_acc=1.0, q_tyre=10.0)
    >>> d.states, d.cancel
    (('x1', 'x2', 'x3', 'x4'), True)
    """
    q_acc, q_tyre, q_defl, r_force = (_check_weight(n, v) for n, v in (
        ("q_acc", q_acc), ("q_tyre", q_tyre), ("q_defl", q_defl), ("r_force", r_force)))
    if q_acc == 0 and r_force == 0:
        raise ValueError("q_acc = 0 and r_force = 0 is invalid: the force must carry a "
                         "weight (R = q_acc/m_s^2 + r_force/F_0^2 must be > 0)")
    if measured not in ("plant", "full"):
        raise ValueError(f"measured = {measured!r} is invalid: must be 'plant' or 'full'")
    p = scenario.plant
    f0 = p.m_s * p.g if force_scale is None else float(force_scale)
    if not (math.isfinite(f0) and f0 > 0):
        raise ValueError(f"force_scale = {force_scale!r} is invalid: must be a finite "
                         "number > 0")
    A, B, C, D = (np.array(m) for m in _linear_matrices(p))
    rows = [_ROW["zs_ddot"], _ROW["tyre_load_ratio"], _ROW["z1"]]
    Cz = np.vstack([C[rows], np.zeros((1, 4))])
    Dz = np.concatenate([D[rows, _IN["u"]], [1.0 / f0]])
    Cz[2] /= p.z_max
    Dz[2] /= p.z_max
    Aa, Ba, states = A, B[:, _IN["u"]], PLANT_STATES
    if measured == "full":
        a, _, _, _ = _road_coefficients(scenario.road)
        # zr enters through zr and zr_dot = -a zr (+ the noise, which no gain can see)
        road = B[:, _IN["zr"]] - a * B[:, _IN["zr_dot"]]
        Aa = np.block([[A, road[:, None]], [np.zeros((1, 4)), -a * np.ones((1, 1))]])
        Ba = np.concatenate([Ba, [0.0]])
        col = (D[rows, _IN["zr"]] - a * D[rows, _IN["zr_dot"]]) / np.array([1.0, 1.0, p.z_max])
        Cz = np.hstack([Cz, np.concatenate([col, [0.0]])[:, None]])
        states = PLANT_STATES + ("zr",)
    W = np.diag([q_acc, q_tyre, q_defl, r_force])
    Q = Cz.T @ W @ Cz
    Q = 0.5 * (Q + Q.T)  # round-off would fail control.lqr's symmetry test
    R = np.atleast_2d(Dz @ W @ Dz)
    N = (Cz.T @ W @ Dz)[:, None]
    try:
        K, _, _ = control.lqr(Aa, Ba[:, None], Q, R, N)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise RiccatiError(f"weights q_acc = {q_acc}, q_tyre = {q_tyre}, q_defl = {q_defl}, "
                           f"r_force = {r_force} (measured = {measured!r}) are invalid: "
                           f"the Riccati equation cannot be solved ({exc})") from None
    return LQRDesign(K=np.asarray(K, dtype=float).ravel(), states=tuple(states),
                     weights={"q_acc": q_acc, "q_tyre": q_tyre, "q_defl": q_defl,
                              "r_force": r_force, "force_scale": f0},
                     A=A, B=B[:, _IN["u"]].copy(), cancel=bool(cancel), measured=measured)


def passive_design(scenario: Scenario) -> LQRDesign:
    """The passive car as a design with K = 0 (for :func:`covariance_metrics`).

    Examples
    --------
    >>> from ppfctl.analysis.frontier import passive_design
    >>> from ppfctl.params.scenario import paper_scenario
    >>> passive_design(paper_scenario("random")).gains["x1"]
    0.0
    """
    A, B, _, _ = _linear_matrices(scenario.plant)
    return LQRDesign(K=np.zeros(4), states=PLANT_STATES, weights={}, A=np.array(A),
                     B=np.array(B[:, _IN["u"]]), cancel=False)


def _closed_loop(scenario: Scenario, design: LQRDesign):
    """``(A, B, C, D)`` from the noise omega to (acc, tyre ratio, z1, u); states x1..x4, zr."""
    a, b, _, _ = _road_coefficients(scenario.road)
    A, B, C, D = (np.array(m) for m in _linear_matrices(scenario.plant))
    K = np.zeros(5)
    K[:design.K.size] = design.K
    bu, du = B[:, _IN["u"]], D[:, _IN["u"]]
    road_b = B[:, _IN["zr"]] - a * B[:, _IN["zr_dot"]]
    road_d = D[:, _IN["zr"]] - a * D[:, _IN["zr_dot"]]
    Acl = np.block([[A, road_b[:, None]], [np.zeros((1, 4)), -a * np.ones((1, 1))]])
    Acl[:4] -= np.outer(bu, K)
    Bcl = np.concatenate([b * B[:, _IN["zr_dot"]], [b]])[:, None]
    rows = [_ROW["zs_ddot"], _ROW["tyre_load_ratio"], _ROW["z1"]]
    Ccl = np.vstack([np.hstack([C[rows], road_d[rows, None]]) - np.outer(du[rows], K), -K])
    Dcl = np.concatenate([b * D[rows, _IN["zr_dot"]], [0.0]])[:, None]
    return Acl, Bcl, Ccl, Dcl


def _held_covariance(A, B, C, D, hold: float, var: float, steps: int | None = None,
                     nodes: int = 8) -> np.ndarray:
    """Time-averaged output covariance of the loop driven by samples held `hold` s.

    Between hold instants the state is :math:`e^{A\\tau}x_k + \\Gamma(\\tau)\\omega_k`
    with :math:`\\Gamma(\\tau) = \\int_0^\\tau e^{As}ds\\,B`; the stationary
    covariance at the instants solves a discrete Lyapunov equation, and the
    average over the interval is integrated by composite Gauss-Legendre (the
    integrand is smooth; the panels keep :math:`|\\lambda|\\tau` small). With
    `steps`, the mean of the covariances of the first `steps` intervals from rest
    replaces the stationary one (the output covariance is linear in it).
    """
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * hold)
    Phi_T, Q_T = E[:n, :n], var * E[:n, n:] @ E[:n, n:].T
    if steps is None:
        P = control.dlyap(Phi_T, Q_T)
    else:
        P, Pk = np.zeros((n, n)), np.zeros((n, n))
        for _ in range(steps):
            P += Pk
            Pk = Phi_T @ Pk @ Phi_T.T + Q_T
        P /= steps
    panels = max(1, int(math.ceil(hold * np.max(np.abs(np.linalg.eigvals(A))) / 0.5)))
    x, w = roots_legendre(nodes)
    edges = np.linspace(0.0, hold, panels + 1)
    out = np.zeros((C.shape[0], C.shape[0]))
    for lo, hi in zip(edges[:-1], edges[1:]):
        for xi, wi in zip(x, w):
            tau = lo + 0.5 * (hi - lo) * (xi + 1.0)
            Et = expm(M * tau)
            Phi, G = C @ Et[:n, :n], C @ Et[:n, n:] + D
            out += 0.5 * (hi - lo) * wi * (Phi @ P @ Phi.T + var * G @ G.T)
    return out / hold


def covariance_metrics(scenario: Scenario, design: LQRDesign | None = None, *,
                       noise: str = "held", horizon: float | None = None) -> dict:
    """Stationary RMS values of the linearised closed loop on the road of eq. (56).

    Parameters
    ----------
    scenario : Scenario
        Plant and random road (speed, roughness, hold time, sample convention).
    design : LQRDesign, optional
        Default: the passive car (:func:`passive_design`). A cancelling design
        gives the nominal nonlinear loop exactly; a non-cancelling one its
        linearisation.
    noise : {"held", "white"}
        ``"held"``: the road's samples held ``hold_time`` (the simulation's
        noise, whose time-averaged spectrum is :math:`\\sigma^2 T
        \\mathrm{sinc}^2(fT)`), exactly; ``"white"``: white noise of the same
        low-frequency intensity :math:`\\sigma^2 T`, from :func:`control.lyap`.
        The white tyre load leaves out the noise's direct path through
        :math:`c_t \\dot z_r`, whose variance would be infinite.
    horizon : float, optional
        Instead of the stationary values, the expected mean squares over
        ``[0, horizon]`` s from rest (car and road), which is what one simulated
        run from rest estimates; held noise only. The road's slow mode
        (:math:`1/a` = 57 s at 100 km/h) is far from stationary after 50 s,
        which matters for a design that feeds back absolute positions.

    Returns
    -------
    dict
        :data:`METRICS` (time averages of the cyclostationary loop).

    Examples
    --------
    >>> from ppfctl.analysis.frontier import covariance_metrics
    >>> from ppfctl.params.scenario import paper_scenario
    >>> m = covariance_metrics(paper_scenario("random"))
    >>> 0.2 < m["rms_acc"] < 0.3, m["rms_force"]
    (True, 0.0)
    """
    if noise not in ("held", "white"):
        raise ValueError(f"noise = {noise!r} is invalid: must be 'held' or 'white'")
    design = passive_design(scenario) if design is None else design
    A, B, C, D = _closed_loop(scenario, design)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        raise ValueError(f"design with gains {design.gains} is invalid: the linearised "
                         "closed loop is not stable")
    _, _, hold, var = _road_coefficients(scenario.road)
    steps = None
    if horizon is not None:
        if noise != "held":
            raise ValueError(f"horizon = {horizon!r} with noise = {noise!r} is invalid: "
                             "a finite horizon needs noise = 'held'")
        if not (math.isfinite(horizon) and horizon >= hold):
            raise ValueError(f"horizon = {horizon!r} is invalid: must be a finite number "
                             f">= hold_time = {hold}")
        steps = int(round(horizon / hold))
    if noise == "held":
        S = _held_covariance(A, B, C, D, hold, var, steps)
    else:
        P = control.lyap(A, var * hold * (B @ B.T))
        S = C @ P @ C.T
    return dict(zip(METRICS, (float(v) for v in np.sqrt(np.clip(np.diag(S), 0.0, None)))))


def _response(A, B, c, d, f: np.ndarray) -> np.ndarray:
    """:math:`c(j2\\pi f I - A)^{-1}B + d` of a single-input loop, batched over `f`."""
    H = np.empty(f.size, dtype=complex)
    for lo in range(0, f.size, 10_000):  # chunks bound the memory of the batched solve
        fc = f[lo:lo + 10_000]
        M = 2j * np.pi * fc[:, None, None] * np.eye(A.shape[0]) - A
        X = np.linalg.solve(M, np.broadcast_to(B, (fc.size,) + B.shape))
        H[lo:lo + fc.size] = X[:, :, 0] @ c + d
    return H


def road_to_acceleration(scenario: Scenario, design: LQRDesign | None,
                         f: np.ndarray) -> np.ndarray:
    """Frequency response from the road height to the body acceleration [1/s^2].

    The loop's input is the noise of eq. (56), which reaches :math:`z_r`
    through :math:`b/(s + a)`; dividing by it leaves :math:`\\ddot z_s/z_r`.

    Parameters
    ----------
    scenario, design
        As :func:`covariance_metrics`.
    f : array_like
        Frequencies [Hz].

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> import math
    >>> from ppfctl.analysis.frontier import road_to_acceleration
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("random")
    >>> h = road_to_acceleration(scn, None, [1e-3])
    >>> bool(abs(h[0]) < 1e-3)        # the car follows a slow road
    True
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    design = passive_design(scenario) if design is None else design
    a, b, _, _ = _road_coefficients(scenario.road)
    A, B, C, D = _closed_loop(scenario, design)
    return _response(A, B, C[0], D[0, 0], f) * (2j * np.pi * f + a) / b


def output_psd(scenario: Scenario, design: LQRDesign | None, f: np.ndarray, *,
               output: str = "rms_acc", noise: str = "held") -> np.ndarray:
    """One-sided PSD of one closed-loop output at frequencies `f` [Hz].

    :math:`S_y(f) = 2|H(j2\\pi f)|^2 S_\\omega(f)` with the held noise's
    :math:`S_\\omega = \\sigma^2 T\\,\\mathrm{sinc}^2(fT)` (or :math:`\\sigma^2 T`
    for ``noise="white"``); its integral is the square of
    :func:`covariance_metrics`' value.

    Parameters
    ----------
    scenario, design, noise
        As :func:`covariance_metrics`.
    f : array_like
        Frequencies [Hz], >= 0.
    output : str
        One of :data:`METRICS`.

    Returns
    -------
    ndarray
        PSD in the output's unit squared per Hz.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import output_psd
    >>> from ppfctl.params.scenario import paper_scenario
    >>> s = output_psd(paper_scenario("random"), None, np.array([1.2, 14.0]))
    >>> bool(s[0] > s[1])       # per Hz, the passive body mode outweighs the wheel hop
    True
    """
    if output not in METRICS:
        raise ValueError(f"output = {output!r} is invalid: must be one of {', '.join(METRICS)}")
    if noise not in ("held", "white"):
        raise ValueError(f"noise = {noise!r} is invalid: must be 'held' or 'white'")
    f = np.atleast_1d(np.asarray(f, dtype=float))
    design = passive_design(scenario) if design is None else design
    A, B, C, D = _closed_loop(scenario, design)
    _, _, hold, var = _road_coefficients(scenario.road)
    i = METRICS.index(output)
    H = _response(A, B, C[i], D[i, 0], f)
    spectrum = var * hold * (np.sinc(f * hold) ** 2 if noise == "held" else 1.0)
    return 2.0 * np.abs(np.ravel(H)) ** 2 * spectrum


# --------------------------------------------------------------------------
# The frontier
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Front:
    """The Pareto front of one speed, sorted by increasing RMS tyre-load ratio.

    Attributes
    ----------
    speed_kmh : float
        Road speed.
    rms_tyre, rms_acc, rms_deflection, rms_force : ndarray
        The front's points (:data:`METRICS`); ``rms_acc`` decreases along it.
    weights : tuple of dict
        The LQR weights of each point (:func:`lqr_design`).
    passive : dict
        The linearised passive car's :func:`covariance_metrics`.
    measured : str
        The designs' fed-back states.
    """

    speed_kmh: float
    rms_tyre: np.ndarray
    rms_acc: np.ndarray
    rms_deflection: np.ndarray
    rms_force: np.ndarray
    weights: tuple
    passive: dict
    measured: str

    def reduction(self, rms_acc: float) -> float:
        """Reduction of `rms_acc` against the passive car's, as a fraction."""
        return 1.0 - rms_acc / self.passive["rms_acc"]


def _pareto(tyre: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated points (both minimised), by increasing tyre load."""
    order = np.lexsort((acc, tyre))
    keep, best = [], math.inf
    for i in order:
        if acc[i] < best:
            keep.append(i)
            best = acc[i]
    return np.array(keep, dtype=int)


def frontier(scenario: Scenario, *, speeds=(20.0, 40.0, 60.0, 100.0), n_points: int = 25,
             deflection_limit: float | None = None, force_limit: float | None = None,
             q_tyre_range: tuple[float, float] = (1e-3, 1e3),
             q_defl_values=(1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0),
             r_force_values=(0.0, 1e-3, 1e-2, 1e-1, 1.0),
             measured: str = "plant", noise: str = "held") -> dict[float, Front]:
    """The Pareto front of RMS acceleration against RMS dynamic tyre load, per speed.

    Sweeps the LQR weights of :func:`lqr_design` (``q_acc = 1``; `n_points`
    log-spaced ``q_tyre`` times every ``q_defl`` and ``r_force`` value), keeps
    the designs whose RMS deflection and force are within the limits, and
    returns the non-dominated ones. Weightings whose Riccati equation cannot be
    solved (:class:`RiccatiError`) are left out.

    Parameters
    ----------
    scenario : Scenario
        Plant and random road; the road's speed is replaced by each of `speeds`.
    speeds : sequence of float
        Road speeds [km/h].
    n_points : int
        Number of ``q_tyre`` values (>= 2).
    deflection_limit : float, optional
        Largest RMS deflection [m]; default :math:`z_{max}/3` (three standard
        deviations within the stroke).
    force_limit : float, optional
        Largest RMS force [N]; default :math:`m_s g/4` (three standard
        deviations within 3/4 of the sprung weight).
    q_tyre_range : (float, float)
        Range of ``q_tyre``.
    q_defl_values, r_force_values : sequence of float
        The other weights swept.
    measured, noise
        As :func:`lqr_design` and :func:`covariance_metrics`.

    Returns
    -------
    dict
        ``{speed_kmh: Front}``.

    Raises
    ------
    ValueError
        Bad `n_points`, limits or ranges, or no design within the limits.

    Examples
    --------
    >>> from ppfctl.analysis.frontier import frontier
    >>> from ppfctl.params.scenario import paper_scenario
    >>> front = frontier(paper_scenario("random"), speeds=(100.0,), n_points=4,
    ...                  q_defl_values=(1.0,), r_force_values=(0.0,))[100.0]
    >>> bool(all(front.rms_acc[1:] < front.rms_acc[:-1]))
    True
    """
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) \
            or n_points < 2:
        raise ValueError(f"n_points = {n_points!r} is invalid: must be an integer >= 2")
    p = scenario.plant
    limits = {"deflection_limit": p.z_max / 3 if deflection_limit is None else deflection_limit,
              "force_limit": p.m_s * p.g / 4 if force_limit is None else force_limit}
    for name, v in limits.items():
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    lo, hi = q_tyre_range
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"q_tyre_range = {q_tyre_range!r} is invalid: must be "
                         "(low, high) with 0 < low < high")
    for name, values in (("q_defl_values", q_defl_values), ("r_force_values", r_force_values)):
        for x in values:
            _check_weight(name, x)
    out = {}
    for v in speeds:
        scn = scenario.with_overrides({"road.speed_kmh": float(v)})
        rows, weights = [], []
        for qt in np.geomspace(lo, hi, n_points):
            for qd in q_defl_values:
                for rf in r_force_values:
                    try:
                        d = lqr_design(scn, q_acc=1.0, q_tyre=float(qt), q_defl=float(qd),
                                       r_force=float(rf), measured=measured)
                    except RiccatiError:
                        continue  # not a point of the sweep; the others cover the front
                    m = covariance_metrics(scn, d, noise=noise)
                    if (m["rms_deflection"] <= limits["deflection_limit"]
                            and m["rms_force"] <= limits["force_limit"]):
                        rows.append([m[k] for k in METRICS])
                        weights.append({k: d.weights[k] for k in
                                        ("q_acc", "q_tyre", "q_defl", "r_force")})
        if not rows:
            raise ValueError(f"no design at {v} km/h is within deflection_limit = "
                             f"{limits['deflection_limit']} m and force_limit = "
                             f"{limits['force_limit']} N: must widen the limits or the sweep")
        M = np.array(rows)
        keep = _pareto(M[:, 1], M[:, 0])
        out[float(v)] = Front(float(v), M[keep, 1], M[keep, 0], M[keep, 2], M[keep, 3],
                              tuple(weights[i] for i in keep),
                              covariance_metrics(scn, noise=noise), measured)
    return out


def frontier_at(front: Front, rms_tyre: float) -> float:
    """The front's RMS acceleration at an RMS tyre-load ratio (linear interpolation).

    A controller's distance to the frontier is its RMS acceleration minus
    this value at its own RMS tyre load.

    Parameters
    ----------
    front : Front
        One speed of :func:`frontier`.
    rms_tyre : float
        Within the front's range of RMS tyre-load ratios.

    Returns
    -------
    float
        RMS acceleration [m/s^2].

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import Front, frontier_at
    >>> f = Front(100.0, np.array([0.1, 0.2]), np.array([0.2, 0.1]), np.zeros(2),
    ...           np.zeros(2), ({}, {}), {"rms_acc": 0.26}, "plant")
    >>> round(frontier_at(f, 0.15), 6)
    0.15
    """
    lo, hi = float(front.rms_tyre[0]), float(front.rms_tyre[-1])
    if not (lo <= rms_tyre <= hi):
        raise ValueError(f"rms_tyre = {rms_tyre!r} is invalid: must be within the "
                         f"front's range [{lo:.4g}, {hi:.4g}]")
    return float(np.interp(rms_tyre, front.rms_tyre, front.rms_acc))


def knee(front: Front) -> int:
    """Index of the front's knee: the point farthest below the chord of its ends.

    Both axes are normalised by the passive car's values, so that the knee
    does not depend on units.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import Front, knee
    >>> f = Front(100.0, np.array([0.1, 0.11, 0.3]), np.array([0.2, 0.05, 0.04]),
    ...           np.zeros(3), np.zeros(3), ({},) * 3,
    ...           {"rms_acc": 0.26, "rms_tyre_load_ratio": 0.04}, "plant")
    >>> knee(f)
    1
    """
    x = front.rms_tyre / front.passive["rms_tyre_load_ratio"]
    y = front.rms_acc / front.passive["rms_acc"]
    dx, dy = x[-1] - x[0], y[-1] - y[0]
    # signed distance below the chord (positive towards the origin)
    dist = (dx * (y[0] - y) - dy * (x[0] - x)) / math.hypot(dx, dy)
    return int(np.argmax(dist))


# --------------------------------------------------------------------------
# The law on the nonlinear car
# --------------------------------------------------------------------------
def lqr_force(design: LQRDesign, x: np.ndarray, plant: SuspensionParams,
              zr: float = 0.0) -> float:
    """The actuator force of `design` at plant state `x` [N].

    :math:`u = -K x`, plus with ``design.cancel`` the nonlinear parts of
    eq. (55), :math:`k_{s2}z_1^2 + k_{s3}z_1^3 + c_{s2}q(z_2)` with
    :math:`q(z_2) = z_2^2` (or :math:`z_2|z_2|` for ``plant.damper =
    "symmetric"``): the force then leaves the linear spring and damper alone
    between the masses, so the nominal loop is exactly linear.

    Parameters
    ----------
    design : LQRDesign
    x : array_like, shape (4,)
        :math:`[x_1..x_4]`.
    plant : SuspensionParams
        The car the cancellation assumes.
    zr : float
        Road height, used only by ``measured="full"``.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import lqr_design, lqr_force
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("random")
    >>> d = lqr_design(scn, q_tyre=10.0, q_defl=1.0)
    >>> lqr_force(d, np.zeros(4), scn.plant)
    0.0
    """
    x = np.asarray(x, dtype=float)
    state = np.concatenate([x, [zr]]) if design.measured == "full" else x
    u = -float(design.K @ state)
    if design.cancel:
        z1, z2 = x[0] - x[2], x[1] - x[3]
        quad = z2 * abs(z2) if plant.damper == "symmetric" else z2 * z2
        u += plant.k_s2 * z1 ** 2 + plant.k_s3 * z1 ** 3 + plant.c_s2 * quad
    return float(u)


def lqr_block(design: LQRDesign, plant: SuspensionParams, name: str = "controller"
              ) -> control.NonlinearIOSystem:
    """:func:`lqr_force` as a static :class:`control.NonlinearIOSystem`.

    Inputs ``x1..x4`` (and ``zr`` for ``measured="full"``), output ``u``.

    Examples
    --------
    >>> from ppfctl.analysis.frontier import lqr_block, lqr_design
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("random")
    >>> lqr_block(lqr_design(scn, q_defl=1.0), scn.plant).input_labels
    ['x1', 'x2', 'x3', 'x4']
    """
    full = design.measured == "full"

    def out(t, x, u, params):
        return np.array([lqr_force(design, u[:4], plant, u[4] if full else 0.0)])

    return control.NonlinearIOSystem(None, out, inputs=list(design.states), outputs=["u"],
                                     name=name)


def lqr_response(scenario: Scenario, design: LQRDesign, *, duration: float | None = None,
                 linear: bool = False, output_dt: float = 1e-3, rtol: float = 1e-6,
                 atol: float = 1e-9) -> control.TimeResponseData:
    """Simulate the law on the car with :func:`control.input_output_response`.

    The loop is :func:`control.interconnect` of the plant block (nonlinear, or
    its linearisation with ``linear=True``), the road blocks of
    :func:`ppfctl.blocks.roads.road_blocks` (the held noise exactly: the solver never
    steps over a hold instant) and :func:`lqr_block`; no disturbance, no
    reference model (the law does not use it).

    Parameters
    ----------
    scenario : Scenario
        Plant, random road (speed, seed) and, by default, the horizon.
    design : LQRDesign
    duration : float, optional
        Horizon [s]; default ``scenario.duration``.
    linear : bool
        Use the linearised plant (then a cancelling law must not cancel: the
        response is that of :func:`covariance_metrics`' loop).
    output_dt, rtol, atol : float
        Output period [s] and ``solve_ivp``'s tolerances.

    Returns
    -------
    control.TimeResponseData
        Outputs ``zs_ddot, tyre_load_ratio, z1, u``, states ``x1..x4, zr``.

    Examples
    --------
    >>> from ppfctl.analysis.frontier import lqr_design, lqr_response
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("random")
    >>> r = lqr_response(scn, lqr_design(scn, q_defl=1.0), duration=0.05)
    >>> r.output_labels
    ['zs_ddot', 'tyre_load_ratio', 'z1', 'u']
    """
    from ..blocks.roads import road_blocks

    duration = scenario.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r} is invalid: must be a finite number > 0")
    if linear and design.cancel:
        raise ValueError("linear = True with design.cancel = True is invalid: the "
                         "linearised car has no nonlinear terms to cancel")
    _road_coefficients(scenario.road)
    car = linearised_plant(scenario.plant) if linear else plant_block(scenario.plant)
    car.name = "plant"
    roads = road_blocks(scenario.road, duration)
    zero = control.NonlinearIOSystem(None, lambda t, x, u, prm: np.zeros(1), inputs=0,
                                     outputs=["w"], name="nodist")
    ctrl = lqr_block(design, scenario.plant)
    conn = [["plant.u", "controller.u"], ["plant.zr", "road.zr"],
            ["plant.zr_dot", "road.zr_dot"], ["plant.w", "nodist.w"],
            ["road.omega", "noise.omega"]]
    conn += [[f"controller.{s}", f"plant.{s}"] for s in PLANT_STATES]
    if design.measured == "full":
        conn.append(["controller.zr", "road.zr"])
    loop = control.interconnect(
        [car, ctrl, zero] + roads, connections=conn, inplist=[],
        outlist=["plant.zs_ddot", "plant.tyre_load_ratio", "plant.z1", "controller.u"],
        outputs=["zs_ddot", "tyre_load_ratio", "z1", "u"],
        states=list(PLANT_STATES) + ["zr"], name="lqr_loop", check_unused=False)
    n = int(math.floor(duration / output_dt + 1e-9))
    T = np.arange(n + 1) * output_dt
    return control.input_output_response(
        loop, T, 0.0, np.zeros(5), solve_ivp_method="RK45",
        solve_ivp_kwargs={"rtol": rtol, "atol": atol, "max_step": scenario.road.hold_time})
