"""The comparison with the fuzzy adaptive controller: eq. (38)-(54)."""
from __future__ import annotations

import math

import sympy as sp

from .core import Verdict, claim, identity, sampled_counterexample

e1, e2, lam1, lam2, wt, phi, wst = sp.symbols("e1 e2 lambda1 lambda2 w_tilde phi w_star",
                                              real=True)
s1, s2, g1, g2 = sp.symbols("s1 s2 gamma1 gamma2", real=True)
CONVENTIONS = {"w_tilde = w* - w_hat": 1, "w_tilde = w_hat - w*": -1}


def _vdot(x1, x2, gain1, gain2, law_sign, conv):
    """V = x1^2/2 + x2^2/2 + w_tilde^2/2 for the FLS loop, the FLS exact (w* phi).

    x2_dot = w* phi + (theta u) - alpha_dot with theta u = -gain2 x2 - x1 - w_hat phi
    + alpha_dot; the adaptive law is w_hat_dot = law_sign x2 phi.
    """
    what = wst - conv * wt
    x2dot = wst * phi + (-gain2 * x2 - x1 - what * phi)
    wt_dot = -conv * law_sign * x2 * phi          # d/dt w_tilde = conv * (-w_hat_dot)
    return sp.expand(x1 * (x2 - gain1 * x1) + x2 * x2dot + wt * wt_dot)


def _check_law(names):
    x1, x2, gain1, gain2 = names

    def check(law_sign) -> Verdict:
        target = -gain1 * x1 ** 2 - gain2 * x2 ** 2
        rows, ok = [], True
        for conv_name, conv in CONVENTIONS.items():
            vd = _vdot(x1, x2, gain1, gain2, law_sign, conv)
            rest = sp.simplify(vd - target)
            ok &= rest == 0
            rows.append(f"{conv_name}: V_dot = {vd} (left over: {rest})")
        law = f"w_hat_dot = {'-' if law_sign < 0 else '+'}{x2} phi"
        if ok:
            return Verdict("proved", f"with {law}: " + "; ".join(rows) + ".")
        return Verdict("refuted", f"with {law} (as printed): " + "; ".join(rows) + ". The cross "
                       f"term remains under both conventions for w_tilde; with w_hat_dot = "
                       f"+{x2} phi it cancels under both (V_dot = {target}).",
                       {"printed": str(_vdot(x1, x2, gain1, gain2, law_sign, 1)),
                        "corrected": str(_vdot(x1, x2, gain1, gain2, -law_sign, 1))})
    return check


@claim("eq41", "eq. (38)-(41)", "with eq. (38) and the adaptive law eq. (39), w_hat_dot = "
       "-e2 phi, V_e_dot = -lambda1 e1^2 - lambda2 e2^2",
       "ppfctl's FAC uses the corrected law w_hat_dot = +e2 phi (params.FACParams).",
       check=_check_law((e1, e2, lam1, lam2)), mutate=lambda s: -s)
def _eq41():
    return -1


@claim("eq41_result", "eq. (41), last line", "V_e_dot = -lambda1 e1^2 - lambda2 e1^2",
       "None (typo: -lambda2 e2^2).",
       check=lambda p: identity(_vdot(e1, e2, lam1, lam2, 1, 1), p,
                                "V_e_dot with the corrected law minus the printed result"),
       mutate=lambda p: -lam1 * e1 ** 2 - lam2 * e2 ** 2)
def _eq41_result():
    return -lam1 * e1 ** 2 - lam2 * e1 ** 2


@claim("eq48", "eq. (45)-(48)", "with eq. (45) and eq. (46), w_hat2_dot = -s2 phi2, "
       "V_s_dot = -gamma1 s1^2 - gamma2 s2^2",
       "As eq41: the corrected sign in ppfctl.blocks.controllers.fac.fac_update.",
       check=_check_law((s1, s2, g1, g2)), mutate=lambda s: -s)
def _eq48():
    return -1


t = sp.Symbol("t", real=True)
a, b = sp.symbols("a b", positive=True)
xs1 = sp.Function("x_s1", real=True)(t)
rho = sp.Function("rho", positive=True)(t)
XS = {sp.Derivative(xs1, t): sp.Function("x_s2", real=True)(t)}
xs2 = XS[sp.Derivative(xs1, t)]
XI = xs1 / rho
R = (a + b) / ((a + XI) * (b - XI) * rho)
EPS_S2 = R * (xs2 - xs1 * sp.diff(rho, t) / rho)


@claim("eq43", "eq. (42)-(43)", "d/dt ln((a + xi)/(b - xi)) = r (x_s2 - x_s1 rho_dot/rho), "
       "xi = x_s1/rho, r = (a + b)/((a + xi)(b - xi) rho)", "None needed.",
       check=lambda p: identity(sp.diff(sp.log((a + XI) / (b - XI)), t).subs(XS), p,
                                "derivative minus the printed form"),
       mutate=lambda p: p.subs(sp.Derivative(rho, t), -sp.Derivative(rho, t)))
def _eq43():
    return EPS_S2


@claim("eq44", "eq. (44)", "eps_s2_dot = r_dot (x_s2 - x_s1 rho_dot/rho) + r (x_s2_dot - "
       "x_s2 rho_dot/rho - x_s1 rho_ddot/rho + x_s1 rho_dot^2/rho^2)", "None needed.",
       check=lambda p: identity(sp.diff(EPS_S2, t).subs(XS), p.subs(XS),
                                "derivative of eq. (43) minus the printed form"),
       mutate=lambda p: p + 2 * R * xs1 * sp.diff(rho, t) ** 2 / rho ** 2)
def _eq44():
    rd = sp.diff(rho, t)
    return (sp.diff(R, t) * (xs2 - xs1 * rd / rho)
            + R * (sp.diff(xs2, t) - xs2 * rd / rho - xs1 * sp.diff(rho, t, 2) / rho
                   + xs1 * rd ** 2 / rho ** 2))


def _check_eq49(hyp) -> Verdict:
    def gap(av, bv, xv, yv):
        if not (-av < xv < bv) or not hyp(xv - (bv - av) / 2, yv):
            return 1.0
        left = abs(math.log((av + xv) / (bv - xv)) + (av + bv) / ((av + xv) * (bv - xv)) * yv)
        right = abs(4 / (av + bv) * (xv - (bv - av) / 2) + 4 / (av + bv) * yv)
        return left - right
    cex = sampled_counterexample(gap, [(0.1, 2), (0.1, 2), (-2, 2), (-3, 3)], n=20000)
    if cex:
        (av, bv, xv, yv), g = cex
        return Verdict("refuted", f"counterexample a = {av:.3g}, b = {bv:.3g}, xi = {xv:.3g}, "
                       f"xi_dot = {yv:.3g}: lhs - rhs = {g:.3g}. The inequality holds when "
                       "xi_dot (xi - (b-a)/2) >= 0 (both terms then add in magnitude, "
                       "eq. 37 for the first and (a+b)/((a+xi)(b-xi)) >= 4/(a+b) for the "
                       "second), but the paper's argument does not give that sign: xi_dot = "
                       "(x_s2 - xi rho_dot)/rho depends on x_s2, which is free.",
                       {"counterexample": [av, bv, xv, yv]})
    return Verdict("proved", "no counterexample in 20000 samples; under xi_dot (xi - (b-a)/2) "
                   ">= 0 the two terms add in magnitude and each is bounded below by eq. (37) "
                   "and by (a+b)/((a+xi)(b-xi)) >= 4/(a+b) ((a+xi)(b-xi) <= ((a+b)/2)^2).")


@claim("eq49", "eq. (49)", "|ln((a+xi)/(b-xi)) + (a+b)/((a+xi)(b-xi)) xi_dot| >= "
       "|4/(a+b)(xi - (b-a)/2) + 4/(a+b) xi_dot| for the FLS loop with PPF",
       "None (affects only the paper's comparison argument, not a controller).",
       check=_check_eq49, mutate=lambda h: (lambda d, y: d * y >= 0))
def _eq49():
    return lambda d, y: True


def _check_eq50(e2_form) -> Verdict:
    xi, xid, rv, rvd, k1 = sp.symbols("xi xi_dot rho rho_dot k1", real=True)
    # FAC errors in xi: e1 = x_s1 = rho xi, e2 = x_s2 + lambda1 x_s1, x_s2 = rho xi_dot + rho_dot xi
    derived = rv * xid + rvd * xi + lam1 * rv * xi
    return identity(derived, e2_form(xi, xid, rv, rvd, k1), "e2 = x_s2 + lambda1 x_s1 minus "
                    "eq. (50)'s rho xi_dot + (k1 rho + rho_dot) xi (and eq. 51's e = k1 rho + "
                    "rho_dot)")


@claim("eq50", "eq. (50)-(51)", "e2 = rho xi_dot + (k1 rho + rho_dot) xi, i.e. e = k1 rho + "
       "rho_dot in eq. (51)",
       "None (k1 stands for lambda1; the next line of eq. 50 has lambda1).",
       check=_check_eq50,
       mutate=lambda f: (lambda xi, xid, rv, rvd, k1: rv * xid + (lam1 * rv + rvd) * xi))
def _eq50():
    return lambda xi, xid, rv, rvd, k1: rv * xid + (k1 * rv + rvd) * xi


X, Y, c, d, e, rv = sp.symbols("X Y c d e rho", real=True)
A1 = g1 * c ** 2 - lam1 * rv ** 2
A2 = g2 * c ** 2 - lam2 * rv ** 2
B = g1 * g2 * c ** 2 - lam2 * e * rv
START51 = (g1 * c ** 2 * (X - d) ** 2 + g2 * (g1 * c * (X - d) + c * Y) ** 2
           - lam1 * rv ** 2 * X ** 2 - lam2 * (e * X + rv * Y) ** 2)


@claim("eq51", "eq. (51)", "the completed-square form of eq. (51) equals its first line",
       "None (affects only the comparison argument).",
       check=lambda p: identity(START51, p, "first line minus the printed completed form"),
       mutate=lambda p: sp.expand(START51))
def _eq51():
    return (A1 * (X - g1 * c ** 2 * d / (2 * A1)) ** 2 + A2 * (Y + B / A2 * X) ** 2
            + (g2 * g1 ** 2 * c ** 2 - lam2 * e ** 2 - B ** 2 / A2) * X ** 2
            - 2 * lam2 * d * c ** 2 * X - 2 * lam2 * c * d * e * Y + lam2 * c ** 2 * d ** 2
            - (g1 * c ** 2) ** 2 * d ** 2 / (4 * A1) + g1 * c ** 2 * d ** 2)


COND3 = g2 * g1 ** 2 * c ** 2 - lam2 * e ** 2 - B ** 2 / A2


def _check_cond3(printed) -> Verdict:
    ab, rh = sp.symbols("a_plus_b rho_1", positive=True)
    sub = {c: 4 / ab, e: lam1 * rh + sp.Symbol("rho_dot"), rv: rh}
    v = identity(COND3.subs(sub), printed, "condition 3 (c = 4/(a+b), e = lambda1 rho + "
                 "rho_dot) minus the printed closed form")
    return Verdict(v.status, f"derived: condition 3 = {sp.factor(sp.simplify(COND3))}; "
                   f"{v.evidence}.", v.data)


@claim("eq51_cond3", "eq. (51), condition 3", "condition 3 = 16 (rho1 (gamma1 - lambda1) + "
       "rho1_dot)^2 gamma2 lambda2 / ((a+b)^2 lambda2 rho^2 - 16 gamma2)",
       "None (affects only the comparison argument).", check=_check_cond3,
       mutate=lambda p: p.subs(g1 - lam1, lam1 - g1))
def _eq51_cond3():
    ab, rh = sp.symbols("a_plus_b rho_1", positive=True)
    return 16 * (rh * (g1 - lam1) + sp.Symbol("rho_dot")) ** 2 * g2 * lam2 / (
        ab ** 2 * lam2 * rh ** 2 - 16 * g2)


def _check_feasible(cond3) -> Verdict:
    """Can conditions 1-3 of eq. (51) hold together (strictly)?"""
    rhod = sp.Symbol("rho_dot", real=True)
    c3 = sp.lambdify((g1, g2, lam1, lam2, c, rv, rhod), cond3.subs(e, lam1 * rv + rhod))

    def worst(g1v, g2v, l1v, l2v, cv, rvv, rdv):
        c1, c2 = g1v * cv ** 2 - l1v * rvv ** 2, g2v * cv ** 2 - l2v * rvv ** 2
        return -min(c1, c2, c3(g1v, g2v, l1v, l2v, cv, rvv, rdv)) if c1 > 0 and c2 > 0 else 1.0
    found = sampled_counterexample(worst, [(0.1, 5)] * 5 + [(0.01, 1), (-5, 0)], n=20000)
    product = sp.factor(sp.simplify(sp.cancel(cond3 * A2)))
    if found:
        pt = [round(v, 3) for v in found[0]]
        return Verdict("proved", f"all three hold strictly at (gamma1, gamma2, lambda1, lambda2, "
                       f"c, rho, rho_dot) = {pt}.", {"example": pt})
    return Verdict("refuted", f"condition 3 times condition 2's left side = {product}, <= 0: "
                   "where condition 2 holds strictly, condition 3 >= 0 needs e = gamma1 rho, "
                   "i.e. rho_dot = (gamma1 - lambda1) rho, which rho = (rho0 - rho_inf) "
                   "e^{-l t} + rho_inf with rho_inf > 0 meets at one instant at most (no "
                   "sample of 20000 satisfies 1-3 strictly). Eq. (51) does not show "
                   "F(X, Y) >= 0, so Sec. 3.4's claim that the PPF speeds up convergence is "
                   "unsupported.", {"product": str(product)})


@claim("eq51_feasible", "eq. (51), conditions 1-4", "conditions 1)-3) (with 4) a = b) can "
       "hold together, making eq. (51) positive",
       "None (ppfctl compares the controllers' convergence by simulation).",
       check=_check_feasible, mutate=lambda c3: c3 + 2 * lam2 * e ** 2)
def _eq51_feasible():
    return COND3


def _check_eq52(total) -> Verdict:
    terms = [(sp.Symbol(f"r{i}", positive=True), sp.Symbol(f"k{i}", positive=True),
              sp.Symbol(f"Q{i}", positive=True), sp.Symbol(f"epsilon{i}", real=True))
             for i in (1, 2, 3)]
    summed = sum(r * (sp.Abs(ep) * q - k * ep ** 2) for r, k, q, ep in terms)
    return identity(summed, total, "sum of the bounds of eq. (25), (28), (31) minus eq. (52)")


@claim("eq52", "eq. (52)", "V_eps_dot = V1_dot + V2_dot + V3_dot <= -sum r_i (k_i eps_i^2 - "
       "Q_i |eps_i|)", "None needed (it inherits the gaps of eq28_step and eq28_Q2).",
       check=_check_eq52, mutate=lambda p: p + sp.Symbol("Q1", positive=True))
def _eq52():
    return -sum(sp.Symbol(f"r{i}", positive=True) * (
        sp.Symbol(f"k{i}", positive=True) * sp.Symbol(f"epsilon{i}", real=True) ** 2
        - sp.Symbol(f"Q{i}", positive=True) * sp.Abs(sp.Symbol(f"epsilon{i}", real=True)))
        for i in (1, 2, 3))


def _check_eq53(printed3) -> Verdict:
    x2, u1, u2, Delta, beta = sp.symbols("x2 u1 u2 Delta beta", real=True)
    step2 = beta * (x2 ** 2 - 2 * x2 * u2 + u2 ** 2)
    v = identity(step2.subs(x2, Delta + u1), printed3.subs(x2, Delta + u1),
                 "beta (x2 - u2)^2 with x2 = Delta + u1 minus the printed third line")
    k3v, epv, Qv, av = sp.symbols("k3 epsilon Q a", positive=True)
    # first step: k3 eps^2 - Q eps >= (k3 - 1/2) eps^2 - Q^2/2 >= 2 (2 k3 - 1) xi^2/a^2 - Q^2/2
    young = sp.factor(sp.expand((k3v * epv ** 2 - Qv * epv) - ((k3v - sp.Rational(1, 2))
                                                                 * epv ** 2 - Qv ** 2 / 2)))
    return Verdict(v.status, f"{v.evidence}. The correct third line has 2 beta Delta u1 (as "
                   f"the fourth line has it). First step: k3 eps^2 - Q|eps| - ((k3 - 1/2) "
                   f"eps^2 - Q^2/2) = {young} >= 0, then eps^2 >= 4 xi^2/a^2 (eq. 37, a = b) "
                   "needs k3 >= 1/2.", {"difference": v.data.get("difference")})


@claim("eq53", "eq. (53)", "beta (x2 - u2)^2 = beta u2^2 + beta u1^2 + 2 beta Delta + "
       "beta Delta^2 - 2 beta x2 u2 with x2 = Delta + u1",
       "None (typo: 2 beta Delta u1).", check=_check_eq53,
       mutate=lambda p: p + 2 * sp.Symbol("beta", real=True) * sp.Symbol("Delta", real=True)
       * (sp.Symbol("u1", real=True) - 1))
def _eq53():
    x2, u1, u2, Delta, beta = sp.symbols("x2 u1 u2 Delta beta", real=True)
    return (beta * u2 ** 2 + beta * u1 ** 2 + 2 * beta * Delta + beta * Delta ** 2
            - 2 * beta * x2 * u2)


def _check_k3(gains) -> Verdict:
    rows = "; ".join(f"{n}: k3 = {k:g}" for n, k in gains.items())
    if all(k >= 0.5 for k in gains.values()):
        return Verdict("proved", f"{rows}: each >= 1/2.")
    return Verdict("refuted", f"{rows}: not all >= 1/2, so eq. (53)'s first step fails.")


@claim("eq53_k3", "eq. (53), first step", "the paper's parameter sets have k3 >= 1/2, as "
       "eq. (53)'s first step needs", "None needed.", check=_check_k3,
       mutate=lambda g: {**g, "random": 0.4})
def _eq53_k3():
    from ...params.scenario import paper_scenario
    return {n: paper_scenario(n).controller.k3 for n in ("random", "bump", "sine")}


def _check_eq54(printed) -> Verdict:
    xi1, xi2, ep1, rho1, rho2, k1, beta = sp.symbols("xi1 xi2 epsilon1 rho1 rho2 k1 beta",
                                                     real=True)
    # the polynomial part: -lambda2 (lambda1 rho1 xi1 - k1 eps1 + rho2 xi2)^2 from the FAC's e2,
    # plus beta k1^2 eps1^2 from eq. (53)
    derived = sp.expand(-lam2 * (lam1 * rho1 * xi1 - k1 * ep1 + rho2 * xi2) ** 2
                        + beta * k1 ** 2 * ep1 ** 2)
    keys = {"eps1^2": ep1 ** 2, "xi1 eps1": xi1 * ep1, "xi2 eps1": xi2 * ep1}
    got = {n: sp.simplify(derived.coeff(ep1, 2) if n == "eps1^2" else
                          derived.coeff(ep1, 1).coeff(m / ep1)) for n, m in keys.items()}
    bad = {n: (got[n], printed[n]) for n in keys if sp.simplify(got[n] - printed[n]) != 0}
    if not bad:
        return Verdict("proved", f"the eps1 coefficients of the last line match: {got}.")
    return Verdict("refuted", "coefficients in the last line of eq. (54), derived vs printed: "
                   + "; ".join(f"{n}: {g} vs {p}" for n, (g, p) in bad.items())
                   + ". -lambda2 k1^2 eps1^2 of the third line becomes +lambda2 k1^2 eps1^2, "
                   "and the cross terms 2 k1 lambda2 (lambda1 rho1 xi1 + rho2 xi2) eps1 are "
                   "dropped: the conditions drawn from eq. (54) do not follow.",
                   {"derived": {n: str(v) for n, v in got.items()}})


@claim("eq54", "eq. (54)", "the last form of eq. (54): (lambda2 k1^2 + beta k1^2) eps1^2 and no "
       "xi-eps1 cross terms", "None (affects only the comparison argument).",
       check=_check_eq54,
       mutate=lambda p: {"eps1^2": (sp.Symbol("beta", real=True) - lam2)
                         * sp.Symbol("k1", real=True) ** 2,
                         "xi1 eps1": 2 * lam1 * lam2 * sp.Symbol("rho1", real=True)
                         * sp.Symbol("k1", real=True),
                         "xi2 eps1": 2 * lam2 * sp.Symbol("rho2", real=True)
                         * sp.Symbol("k1", real=True)})
def _eq54():
    k1, beta = sp.symbols("k1 beta", real=True)
    return {"eps1^2": (lam2 + beta) * k1 ** 2, "xi1 eps1": 0, "xi2 eps1": 0}
