"""The closed loop and the Lyapunov steps of Theorem 1: eq. (3), (19)-(31), Remark 4."""
from __future__ import annotations

import sympy as sp

from .core import Verdict, claim, fmt, identity, sampled_counterexample

t = sp.Symbol("t", real=True)
theta, M = sp.symbols("theta M", positive=True)
k1, k2, k3 = sp.symbols("k1 k2 k3", positive=True)
dL, dU = sp.symbols("delta_L delta_U", positive=True)


def _f(*names):
    return [sp.Function(n, real=True)(t) for n in names]


x1, x2, x3, x4, y1, y2, rho1, rho2, rho3, u, u1, u2 = _f(
    "x1", "x2", "x3", "x4", "y1", "y2", "rho1", "rho2", "rho3", "u", "u1", "u2")
chi, fg, zu_dd = _f("chi", "f_plus_g", "zu_ddot")     # chi = -F_s - F_d
z1, z2 = x1 - x3, x2 - x4
e1, e2, e3 = z1 - y1, z2 - y2 - u1, x2 - u2            # eq. (13), (15), (17)
#: eq. (2)/(3) for the plant, eq. (8) for the reference driven by the unsprung mass
MODEL = {sp.Derivative(x1, t): x2, sp.Derivative(x3, t): x4,
         sp.Derivative(x2, t): theta * (chi + u), sp.Derivative(x4, t): zu_dd,
         sp.Derivative(y1, t): y2, sp.Derivative(y2, t): -fg / M - zu_dd}
xi_s = sp.symbols("xi1 xi2 xi3", real=True)
XI = {xi_s[0]: e1 / rho1, xi_s[1]: e2 / rho2, xi_s[2]: e3 / rho3}


def _derived(expr):
    return sp.diff(expr, t).subs(MODEL).doit()


@claim("eq3", "eq. (3)", "z2_dot = zs_ddot - zu_ddot = theta (chi(z1, z2) + u) - zu_ddot",
       "ppfctl.blocks.plant implements eq. (1)-(2); eq. (3) is only used in the proof.",
       check=lambda rhs: identity(_derived(z2), rhs, "z2_dot from eq. (2) minus eq. (3)"),
       mutate=lambda rhs: rhs + 2 * zu_dd)
def _eq3():
    return theta * (chi + u) - zu_dd


def _xi_dot_check(i):
    def check(printed) -> Verdict:
        return identity(_derived([e1, e2, e3][i] / [rho1, rho2, rho3][i]),
                        printed.subs(XI), f"d/dt(e{i + 1}/rho{i + 1}) with eq. (2), (3), (8) "
                        "minus the printed right-hand side")
    return check


@claim("eq19", "eq. (19)", "xi1_dot = (xi2 rho2 + u1 - xi1 rho1_dot) / rho1",
       "ppfctl.blocks.controllers.proposed computes the errors from their definitions (eq. 13-17).",
       check=_xi_dot_check(0), mutate=lambda p: p - 2 * u1 / rho1)
def _eq19():
    return (xi_s[1] * rho2 + u1 - xi_s[0] * sp.diff(rho1, t)) / rho1


@claim("eq20", "eq. (20)", "xi2_dot = (theta chi + theta u + (f + g)/M - u1_dot - xi2 rho2_dot) "
       "/ rho2 (z_u's acceleration cancels because eq. 6 is driven by zu_ddot)",
       "The reference is driven by the unsprung acceleration (default); the option "
       "reference.base = 'road' breaks this cancellation (docs/readings.md).",
       check=_xi_dot_check(1), mutate=lambda p: p - 2 * fg / (M * rho2))
def _eq20():
    return (theta * chi + theta * u + fg / M - sp.diff(u1, t)
            - xi_s[1] * sp.diff(rho2, t)) / rho2


@claim("eq21", "eq. (21)", "xi3_dot = (theta chi + theta u - u2_dot - xi3 rho3_dot) / rho3",
       "None needed.", check=_xi_dot_check(2), mutate=lambda p: p + sp.diff(u2, t) / rho3)
def _eq21():
    return (theta * chi + theta * u - sp.diff(u2, t) - xi_s[2] * sp.diff(rho3, t)) / rho3


eps1, eps2, eps3, q, Q = sp.symbols("epsilon1 epsilon2 epsilon3 q Q", real=True)
r = sp.Symbol("r", positive=True)
rho1d, rho2v = sp.symbols("rho1_dot rho2", real=True)


def _check_eq25(st) -> Verdict:
    v_id = identity(r * eps1 * (xi_s[1] * rho2v + (-k1 * eps1) - xi_s[0] * rho1d),
                    st["identity"], "V1_dot after u1 = -k1 eps1 minus the printed form")
    # the bound: r eps q - k eps^2 <= r (|eps| Q - k eps^2) for |q| <= Q; per sign of eps
    # the gap is r |eps| (Q -+ q) >= 0, i.e. linear in q on [-Q, Q] and >= 0 at both ends
    gap = st["bound"] - r * (eps1 * q - k1 * eps1 ** 2)
    ends = [sp.simplify(gap.subs({q: s * Q}).subs(eps1, sgn * sp.Symbol("E", positive=True)))
            for s in (-1, 1) for sgn in (-1, 1)]
    linear = sp.degree(sp.expand(gap.subs(eps1, sp.Symbol("E", positive=True))), q) <= 1
    Qp = sp.Symbol("Q", positive=True)
    nonneg = all(sp.simplify(e.subs(Q, Qp)).is_nonnegative for e in ends)
    # Q1 is finite on the funnel:
    # |xi2 rho2 - xi1 rho1_dot| <= dmax2 rho20 + dmax1 l1 (rho10 - rho1inf)
    from ...params.scenario import paper_scenario
    rows = []
    for name in ("random", "bump", "sine"):
        c = paper_scenario(name).controller
        p1, p2 = c.ppfs()[0], c.ppfs()[1]
        q1 = max(p2.delta_L, p2.delta_U) * p2.rho0 + max(p1.delta_L, p1.delta_U) * \
            p1.l * (p1.rho0 - p1.rho_inf)
        rows.append(f"{name}: Q1 <= {fmt(q1)} m/s")
    if v_id.status != "proved":
        return v_id
    status = "proved" if (linear and nonneg) else "refuted"
    return Verdict(status, f"{v_id.evidence}. Bound: r eps1 q - k1 eps1^2 minus the printed "
                   f"right-hand side is affine in q with values {ends} at q = -+Q1 for "
                   f"eps1 = -+E (E > 0): {'all' if nonneg else 'not all'} >= 0, so the "
                   "bound holds for |q| <= Q1. Q1 is finite while xi stays in its funnel: "
                   "|xi2 rho2 - xi1 rho1_dot| <= max(dL2, dU2) rho20 + max(dL1, dU1) "
                   f"l1 (rho10 - rho1inf) ({'; '.join(rows)}).")


@claim("eq25", "eq. (25)", "V1_dot = r1 eps1 (xi2 rho2 - k1 eps1 - xi1 rho1_dot) <= "
       "r1 (|eps1| Q1 - k1 eps1^2), Q1 = sup|xi2 rho2 - xi1 rho1_dot| finite",
       "None needed.", check=_check_eq25,
       mutate=lambda st: {**st, "bound": r * (sp.Abs(eps1) * Q - 2 * k1 * eps1 ** 2)})
def _eq25():
    return {"identity": r * eps1 * (xi_s[1] * rho2v - k1 * eps1 - xi_s[0] * rho1d),
            "bound": r * (sp.Abs(eps1) * Q - k1 * eps1 ** 2)}


@claim("eq27", "eq. (27)", "V2_dot = r2 eps2 (theta chi + theta u + (f + g)/M - u1_dot - "
       "xi2 rho2_dot)", "None needed.",
       check=lambda p: identity(rho2 * _derived(e2 / rho2), p.subs(XI),
                                "rho2 xi2_dot from eq. (2), (3), (8) minus the bracket"),
       mutate=lambda p: p - theta * u)
def _eq27():
    return theta * chi + theta * u + fg / M - sp.diff(u1, t) - xi_s[1] * sp.diff(rho2, t)


def _check_eq28_step(hyp) -> Verdict:
    # eps2 u <= eps2 (u1 + u2) for every sample satisfying the hypothesis?
    def gap(e, uu, s):
        return (e * s - e * uu) if hyp(e, uu, s) else 1.0
    cex = sampled_counterexample(gap, [(-2, 2), (-10, 10), (-2, 2)])
    if cex:
        (e, uu, s), _ = cex
        return Verdict("refuted", f"counterexample eps2 = {e:.3g}, u = {uu:.3g}, u1 + u2 = "
                       f"{s:.3g}: the hypothesis holds but eps2 u = {e * uu:.3g} > eps2 (u1 + u2)"
                       f" = {e * s:.3g}. The step needs sign(u) = -sign(eps2) as well; then "
                       "eps2 u = -|eps2||u| < -|eps2||u1 + u2| <= eps2 (u1 + u2).",
                       {"counterexample": {"eps2": e, "u": uu, "u1_plus_u2": s}})
    return Verdict("proved", "no counterexample in 4000 samples; with sign(u) = -sign(eps2) "
                   "and |u| > |u1 + u2|: eps2 u = -|eps2||u| <= -|eps2||u1 + u2| <= "
                   "eps2 (u1 + u2).")


@claim("eq28_step", "eq. (28), first line", "r2 eps2 theta u <= r2 eps2 theta (u1 + u2) "
       "follows from |u| > |u1 + u2|",
       "ppfctl.analysis.verify checks |u| > |u1 + u2| along a run (condition u_dominates); the "
       "missing sign condition is not checked because Remark 4 does not establish it.",
       check=_check_eq28_step,
       mutate=lambda h: (lambda e, uu, s: abs(uu) > abs(s) and e * uu <= 0))
def _eq28_step():
    return lambda e, uu, s: abs(uu) > abs(s)


U2_FORMS = {"eq16": -k2 * eps2 / theta, "remark4": -k2 * eps2}
u1s, u2s = sp.symbols("u1 u2", real=True)


def _check_eq28_algebra(u2_value) -> Verdict:
    return identity(theta * (u1s + u2s).subs(u2s, u2_value), theta * u1s - k2 * eps2,
                    "theta (u1 + u2) minus eq. (28)'s theta u1 - k2 eps2")


@claim("eq28_algebra", "eq. (28), second line", "theta (u1 + u2) = theta u1 - k2 eps2 with "
       "the paper's u2 of eq. (16)",
       "Default reading u2 = -k2 eps2/theta (eq. 16); the option controller.u2_form = "
       "'remark4' gives u2 = -k2 eps2, for which this step is false (see eq16).",
       check=_check_eq28_algebra, mutate=lambda _: U2_FORMS["remark4"])
def _eq28_algebra():
    return U2_FORMS["eq16"]


def _check_eq16(sites) -> Verdict:
    """The u2 each site of the paper uses, grouped by form."""
    groups: dict[str, list[str]] = {}
    for site, form in sites.items():
        key = next((n for n, f in U2_FORMS.items() if sp.simplify(form - f) == 0), str(form))
        groups.setdefault(key, []).append(site)
    text = "; ".join(f"u2 = {U2_FORMS.get(k, k)}: {', '.join(v)}" for k, v in groups.items())
    if len(groups) == 1:
        return Verdict("proved", f"every site uses one u2 ({text}).", {"groups": groups})
    from ...params.model import SuspensionParams
    return Verdict("refuted", f"the paper uses two different u2: {text}. Units do not decide "
                   "it (k2 may carry m/(kg s) in eq. 16, m/s in Remark 4; claim units_eq16). "
                   f"For the same k2, eq. (16)'s u2 is 1/theta = m_s = {SuspensionParams().m_s:g}"
                   " times Remark 4's.", {"groups": groups})


def _sites_u2():
    xi3_remark4 = (x2 + k2 * sp.Symbol("epsilon2", real=True)) / rho3  # xi3 as Remark 4 writes it
    from_remark4 = sp.solve(sp.Eq(xi3_remark4, (x2 - u2s) / rho3), u2s)[0]
    from_eq28 = sp.solve(sp.Eq(theta * (u1s + u2s), theta * u1s - k2 * eps2), u2s)[0]
    # eq. (54) turns eq. (53)'s -2 beta x2 u2 into +2 beta (k2/theta) x2 eps2
    beta = sp.Symbol("beta", positive=True)
    from_eq54 = sp.solve(sp.Eq(-2 * beta * x2 * u2s, 2 * beta * (k2 / theta) * x2 * eps2), u2s)[0]
    return {"eq. (16)": U2_FORMS["eq16"], "eq. (28) algebra": from_eq28,
            "eq. (53)-(54)": from_eq54,
            "Remark 4 (xi3 = (x2 + k2 eps2)/rho3)": from_remark4,
            "sentence after eq. (28) (u2 = -k2 eps2)": U2_FORMS["remark4"]}


@claim("eq16", "eq. (16), (28), (52)-(54), Remark 4", "the paper uses one second virtual "
       "control u2 throughout",
       "Default u2 = -k2 eps2/theta (eq. 16, which eq. 28's algebra and eq. 53-54 also use); "
       "the option controller.u2_form = 'remark4' selects Remark 4's. Both are simulated "
       "(docs/readings.md).",
       check=_check_eq16,
       mutate=lambda s: {k: U2_FORMS["eq16"] for k in s})
def _eq16():
    return _sites_u2()


def _check_remark4(st) -> Verdict:
    """sign(eps3) = sign(eps2) on the stated domain?"""
    cex = sampled_counterexample(
        lambda e2v, x2v: (e2v * (x2v + st["k2"] * e2v)) if st["domain"](e2v, x2v) else 1.0,
        [(-1, 1), (-1, 1)])
    d = sp.diff(sp.log((1 + sp.Symbol("xi3")) / (1 - sp.Symbol("xi3"))), sp.Symbol("xi3"))
    mono = f"d eps3/d xi3 = {sp.simplify(d)} > 0 and d xi3/d eps2 = k2/rho3 > 0 (true)"
    if cex:
        (e2v, x2v), _ = cex
        return Verdict("refuted", f"{mono}, but monotone in eps2 is not sign-preserving: "
                       f"sign(eps3) = sign(xi3) = sign(x2 + k2 eps2), and with k2 = {st['k2']}"
                       f", eps2 = {e2v:.3g}, x2 = {x2v:.3g} m/s eps3 has the opposite sign "
                       "of eps2, so u = -k3 eps3/theta has the sign of eps2 and the step of "
                       "eq. (28) (claim eq28_step) fails.",
                       {"counterexample": {"eps2": e2v, "x2": x2v}})
    return Verdict("proved", f"{mono}; on the stated domain sign(x2 + k2 eps2) = sign(eps2).")


@claim("remark4", "Remark 4", "eps2 and eps3 have the same sign, so u has the sign opposite "
       "to eps2 (which eq. 28 needs)",
       "None (a proof gap: the sign condition is not enforced by the controller).",
       check=_check_remark4,
       mutate=lambda st: {**st, "domain": lambda e2v, x2v: e2v * x2v >= 0})
def _remark4():
    from ...params.model import ControllerParams
    return {"k2": ControllerParams().k2, "domain": lambda e2v, x2v: True}


def _check_bounded_derivative(fn) -> Verdict:
    s = sp.Symbol("s", integer=True, positive=True)
    d = sp.diff(fn, t)
    grow = sp.simplify(sp.Abs(d.subs(t, sp.sqrt(2 * sp.pi * s))))
    unbounded = sp.limit(grow, s, sp.oo) == sp.oo
    if unbounded:
        return Verdict("refuted", f"f(t) = {fn} is bounded and continuous, but f'(t) = {d} has "
                       f"|f'(sqrt(2 pi s))| = {grow} -> oo: boundedness and continuity of u1, "
                       "u2, rho_i do not bound their derivatives. Q2 and Q3 are finite only "
                       "because u1_dot, u2_dot are smooth functions of xi and t that stay "
                       "bounded while xi stays in a compact subset of the funnel, which is "
                       "what Phase B is proving (circular unless argued on [0, tau_max)).")
    return Verdict("proved", f"f(t) = {fn} is bounded and so is f'(t) = {d}.")


@claim("eq28_Q2", "eq. (28), (31) (bounds Q2, Q3)", "u1, u2, rho_i bounded and continuous "
       "imply u1_dot, u2_dot, rho_i_dot bounded",
       "None (proof gap; ppfctl.analysis.verify reports the observed derivatives along runs instead).",
       check=_check_bounded_derivative, mutate=lambda fn: sp.sin(t))
def _eq28_q2():
    return sp.sin(t ** 2)


@claim("eq30", "eq. (30)", "V3_dot = r3 eps3 (x2_dot - u2_dot - xi3 rho3_dot)",
       "None needed.",
       check=lambda p: identity(rho3 * sp.diff(e3 / rho3, t).subs(XI), p.subs(XI),
                                "rho3 xi3_dot minus the bracket"),
       mutate=lambda p: p + sp.diff(u2, t))
def _eq30():
    return sp.diff(x2, t) - sp.diff(u2, t) - xi_s[2] * sp.diff(rho3, t)


def _check_eq31(st) -> Verdict:
    chi_f = sp.Function("chi")
    z1v, z2v = xi_s[0] * sp.Symbol("rho1") + sp.Symbol("y1"), \
        xi_s[1] * sp.Symbol("rho2") + sp.Symbol("y2") + sp.Symbol("u1")
    derived = theta * chi_f(z1v, z2v) + theta * (-k3 * eps3 / theta)
    return identity(derived, st(chi_f), "theta chi(z1, z2) + theta u (eq. 18) minus eq. (31)'s "
                    "bracket (chi(z1, z2) with z1 = xi1 rho1 + y1, z2 = xi2 rho2 + y2 + u1)")


@claim("eq31", "eq. (31)", "V3_dot = r3 eps3 (theta chi(xi2 rho2 + y2 + u1, xi1 rho1 + y1) - "
       "k3 eps3 - u2_dot - xi3 rho3_dot)",
       "None (a typo: chi's arguments are swapped; the bound Q3 is unaffected).",
       check=_check_eq31,
       mutate=lambda st: (lambda chi_f: theta * chi_f(
           xi_s[0] * sp.Symbol("rho1") + sp.Symbol("y1"),
           xi_s[1] * sp.Symbol("rho2") + sp.Symbol("y2") + sp.Symbol("u1")) - k3 * eps3))
def _eq31():
    return lambda chi_f: theta * chi_f(
        xi_s[1] * sp.Symbol("rho2") + sp.Symbol("y2") + sp.Symbol("u1"),
        xi_s[0] * sp.Symbol("rho1") + sp.Symbol("y1")) - k3 * eps3
