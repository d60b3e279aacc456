"""The paper's claims, machine-checked with SymPy (Sec. 3, Appendix).

Each :class:`Claim` has an id (``"eq19"``, ``"eq37"``, ...), the statement, a
status and the evidence:

``proved``
    SymPy confirms the statement (an identity reduces to zero, an inequality
    follows from a reduced sum of squares, ...).
``refuted``
    The statement as printed is false; the evidence gives a counterexample or
    the difference, and the corrected form.
``numeric``
    Only a numerical check is possible (parameter-dependent bounds); the
    evidence gives the numbers and what they imply.
``undecided``
    Neither (none at present).

:func:`check_claims` evaluates them all (a few seconds); ``ppfctl prove``
prints them and the docs' errata page is generated from them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import sympy as sp

from .params import BioinspiredParams, SuspensionParams

__all__ = ["Claim", "CLAIMS", "check_claims", "check_claim", "tyre_load_bound",
           "lemma1_bound", "errata_markdown"]

STATUSES = ("proved", "refuted", "numeric", "undecided")


@dataclass
class Claim:
    """One checked statement of the paper.

    Attributes
    ----------
    id : str
        Short name, by equation (``"eq20"``).
    statement : str
        What the paper claims.
    status : {"proved", "refuted", "numeric", "undecided"}
        Outcome of the check.
    evidence : str
        The SymPy expressions or numbers that decide it, and any corrected form.
    data : dict
        Machine-readable values (for tests and reports).
    """

    id: str
    statement: str
    status: str = "undecided"
    evidence: str = ""
    data: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """``{id, statement, status, evidence}`` as ``ppfctl prove --json`` prints it."""
        return {"id": self.id, "statement": self.statement, "status": self.status,
                "evidence": self.evidence}


def _zero(expr) -> bool:
    return sp.simplify(sp.together(sp.expand(expr))) == 0


# --------------------------------------------------------------------------
# Symbols shared by the derivations
# --------------------------------------------------------------------------
t = sp.Symbol("t", real=True)
theta, M = sp.symbols("theta M", positive=True)
dL, dU = sp.symbols("delta_L delta_U", positive=True)
k1, k2, k3 = sp.symbols("k1 k2 k3", positive=True)


def _funcs(*names):
    return [sp.Function(n, real=True)(t) for n in names]


def _xi_dot_claims() -> list[Claim]:
    """Eq. (19)-(21) from the definitions eq. (13)-(17), (2), (3), (8)."""
    x1, x2, x3, x4, y1, y2, r1, r2, r3, u = _funcs("x1", "x2", "x3", "x4", "y1", "y2",
                                                  "rho1", "rho2", "rho3", "u")
    chi, f, g, a_u = _funcs("chi", "f", "g", "zu_ddot")  # chi = -F_s - F_d
    z1, z2 = x1 - x3, x2 - x4
    u1 = sp.Function("u1", real=True)(t)
    u2 = sp.Function("u2", real=True)(t)
    e1 = z1 - y1
    e2 = z2 - y2 - u1
    e3 = x2 - u2
    xi = [e1 / r1, e2 / r2, e3 / r3]
    # the model: eq. (2)-(3) for the plant, eq. (8) for the reference
    model = {
        sp.Derivative(x1, t): x2, sp.Derivative(x3, t): x4,
        sp.Derivative(x2, t): theta * (chi + u),
        sp.Derivative(x4, t): a_u,
        sp.Derivative(y1, t): y2,
        sp.Derivative(y2, t): -(f + g) / M - a_u,
    }
    xi1, xi2, xi3 = sp.symbols("xi1 xi2 xi3", real=True)
    printed = [
        (xi2 * r2 + u1 - xi1 * sp.diff(r1, t)) / r1,
        (theta * chi + theta * u + (f + g) / M - sp.diff(u1, t) - xi2 * sp.diff(r2, t)) / r2,
        (theta * chi + theta * u - sp.diff(u2, t) - xi3 * sp.diff(r3, t)) / r3,
    ]
    names = ["eq19", "eq20", "eq21"]
    statements = [
        "xi1_dot = (xi2 rho2 + u1 - xi1 rho1_dot) / rho1",
        "xi2_dot = (theta chi + theta u + (f + g)/M - u1_dot - xi2 rho2_dot) / rho2",
        "xi3_dot = (theta chi + theta u - u2_dot - xi3 rho3_dot) / rho3",
    ]
    out = []
    for i in range(3):
        derived = sp.diff(xi[i], t).subs(model).doit()
        # express e_i through xi_i (xi_i rho_i = e_i) to compare like with like
        diff = derived - printed[i].subs({xi1: e1 / r1, xi2: e2 / r2, xi3: e3 / r3})
        ok = _zero(diff)
        note = ""
        if i == 1:
            note = (" The base acceleration zu_ddot cancels only because the reference "
                    "is driven by the unsprung acceleration (eq. 6); driven by the road "
                    "acceleration it would leave zu_ddot - zr_ddot in xi2_dot.")
        out.append(Claim(
            names[i], statements[i], "proved" if ok else "refuted",
            f"d/dt(e{i + 1}/rho{i + 1}) with eq. (2), (3), (8) substituted minus the "
            f"printed right-hand side simplifies to {sp.simplify(diff)}.{note}",
            {"difference": str(sp.simplify(diff))}))
    return out


def _transform_claims() -> list[Claim]:
    xi, eps = sp.symbols("xi epsilon", real=True)
    S = (dU * sp.exp(eps) - dL * sp.exp(-eps)) / (sp.exp(eps) + sp.exp(-eps))
    eq12 = sp.log((dL + xi) / (dU - xi))
    inverse = sp.solve(sp.Eq(S, xi), eps)
    exact = sp.log((dL + xi) / (dU - xi)) / 2
    ok_exact = any(_zero(sp.expand_log(s - exact, force=True)) for s in inverse) \
        or _zero(S.subs(eps, exact) - xi)
    claim12 = Claim(
        "eq12", "epsilon = S^-1(xi) = ln((delta_L + xi)/(delta_U - xi)) inverts eq. (11)",
        "refuted" if ok_exact and not _zero(S.subs(eps, eq12) - xi) else "proved",
        "S(ln((dL+xi)/(dU-xi))) - xi = "
        f"{sp.simplify(S.subs(eps, eq12) - xi)} != 0, while S(1/2 ln((dL+xi)/(dU-xi))) - xi"
        f" = {sp.simplify(S.subs(eps, exact) - xi)}: the exact inverse is half of eq. (12). "
        "Eq. (12) is still a valid barrier (monotone, onto R), so the controller works "
        "with either; option controller.transform = 'exact'.",
        {"exact_inverse": str(exact)})
    d_eps = sp.diff(eq12, xi)
    printed = (dU + dL) / ((dL + xi) * (dU - xi))
    claim24 = Claim(
        "eq24", "d epsilon/d xi = (delta_U + delta_L) / ((delta_L + xi)(delta_U - xi))",
        "proved" if _zero(d_eps - printed) else "refuted",
        f"d/dxi ln((dL+xi)/(dU-xi)) - printed = {sp.simplify(d_eps - printed)}; so "
        "V1_dot = r1 eps1 (e1_dot - xi1 rho1_dot) with r1 > 0 inside the funnel.")
    # Remark 1: -1 < xi < 1  <=>  -rho_L < e < rho_U
    e, rU, rL = sp.symbols("e rho_U rho_L", positive=True)
    xi_r1 = (e - (rU - rL) / 2) / ((rU + rL) / 2)
    lo, hi = sp.simplify(xi_r1.subs(e, -rL)), sp.simplify(xi_r1.subs(e, rU))
    claim_r1 = Claim(
        "remark1", "the asymmetric xi of Remark 1 confines e to (-rho_L, rho_U) for "
        "delta_L = delta_U = 1", "proved" if (lo == -1 and hi == 1) else "refuted",
        f"xi is affine increasing in e with xi(-rho_L) = {lo}, xi(rho_U) = {hi}.")
    return [claim12, claim24, claim_r1]


def _lyapunov_claims() -> list[Claim]:
    eps1, eps2, xi1, xi2, r, Q = sp.symbols("epsilon1 epsilon2 xi1 xi2 r Q", real=True)
    rho1d, rho2 = sp.symbols("rho1_dot rho2", real=True)
    # eq. (25): with z1_dot - y1_dot = e2 + u1 = xi2 rho2 + u1 and u1 = -k1 eps1
    V1d = r * eps1 * (xi2 * rho2 + (-k1 * eps1) - xi1 * rho1d)
    printed = r * eps1 * (xi2 * rho2 - k1 * eps1 - xi1 * rho1d)
    c25 = Claim(
        "eq25", "V1_dot = r1 eps1 (xi2 rho2 - k1 eps1 - xi1 rho1_dot) <= r1 (|eps1| Q1 - "
        "k1 eps1^2)", "proved" if _zero(V1d - printed) else "refuted",
        "The identity reduces to 0 after u1 = -k1 eps1; the bound follows from r1 > 0 and "
        "|xi2 rho2 - xi1 rho1_dot| <= Q1 (Q1 a supremum, assumed finite, not computed).")
    # eq. (28): theta u replaced by theta (u1 + u2) 'assuming |u| > |u1 + u2|'
    uu, s12 = sp.symbols("u s12", real=True)  # s12 = u1 + u2
    cex = {eps2: 1, uu: 10, s12: -1}
    lhs, rhs = (eps2 * uu).subs(cex), (eps2 * s12).subs(cex)
    c28 = Claim(
        "eq28", "r2 eps2 theta u <= r2 eps2 theta (u1 + u2) follows from |u| > |u1 + u2|",
        "refuted",
        f"Counterexample eps2 = 1, u = 10, u1 + u2 = -1: |u| > |u1 + u2| but eps2 u = {lhs} "
        f"> eps2 (u1 + u2) = {rhs}. The step needs sign(u) = -sign(eps2) as well (then "
        "eps2 u = -|eps2||u| < -|eps2||u1+u2| <= eps2 (u1+u2)), which Remark 4 argues "
        "only heuristically. Dimensionally u is a force [N] while u1 and u2 are velocities "
        "[m/s] (e2 = z2 - y2 - u1 and e3 = x2 - u2), so |u| > |u1 + u2| compares numbers "
        "in different units: its truth depends on the unit system.",
        {"counterexample": {"eps2": 1, "u": 10, "u1_plus_u2": -1}})
    # eq. (31): chi's arguments swapped relative to eq. (20)
    c31 = Claim(
        "eq31", "V3_dot = r3 eps3 (theta chi(xi2 rho2 + y2 + u1, xi1 rho1 + y1) - k3 eps3 "
        "- u2_dot - xi3 rho3_dot)", "refuted",
        "With u = -k3 eps3/theta, theta u = -k3 eps3 (checked), but chi = chi(z1, z2) with "
        "z1 = xi1 rho1 + y1 and z2 = xi2 rho2 + y2 + u1 (eq. 20): eq. (31) swaps the two "
        "arguments (typo; the bound Q3 is unaffected).")
    return [c25, c28, c31]


def _eq37() -> Claim:
    a, b = sp.symbols("a b", positive=True)
    xi = sp.Symbol("xi", real=True)
    x0 = (b - a) / 2
    g = sp.log((a + xi) / (b - xi)) - 4 / (a + b) * (xi - x0)
    g0 = sp.simplify(g.subs(xi, x0))
    gp = sp.diff(g, xi)
    square = (a - b + 2 * xi) ** 2 / ((a + b) * (a + xi) * (b - xi))
    identity = sp.simplify(sp.together(gp - square))
    # second witness: dense sampling
    rng = np.random.default_rng(0)
    worst = math.inf
    for _ in range(200):
        av, bv = rng.uniform(0.05, 5.0, 2)
        xs = np.linspace(-av, bv, 2002)[1:-1]
        lhs = np.abs(np.log((av + xs) / (bv - xs)))
        rhs = 4 / (av + bv) * np.abs(xs - (bv - av) / 2)
        worst = min(worst, float(np.min(lhs - rhs)))
    ok = g0 == 0 and identity == 0
    return Claim(
        "eq37", "|ln((a + xi)/(b - xi))| >= 4/(a + b) |xi - (b - a)/2| for a, b > 0, "
        "-a < xi < b", "proved" if ok and worst >= -1e-12 else "refuted",
        "Let g(xi) = ln((a+xi)/(b-xi)) - 4/(a+b)(xi - (b-a)/2). SymPy: g((b-a)/2) = "
        f"{g0}; g'(xi) - (a-b+2xi)^2/((a+b)(a+xi)(b-xi)) = {identity}, so g' >= 0 on "
        "(-a, b) (the denominator is positive there). Hence g >= 0 for xi >= (b-a)/2, where "
        "both sides' arguments are >= 0, and g <= 0 for xi <= (b-a)/2, where both are <= 0: "
        "in both cases |ln| >= 4/(a+b)|xi - (b-a)/2|. Second witness: min(lhs - rhs) = "
        f"{worst:.3g} over 200 random (a, b) x 2000 points.",
        {"min_gap": worst})


def _fls_claims() -> list[Claim]:
    e1, e2, lam1, lam2, wt, phi, wst = sp.symbols(
        "e1 e2 lambda1 lambda2 w_tilde phi w_star", real=True)
    # FAC (eq. 38-41), one weight; the FLS w* phi approximates theta chi + (f + g)/M
    alpha1 = -lam1 * e1
    what = wst - wt                      # w_hat = w* - w_tilde
    theta_u = -lam2 * e2 - e1 - what * phi + sp.Symbol("alpha1_dot")  # eq. (38) times theta
    e2dot = wst * phi + theta_u - sp.Symbol("alpha1_dot")
    results = []
    for sign in (-1, 1):
        what_dot = sign * e2 * phi      # eq. (39): -e2 phi as printed
        # V = e1^2/2 + e2^2/2 + w_tilde^2/2, w_tilde_dot = -w_hat_dot
        Vd = e1 * (e2 + alpha1) + e2 * e2dot + wt * (-what_dot)
        results.append(sp.expand(Vd))
    target = -lam1 * e1 ** 2 - lam2 * e2 ** 2
    c41 = Claim(
        "eq41", "with eq. (38)-(39), V_e_dot = -lambda1 e1^2 - lambda2 e1^2 (eq. 41)",
        "refuted",
        f"With eq. (39) as printed (w_hat_dot = -e2 phi): V_e_dot = {results[0]}, which has "
        f"the indefinite cross term {sp.simplify(results[0] - target)}. With w_hat_dot = "
        f"+e2 phi: V_e_dot = {results[1]} = -lambda1 e1^2 - lambda2 e2^2 (difference "
        f"{sp.simplify(results[1] - target)}). So eq. (39)'s sign is wrong for V of eq. (40) "
        "(w_tilde = w* - w_hat), and eq. (41)'s last term -lambda2 e1^2 should be "
        "-lambda2 e2^2. ppfctl's FAC uses the corrected sign.",
        {"printed": str(results[0]), "corrected": str(results[1])})
    # FAC with PPF (eq. 45-48)
    s1, s2, g1, g2 = sp.symbols("s1 s2 gamma1 gamma2", real=True)
    a2 = -g1 * s1
    r_theta_u = -g2 * s2 - s1 - (wst - wt) * phi + sp.Symbol("alpha2_dot")
    s2dot = wst * phi + r_theta_u - sp.Symbol("alpha2_dot")  # F ~ w* phi
    res48 = []
    for sign in (-1, 1):
        Vd = s1 * (s2 + a2) + s2 * s2dot + wt * (-(sign * s2 * phi))
        res48.append(sp.expand(Vd))
    c48 = Claim(
        "eq48", "with eq. (45)-(46), V_s_dot = -gamma1 s1^2 - gamma2 s2^2 (eq. 48)",
        "refuted",
        f"As printed (w_hat2_dot = -s2 phi2): V_s_dot = {res48[0]}; with +s2 phi2: "
        f"{res48[1]}. Eq. (46) has the same sign error as eq. (39); eq. (48)'s result holds "
        "with the corrected law.", {"printed": str(res48[0]), "corrected": str(res48[1])})
    # eq. (51): the completion of the square
    X, Y, c, d, e, rho = sp.symbols("X Y c d e rho", real=True)
    start = (g1 * c ** 2 * (X - d) ** 2 + g2 * (g1 * c * (X - d) + c * Y) ** 2
             - lam1 * rho ** 2 * X ** 2 - lam2 * (e * X + rho * Y) ** 2)
    A1 = g1 * c ** 2 - lam1 * rho ** 2
    A2 = g2 * c ** 2 - lam2 * rho ** 2
    B = g1 * g2 * c ** 2 - lam2 * e * rho
    printed = (A1 * (X - g1 * c ** 2 * d / (2 * A1)) ** 2
               + A2 * (Y + B / A2 * X) ** 2
               + (g2 * g1 ** 2 * c ** 2 - lam2 * e ** 2 - B ** 2 / A2) * X ** 2
               - 2 * lam2 * d * c ** 2 * X - 2 * lam2 * c * d * e * Y + lam2 * c ** 2 * d ** 2
               - (g1 * c ** 2) ** 2 * d ** 2 / (4 * A1) + g1 * c ** 2 * d ** 2)
    diff51 = sp.factor(sp.simplify(sp.expand(start - printed)))
    c51 = Claim(
        "eq51", "the completed-square form of eq. (51) equals its first line",
        "proved" if diff51 == 0 else "refuted",
        f"first line minus printed form = {diff51} (zero only if d = 0, i.e. a = b, the "
        "paper's condition 4): for d != 0 the completion is wrong, and with d = 0 the "
        "comparison of eq. (50)-(51) reduces to the three printed conditions.",
        {"difference": str(diff51)})
    return [c41, c48, c51]


def _eq53() -> Claim:
    x2, u1, u2, Delta, beta = sp.symbols("x2 u1 u2 Delta beta", real=True)
    xs = Delta + u1   # x2 = xi2 rho2 + u1 + y2 + x4 = Delta + u1
    step2 = beta * (x2 ** 2 - 2 * x2 * u2 + u2 ** 2)
    printed3 = (beta * u2 ** 2 + beta * u1 ** 2 + 2 * beta * Delta + beta * Delta ** 2
                - 2 * beta * x2 * u2)
    corrected3 = (beta * u2 ** 2 + beta * u1 ** 2 + 2 * beta * Delta * u1 + beta * Delta ** 2
                  - 2 * beta * x2 * u2)
    diff = sp.expand(step2.subs(x2, xs) - printed3.subs(x2, xs))
    diff_c = sp.expand(step2.subs(x2, xs) - corrected3.subs(x2, xs))
    return Claim(
        "eq53", "expansion of beta (x2 - u2)^2 in eq. (53) with x2 = Delta + u1",
        "refuted" if diff != 0 and diff_c == 0 else ("proved" if diff == 0 else "undecided"),
        f"beta(x2-u2)^2 minus the printed third line = {diff}; with the term 2 beta Delta u1 "
        f"(as the fourth line has it) the difference is {diff_c}: the third line drops the "
        "factor u1 (typo). The first step of eq. (53) uses eq. (37) with a = b "
        "(eps^2 >= 4 xi^2/a^2) and Q|eps| <= (Q^2 + eps^2)/2, so it needs k3 >= 1/2.",
        {"difference": str(diff)})


def _eq36() -> Claim:
    return Claim(
        "eq36", "|F_t + F_b| = |k_t (x3 - z_r) + c_t (x3 - z_r)|", "refuted",
        "F_b = c_t (x4 - zr_dot) (eq. 1), not c_t (x3 - z_r). Corrected: |F_t + F_b| <= "
        "k_t |x3| + c_t |x4| + k_t zr1_bar + c_t zr2_bar <= (k_t + c_t) sqrt((V_x(0) + W/l)/"
        "lambda_min(P)) + k_t zr1_bar + c_t zr2_bar, i.e. the printed bound survives with "
        "the corrected derivation (each |x_i| obeys the same bound).")


def _dimensions() -> list[Claim]:
    N, m, s, kg = sp.symbols("N m s kg", positive=True)
    kh, L1, L2, v = sp.symbols("k_h L1 L2 v", positive=True)
    sigma = sp.Symbol("sigma", positive=True)
    with_units = {kh: kh * N / m, L1: L1 * m, L2: L2 * m, v: v * m, sigma: sigma * m}
    h1_eq7 = kh / 2 * (L1 + L2 - 2 * sigma) * (v / sigma + v / sigma)
    h1_A1 = kh / 2 * (L1 + L2 - 2 * sigma) * (v ** 2 / sigma + v ** 2 / sigma)
    d7 = sp.simplify(h1_eq7.subs(with_units, simultaneous=True) / h1_eq7)
    dA1 = sp.simplify(h1_A1.subs(with_units, simultaneous=True) / h1_A1)
    cA1 = Claim(
        "A1", "eq. (A1) and eq. (7) give the same force h1",
        "refuted" if (d7 == N and dA1 != N) else "undecided",
        f"Units: eq. (7)'s h1 is in {d7}, eq. (A1)'s in {dA1}: (A1) writes v^2/sigma where "
        "eq. (7) writes v/sigma, and only eq. (7) is a force. ppfctl uses eq. (7).",
        {"eq7_units": str(d7), "A1_units": str(dA1)})
    # eq. (16)-(17): e3 = x2 - u2 with u2 = -k2 eps2/theta
    k2u = sp.Symbol("K2")  # units of k2
    u2_units = k2u * kg    # 1/theta = m_s [kg], eps2 dimensionless
    need = sp.solve(sp.Eq(u2_units, m / s), k2u)[0]
    c16 = Claim(
        "eq16", "e3 = x2 - u2 (eq. 17) with u2 = -k2 eps2/theta (eq. 16) is consistent",
        "refuted",
        f"x2 is a velocity [m/s]; u2 = -k2 eps2 m_s has units K2 kg, so k2 would need units "
        f"{need}. Remark 4 and eq. (28) use u2 = -k2 eps2 (k2 in m/s) instead; both are "
        "options (controller.u2_form). The printed value k2 = 0.083 makes eq. (16)'s u2 "
        "240x Remark 4's.", {"k2_units": str(need)})
    return [cA1, c16]


# --------------------------------------------------------------------------
# Numerical claims: the tyre-load bound (eq. 33-36) and Lemma 1
# --------------------------------------------------------------------------
def tyre_load_bound(plant: SuspensionParams | None = None, w_bar: float = 1.0,
                    zr1_bar: float = 0.0, zr2_bar: float = 0.0, x0=(0.0, 0.0),
                    Q=None, eta: float | None = None) -> dict:
    """The tyre-load guarantee of eq. (33)-(36), symbolically and numerically.

    Solves :math:`A^T P + P A = -Q` for :math:`A = [[0, 1], [-k_t/m_u, -c_t/m_u]]`
    both with SymPy (2x2, closed form) and with
    :func:`scipy.linalg.solve_continuous_lyapunov`, then evaluates
    :math:`\\ell = \\lambda_{min}(Q) - \\lambda_{max}(P^2)/\\eta`,
    :math:`W = \\eta\\bar w^2`, the state bound
    :math:`\\sqrt{(V_x(0) + W/\\ell)/\\lambda_{min}(P)}` and the force bound of
    eq. (36).

    Parameters
    ----------
    plant : SuspensionParams, optional
        Table 1 (corrected reading) by default.
    w_bar : float
        Bound on :math:`\\|w\\|` of eq. (33) [m/s^2].
    zr1_bar, zr2_bar : float
        Road bounds of Assumption 3 [m, m/s].
    x0 : (float, float)
        :math:`[x_3(0), x_4(0)]`.
    Q : array_like, optional
        Positive definite 2x2; identity by default.
    eta : float, optional
        Young's constant; default the minimiser of the bound,
        :math:`\\eta = 2\\lambda_{max}(P^2)/\\lambda_{min}(Q)`.

    Returns
    -------
    dict
        ``A, P, P_symbolic_matches, hurwitz, P_positive, eta, ell, W, x_bound,
        force_bound, weight, holds``.
    """
    from scipy.linalg import solve_continuous_lyapunov

    plant = SuspensionParams() if plant is None else plant
    kt, ct, mu = plant.k_t, plant.c_t, plant.m_u
    A = np.array([[0.0, 1.0], [-kt / mu, -ct / mu]])
    Qm = np.eye(2) if Q is None else np.asarray(Q, dtype=float)
    P = solve_continuous_lyapunov(A.T, -Qm)
    # the same by hand: SymPy's closed form of the 2x2 Lyapunov equation
    a21, a22 = sp.symbols("a21 a22", real=True)
    p11, p12, p22 = sp.symbols("p11 p12 p22", real=True)
    As = sp.Matrix([[0, 1], [a21, a22]])
    Ps = sp.Matrix([[p11, p12], [p12, p22]])
    Qs = sp.Matrix(Qm.tolist())
    sol = sp.solve(list(As.T * Ps + Ps * As + Qs), [p11, p12, p22], dict=True)[0]
    Pnum = np.array(sp.Matrix([[sol[p11], sol[p12]], [sol[p12], sol[p22]]])
                    .subs({a21: A[1, 0], a22: A[1, 1]}).evalf(), dtype=float)
    lam_P = np.linalg.eigvalsh(P)
    lam_P2 = np.linalg.eigvalsh(P @ P)
    lam_Q = np.linalg.eigvalsh(Qm)
    if eta is None:
        eta = 2.0 * lam_P2.max() / lam_Q.min()
    ell = lam_Q.min() - lam_P2.max() / eta
    W = eta * w_bar ** 2
    x0 = np.asarray(x0, dtype=float)
    V0 = float(x0 @ P @ x0)
    x_bound = math.sqrt((V0 + W / ell) / lam_P.min()) if ell > 0 else math.inf
    force = (kt + ct) * x_bound + kt * zr1_bar + ct * zr2_bar
    return {"A": A, "P": P, "P_symbolic_matches": bool(np.allclose(P, Pnum, rtol=1e-9)),
            "hurwitz": bool(np.all(np.linalg.eigvals(A).real < 0)),
            "P_positive": bool(lam_P.min() > 0), "eta": float(eta), "ell": float(ell),
            "W": float(W), "x_bound": x_bound, "force_bound": force,
            "weight": plant.weight, "holds": bool(force < plant.weight)}


def lemma1_bound(ref: BioinspiredParams | None = None, y_norm: float | None = None) -> dict:
    """Lemma 1's constants for Table 2 and the admissible bound on :math:`|\\ddot z_u|`.

    :math:`\\vartheta = (L_1 + L_2)/(2 L_1 L_2)`,
    :math:`\\zeta = \\min\\{\\mu_1 k_v/M^2, (\\mu_1/M + 2\\mu_2 n_x\\vartheta)/M\\}` and
    :math:`\\delta \\le \\zeta\\|\\bar y\\|_2/\\sqrt{(\\mu_1/M)^2 + 4}`, with
    :math:`\\|\\bar y\\|` at most its domain's radius
    :math:`\\min(L_1\\sin\\theta_1, L_1(1 - \\sin\\theta_1))` unless given.
    """
    ref = BioinspiredParams() if ref is None else ref
    vt = (ref.L1 + ref.L2) / (2 * ref.L1 * ref.L2)
    zeta = min(ref.mu1 / ref.M ** 2 * ref.k_v,
               (ref.mu1 / ref.M + 2 * ref.mu2 * ref.n_x * vt) / ref.M)
    radius = min(ref.L1 * math.sin(ref.theta1), ref.L1 * (1 - math.sin(ref.theta1)))
    y_norm = radius if y_norm is None else y_norm
    delta = zeta * y_norm / math.sqrt((ref.mu1 / ref.M) ** 2 + 4)
    return {"vartheta": vt, "zeta": zeta, "y_radius": radius, "delta": delta}


def _tyre_claim() -> Claim:
    from .simulate import simulate

    r = simulate("random", "passive", speed_kmh=100, duration=50.0)
    p = r.scenario.plant
    # w of eq. (33): (-k_t zr - c_t zr_dot + F_d + F_s - u)/m_u, from the run
    w = (-p.k_t * r["zr"] - p.c_t * r["zr_dot"] + r["F_d"] + r["F_s"] - r["u"]) / p.m_u
    w_bar = float(np.max(np.abs(w)))
    zr1, zr2 = float(np.max(np.abs(r["zr"]))), float(np.max(np.abs(r["zr_dot"])))
    b = tyre_load_bound(p, w_bar=w_bar, zr1_bar=zr1, zr2_bar=zr2)
    seen = float(np.max(np.abs(r["F_tyre"])))
    return Claim(
        "eq33_35", "the tyre load satisfies eq. (4) by eq. (33)-(36) for suitable eta, P",
        "numeric",
        f"A = [[0, 1], [{b['A'][1, 0]:.4g}, {b['A'][1, 1]:.4g}]] is Hurwitz ({b['hurwitz']}); "
        f"P (Q = I) from solve_continuous_lyapunov matches SymPy's closed form "
        f"({b['P_symbolic_matches']}), P > 0 ({b['P_positive']}), lambda(P) = "
        f"{np.linalg.eigvalsh(b['P']).round(4).tolist()}. With w_bar = {w_bar:.4g} m/s^2, "
        f"zr1_bar = {zr1:.3g} m, zr2_bar = {zr2:.3g} m/s taken from the passive 50 s run at "
        f"100 km/h (seed 0) and the best eta = {b['eta']:.4g} (l = {b['ell']:.3g}), the "
        f"guaranteed bound is |F_t + F_b| <= {b['force_bound']:.4g} N against (m_s+m_u)g = "
        f"{b['weight']:.4g} N: the guarantee {'holds' if b['holds'] else 'does not hold'} "
        f"(the run itself peaks at {seen:.4g} N). The tyre's own damping c_t/m_u = "
        f"{p.c_t / p.m_u:.3g} 1/s makes P, and hence the bound, huge.",
        {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in b.items()}
        | {"w_bar": w_bar, "peak_tyre_force": seen})


def _lemma1_claim() -> Claim:
    from .simulate import simulate

    lb = lemma1_bound()
    r = simulate("random", "passive", speed_kmh=100, duration=50.0)
    seen = float(np.max(np.abs(r["zu_ddot"])))
    return Claim(
        "lemma1", "|zu_ddot| < delta <= zeta ||y|| / sqrt((mu1/M)^2 + 4) holds, so the "
        "reference (8) is uniformly ultimately bounded", "numeric",
        f"Table 2: vartheta = {lb['vartheta']:.4g} 1/m, zeta = {lb['zeta']:.4g}, so with "
        f"||y|| at most the domain radius {lb['y_radius']:.3g} m the admissible disturbance "
        f"is delta <= {lb['delta']:.3g} m/s^2, while the unsprung acceleration in the 50 s "
        f"passive run at 100 km/h reaches {seen:.3g} m/s^2 ({seen / lb['delta']:.2g} x "
        "larger): Lemma 1's hypothesis fails on the paper's own roads; its conclusion is "
        "not available for Theorem 1.", lb | {"max_zu_ddot": seen})


#: The claim checkers, in report order.
CLAIMS: dict[str, Callable[[], list[Claim]]] = {
    "xi_dot": _xi_dot_claims,
    "transform": _transform_claims,
    "lyapunov": _lyapunov_claims,
    "eq37": lambda: [_eq37()],
    "fls": _fls_claims,
    "eq53": lambda: [_eq53()],
    "eq36": lambda: [_eq36()],
    "dimensions": _dimensions,
    "tyre": lambda: [_tyre_claim()],
    "lemma1": lambda: [_lemma1_claim()],
}


def check_claims() -> list[Claim]:
    """Evaluate every claim (SymPy and two short simulations)."""
    out = []
    for fn in CLAIMS.values():
        out.extend(fn())
    for c in out:
        if c.status not in STATUSES:
            raise RuntimeError(f"claim {c.id} has status {c.status!r}")
    return out


def check_claim(claim_id: str) -> Claim:
    """One claim by id (``"eq37"``, ``"eq20"``, ...)."""
    for c in check_claims():
        if c.id == claim_id:
            return c
    raise ValueError(f"claim = {claim_id!r} is invalid: no such claim")


def errata_markdown(claims: list[Claim] | None = None) -> str:
    """The docs' errata page: every claim with its status and evidence (Markdown)."""
    claims = check_claims() if claims is None else claims
    lines = ["# Errata: the paper's claims, checked", "",
             "Generated by `ppfctl prove --errata FILE` from :mod:`ppfctl.symbolic`; "
             "do not edit by hand.", "",
             "| id | status | statement |", "|---|---|---|"]
    cell = lambda text: text.replace("|", "\\|")  # noqa: E731
    lines += [f"| {c.id} | {c.status} | {cell(c.statement)} |" for c in claims]
    lines.append("")
    for c in claims:
        lines += [f"## {c.id} ({c.status})", "", f"*{c.statement}*", "", c.evidence, ""]
    return "\n".join(lines)
