"""Theorem 1's conditions, ride safety and Lemma 1, checked on trajectories.

:func:`initial_conditions` and :func:`local_stability` need no simulation;
:func:`verify` checks a finished run. Each condition reports whether it
holds, its worst value, the margin to its limit and when the worst occurs.
A controller's spec names which apply (``verifications``): ``"theorem1"``
for the paper's, ``"ppfh2"`` for the ``ppf-h2`` design
(:func:`ppfh2_initial_conditions`, :func:`ppfh2_conditions`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from ..loop.closedloop import closed_loop, loop_params, state_labels
from ..loop.registry import ControllerSpec
from ..blocks.controllers import ppfh2 as h2
from ..blocks.controllers.proposed import pack_proposed, proposed_law
from ..blocks.ppf import performance, performance_dot
from ..blocks.reference import pack_reference, reference_forces, reference_params
from ..params.scenario import Scenario
from .bounds import lemma1_bound
from .signals import rms

__all__ = ["Condition", "VerificationReport", "initial_conditions", "least_stable_mode",
           "local_stability", "ppfh2_initial_conditions", "ppfh2_step_bounds",
           "ppfh2_conditions", "verify"]


@dataclass
class Condition:
    """One checked condition.

    Attributes
    ----------
    id : str
        ``"funnel1"``, ``"u_dominates"``, ``"tyre_load"``, ...
    holds : bool
        The condition holds over the whole run.
    worst : float
        Its worst value (e.g. largest :math:`|\\xi_1|/\\delta`).
    limit : float
        The bound it is compared with.
    margin : float
        ``limit - worst`` (negative when violated), in the condition's units.
    time : float or None
        When the worst value occurs [s].
    detail : str
        A sentence for humans.
    """

    id: str
    holds: bool
    worst: float
    limit: float
    margin: float
    time: float | None
    detail: str = ""

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"id": self.id, "holds": bool(self.holds), "worst": _num(self.worst),
                "limit": _num(self.limit), "margin": _num(self.margin),
                "time": self.time, "detail": self.detail}


def _num(v):
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass
class VerificationReport:
    """Initial conditions, local stability and the conditions along a run."""

    initial_conditions: list = field(default_factory=list)
    conditions: list = field(default_factory=list)

    @property
    def holds(self) -> bool:
        """Every condition holds."""
        return all(c["holds"] for c in self.initial_conditions) and \
            all(c.holds for c in self.conditions)

    def as_dict(self) -> dict:
        """``{"initial_conditions": [...], "conditions": [...]}``."""
        return {"initial_conditions": self.initial_conditions,
                "conditions": [c.as_dict() for c in self.conditions]}

    def condition(self, cid: str) -> Condition:
        """A condition by id."""
        for c in self.conditions:
            if c.id == cid:
                return c
        raise KeyError(cid)


def initial_conditions(scenario: Scenario) -> list[dict]:
    """Theorem 1's :math:`\\min\\{\\delta_{Li},\\delta_{Ui}\\}\\rho_{i0} > |e_i(0)|`, i = 1..3.

    Evaluated with the controller's own definitions at t = 0 (eq. 13-17).
    ``lhs`` is :math:`\\min\\{\\delta_L,\\delta_U\\}\\rho_i(0)` (upper function
    for Remark 1's asymmetric funnel), ``rhs`` is :math:`|e_i(0)|`; ``holds``
    is the exact requirement :math:`-\\delta_L < \\xi_i(0) < \\delta_U`. A step
    after a failed one cannot be evaluated (its error needs the previous
    :math:`\\varepsilon`, which is infinite): ``rhs`` is then None.
    """
    pc = pack_proposed(loop_params("proposed", scenario))
    u = np.array(scenario.x0 + scenario.y0, dtype=float)
    out = proposed_law(0.0, u, pc)
    e = out[3:6]
    xi = out[6:9]
    rows = []
    for i, f in enumerate(scenario.controller.ppfs()):
        lhs = min(f.delta_L, f.delta_U) * f.rho0
        ok = bool(math.isfinite(xi[i]) and -f.delta_L < xi[i] < f.delta_U)
        rows.append({"step": i + 1, "holds": ok, "lhs": lhs,
                     "rhs": float(abs(e[i])) if math.isfinite(e[i]) else None,
                     "xi0": float(xi[i]) if math.isfinite(xi[i]) else None})
    return rows


def least_stable_mode(controller: str, scenario: Scenario,
                      t: float | None = None) -> tuple[complex, float]:
    """The eigenvalue of largest real part of the loop linearised at rest, and its time.

    :func:`control.linearize` of :func:`~ppfctl.loop.closedloop.closed_loop` at the
    zero state and ``t`` (default: 20 time constants of the slowest funnel,
    where every :math:`\\rho_i` is at its limit and the funnel transforms are
    smooth at zero error).
    """
    if t is None:
        rates = [f.l for f in scenario.controller.ppfs()] + \
            [f.lower_l for f in scenario.controller.ppfs() if f.asymmetric]
        positive = [r for r in rates if r and r > 0]
        t = 20.0 / min(positive) if positive else 0.0
    sys = closed_loop(controller, scenario)
    # a small step: with the bump/sine funnels (rho1 = 1e-4, rho2 = 0.01, k1 = 3)
    # a 1e-6 m perturbation of z1 already pushes xi2 out of its funnel
    lin = control.linearize(sys, np.zeros(sys.nstates), [], t=t, eps=1e-10)
    ev = np.linalg.eigvals(lin.A)
    return complex(ev[int(np.argmax(ev.real))]), float(t)


def local_stability(controller: str, scenario: Scenario, t: float | None = None) -> Condition:
    """Theorem 1's stability, locally: :func:`least_stable_mode` in the left half-plane.

    ``worst`` is the largest real part; the detail names that mode's frequency.
    """
    ev, t = least_stable_mode(controller, scenario, t)
    worst = ev.real
    freq = abs(ev.imag) / (2 * math.pi)
    n = len(state_labels(controller, scenario))
    return Condition(
        "local_stability", worst < 0, worst, 0.0, -worst, t,
        f"largest real part {worst:.4g} 1/s (mode at {freq:.3g} Hz) of "
        f"{n} eigenvalues at t = {t:.3g} s",
    )


def _worst(values, t, limit, cid, what, larger_is_worse=True):
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return Condition(cid, False, math.nan, limit, math.nan, None, "no samples")
    k = int(np.nanargmax(v)) if larger_is_worse else int(np.nanargmin(v))
    w = float(v[k])
    holds = bool(np.all(v < limit)) if larger_is_worse else bool(np.all(v > limit))
    margin = (limit - w) if larger_is_worse else (w - limit)
    return Condition(cid, holds, w, limit, margin, float(t[k]),
                     f"{what}: worst {w:.4g} at t = {t[k]:.4g} s (limit {limit:.4g})")


def ppfh2_initial_conditions(spec: ControllerSpec, scenario: Scenario) -> list[dict]:
    """Theorem 1's initial condition for both funnels: :math:`|\\xi_i(0)| < 1`.

    Rows as :func:`initial_conditions` (``lhs`` is :math:`\\rho_i(0)`,
    ``rhs`` :math:`|e_i(0)|`) for a spec of ``ppf-h2``
    (:func:`ppfctl.loop.builtins.ppfh2_spec`).

    Parameters
    ----------
    spec : ControllerSpec
        A ``ppf-h2`` spec (its parameters give the funnels).
    scenario : Scenario
        The case (its ``x0`` and ``y0``).

    Returns
    -------
    list of dict
        One row per step: ``step, holds, lhs, rhs, xi0``.
    """
    p = spec.kernel_params(spec.loop_params(scenario))
    u = np.array(tuple(scenario.x0) + tuple(scenario.y0), dtype=float)
    out = h2.ppfh2_law(0.0, u, p)
    rows = []
    for i, (e, xi, rho0) in enumerate(((out[4], out[6], p[h2.P_R10]),
                                       (out[5], out[7], p[h2.P_R20])), start=1):
        ok = bool(math.isfinite(xi) and abs(xi) < 1.0)
        rows.append({"step": i, "holds": ok, "lhs": float(rho0),
                     "rhs": float(abs(e)) if math.isfinite(e) else None,
                     "xi0": float(xi) if math.isfinite(xi) else None})
    return rows


def ppfh2_step_bounds(result) -> dict:
    """The Lyapunov bounds of Steps 1-2 evaluated along a ``ppf-h2`` run.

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
    spec, scn = result.controller_spec, result.scenario
    p = spec.kernel_params(spec.loop_params(scn))
    t, o = np.asarray(result.time), result.outputs
    rp = pack_reference(reference_params(scn.reference))
    fg = np.array([sum(reference_forces(a, b, rp)[:2]) for a, b in zip(o["y1"], o["y2"])])
    rho1 = np.array([performance(s, p[h2.P_R10], p[h2.P_R1I], p[h2.P_L1]) for s in t])
    rho1_dot = np.array([performance_dot(s, p[h2.P_R10], p[h2.P_R1I], p[h2.P_L1]) for s in t])
    rho2_dot = np.array([performance_dot(s, p[h2.P_R20], p[h2.P_R2I], p[h2.P_L2]) for s in t])
    xi1, xi2 = np.asarray(o["xi1"]), np.asarray(o["xi2"])
    kb1 = p[h2.P_KB1]
    kappa = p[h2.P_M] * p[h2.P_KB2] / scn.plant.m_s
    xi1_dot = ((np.asarray(o["z2"]) - np.asarray(o["y2"])) - xi1 * rho1_dot) / rho1
    u1_dot = -kb1 * (2.0 / (1.0 - xi1 ** 2) - 2.0) * xi1_dot
    body = np.asarray(o["zs_ddot"]) - np.asarray(o["u_ppf"]) / scn.plant.m_s
    Q1 = np.abs(np.asarray(o["e2"]) + 2 * kb1 * xi1 - xi1 * rho1_dot)
    Q2 = np.abs(body + fg / scn.reference.M - u1_dot - xi2 * rho2_dot + 2 * kappa * xi2)
    e1, e2 = np.abs(o["eps1"]), np.abs(o["eps2"])
    return {"max_eps1": float(np.max(e1)), "bound1": float(max(e1[0], np.max(Q1) / kb1)),
            "max_eps2": float(np.max(e2)), "bound2": float(max(e2[0], np.max(Q2) / kappa)),
            "Q1": Q1, "Q2": Q2}


def ppfh2_conditions(result) -> list[Condition]:
    """The ``ppf-h2`` design's conditions along a run.

    ``funnel1``, ``funnel2`` (:math:`|\\xi_i| < 1`, worst :math:`|\\xi_i|`);
    ``step1_bound``, ``step2_bound`` (:func:`ppfh2_step_bounds`: the run's
    :math:`\\max|\\varepsilon_i|` within the proof's bound computed from the
    run's :math:`\\bar Q_i`); ``reference_base`` (the reference is driven by
    :math:`\\ddot z_u`, which makes :math:`\\ddot z_u` cancel from
    :math:`\\dot e_2`, eq. 20); ``reference_domain`` (:math:`y_1` inside the
    interval where eq. 7 is real, the hypothesis Lemma 1 was to give);
    ``deflection_by_funnel`` (:math:`\\rho_1 + \\max|y_1|` within the stroke
    :math:`z_{max}`: eq. 5 by construction); ``barrier_share`` (RMS of the
    barrier force over the RMS force: how idle the funnels were; limit 0.1).

    Parameters
    ----------
    result : SimulationResult
        A run of a ``ppf-h2`` spec.

    Returns
    -------
    list of Condition
    """
    spec, scn = result.controller_spec, result.scenario
    p = spec.kernel_params(spec.loop_params(scn))
    t, o = np.asarray(result.time), result.outputs
    conds = []
    for i in (1, 2):
        xi = np.abs(np.asarray(o[f"xi{i}"]))
        conds.append(_worst(xi, t, 1.0, f"funnel{i}", f"|xi{i}| / delta"))
    b = ppfh2_step_bounds(result)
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
    reach = p[h2.P_R1I] + float(np.max(np.abs(y1)))
    if p[h2.P_R10] > p[h2.P_R1I]:
        reach = max(reach, p[h2.P_R10] + float(np.max(np.abs(y1))))
    conds.append(Condition("deflection_by_funnel", reach < scn.plant.z_max, reach,
                           scn.plant.z_max, scn.plant.z_max - reach, None,
                           f"rho1 + max|y1| = {reach:.4g} m against z_max "
                           f"{scn.plant.z_max:.4g} m (eq. 5)"))
    share = rms(o["u_ppf"], t) / max(rms(o["u"], t), 1e-300)
    conds.append(Condition("barrier_share", share < 0.1, share, 0.1, 0.1 - share, None,
                           f"RMS barrier force / RMS force = {share:.3g}"))
    return conds


def verify(result, stability: bool = True) -> VerificationReport:
    """Check Theorem 1, ride safety and Lemma 1 along a run.

    Parameters
    ----------
    result : SimulationResult
        A run of a PPF controller (``"proposed"``, or ``"ppf-h2"``:
        :func:`ppfh2_conditions`) or any other (the funnel
        conditions are then skipped).
    stability : bool
        Also linearise the closed loop (:func:`local_stability`).

    Returns
    -------
    VerificationReport
        ``funnel1..3`` (:math:`-\\delta_L < \\xi_i < \\delta_U`, worst
        :math:`|\\xi_i|/\\delta`; detail gives max :math:`|\\varepsilon_i|`),
        ``u_dominates`` (:math:`|u| > |u_1 + u_2|`, worst = smallest
        :math:`|u| - |u_1+u_2|`, detail the fraction of time it holds),
        ``tyre_load`` (eq. 4), ``deflection`` (eq. 5), ``lemma1``
        (:math:`|\\ddot z_u| < \\delta`), ``completed`` (no breach stopped
        the run) and ``local_stability``.
    """
    scn = result.scenario
    t = np.asarray(result.time)
    report = VerificationReport()
    conds = report.conditions
    if "theorem1" in result.controller_spec.verifications:
        report.initial_conditions = initial_conditions(scn)
        for i, f in enumerate(scn.controller.ppfs(), start=1):
            xi = result.outputs[f"xi{i}"]
            ratio = np.where(xi >= 0, xi / f.delta_U, -xi / f.delta_L)
            c = _worst(ratio, t, 1.0, f"funnel{i}", f"|xi{i}| / delta")
            eps = np.abs(result.outputs[f"eps{i}"])
            c.detail += f"; max |eps{i}| = {float(np.max(eps)) if eps.size else math.nan:.4g}"
            conds.append(c)
        gap = np.abs(result.outputs["u"]) - np.abs(result.outputs["u1"] + result.outputs["u2"])
        c = _worst(gap, t, 0.0, "u_dominates", "|u| - |u1 + u2|", larger_is_worse=False)
        frac = float(np.mean(gap > 0)) if gap.size else math.nan
        c.detail += f"; holds {100 * frac:.1f} % of the time (mixes N with m/s: see eq28)"
        conds.append(c)
    if "ppfh2" in result.controller_spec.verifications:
        report.initial_conditions = ppfh2_initial_conditions(result.controller_spec, scn)
        conds.extend(ppfh2_conditions(result))
    conds.append(_worst(np.abs(result.outputs["tyre_load_ratio"]), t, 1.0, "tyre_load",
                        "|F_t + F_b| / ((m_s + m_u) g), eq. (4)"))
    conds.append(_worst(np.abs(result.outputs["z1"]), t, scn.plant.z_max, "deflection",
                        "|z_s - z_u| [m], eq. (5)"))
    delta = lemma1_bound(scn.reference)["delta"]
    conds.append(_worst(np.abs(result.outputs["zu_ddot"]), t, delta, "lemma1",
                        "|zu_ddot| [m/s^2] against Lemma 1's delta"))
    fb = result.funnel_breach
    conds.append(Condition("completed", bool(result.completed),
                           result.t_end, scn.duration, result.t_end - scn.duration,
                           fb["time"] if fb else None, result.message))
    if stability:
        conds.append(local_stability(result.controller_spec, scn))
    return report
