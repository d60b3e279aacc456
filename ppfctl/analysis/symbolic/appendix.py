"""The bioinspired reference: eq. (6)-(8) from (A1)-(A4), Lemma 1, Theorem 1's initial condition."""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ...params.model import BioinspiredParams
from ..bounds import lemma1_bound
from .core import Verdict, claim, fmt, identity, passive_run

M, g, kh, kv, L1, L2, mu1, mu2, nx = sp.symbols("M g k_h k_v L1 L2 mu1 mu2 n_x", positive=True)
th1, th2 = sp.symbols("theta1 theta2", positive=True)
vv = sp.Symbol("v", real=True)               # v(y_r) = L1 sin(theta1) + y_r/2, so d/dy_r = d/dv / 2
SIG = [sp.Function("sigma1", positive=True)(vv), sp.Function("sigma2", positive=True)(vv)]
#: sigma_i = sqrt(L_i^2 - v^2): d sigma_i/dv = -v/sigma_i
SIG_D = {sp.Derivative(SIG[0], vv): -vv / SIG[0], sp.Derivative(SIG[1], vv): -vv / SIG[1]}
Y = 2 * (vv - L1 * sp.sin(th1))               # y_r in terms of v
XH = L1 * sp.cos(th1) + L2 * sp.cos(th2) - SIG[0] - SIG[1]     # horizontal spring deformation
H1 = kh / 2 * XH * (vv / SIG[0] + vv / SIG[1])                 # eq. (7)
H2 = 1 / (2 * SIG[0]) + 1 / (2 * SIG[1])                        # eq. (7)


def d_dyr(expr):
    """d/dy_r through v (chain rule, dv/dy_r = 1/2)."""
    return (sp.diff(expr, vv) / 2).subs(SIG_D)


def _dphi_dv():
    """d phi_i/dv from sin(theta_i + phi_i) = v/L_i, with cos(theta_i + phi_i) = sigma_i/L_i."""
    out = []
    for L, th, sig in ((L1, th1, SIG[0]), (L2, th2, SIG[1])):
        phi = sp.Function("phi")(vv)
        d = sp.solve(sp.diff(sp.sin(th + phi) - vv / L, vv), sp.Derivative(phi, vv))[0]
        out.append(d.subs(sp.cos(th + phi), sig / L))
    return out


yr, yrd, yrdd, zudd, dy = sp.symbols("y_r yr_dot yr_ddot zu_ddot Delta_y", real=True)


def _lagrange() -> sp.Expr:
    """(A2)-(A4) worked out, as 'left side of eq. (6) + M zu_ddot' (zero on solutions).

    y = y_r + z_u is the coordinate (z_u given): d/dt dT/dy_dot = M (yr_ddot + zu_ddot);
    dV/dy = d/dy_r of (A3); (A4)'s friction is mu2 n_x phi_dot dphi/dy with
    phi_dot = (dphi/dy_r) yr_dot.
    """
    V = kh * XH ** 2 / 2 + kv * (Y - dy) ** 2 / 2 + M * g * Y      # (A3); M g z_u drops out
    dphi = sum(_dphi_dv()) / 2                                      # d phi/dy_r
    lhs = M * (yrdd + zudd) + d_dyr(V) + mu1 * yrd + mu2 * nx * dphi * yrd * dphi
    return lhs.subs(dy, M * g / kv)


def _eq6_lhs(h2_power: int):
    return M * yrdd + H1 + kv * Y + mu1 * yrd + mu2 * nx * H2 ** h2_power * yrd + M * zudd


def _check_a2_a4(eq6) -> Verdict:
    v = identity(_lagrange(), eq6, "(A2)-(A4) worked out (Delta_y = M g/k_v, phi_i = "
                 "asin(v/L_i) - theta_i) minus eq. (6)")
    if v.status != "refuted":
        return v
    rest = sp.simplify(_lagrange() - eq6 - mu2 * nx * (H2 ** 2 - H2) * yrd)
    named = " = mu2 n_x (h2^2 - h2) y_r_dot: (A4)'s friction mu2 n_x phi_dot dphi/dy = mu2 " \
        "n_x h2^2 y_r_dot, since dphi/dy_r = h2" if rest == 0 else ""
    ref = BioinspiredParams()
    h2_0 = 1 / (2 * ref.L1 * math.cos(ref.theta1)) + 1 / (2 * ref.L2 * math.cos(ref.theta2))
    return Verdict("refuted", v.evidence + named + ". The other terms (M y_ddot, h1 of eq. 7, "
                   "k_v y_r once the static deflection balances M g, mu1 y_r_dot) agree. For "
                   f"Table 2 at rest h2 = {fmt(h2_0, 3)} 1/m, so the derived friction is "
                   f"{fmt(h2_0, 3)} times the printed one ({fmt(ref.mu2 * ref.n_x * h2_0, 3)} vs "
                   f"{fmt(ref.mu2 * ref.n_x * h2_0 ** 2, 3)} N s/m against mu1 = {fmt(ref.mu1)}).",
                   v.data | {"h2_at_rest": h2_0})


@claim("A2_A4", "eq. (A2)-(A4) -> eq. (6)-(8)", "Lagrange's equation with (A2)-(A4) gives "
       "eq. (6): M y_r_ddot + h1 + k_v y_r + mu1 y_r_dot + mu2 n_x h2 y_r_dot = -M zu_ddot",
       "ppfctl.blocks.reference implements eq. (6)-(8) as printed (h2 to the first power). The "
       "derived friction term mu2 n_x h2^2 y_r_dot is h2 times larger (see the evidence); "
       "adopting it would change the reference's damping, i.e. every simulation, so it is "
       "reported, not made an option here.",
       check=lambda eq6: _check_a2_a4(eq6),
       mutate=lambda eq6: _eq6_lhs(2))
def _a2_a4():
    return _eq6_lhs(1)


@claim("eq7_h1", "eq. (7)", "h1 = k_h/2 (L1 cos th1 + L2 cos th2 - sigma1 - sigma2)(v/sigma1 + "
       "v/sigma2) is the horizontal spring's force d/dy_r (k_h x^2/2)",
       "ppfctl.blocks.reference.reference_forces uses eq. (7).",
       check=lambda h: identity(d_dyr(kh * XH ** 2 / 2), h, "d/dy_r (k_h x^2/2) minus h1"),
       mutate=lambda h: h * vv)
def _eq7_h1():
    return H1


@claim("A1", "eq. (A1)", "eq. (A1)'s f = k_v y_r + k_h/2 (...)(v^2/sigma1 + v^2/sigma2) is "
       "the force of eq. (7)-(8)",
       "ppfctl uses eq. (7) (v/sigma), which the derivation gives (claim eq7_h1).",
       check=lambda f: identity(kv * Y + d_dyr(kh * XH ** 2 / 2), f,
                                "k_v y_r + d/dy_r (k_h x^2/2) minus (A1)"),
       mutate=lambda f: kv * Y + H1)
def _a1():
    return kv * Y + kh / 2 * XH * (vv ** 2 / SIG[0] + vv ** 2 / SIG[1])


def _check_vartheta(vt) -> Verdict:
    vv = sp.Symbol("v", real=True)
    h2v = 1 / (2 * sp.sqrt(L1 ** 2 - vv ** 2)) + 1 / (2 * sp.sqrt(L2 ** 2 - vv ** 2))
    at0 = sp.simplify(h2v.subs(vv, 0) - vt)
    slope = sp.simplify(sp.diff(h2v, vv) / vv)
    # slope is a sum of positive powers of L_i^2 - v^2 > 0, so h2 grows with |v|; SymPy
    # cannot use |v| < L1 itself, hence the check of each term's base
    bases_positive = all(sp.simplify(term.as_base_exp()[0].subs(vv ** 2, 0)).is_positive
                         for term in sp.Add.make_args(slope))
    ok = at0 == 0 and bases_positive
    return Verdict("proved" if ok else "refuted",
                   f"h2(v) = {h2v}; h2(0) - vartheta = {at0}; h2'(v)/v = {slope} > 0, so "
                   "vartheta is the minimum of h2 over |v| < L1: the friction term is at "
                   "least mu2 n_x vartheta y2^2, as Lemma 1 uses it.")


@claim("lemma1_vartheta", "Lemma 1", "vartheta = (L1 + L2)/(2 L1 L2) is the least value of h2 "
       "(so the friction damping is at least mu2 n_x vartheta)",
       "lemma1_bound computes it; ppfctl.analysis.verify compares |zu_ddot| with delta (condition lemma1).",
       check=_check_vartheta, mutate=lambda vt: 2 * vt)
def _lemma1_vartheta():
    return (L1 + L2) / (2 * L1 * L2)


def _check_lemma1(st) -> Verdict:
    lb = lemma1_bound()
    seen = st["max_zu_ddot"]
    if not math.isfinite(seen):
        return Verdict("undecided", f"max |zu_ddot| = {seen} {st['source']}")
    holds = seen < lb["delta"]
    return Verdict("numeric", f"Table 2: vartheta = {fmt(lb['vartheta'])} 1/m, zeta = "
                   f"{fmt(lb['zeta'])}, ||y|| at most the domain radius {fmt(lb['y_radius'], 3)} "
                   f"m: delta <= {fmt(lb['delta'], 3)} m/s^2 (SI numbers; the expression mixes "
                   f"units, claim units_lemma1). The unsprung acceleration {st['source']} "
                   f"reaches {fmt(seen, 3)} m/s^2 ({fmt(seen / lb['delta'], 2)} x delta): "
                   f"Lemma 1's hypothesis {'holds' if holds else 'fails'}"
                   + ("" if holds else " on the paper's own road; its conclusion is not "
                      "available for Theorem 1") + ".",
                   lb | {"max_zu_ddot": seen, "holds": bool(holds)})


@claim("lemma1", "Lemma 1", "|zu_ddot| < delta <= zeta ||y|| / sqrt((mu1/M)^2 + 4) holds, so "
       "the reference (8) is uniformly ultimately bounded",
       "ppfctl.analysis.verify reports the condition on every run (condition lemma1).",
       check=_check_lemma1,
       mutate=lambda st: {**st, "max_zu_ddot": lemma1_bound()["delta"] / 2})
def _lemma1():
    r = passive_run()
    return {"max_zu_ddot": float(np.max(np.abs(r.outputs["zu_ddot"]))),
            "source": "in the passive 50 s run at 100 km/h (seed 0)"}


def _check_ic(scn) -> Verdict:
    from ..verify import initial_conditions

    rows = initial_conditions(scn)
    text = "; ".join(
        f"step {r['step']}: min(dL, dU) rho0 = {fmt(r['lhs'])} vs |e(0)| = "
        + ("undefined (previous step outside)" if r["rhs"] is None else fmt(r["rhs"]))
        + (f", xi(0) = {fmt(r['xi0'])}" if r["xi0"] is not None else "")
        + (" holds" if r["holds"] else " FAILS") for r in rows)
    ok = all(r["holds"] for r in rows)
    return Verdict("proved" if ok else "refuted",
                   f"{scn.name} set (u2_form = {scn.controller.u2_form}): {text}.",
                   {"rows": rows})


def _ic_claim(name: str):
    def build():
        from ...params.scenario import paper_scenario
        return paper_scenario(name)

    def mutate(scn):
        import dataclasses
        from ...params.model import PPF
        c = scn.controller
        if all(r["holds"] for r in _check_ic(scn).data["rows"]):
            # start far outside the first funnel
            return dataclasses.replace(scn, x0=(10 * c.ppf1.rho0 + 0.1,) + tuple(scn.x0[1:]))
        # widen every funnel a hundredfold
        wide = {f"ppf{i}": PPF(100 * p.rho0, p.rho_inf, p.l, p.delta_L, p.delta_U,
                               *((100 * p.lower_rho0, p.lower_rho_inf, p.lower_l)
                                 if p.asymmetric else ()))
                for i, p in zip((1, 2, 3), c.ppfs())}
        return dataclasses.replace(scn, controller=dataclasses.replace(c, **wide))

    claim(f"theorem1_ic_{name}", "Theorem 1", f"the {name} parameter set of Sec. 4 satisfies "
          "min{delta_Li, delta_Ui} rho_i0 > |e_i(0)|, i = 1, 2, 3",
          "ppfctl verify refuses to simulate a set that fails it (exit 3) unless --force.",
          check=_check_ic, mutate=mutate)(build)


for _name in ("random", "bump", "sine"):
    _ic_claim(_name)
