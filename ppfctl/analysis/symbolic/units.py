"""Dimensional checks of the equations where the paper mixes quantities.

Each quantity gets its SI dimension as a monomial in ``kg, m, s``; a gain gets
the dimension its defining equation forces (``k1`` from eq. 15, ``k3`` from
eq. 18, ...). :func:`dimension` walks an expression and reports the first sum,
comparison or function argument whose parts disagree.
"""
from __future__ import annotations

import sympy as sp

from .core import Verdict, claim

__all__ = ["DimensionMismatch", "dimension"]

kg, m, s = sp.symbols("kg m s", positive=True)
N = kg * m / s ** 2
ONE = sp.Integer(1)


class DimensionMismatch(Exception):
    """Terms of different dimensions added, compared or passed to a function."""


def dimension(expr, units: dict, issues: list | None = None) -> sp.Expr:
    """The dimension of ``expr`` (a monomial in ``kg, m, s``).

    Each mismatch is appended to ``issues``; without a list the first raises
    :class:`DimensionMismatch`. A mismatched sum takes its first term's dimension.
    """
    def bad(text):
        if issues is None:
            raise DimensionMismatch(text)
        issues.append(text)
    if expr.is_Number:
        return ONE
    if expr in units:
        return units[expr]
    if isinstance(expr, sp.Symbol):
        raise KeyError(f"no unit for {expr}")
    if expr.is_Mul:
        out = ONE
        for a in expr.args:
            out *= dimension(a, units, issues)
        return sp.simplify(out)
    if expr.is_Pow:
        if dimension(expr.exp, units, issues) != ONE:
            bad(f"exponent {expr.exp} is not dimensionless")
        return sp.simplify(dimension(expr.base, units, issues) ** expr.exp)
    if isinstance(expr, (sp.Abs,)):
        return dimension(expr.args[0], units, issues)
    if expr.is_Add or isinstance(expr, (sp.Min, sp.Max, sp.core.relational.Relational)):
        parts = expr.args
        dims = [dimension(a, units, issues) for a in parts]
        for a, d in zip(parts[1:], dims[1:]):
            if sp.simplify(d / dims[0]) != 1:
                bad(f"{parts[0]} [{dims[0]}] and {a} [{d}] are combined in {expr}")
        return dims[0]
    if isinstance(expr, (sp.log, sp.exp, sp.sin, sp.cos, sp.tanh)):
        d = dimension(expr.args[0], units, issues)
        if d != ONE:
            bad(f"{expr.func.__name__} of {expr.args[0]} [{d}]")
        return ONE
    raise TypeError(f"no dimension rule for {type(expr).__name__}")


def _check(st) -> Verdict:
    expr, units, expected = st
    issues: list[str] = []
    d = dimension(expr, units, issues)
    if issues:
        return Verdict("refuted", f"{len(issues)} dimension mismatch(es): " + "; ".join(issues)
                       + ".", {"mismatches": issues})
    if expected is not None and sp.simplify(d / expected) != 1:
        return Verdict("refuted", f"{expr} has dimension {d}, not {expected}.",
                       {"dimension": str(d)})
    return Verdict("proved", f"{expr} is consistent, dimension {d}.", {"dimension": str(d)})


def _sym(names):
    return sp.symbols(names, real=True)


theta, chi, u, u1, u2, k1, k2, k3, eps1, eps2, eps3, x2, z2, y2 = _sym(
    "theta chi u u1 u2 k1 k2 k3 epsilon1 epsilon2 epsilon3 x2 z2 y2")
rho3d, xi3, u2d = _sym("rho3_dot xi3 u2_dot")
#: SI dimensions of the controller's quantities, each gain by its defining equation
BASE = {theta: 1 / kg, chi: N, u: N, x2: m / s, z2: m / s, y2: m / s,
        eps1: ONE, eps2: ONE, eps3: ONE, xi3: ONE,
        k1: m / s,                  # eq. (15): e2 = z2 - y2 - u1, u1 = -k1 eps1
        k3: m / s ** 2,             # eq. (18): u = -k3 eps3 / theta
        u1: m / s, u2: m / s,       # eq. (15), (17): subtracted from velocities
        rho3d: m / s ** 2, u2d: m / s ** 2}


def _units_claim(id, equation, text, action, build, mutate):
    claim(id, equation, text, action, check=_check, mutate=mutate)(build)


_units_claim(
    "units_eq16", "eq. (16)-(17)", "e3 = x2 - u2 with u2 = -k2 eps2/theta is dimensionally "
    "consistent (k2 in m/(kg s))",
    "None: units alone do not refute eq. (16) (k2 may carry m/(kg s)); Remark 4's u2 = "
    "-k2 eps2 needs k2 in m/s. The paper's inconsistency is claim eq16.",
    lambda: (x2 - (-k2 * eps2 / theta), BASE | {k2: m / (kg * s)}, m / s),
    lambda st: (st[0], st[1] | {k2: m / s}, st[2]))

_units_claim(
    "units_eq28", "eq. (28)", "theta chi + theta (u1 + u2) + ... (eq. 28's first line) adds "
    "quantities of one dimension",
    "None (the substitution of u by u1 + u2 replaces a force by velocities).",
    lambda: (theta * chi + theta * (u1 + u2), BASE, m / s ** 2),
    lambda st: (theta * chi + theta * u, st[1], st[2]))

_units_claim(
    "units_u_dominates", "eq. (18), (27)-(28), Theorem 1", "the condition |u| > |u1 + u2| "
    "compares like quantities",
    "ppfctl.analysis.verify evaluates it in SI numbers as printed (condition u_dominates) and says "
    "that its truth depends on the unit system.",
    lambda: (sp.Abs(u) > sp.Abs(u1 + u2), BASE, None),
    lambda st: (sp.Abs(theta * u) > sp.Abs(theta * chi), st[1], None))

_units_claim(
    "units_eq31", "eq. (31)", "theta chi - k3 eps3 - u2_dot - xi3 rho3_dot is consistent",
    "None needed.",
    lambda: (theta * chi - k3 * eps3 - u2d - xi3 * rho3d, BASE, m / s ** 2),
    lambda st: (st[0] + u2, st[1], st[2]))

kt, ct, x3 = _sym("k_t c_t x3")
_units_claim(
    "units_eq36", "eq. (36)", "(k_t + c_t) sqrt(...) is a force",
    "The corrected bound k_t |x3| + c_t |x4| (claim eq36) is consistent.",
    lambda: ((kt + ct) * x3, BASE | {kt: N / m, ct: N * s / m, x3: m}, N),
    lambda st: (kt * x3 + ct * x2, st[1] | {x3: m}, N))

M, mu1, mu2, kv, nx, vt, y1, Y2 = _sym("M mu1 mu2 k_v n_x vartheta y1 y2n")
LEMMA = {M: kg, mu1: N * s / m, mu2: N * s / m, kv: N / m, nx: ONE, vt: 1 / m, y1: m,
         Y2: m / s}
_units_claim(
    "units_lemma1", "Lemma 1", "zeta = min{mu1 k_v/M^2, (mu1/M + 2 mu2 n_x vartheta)/M} and "
    "delta = zeta ||(y1, y2)|| / sqrt((mu1/M)^2 + 4) are dimensionally consistent",
    "lemma1_bound evaluates it in SI numbers as printed; the comparison with |zu_ddot| is "
    "then unit-dependent (claim lemma1).",
    lambda: (sp.Min(mu1 * kv / M ** 2, (mu1 / M + 2 * mu2 * nx * vt) / M)
             * sp.sqrt(y1 ** 2 + Y2 ** 2) / sp.sqrt((mu1 / M) ** 2 + 4), LEMMA, m / s ** 2),
    lambda st: (mu1 * kv / M ** 2 * y1 / (mu1 / M), st[1], m / s ** 2))

h2, yrd = _sym("h2 yr_dot")
_units_claim(
    "units_eq6", "eq. (6), Table 2", "mu2 n_x h2 y_r_dot is a force with mu2 in N s/m (Table 2)",
    "None (mu2 = 0.155 is used as an SI number; the term is a force only with mu2 in N s).",
    lambda: (mu1 * yrd + mu2 * nx * h2 * yrd, LEMMA | {h2: 1 / m, yrd: m / s}, N),
    lambda st: (st[0], st[1] | {mu2: N * s}, N))

kh, L1, v, sigma = _sym("k_h L1 v sigma")
_units_claim(
    "units_A1", "eq. (A1)", "(A1)'s k_h/2 (...)(v^2/sigma1 + v^2/sigma2) is a force",
    "ppfctl uses eq. (7) (v/sigma), a force (claim A1).",
    lambda: (kh * (L1 - sigma) * (v ** 2 / sigma),
             {kh: N / m, L1: m, sigma: m, v: m}, N),
    lambda st: (kh * (L1 - sigma) * (v / sigma), st[1], N))

_units_claim(
    "units_eq53", "eq. (53)", "beta = 2 r3 (2 k3 - 1)/(a^2 rho3^2) and k3 eps3^2 - Q3 |eps3| >= "
    "(k3 - 1/2) eps3^2 - Q3^2/2 combine like quantities",
    "None (the comparison argument of Sec. 3.4 only).",
    lambda: (2 * k3 - 1, BASE, None),
    lambda st: (2 * k3 - k3, st[1], None))

lam1, lam2, e1, e2, V1d = _sym("lambda1 lambda2 e1 e2 V_eps_dot")
FAC = BASE | {lam1: 1 / s, lam2: 1 / s, e1: m, e2: m / s, V1d: 1 / s}
_units_claim(
    "units_eq38", "eq. (38), (40)", "theta u = -lambda2 e2 - e1 - ... and V_e = e1^2/2 + e2^2/2 "
    "add like quantities",
    "ppfctl's FAC uses eq. (38) in SI numbers as printed.",
    lambda: (-lam2 * e2 - e1, FAC, m / s ** 2),
    lambda st: (-lam2 * e2 - lam1 ** 2 * e1, st[1], m / s ** 2))

_units_claim(
    "units_eq54", "eq. (52)-(54)", "|V_eps_dot| - |V_z_dot| subtracts like quantities",
    "None (the comparison argument of Sec. 3.4 only).",
    lambda: (V1d - lam1 * e1 ** 2, FAC, None),
    lambda st: (V1d - lam1, st[1], None))

x4, s_time = _sym("x4 T")
_units_claim(
    "units_eq34", "eq. (34)", "x^T Q x with Q = I (and lambda_min(Q), lambda_max(P^2)) is "
    "well defined for x = [x3, x4]",
    "tyre_load_bound evaluates eq. (34) in SI numbers; the bound then depends on the unit "
    "system (a valid bound would weight x4 by a time constant squared).",
    lambda: (x3 ** 2 + x4 ** 2, {x3: m, x4: m / s}, None),
    lambda st: (x3 ** 2 + x4 ** 2 * s_time ** 2, st[1] | {s_time: s}, None))

g1, g2, s1, s2 = _sym("gamma1 gamma2 s1 s2")
FLS = FAC | {g1: 1 / s, g2: 1 / s, s1: ONE, s2: 1 / s}
_units_claim(
    "units_eq50", "eq. (50)", "F = gamma1 s1^2 + gamma2 s2^2 - lambda1 e1^2 - lambda2 e2^2 "
    "(eq. 50) adds like quantities",
    "None (the comparison argument of Sec. 3.4 only).",
    lambda: (g1 * s1 ** 2 + g2 * s2 ** 2 - lam1 * e1 ** 2 - lam2 * e2 ** 2, FLS, None),
    lambda st: (g1 * s1 ** 2 + g2 * s2 ** 2 * s_time ** 2, st[1] | {s_time: s}, None))
