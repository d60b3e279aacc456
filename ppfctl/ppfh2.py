"""``ppf-h2``: prescribed-performance funnels around an H2 state feedback.

The paper's structure (eq. 13-18) makes the funnels carry the whole law:
the force is a function of the tracking errors only, and tracking the
lightly damped bioinspired reference takes the wheel's damping away
(:doc:`/tuning`). This controller separates the two jobs:

* a **nominal law** :math:`u_0(x) = -Kx + k_{s2}z_1^2 + k_{s3}z_1^3 + c_{s2}q(z_2)`,
  the LQR/H2 gain of :func:`ppfctl.frontier.lqr_design` on the linearised
  car plus the exact cancellation of the nonlinear spring and damper terms
  of eq. (55) (:func:`ppfctl.frontier.lqr_force`), which sets the comfort;
* the **funnels** of the paper's Steps 1-2 on the tracking errors of the
  bioinspired reference (eq. 8, driven by :math:`\\ddot z_u` as printed),
  :math:`e_1 = z_1 - y_1` and :math:`e_2 = z_2 - y_2 - u_1`, whose barrier
  terms are added to the force:

  .. math::

     u_1 = -k_{b1}\\beta(\\xi_1), \\qquad
     u = u_0(x) - \\hat m_s k_{b2}\\beta(\\xi_2), \\qquad
     \\beta(\\xi) = \\ln\\frac{1+\\xi}{1-\\xi} - 2\\xi,

  with :math:`\\xi_i = e_i/\\rho_i(t)` and :math:`\\rho_i` the performance
  function of Sec. 3.1 (:math:`\\delta_L = \\delta_U = 1`).

:math:`\\beta` is the printed transformation of eq. (12) without its linear
part: it is :math:`O(\\xi^3)` near zero, so wide funnels leave the nominal law
alone (the barrier is *idle*), and it is unbounded at the walls, so the
Lyapunov argument of Theorem 1 still keeps every :math:`\\xi_i` inside its
funnel. The force enters at Step 2, not at a Step 3 on the body velocity:
with the reference driven by :math:`\\ddot z_u`,
:math:`\\dot e_2 = \\theta(\\chi + u) + (f + g)/M - \\dot u_1` (eq. 20), so
the step-2 error has relative degree one in u with the known sign
:math:`\\theta > 0` (the theory page, :doc:`/theory`, says which steps of the
paper's proof carry over).

The controller is a user kernel (:mod:`ppfctl.userkernels`) registered as
``"ppf-h2"``; :func:`ppfh2_spec` builds it for other weights or a preset's
parameters, :func:`load_preset` reads the shipped one.
"""
from __future__ import annotations

import json
import math
from importlib import resources
from typing import Mapping

import numpy as np

from ._jit import jit
from .frontier import lqr_design
from .params import Scenario, paper_scenario
from .ppf import performance, transform
from .registry import ControllerSpec, get_controller, register_controller

__all__ = ["NAME", "MEASUREMENTS", "OUTPUTS", "DEFAULT_WEIGHTS", "LIMITS", "barrier",
           "ppfh2_law", "ppfh2_output", "ppfh2_parameters", "ppfh2_spec", "load_preset",
           "preset_spec", "PRESET_FILE", "run_metrics", "holdout", "initial_conditions",
           "step_bounds", "verify_conditions"]

NAME = "ppf-h2"
MEASUREMENTS = ("x1", "x2", "x3", "x4", "y1", "y2")
OUTPUTS = ("u", "u_nom", "u_ppf", "u1", "e1", "e2", "xi1", "xi2", "eps1", "eps2")
#: Weights of :func:`ppfctl.frontier.lqr_design` for the nominal law (``q_acc = 1``).
DEFAULT_WEIGHTS = {"q_tyre": 0.0316, "q_defl": 0.1, "r_force": 0.01}
#: The aim's limits on every run: peak tyre-load ratio (eq. 4), deflection [m]
#: (eq. 5 has 0.1), funnel ratio :math:`\max_i|\xi_i|/\delta`, force [N].
LIMITS = {"tyre_load": 0.95, "deflection": 0.08, "funnel": 0.95, "force": 3000.0}
#: The shipped preset (its command in the file), read by :func:`load_preset`.
PRESET_FILE = "data/ppfh2_random.json"

# order of the kernel's parameter vector (ControllerSpec.parameters keeps it)
_NAMES = ("K_x1", "K_x2", "K_x3", "K_x4", "cancel_ks2", "cancel_ks3", "cancel_cs2",
          "damper_symmetric", "m_nominal", "kb1", "kb2",
          "rho1_0", "rho1_inf", "rate1", "rho2_0", "rho2_inf", "rate2")
(P_K1, P_K2, P_K3, P_K4, P_KS2, P_KS3, P_CS2, P_SYM, P_M, P_KB1, P_KB2,
 P_R10, P_R1I, P_L1, P_R20, P_R2I, P_L2) = range(len(_NAMES))


@jit
def barrier(xi):
    """:math:`\\beta(\\xi) = \\ln((1+\\xi)/(1-\\xi)) - 2\\xi`; NaN outside (-1, 1).

    Eq. (12) as printed with :math:`\\delta_L = \\delta_U = 1`, less its
    slope at zero: odd, :math:`2\\xi^3/3 + O(\\xi^5)` near zero and
    :math:`\\pm\\infty` at the walls.
    """
    eps = transform(xi, 1.0, 1.0, False)
    return eps - 2.0 * xi


@jit
def ppfh2_law(t, u, p):
    """The law as a tuple of :data:`OUTPUTS` for ``u = [x1, x2, x3, x4, y1, y2]``.

    NaN from the first step whose :math:`\\xi` is outside its funnel.
    """
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    quad = z2 * abs(z2) if p[P_SYM] != 0.0 else z2 * z2
    u_nom = (-(p[P_K1] * u[0] + p[P_K2] * u[1] + p[P_K3] * u[2] + p[P_K4] * u[3])
             + p[P_KS2] * z1 * z1 + p[P_KS3] * z1 * z1 * z1 + p[P_CS2] * quad)
    e1 = z1 - u[4]
    xi1 = e1 / performance(t, p[P_R10], p[P_R1I], p[P_L1])
    u1 = -p[P_KB1] * barrier(xi1)
    e2 = z2 - u[5] - u1
    xi2 = e2 / performance(t, p[P_R20], p[P_R2I], p[P_L2])
    u_ppf = -p[P_M] * p[P_KB2] * barrier(xi2)
    eps1 = transform(xi1, 1.0, 1.0, False)
    eps2 = transform(xi2, 1.0, 1.0, False)
    return u_nom + u_ppf, u_nom, u_ppf, u1, e1, e2, xi1, xi2, eps1, eps2


def ppfh2_output(t, x, u, p):
    """Output kernel ``(t, x, u, params) -> OUTPUTS`` (static: ``x`` is empty)."""
    return ppfh2_law(t, u, p)


def ppfh2_parameters(scenario: Scenario | None = None, *, q_tyre: float | None = None,
                     q_defl: float | None = None, r_force: float | None = None,
                     kb1: float = 0.02, kb2: float = 20.0, rho1: float = 0.08,
                     rho2: float = 0.15) -> dict:
    """The controller's named parameters for a nominal car and LQR weights.

    Parameters
    ----------
    scenario : Scenario, optional
        The car the nominal law is designed for (its plant; default the
        paper's random-road scenario). The gain is the same at every speed
        (``measured="plant"``: the road is not fed back).
    q_tyre, q_defl, r_force : float, optional
        :func:`ppfctl.frontier.lqr_design`'s weights (``q_acc = 1``); default
        :data:`DEFAULT_WEIGHTS`.
    kb1 : float
        Step-1 barrier gain [m/s].
    kb2 : float
        Step-2 barrier gain [m/s^2] (times the nominal sprung mass: a force).
    rho1, rho2 : float
        Constant funnel half-widths [m] and [m/s] (:math:`\\rho_0 = \\rho_\\infty`).

    Returns
    -------
    dict
        ``{name: value}`` in the kernel's order.

    Raises
    ------
    ValueError
        A gain or width that is not a finite number > 0.

    Examples
    --------
    >>> from ppfctl.ppfh2 import ppfh2_parameters
    >>> p = ppfh2_parameters()
    >>> p["m_nominal"], p["rho1_0"] == p["rho1_inf"]
    (240.0, True)
    """
    for name, v in (("kb1", kb1), ("kb2", kb2), ("rho1", rho1), ("rho2", rho2)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    scn = paper_scenario("random") if scenario is None else scenario
    w = dict(DEFAULT_WEIGHTS)
    w.update({k: v for k, v in (("q_tyre", q_tyre), ("q_defl", q_defl),
                                ("r_force", r_force)) if v is not None})
    d = lqr_design(scn, q_acc=1.0, cancel=True, **w)
    pl = scn.plant
    values = list(d.K) + [pl.k_s2, pl.k_s3, pl.c_s2, 1.0 if pl.damper == "symmetric" else 0.0,
                          pl.m_s, kb1, kb2, rho1, rho1, 1.0, rho2, rho2, 1.0]
    return {k: float(v) for k, v in zip(_NAMES, values)}


def _check(values: Mapping[str, float]) -> None:
    positive = ("m_nominal", "kb1", "kb2", "rho1_0", "rho1_inf", "rho2_0", "rho2_inf")
    for k in positive:
        if not values[k] > 0:
            raise ValueError(f"controller.{k} = {values[k]!r} is invalid: must be > 0")
    for k in ("rate1", "rate2"):
        if not values[k] >= 0:
            raise ValueError(f"controller.{k} = {values[k]!r} is invalid: must be >= 0")
    if values["damper_symmetric"] not in (0.0, 1.0):
        raise ValueError(f"controller.damper_symmetric = {values['damper_symmetric']!r} is "
                         "invalid: must be 0 or 1")


def ppfh2_spec(parameters: Mapping[str, float] | None = None, name: str = NAME
               ) -> ControllerSpec:
    """The controller's :class:`~ppfctl.registry.ControllerSpec`.

    Parameters
    ----------
    parameters : mapping, optional
        Values of some or all of its parameters (:func:`ppfh2_parameters`
        gives all of them; missing ones take its defaults).
    name : str
        Registry name.

    Raises
    ------
    ValueError
        An unknown parameter, or a gain, width or mass that is not > 0.

    Examples
    --------
    >>> from ppfctl.ppfh2 import ppfh2_spec
    >>> ppfh2_spec().funnels
    ('xi1', 'xi2')
    """
    values = ppfh2_parameters()
    for k, v in (parameters or {}).items():
        key = k[len("controller."):] if k.startswith("controller.") else k
        if key not in values:
            raise ValueError(f"parameter {k!r} is invalid: must be one of "
                             + ", ".join(_NAMES))
        values[key] = float(v)
    _check(values)
    return ControllerSpec(name, OUTPUTS, MEASUREMENTS, output=ppfh2_output,
                          parameters=values, funnels=("xi1", "xi2"),
                          verifications=("ppfh2",))


def load_preset() -> dict:
    """The shipped preset: ``{"controller", "scenario", "command", "parameters", ...}``.

    ``parameters`` are the controller's (``controller.<name>`` keys of
    ``overrides=``); ``overrides`` the scenario's (may be empty).
    """
    return json.loads(resources.files("ppfctl").joinpath(PRESET_FILE).read_text())


try:
    get_controller(NAME)
except ValueError:
    register_controller(ppfh2_spec())


def preset_spec() -> tuple[ControllerSpec, dict]:
    """The shipped preset as ``(spec, scenario overrides)``."""
    rec = load_preset()
    return ppfh2_spec(rec["parameters"]), dict(rec.get("overrides", {}))


def run_metrics(result, funnels: tuple = ("xi1", "xi2")) -> dict:
    """The figures the aim judges a run by.

    Parameters
    ----------
    result : SimulationResult
        A run of any controller (``funnels`` its normalised-error outputs;
        empty for a controller without funnels).
    funnels : tuple of str
        Output names of the funnel signals.

    Returns
    -------
    dict
        ``rms_acc`` [m/s^2], ``rms_tyre_ratio`` (RMS of the dynamic tyre
        load over the static load, :math:`(F_t + F_b)/((m_s + m_u)g)`),
        the worst values ``tyre_load``, ``deflection`` [m], ``funnel``
        (:math:`\\max_i|\\xi_i|`, NaN without funnels), ``force`` [N],
        ``xi0`` (:math:`\\max_i|\\xi_i(0)|`: Theorem 1's initial condition
        holds when < 1) and ``completed``.
    """
    from .metrics import rms

    t, o = np.asarray(result.time), result.outputs
    fun = [np.asarray(o[f]) for f in funnels]
    return {"rms_acc": result.metrics["rms_acc"],
            "rms_tyre_ratio": rms(o["tyre_load_ratio"], t),
            "tyre_load": result.metrics["max_tyre_load_ratio"],
            "deflection": result.metrics["max_deflection"],
            "funnel": float(max(np.max(np.abs(f)) for f in fun)) if fun else math.nan,
            "force": result.metrics["max_force"],
            "xi0": float(max(abs(f[0]) for f in fun)) if fun else math.nan,
            "completed": bool(result.completed)}


def holdout(spec: ControllerSpec | None = None, overrides: Mapping | None = None, *,
            speeds=(20.0, 40.0, 60.0, 100.0), seeds=range(100, 105),
            duration: float = 50.0, scenario: str = "random", fronts: dict | None = None
            ) -> list[dict]:
    """Runs of `spec` and of the passive car on held-out roads, with the frontier.

    Parameters
    ----------
    spec : ControllerSpec, optional
        Default: the shipped preset (:func:`preset_spec`, with its overrides).
    overrides : mapping, optional
        Scenario overrides of every run (default: the preset's with the
        default `spec`, else none).
    speeds, seeds, duration :
        The roads (km/h, seeds never used in tuning, seconds).
    scenario : str
        Scenario name.
    fronts : dict, optional
        ``{speed: Front}`` of :func:`ppfctl.frontier.frontier`; computed
        (default sweep) when not given.

    Returns
    -------
    list of dict
        One row per run: ``speed, seed``, :func:`run_metrics`, the passive
        car's ``passive_rms_acc``, ``reduction`` (fraction below passive),
        ``frontier_acc`` (:func:`~ppfctl.frontier.frontier_at` at the run's
        RMS tyre ratio; NaN outside the front's range) and ``to_frontier``
        (``rms_acc / frontier_acc - 1``).
    """
    from .frontier import frontier, frontier_at
    from .simulate import simulate

    if spec is None:
        spec, preset_overrides = preset_spec()
        overrides = preset_overrides if overrides is None else overrides
    overrides = dict(overrides or {})
    if fronts is None:
        scn = paper_scenario(scenario).with_overrides(
            {k: v for k, v in overrides.items() if not k.startswith("controller.")})
        fronts = frontier(scn, speeds=tuple(float(v) for v in speeds))
    rows = []
    for v in speeds:
        for seed in seeds:
            kw = dict(speed_kmh=float(v), seed=int(seed), duration=duration,
                      overrides=overrides)
            r = simulate(scenario, spec, **kw)
            passive = simulate(scenario, "passive", **kw).metrics["rms_acc"]
            row = {"speed": float(v), "seed": int(seed), **run_metrics(r, spec.funnels),
                   "passive_rms_acc": passive}
            row["reduction"] = 1.0 - row["rms_acc"] / passive
            try:
                row["frontier_acc"] = frontier_at(fronts[float(v)], row["rms_tyre_ratio"])
            except ValueError:  # outside the front's range of tyre loads
                row["frontier_acc"] = math.nan
            row["to_frontier"] = row["rms_acc"] / row["frontier_acc"] - 1.0
            rows.append(row)
    return rows


# --------------------------------------------------------------------------
# The guarantee's conditions along a run (ppfctl.verify, verification "ppfh2")
# --------------------------------------------------------------------------
def initial_conditions(spec: ControllerSpec, scenario: Scenario) -> list[dict]:
    """Theorem 1's initial condition for both funnels: :math:`|\\xi_i(0)| < 1`.

    Rows as :func:`ppfctl.verify.initial_conditions` (``lhs`` is
    :math:`\\rho_i(0)`, ``rhs`` :math:`|e_i(0)|`).
    """
    p = spec.kernel_params(spec.loop_params(scenario))
    u = np.array(tuple(scenario.x0) + tuple(scenario.y0), dtype=float)
    out = ppfh2_law(0.0, u, p)
    rows = []
    for i, (e, xi, rho0) in enumerate(((out[4], out[6], p[P_R10]),
                                       (out[5], out[7], p[P_R20])), start=1):
        ok = bool(math.isfinite(xi) and abs(xi) < 1.0)
        rows.append({"step": i, "holds": ok, "lhs": float(rho0),
                     "rhs": float(abs(e)) if math.isfinite(e) else None,
                     "xi0": float(xi) if math.isfinite(xi) else None})
    return rows


def step_bounds(result) -> dict:
    """The Lyapunov bounds of Steps 1-2 evaluated along a run.

    Step 1: :math:`\\dot V_1 \\le r_1|\\varepsilon_1|(Q_1 - k_{b1}|\\varepsilon_1|)`
    with :math:`Q_1 = |e_2 + 2k_{b1}\\xi_1 - \\xi_1\\dot\\rho_1|`, so
    :math:`|\\varepsilon_1| \\le \\max(|\\varepsilon_1(0)|, \\bar Q_1/k_{b1})`.
    Step 2: with :math:`\\kappa = \\theta\\hat m_s k_{b2}` (the plant's
    :math:`\\theta = 1/m_s`), :math:`Q_2 = |\\theta(\\chi + u_0) + (f+g)/M
    - \\dot u_1 - \\xi_2\\dot\\rho_2 + 2\\kappa\\xi_2|` and
    :math:`|\\varepsilon_2| \\le \\max(|\\varepsilon_2(0)|, \\bar Q_2/\\kappa)`
    (claims ``ppfh2_step1``, ``ppfh2_step2``). :math:`\\theta(\\chi + u_0)` is the
    body acceleration less the barrier's share, :math:`(f+g)/M` the
    reference's forces (eq. 7-8) and :math:`\\dot u_1 = -k_{b1}\\beta'(\\xi_1)
    \\dot\\xi_1` exactly.

    Returns
    -------
    dict
        ``max_eps1, bound1, max_eps2, bound2``; ``Q1``, ``Q2`` the arrays.
    """
    from .ppf import performance_dot
    from .reference import pack_reference, reference_forces, reference_params

    spec, scn = result.controller_spec, result.scenario
    p = spec.kernel_params(spec.loop_params(scn))
    t, o = np.asarray(result.time), result.outputs
    rp = pack_reference(reference_params(scn.reference))
    fg = np.array([sum(reference_forces(a, b, rp)[:2]) for a, b in zip(o["y1"], o["y2"])])
    rho1 = np.array([performance(s, p[P_R10], p[P_R1I], p[P_L1]) for s in t])
    rho1_dot = np.array([performance_dot(s, p[P_R10], p[P_R1I], p[P_L1]) for s in t])
    rho2_dot = np.array([performance_dot(s, p[P_R20], p[P_R2I], p[P_L2]) for s in t])
    xi1, xi2 = np.asarray(o["xi1"]), np.asarray(o["xi2"])
    kb1 = p[P_KB1]
    kappa = p[P_M] * p[P_KB2] / scn.plant.m_s
    xi1_dot = ((np.asarray(o["z2"]) - np.asarray(o["y2"])) - xi1 * rho1_dot) / rho1
    u1_dot = -kb1 * (2.0 / (1.0 - xi1 ** 2) - 2.0) * xi1_dot
    body = np.asarray(o["zs_ddot"]) - np.asarray(o["u_ppf"]) / scn.plant.m_s
    Q1 = np.abs(np.asarray(o["e2"]) + 2 * kb1 * xi1 - xi1 * rho1_dot)
    Q2 = np.abs(body + fg / scn.reference.M - u1_dot - xi2 * rho2_dot + 2 * kappa * xi2)
    e1, e2 = np.abs(o["eps1"]), np.abs(o["eps2"])
    return {"max_eps1": float(np.max(e1)), "bound1": float(max(e1[0], np.max(Q1) / kb1)),
            "max_eps2": float(np.max(e2)), "bound2": float(max(e2[0], np.max(Q2) / kappa)),
            "Q1": Q1, "Q2": Q2}


def verify_conditions(result) -> list:
    """The new design's conditions along a run, as :class:`ppfctl.verify.Condition`.

    ``funnel1``, ``funnel2`` (:math:`|\\xi_i| < 1`, worst :math:`|\\xi_i|`);
    ``step1_bound``, ``step2_bound`` (:func:`step_bounds`: the run's
    :math:`\\max|\\varepsilon_i|` within the proof's bound computed from the
    run's :math:`\\bar Q_i`); ``reference_base`` (the reference is driven by
    :math:`\\ddot z_u`, which makes :math:`\\ddot z_u` cancel from
    :math:`\\dot e_2`, eq. 20); ``reference_domain`` (:math:`y_1` inside the
    interval where eq. 7 is real, the hypothesis Lemma 1 was to give);
    ``deflection_by_funnel`` (:math:`\\rho_1 + \\max|y_1|` within the stroke
    :math:`z_{max}`: eq. 5 by construction); ``barrier_share`` (RMS of the
    barrier force over the RMS force: how idle the funnels were; limit 0.1).
    """
    from .verify import Condition, _worst

    spec, scn = result.controller_spec, result.scenario
    p = spec.kernel_params(spec.loop_params(scn))
    t, o = np.asarray(result.time), result.outputs
    conds = []
    for i in (1, 2):
        xi = np.abs(np.asarray(o[f"xi{i}"]))
        conds.append(_worst(xi, t, 1.0, f"funnel{i}", f"|xi{i}| / delta"))
    b = step_bounds(result)
    for i in (1, 2):
        w, lim = b[f"max_eps{i}"], b[f"bound{i}"]
        conds.append(Condition(f"step{i}_bound", w <= lim * (1 + 1e-9), w, lim, lim - w, None,
                               f"max |eps{i}| = {w:.4g} within max(|eps{i}(0)|, sup Q{i} / k) "
                               f"= {lim:.4g}"))
    base = scn.reference.base
    conds.append(Condition("reference_base", base == "unsprung", 0.0 if base == "unsprung"
                           else 1.0, 0.5, 0.5 if base == "unsprung" else -0.5, None,
                           f"reference.base = {base!r} (zu_ddot cancels from e2_dot only "
                           "with 'unsprung')"))
    lo, hi = scn.reference.y1_domain
    y1 = np.asarray(o["y1"])
    gap = np.minimum(y1 - lo, hi - y1) / (0.5 * (hi - lo))
    conds.append(_worst(gap, t, 0.0, "reference_domain",
                        "distance of y1 to eq. (7)'s domain, relative to its half-width",
                        larger_is_worse=False))
    reach = p[P_R1I] + float(np.max(np.abs(y1)))
    if p[P_R10] > p[P_R1I]:
        reach = max(reach, p[P_R10] + float(np.max(np.abs(y1))))
    conds.append(Condition("deflection_by_funnel", reach < scn.plant.z_max, reach,
                           scn.plant.z_max, scn.plant.z_max - reach, None,
                           f"rho1 + max|y1| = {reach:.4g} m against z_max "
                           f"{scn.plant.z_max:.4g} m (eq. 5)"))
    from .metrics import rms

    share = rms(o["u_ppf"], t) / max(rms(o["u"], t), 1e-300)
    conds.append(Condition("barrier_share", share < 0.1, share, 0.1, 0.1 - share, None,
                           f"RMS barrier force / RMS force = {share:.3g}"))
    return conds
