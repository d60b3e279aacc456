"""The new steps of the ``ppf-h2`` design's guarantee (:mod:`ppfctl.blocks.controllers.ppfh2`).

Not claims of the paper but the algebra its proof needs for the design that
adds the funnels of Steps 1-2 to a nominal law: the idle barrier
:math:`\\beta`, the cancellation that makes the nominal loop linear, the
derivatives of the two Lyapunov functions with the force at Step 2, and the
bound they give. ``ppfctl verify`` evaluates the bounds along a run
(:func:`ppfctl.analysis.verify.ppfh2_step_bounds`).
"""
from __future__ import annotations

import sympy as sp

from .core import Verdict, claim, identity
from .lyapunov import MODEL, chi, e1, e2, fg, rho1, rho2, t, theta, u, u1, xi_s

xi = sp.Symbol("xi", real=True)
kb1, kb2, m_hat = sp.symbols("k_b1 k_b2 m_hat", positive=True)
u0 = sp.Function("u_0", real=True)(t)
#: eq. (12) as printed with delta_L = delta_U = 1
EPS = sp.log((1 + xi) / (1 - xi))


def _beta_check(beta) -> Verdict:
    """Idle near zero (value, slope and curvature 0), increasing, unbounded at
    the walls, and within 2|xi| of eq. (12)."""
    series = sp.series(beta, xi, 0, 4).removeO()
    idle = all(sp.simplify(series.coeff(xi, k)) == 0 for k in (0, 1, 2)) \
        and sp.simplify(beta.subs(xi, 0)) == 0
    slope = sp.simplify(sp.diff(beta, xi) - 2 * xi ** 2 / (1 - xi ** 2))
    walls = (sp.limit(beta, xi, 1, "-") == sp.oo and sp.limit(beta, xi, -1, "+") == -sp.oo)
    gap = sp.simplify(sp.expand_log(EPS - beta, force=True) - 2 * xi)
    cubic = sp.simplify(series.coeff(xi, 3))
    ok = idle and slope == 0 and walls and gap == 0
    ev = (f"series {sp.sstr(series)} (cubic coefficient {cubic}); beta' - 2 xi^2/(1 - xi^2) "
          f"= {slope}; limits at the walls {'+-oo' if walls else 'finite'}; eps - beta - 2 xi "
          f"= {gap}")
    return Verdict("proved" if ok else "refuted", ev, {"idle": bool(idle), "walls": walls})


@claim("ppfh2_barrier", "ppf-h2 barrier",
       "beta(xi) = ln((1 + xi)/(1 - xi)) - 2 xi is O(xi^3) at 0, increasing "
       "(beta' = 2 xi^2/(1 - xi^2) >= 0), -oo / +oo at the walls, and eps(xi) - beta(xi) "
       "= 2 xi (bounded by 2 on the funnel)",
       "ppfctl.blocks.controllers.ppfh2.barrier: the funnels of ppf-h2 add nothing to the "
       "nominal law near zero error and an unbounded force at the walls.",
       check=_beta_check, mutate=lambda b: b + xi)
def _ppfh2_barrier():
    return EPS - 2 * xi


@claim("ppfh2_cancel", "eq. (55), ppf-h2 nominal law",
       "F_s + F_d - (k_s2 z1^2 + k_s3 z1^3 + c_s2 z2^2) = k_s1 z1 + c_s1 z2: with the "
       "cancellation the nominal loop is the linearised car's",
       "ppfctl.blocks.controllers.lqr.lqr_force and the ppf-h2 kernel add k_s2 z1^2 + "
       "k_s3 z1^3 + c_s2 z2^2 to -K x.",
       check=lambda c: identity(c[0] - c[1], c[2], "spring and damper forces less the "
                                "cancelled terms minus the linear forces"),
       mutate=lambda c: (c[0], c[1] - c[3], c[2]))
def _ppfh2_cancel():
    ks1, ks2, ks3, cs1, cs2 = sp.symbols("k_s1 k_s2 k_s3 c_s1 c_s2", real=True)
    a, b = sp.symbols("z1 z2", real=True)
    forces = ks1 * a + ks2 * a ** 2 + ks3 * a ** 3 + cs1 * b + cs2 * b ** 2
    return forces, ks2 * a ** 2 + ks3 * a ** 3 + cs2 * b ** 2, ks1 * a + cs1 * b, ks3 * a ** 3


def _beta_of(x):
    return EPS.subs(xi, x) - 2 * x


def _derived(expr):
    return sp.diff(expr, t).subs(MODEL).doit()


def _step1_check(st) -> Verdict:
    """rho1 xi1_dot from the model, with u1 = -kb1 beta(xi1), against the bracket."""
    eps1 = sp.Symbol("epsilon1", real=True)
    bracket = (rho1 * _derived(e1 / rho1)).subs(u1, -kb1 * _beta_of(xi_s[0]))
    bracket = bracket.subs(sp.log((1 + xi_s[0]) / (1 - xi_s[0])), eps1)
    lhs = bracket.subs({xi_s[1]: e2 / rho2}).subs(sp.Derivative(rho1, t), sp.Symbol("rho1_dot"))
    # the printed bracket with xi2 rho2 = e2 and xi1 = e1 / rho1
    rhs = st.subs(sp.Symbol("e2", real=True), e2.subs(u1, -kb1 * (eps1 - 2 * xi_s[0])))
    return identity(lhs.subs(e1 / rho1, xi_s[0]), rhs.subs(e1 / rho1, xi_s[0]),
                    "rho1 xi1_dot with u1 = -k_b1 beta(xi1) minus the bracket")


@claim("ppfh2_step1", "ppf-h2 Step 1 (cf. eq. 25)",
       "rho1 xi1_dot = e2 + 2 k_b1 xi1 - xi1 rho1_dot - k_b1 eps1 with u1 = -k_b1 beta(xi1), so "
       "V1_dot = r1 eps1 (...) <= r1 (|eps1| Q1 - k_b1 eps1^2), Q1 = sup|e2 + 2 k_b1 xi1 - "
       "xi1 rho1_dot| (finite: |xi1| < 1 and |e2| < rho2 on the funnels)",
       "ppfctl verify's step1_bound checks max|eps1| <= max(|eps1(0)|, Q1/k_b1) along a run.",
       check=_step1_check, mutate=lambda b: b + sp.Symbol("k_b1", positive=True) * xi_s[0])
def _ppfh2_step1():
    e2s, eps1, rd = sp.Symbol("e2", real=True), sp.Symbol("epsilon1", real=True), \
        sp.Symbol("rho1_dot")
    return e2s + 2 * kb1 * xi_s[0] - xi_s[0] * rd - kb1 * eps1


def _step2_check(st) -> Verdict:
    """rho2 xi2_dot from the model with u = u0 - m_hat kb2 beta(xi2), against the bracket."""
    eps2 = sp.Symbol("epsilon2", real=True)
    law = u0 - m_hat * kb2 * _beta_of(xi_s[1])
    bracket = (rho2 * _derived(e2 / rho2)).subs(u, law)
    bracket = bracket.subs(sp.log((1 + xi_s[1]) / (1 - xi_s[1])), eps2)
    bracket = bracket.subs(sp.Derivative(rho2, t), sp.Symbol("rho2_dot"))
    return identity(bracket.subs(e2 / rho2, xi_s[1]), st,
                    "rho2 xi2_dot with u = u0 - m_hat k_b2 beta(xi2) minus the bracket")


@claim("ppfh2_step2", "ppf-h2 Step 2 (cf. eq. 27-28)",
       "with the force at Step 2, u = u0(x) - m_hat k_b2 beta(xi2), and the reference driven "
       "by zu_ddot: rho2 xi2_dot = theta (chi + u0) + (f + g)/M - u1_dot - xi2 rho2_dot + "
       "2 kappa xi2 - kappa eps2, kappa = theta m_hat k_b2 > 0; so V2_dot <= r2 (|eps2| Q2 - "
       "kappa eps2^2) with Q2 the sup of the rest (no condition |u| > |u1 + u2|)",
       "ppfctl verify's step2_bound checks max|eps2| <= max(|eps2(0)|, Q2/kappa) along a "
       "run, with the plant's theta (kappa < k_b2 for a heavier car).",
       check=_step2_check, mutate=lambda b: b + theta * m_hat * kb2 * xi_s[1])
def _ppfh2_step2():
    eps2, rd = sp.Symbol("epsilon2", real=True), sp.Symbol("rho2_dot")
    kappa = theta * m_hat * kb2
    return (theta * (chi + u0) + fg / sp.Symbol("M", positive=True) - sp.diff(u1, t)
            - xi_s[1] * rd + 2 * kappa * xi_s[1] - kappa * eps2)


def _bound_check(st) -> Verdict:
    """r E (Q - k E) < 0 for every E > Q/k (E = |eps|): at E = Q/k + d, d > 0."""
    r, Q, k, d = sp.symbols("r Q k d", positive=True)
    vdot = st.subs(sp.Symbol("E", positive=True), Q / k + d)
    expr = sp.factor(sp.expand(vdot))
    neg = sp.simplify(-expr).is_positive
    return Verdict("proved" if neg else "refuted",
                   f"V_dot at |eps| = Q/k + d is {expr}" + (" < 0" if neg else ", not < 0"),
                   {"expression": str(expr)})


@claim("ppfh2_bound", "ppf-h2 Steps 1-2 (cf. eq. 26, 29)",
       "V_dot <= r (|eps| Q - k eps^2) with r, k > 0 is negative for |eps| > Q/k, so "
       "|eps(t)| <= max(|eps(0)|, Q/k) on [0, tau_max)",
       "ppfctl.analysis.verify.ppfh2_step_bounds evaluates Q/k from a run.",
       check=_bound_check, mutate=lambda v: v + 2 * sp.Symbol("k", positive=True)
       * sp.Symbol("E", positive=True) ** 2)
def _ppfh2_bound():
    r, Q, k = sp.symbols("r Q k", positive=True)
    E = sp.Symbol("E", positive=True)
    return r * (E * Q - k * E ** 2)

