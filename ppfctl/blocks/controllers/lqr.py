"""LQR/H2 designs from the plant block, and the law on the nonlinear car.

* :func:`lqr_design` -- an LQR designed from the plant block itself
  (:func:`control.linearize` of :func:`ppfctl.blocks.plant.plant_block`, then
  :func:`control.lqr` with the cross term that the body acceleration's direct
  dependence on the force requires), in two forms: the gain on the
  linearised car alone, or the gain plus exact cancellation of the nonlinear
  spring and damper terms of eq. (55), which makes the loop exactly linear on
  the nominal car (:func:`lqr_force`).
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

from ..signals import PLANT_INPUTS, PLANT_OUTPUTS, PLANT_STATES
from ..plant import plant_block
from ...params.model import SuspensionParams
from ...params.roads import RandomRoad
from ...params.scenario import Scenario

__all__ = ["LQRDesign", "RiccatiError", "linearised_plant", "lqr_design", "passive_design",
           "lqr_force", "lqr_block", "lqr_response"]


#: Row of each weighted plant output in the linearised car's ``C``/``D``.
OUTPUT_ROW = {name: PLANT_OUTPUTS.index(name) for name in ("zs_ddot", "tyre_load_ratio", "z1")}
#: Column of each plant input in the linearised car's ``B``/``D``.
INPUT_COLUMN = {name: PLANT_INPUTS.index(name) for name in PLANT_INPUTS}


@functools.lru_cache(maxsize=64)
def linear_matrices(plant: SuspensionParams) -> tuple:
    """``(A, B, C, D)`` of the plant block linearised at rest (cached per plant)."""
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
        States :data:`~ppfctl.blocks.signals.PLANT_STATES`, inputs
        :data:`~ppfctl.blocks.signals.PLANT_INPUTS`, outputs
        :data:`~ppfctl.blocks.signals.PLANT_OUTPUTS` (the block's signal names).

    Examples
    --------
    >>> from ppfctl.blocks.controllers.lqr import linearised_plant
    >>> from ppfctl.params.model import SuspensionParams
    >>> lin = linearised_plant(SuspensionParams())
    >>> round(float(lin.D[6, 0]) * 240, 6)     # d zs_ddot / d u = 1 / m_s
    1.0
    """
    return control.ss(*(np.array(m) for m in linear_matrices(plant)),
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


def check_weight(name: str, value: float) -> float:
    """`value` as a float, or a ``ValueError`` naming `name` unless finite and >= 0."""
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} = {value!r} is invalid: must be a finite number >= 0")
    return v


def road_filter_coefficients(road) -> tuple[float, float, float, float]:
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
    >>> from ppfctl.blocks.controllers.lqr import lqr_design
    >>> from ppfctl.params.scenario import paper_scenario
    >>> d = lqr_design(paper_scenario("random"), q_acc=1.0, q_tyre=10.0)
    >>> d.states, d.cancel
    (('x1', 'x2', 'x3', 'x4'), True)
    """
    q_acc, q_tyre, q_defl, r_force = (check_weight(n, v) for n, v in (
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
    A, B, C, D = (np.array(m) for m in linear_matrices(p))
    rows = [OUTPUT_ROW["zs_ddot"], OUTPUT_ROW["tyre_load_ratio"], OUTPUT_ROW["z1"]]
    Cz = np.vstack([C[rows], np.zeros((1, 4))])
    Dz = np.concatenate([D[rows, INPUT_COLUMN["u"]], [1.0 / f0]])
    Cz[2] /= p.z_max
    Dz[2] /= p.z_max
    Aa, Ba, states = A, B[:, INPUT_COLUMN["u"]], PLANT_STATES
    if measured == "full":
        a, _, _, _ = road_filter_coefficients(scenario.road)
        # zr enters through zr and zr_dot = -a zr (+ the noise, which no gain can see)
        road = B[:, INPUT_COLUMN["zr"]] - a * B[:, INPUT_COLUMN["zr_dot"]]
        Aa = np.block([[A, road[:, None]], [np.zeros((1, 4)), -a * np.ones((1, 1))]])
        Ba = np.concatenate([Ba, [0.0]])
        col = (D[rows, INPUT_COLUMN["zr"]] - a * D[rows, INPUT_COLUMN["zr_dot"]]) / np.array([1.0, 1.0, p.z_max])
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
                     A=A, B=B[:, INPUT_COLUMN["u"]].copy(), cancel=bool(cancel), measured=measured)


def passive_design(scenario: Scenario) -> LQRDesign:
    """The passive car as a design with K = 0 (for :func:`~ppfctl.analysis.covariance.covariance_metrics`).

    Examples
    --------
    >>> from ppfctl.blocks.controllers.lqr import passive_design
    >>> from ppfctl.params.scenario import paper_scenario
    >>> passive_design(paper_scenario("random")).gains["x1"]
    0.0
    """
    A, B, _, _ = linear_matrices(scenario.plant)
    return LQRDesign(K=np.zeros(4), states=PLANT_STATES, weights={}, A=np.array(A),
                     B=np.array(B[:, INPUT_COLUMN["u"]]), cancel=False)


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
    >>> from ppfctl.blocks.controllers.lqr import lqr_design, lqr_force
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
    >>> from ppfctl.blocks.controllers.lqr import lqr_block, lqr_design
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
        response is that of :func:`~ppfctl.analysis.covariance.covariance_metrics`' loop).
    output_dt, rtol, atol : float
        Output period [s] and ``solve_ivp``'s tolerances.

    Returns
    -------
    control.TimeResponseData
        Outputs ``zs_ddot, tyre_load_ratio, z1, u``, states ``x1..x4, zr``.

    Examples
    --------
    >>> from ppfctl.blocks.controllers.lqr import lqr_design, lqr_response
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("random")
    >>> r = lqr_response(scn, lqr_design(scn, q_defl=1.0), duration=0.05)
    >>> r.output_labels
    ['zs_ddot', 'tyre_load_ratio', 'z1', 'u']
    """
    from ..roads import road_blocks

    duration = scenario.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r} is invalid: must be a finite number > 0")
    if linear and design.cancel:
        raise ValueError("linear = True with design.cancel = True is invalid: the "
                         "linearised car has no nonlinear terms to cancel")
    road_filter_coefficients(scenario.road)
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
