"""Theorem 1's conditions, ride safety and Lemma 1, checked on trajectories.

:func:`initial_conditions` and :func:`local_stability` need no simulation;
:func:`verify` checks a finished run. Each condition reports whether it
holds, its worst value, the margin to its limit and when the worst occurs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from .closedloop import closed_loop, loop_params, state_labels
from .controllers import pack_proposed, proposed_law
from .params import Scenario
from .symbolic import lemma1_bound

__all__ = ["Condition", "VerificationReport", "initial_conditions", "least_stable_mode",
           "local_stability", "verify"]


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

    :func:`control.linearize` of :func:`~ppfctl.closedloop.closed_loop` at the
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


def verify(result, stability: bool = True) -> VerificationReport:
    """Check Theorem 1, ride safety and Lemma 1 along a run.

    Parameters
    ----------
    result : SimulationResult
        A run of a PPF controller (``"proposed"``, or ``"ppf-h2"``:
        :func:`ppfctl.ppfh2.verify_conditions`) or any other (the funnel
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
        from .ppfh2 import initial_conditions as ppfh2_initial, verify_conditions

        report.initial_conditions = ppfh2_initial(result.controller_spec, scn)
        conds.extend(verify_conditions(result))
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
