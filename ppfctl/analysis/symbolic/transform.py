"""The error transformation and the funnel: eq. (10)-(12), (24), (32), (37), Remark 1."""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from .core import Verdict, claim, identity

xi, eps = sp.symbols("xi epsilon", real=True)
dL, dU = sp.symbols("delta_L delta_U", positive=True)
S11 = (dU * sp.exp(eps) - dL * sp.exp(-eps)) / (sp.exp(eps) + sp.exp(-eps))
EQ12 = sp.log((dL + xi) / (dU - xi))


def _check_limits(S) -> Verdict:
    lo, hi = sp.limit(S, eps, -sp.oo), sp.limit(S, eps, sp.oo)
    slope = sp.simplify(sp.diff(S, eps))
    numer = sp.factor(sp.numer(sp.together(slope)))
    positive = bool(sp.simplify(numer).is_positive)
    ok = sp.simplify(lo + dL) == 0 and sp.simplify(hi - dU) == 0 and positive
    return Verdict("proved" if ok else "refuted",
                   f"S(-oo) = {lo}, S(+oo) = {hi}, dS/deps = {slope} "
                   f"({'> 0' if positive else 'not positive'} for delta_L, delta_U > 0).",
                   {"limits": [str(lo), str(hi)]})


@claim("eq11", "eq. (11)", "S(eps) is smooth, increasing, with limits -delta_L and delta_U",
       "ppfctl.blocks.ppf.S implements it as printed.", check=_check_limits,
       mutate=lambda S: S.subs(dL, -dL))
def _eq11():
    return S11


def _check_inverse(eps_of_xi) -> Verdict:
    return identity(S11.subs(eps, eps_of_xi), xi, "S(eps(xi)) - xi")


@claim("eq12", "eq. (12)", "eps = S^-1(xi) = ln((delta_L + xi)/(delta_U - xi)) inverts eq. (11)",
       "Default reading: eq. (12) as printed (a valid barrier, see eq12_barrier); the exact "
       "inverse, half of it, is the option controller.transform = 'exact'. The reading "
       "changes the simulation (docs/readings.md).",
       check=_check_inverse, mutate=lambda e: e / 2)
def _eq12():
    return EQ12


def _check_barrier(e) -> Verdict:
    d = sp.simplify(sp.diff(e, xi))
    lo = sp.limit(e, xi, -dL, "+")
    hi = sp.limit(e, xi, dU, "-")
    pos = sp.simplify(d.subs(xi, (dU - dL) / 2)).is_positive and \
        sp.simplify(sp.numer(sp.together(d)) / (dL + dU)).is_positive
    ok = lo == -sp.oo and hi == sp.oo and bool(pos)
    return Verdict("proved" if ok else "refuted",
                   f"d eps/d xi = {d}; eps -> {lo} at xi -> -delta_L, {hi} at xi -> delta_U: "
                   "a monotone map of the funnel onto R, so bounded eps keeps xi inside.",
                   {"derivative": str(d)})


@claim("eq12_barrier", "eq. (12), Sec. 3.1", "eq. (12) maps (-delta_L, delta_U) monotonically "
       "onto R, so bounded eps keeps e inside the funnel (eq. 10)",
       "Both transforms (eq12, exact) are barriers; the proof's logic survives eq. (12).",
       check=_check_barrier, mutate=lambda e: sp.atan(xi))
def _eq12_barrier():
    return EQ12


@claim("eq24", "eq. (24), (27), (30)",
       "d eps/d xi = (delta_U + delta_L)/((delta_L + xi)(delta_U - xi))",
       "ppfctl.blocks.ppf.transform_derivative implements it; r_i > 0 inside the funnel.",
       check=lambda p: identity(sp.diff(EQ12, xi), p, "derivative minus the printed form"),
       mutate=lambda p: p * 2)
def _eq24():
    return (dU + dL) / ((dL + xi) * (dU - xi))


def _check_remark1(xi_of_e) -> Verdict:
    e, rU, rL = sp.symbols("e rho_U rho_L", positive=True)
    f = xi_of_e(e, rU, rL)
    lo, hi = sp.simplify(f.subs(e, -rL)), sp.simplify(f.subs(e, rU))
    mono = sp.simplify(sp.diff(f, e)).is_positive
    ok = lo == -1 and hi == 1 and bool(mono)
    return Verdict("proved" if ok else "refuted",
                   f"xi(e) is increasing in e ({mono}) with xi(-rho_L) = {lo}, xi(rho_U) = {hi}.")


@claim("remark1", "Remark 1", "the asymmetric xi of Remark 1 confines e to (-rho_L, rho_U) "
       "for delta_L = delta_U = 1",
       "ppfctl.blocks.ppf.PrescribedPerformance uses it for the bump and sine sets (rho_U1, rho_L1).",
       check=_check_remark1,
       mutate=lambda f: (lambda e, rU, rL: (e + (rU - rL) / 2) / ((rU + rL) / 2)))
def _remark1():
    return lambda e, rU, rL: (e - (rU - rL) / 2) / ((rU + rL) / 2)


def _check_eq32(bounds) -> Verdict:
    xiL, xiU = bounds
    eb = sp.Symbol("epsbar", positive=True)
    inv = sp.solve(sp.Eq(EQ12, eps), xi)[0]       # xi as a function of eps, eq. (12)
    v1 = identity(xiL.subs(sp.Symbol("E"), eb), inv.subs(eps, -eb), "xi_L - xi(-epsbar)")
    v2 = identity(xiU.subs(sp.Symbol("E"), eb), inv.subs(eps, eb), "xi_U - xi(epsbar)")
    # strictly inside the funnel for finite epsbar: the compact set of the tau_max argument
    inside = [sp.simplify(xiL.subs(sp.Symbol("E"), eb) + dL),
              sp.simplify(dU - xiU.subs(sp.Symbol("E"), eb))]
    strict = all(bool(g.is_positive) for g in inside)
    ok = v1.status == v2.status == "proved" and strict
    bad = v1 if v1.status != "proved" else v2
    return Verdict("proved" if ok else ("refuted" if bad.status == "proved" else bad.status),
                   f"inverting eq. (12) gives xi = {inv}; eq. (32)'s bounds are xi(-epsbar) "
                   f"and xi(+epsbar) ({v1.evidence}; {v2.evidence}); since xi(eps) is "
                   f"increasing, |eps| <= epsbar gives xi_L <= xi <= xi_U, with xi_L + delta_L "
                   f"= {inside[0]} and delta_U - xi_U = {inside[1]} "
                   f"({'both > 0' if strict else 'not both > 0'}): a compact subset of "
                   "(-delta_L, delta_U), as the tau_max = oo argument needs. They are "
                   "eq. (12)'s inverse, not eq. (11)'s.")


@claim("eq32", "eq. (32)", "|eps_i| <= epsbar_i gives xi_Li <= xi_i <= xi_Ui with "
       "xi_Li = (e^-epsbar dU - dL)/(e^-epsbar + 1), xi_Ui = (e^epsbar dU - dL)/(e^epsbar + 1)",
       "None needed (consistent with eq. 12 as implemented).",
       check=_check_eq32,
       mutate=lambda b: (b[0], b[1].subs(sp.Symbol("E"), -sp.Symbol("E"))))
def _eq32():
    E = sp.Symbol("E")
    return ((sp.exp(-E) * dU - dL) / (sp.exp(-E) + 1), (sp.exp(E) * dU - dL) / (sp.exp(E) + 1))


def _check_eq37(factor) -> Verdict:
    a, b = sp.symbols("a b", positive=True)
    x0 = (b - a) / 2
    g = sp.log((a + xi) / (b - xi)) - factor(a, b) * (xi - x0)
    g0 = sp.simplify(g.subs(xi, x0))
    gp = sp.together(sp.diff(g, xi))
    square = (a - b + 2 * xi) ** 2 / ((a + b) * (a + xi) * (b - xi))
    certificate = sp.simplify(gp - square)
    # dense sampling: a counterexample search independent of the algebra
    rng = np.random.default_rng(0)
    fn = sp.lambdify((a, b), factor(a, b))
    worst = math.inf
    for _ in range(200):
        av, bv = rng.uniform(0.05, 5.0, 2)
        xs = np.linspace(-av, bv, 2002)[1:-1]
        gap = np.abs(np.log((av + xs) / (bv - xs))) - fn(av, bv) * np.abs(xs - (bv - av) / 2)
        worst = min(worst, float(np.min(gap)))
    if worst < -1e-9:
        return Verdict("refuted", f"sampling finds |ln| - rhs = {worst:.3g} < 0.",
                       {"min_gap": worst})
    ok = g0 == 0 and certificate == 0
    return Verdict("proved" if ok else "undecided",
                   f"g(xi) = ln((a+xi)/(b-xi)) - 4/(a+b)(xi - (b-a)/2): g((b-a)/2) = {g0}, "
                   f"g' - (a-b+2xi)^2/((a+b)(a+xi)(b-xi)) = {certificate}, so g' >= 0 on "
                   "(-a, b): g >= 0 right of (b-a)/2 where both sides are >= 0, g <= 0 left "
                   f"of it where both are <= 0. Sampling (200 (a, b) x 2000 xi): min gap "
                   f"{worst:.3g}.", {"min_gap": worst})


@claim("eq37", "eq. (37)", "|ln((a + xi)/(b - xi))| >= 4/(a + b) |xi - (b - a)/2| for "
       "a, b > 0, -a < xi < b", "None needed.", check=_check_eq37,
       mutate=lambda f: (lambda a, b: 5 / (a + b)))
def _eq37():
    return lambda a, b: 4 / (a + b)
