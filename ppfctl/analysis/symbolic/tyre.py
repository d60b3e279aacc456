"""The tyre-load guarantee: eq. (33)-(36)."""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ...params.model import SuspensionParams
from .core import Verdict, claim, fmt, identity, passive_run, road_bounds

kt, ct, mu = sp.symbols("k_t c_t m_u", positive=True)
x3, x4, zr, zrd, Fd, Fs, u = sp.symbols("x3 x4 z_r zr_dot F_d F_s u", real=True)


def tyre_load_bound(plant: SuspensionParams | None = None, w_bar: float = 1.0,
                    zr1_bar: float = 0.0, zr2_bar: float = 0.0, x0=(0.0, 0.0),
                    Q=None, eta: float | None = None, step: str = "valid") -> dict:
    """The tyre-load guarantee of eq. (33)-(36), symbolically and numerically.

    Solves :math:`A^T P + P A = -Q` for :math:`A = [[0, 1], [-k_t/m_u, -c_t/m_u]]`
    both with SymPy (2x2, closed form) and with
    :func:`scipy.linalg.solve_continuous_lyapunov`; with
    :math:`\\ell = \\lambda_{min}(Q) - \\lambda_{max}(P^2)/\\eta` and
    :math:`W = \\eta\\bar w^2` the state bound is
    :math:`\\sqrt{(V_x(0) + W/\\ell')/\\lambda_{min}(P)}` and the force bound
    eq. (36) adds :math:`k_t\\bar z_{r1} + c_t\\bar z_{r2}`.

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
        Young's constant; default the minimiser of :math:`W/\\ell`,
        :math:`\\eta = 2\\lambda_{max}(P^2)/\\lambda_{min}(Q)`.
    step : {"valid", "printed"}
        ``"valid"``: :math:`\\dot V_x \\le -(\\ell/\\lambda_{max}(P)) V_x + W`, so
        :math:`\\ell' = \\ell/\\lambda_{max}(P)`; ``"printed"``: eq. (34)'s last
        step, :math:`\\ell' = \\ell` (valid only if :math:`\\lambda_{max}(P) \\le 1`).

    Returns
    -------
    dict
        ``A, P, P_symbolic_matches, hurwitz, P_positive, lambda_P, eta, ell,
        rate, W, x_bound, road_term, force_bound, weight, holds``.

    Examples
    --------
    >>> from ppfctl.analysis.symbolic import tyre_load_bound
    >>> b = tyre_load_bound(w_bar=0.0)
    >>> b["hurwitz"], b["force_bound"]
    (True, 0.0)
    """
    from scipy.linalg import solve_continuous_lyapunov

    if step not in ("valid", "printed"):
        raise ValueError(f"step = {step!r} is invalid: must be 'valid' or 'printed'")
    plant = SuspensionParams() if plant is None else plant
    A = np.array([[0.0, 1.0], [-plant.k_t / plant.m_u, -plant.c_t / plant.m_u]])
    Qm = np.eye(2) if Q is None else np.asarray(Q, dtype=float)
    P = solve_continuous_lyapunov(A.T, -Qm)
    a21, a22 = sp.symbols("a21 a22", real=True)
    p11, p12, p22 = sp.symbols("p11 p12 p22", real=True)
    As = sp.Matrix([[0, 1], [a21, a22]])
    Ps = sp.Matrix([[p11, p12], [p12, p22]])
    sol = sp.solve(list(As.T * Ps + Ps * As + sp.Matrix(Qm.tolist())), [p11, p12, p22],
                   dict=True)[0]
    Pnum = np.array(Ps.subs(sol).subs({a21: A[1, 0], a22: A[1, 1]}).evalf(), dtype=float)
    lam_P = np.linalg.eigvalsh(P)
    lam_P2 = float(np.linalg.eigvalsh(P @ P).max())
    lam_Q = float(np.linalg.eigvalsh(Qm).min())
    eta = 2.0 * lam_P2 / lam_Q if eta is None else float(eta)
    ell = lam_Q - lam_P2 / eta
    rate = ell / lam_P.max() if step == "valid" else ell
    W = eta * w_bar ** 2
    x0 = np.asarray(x0, dtype=float)
    V0 = float(x0 @ P @ x0)
    x_bound = math.sqrt((V0 + W / rate) / lam_P.min()) if ell > 0 else math.inf
    road = plant.k_t * zr1_bar + plant.c_t * zr2_bar
    force = (plant.k_t + plant.c_t) * x_bound + road
    return {"A": A, "P": P, "P_symbolic_matches": bool(np.allclose(P, Pnum, rtol=1e-9)),
            "hurwitz": bool(np.all(np.linalg.eigvals(A).real < 0)),
            "P_positive": bool(lam_P.min() > 0), "lambda_P": lam_P, "eta": eta,
            "ell": float(ell), "rate": float(rate), "W": float(W), "x_bound": x_bound,
            "road_term": road, "force_bound": force, "weight": plant.weight,
            "holds": bool(force < plant.weight)}


def _x4_dot():
    """eq. (2): m_u x4_dot = F_d + F_s - k_t (x3 - z_r) - c_t (x4 - zr_dot) - u."""
    return (Fd + Fs - kt * (x3 - zr) - ct * (x4 - zrd) - u) / mu


@claim("eq33", "eq. (33)", "x_dot = A x + w with w2 = (-k_t z_r - c_t zr_dot + F_d + F_s - u)/m_u",
       "ppfctl computes w from eq. (2) with the road terms' correct sign (+k_t z_r + c_t "
       "zr_dot); eq. (33) also writes x for x_dot.",
       check=lambda w2: identity(_x4_dot() - (-kt / mu * x3 - ct / mu * x4), w2,
                                 "(x4_dot from eq. 2 - (A x)_2) minus w2"),
       mutate=lambda w2: w2 + 2 * (kt * zr + ct * zrd) / mu)
def _eq33():
    return (-kt * zr - ct * zrd + Fd + Fs - u) / mu


def _check_young(coef) -> Verdict:
    a, c = coef
    det = sp.simplify(a * c - 1)
    eta = sp.Symbol("eta", positive=True)
    if det.is_nonnegative and sp.simplify(a).is_positive:
        return Verdict("proved", f"a |Px|^2 + c |w|^2 - 2 w^T P x is a quadratic form in "
                       f"(Px, w) with matrix [[a, -1], [-1, c]], a = {a}, c = {c}, "
                       f"det = a c - 1 = {det} >= 0: positive semidefinite. With "
                       "|Px|^2 <= lambda_max(P^2) |x|^2 (Rayleigh) the first line of "
                       "eq. (34) follows.")
    cex = {"eta": 1.0}
    av, cv = float(a.subs(eta, 1.0)), float(c.subs(eta, 1.0))
    # w = Px/c minimises the form: value |Px|^2 (a - 1/c)
    return Verdict("refuted", f"a c - 1 = {det} < 0 (eta = 1: a = {av:g}, c = {cv:g}); at "
                   f"w = Px / c the gap is |Px|^2 (a - 1/c) = {av - 1 / cv:g} |Px|^2 < 0.",
                   {"counterexample": cex})


@claim("eq34_young", "eq. (34), first line", "2 w^T P x <= lambda_max(P^2)/eta |x|^2 + "
       "eta |w|^2 (Young)", "None needed.", check=_check_young,
       mutate=lambda c: (c[0], c[1] / 4))
def _eq34_young():
    eta = sp.Symbol("eta", positive=True)
    return (1 / eta, eta)


def _check_last_step(divisor) -> Verdict:
    b = tyre_load_bound()
    P = b["P"]
    d = divisor(P)
    lam = np.linalg.eigvalsh(P)
    if lam.max() <= d * (1 + 1e-12):
        return Verdict("proved", f"V_x = x^T P x <= lambda_max(P) |x|^2 = {fmt(lam.max())} "
                       f"|x|^2 <= {fmt(d)} |x|^2, so -ell |x|^2 <= -(ell/{fmt(d)}) V_x.",
                       {"lambda_max_P": float(lam.max())})
    v = np.linalg.eigh(P)[1][:, -1]
    return Verdict("refuted", f"-ell |x|^2 <= -(ell/{fmt(d)}) V_x needs x^T P x <= {fmt(d)} "
                   f"|x|^2, but lambda_max(P) = {fmt(lam.max())} (Q = I, Table 1): at the "
                   f"eigenvector x = {np.round(v, 6).tolist()} V_x = {fmt(lam.max())} |x|^2. "
                   "The valid step is V_x_dot <= -(ell/lambda_max(P)) V_x + W.",
                   {"lambda_max_P": float(lam.max()), "counterexample": v.tolist()})


@claim("eq34_last", "eq. (34), last line", "-(lambda_min(Q) - lambda_max(P^2)/eta)|x|^2 "
       "+ eta w_bar^2 <= -ell V_x + W",
       "tyre_load_bound(step='valid') (default) uses V_x_dot <= -(ell/lambda_max(P)) V_x + W; "
       "step='printed' reproduces the paper's formula.",
       check=_check_last_step, mutate=lambda d: (lambda P: float(np.linalg.eigvalsh(P).max())))
def _eq34_last():
    return lambda P: 1.0


def _check_scale(step) -> Verdict:
    x0 = (0.01, 0.0)
    b1 = tyre_load_bound(w_bar=1.0, x0=x0, step=step)
    b10 = tyre_load_bound(w_bar=1.0, x0=x0, Q=10 * np.eye(2), step=step)
    same = math.isclose(b1["x_bound"], b10["x_bound"], rel_tol=1e-6)
    text = (f"with the {step} step, w_bar = 1 m/s^2, x(0) = {list(x0)}: state bound "
            f"{fmt(b1['x_bound'])} for Q = I and {fmt(b10['x_bound'])} for Q = 10 I.")
    if same:
        return Verdict("proved", text + " Scaling Q scales P, eta, W and lambda_max(P) "
                       "together, and the bound does not move, as a valid bound must not.")
    return Verdict("refuted", text + " A bound on the same trajectory cannot depend on the "
                   "scale of the Lyapunov function: the printed last step of eq. (34) is "
                   "wrong (claim eq34_last).",
                   {"x_bound_Q1": b1["x_bound"], "x_bound_Q10": b10["x_bound"]})


@claim("eq34_scale", "eq. (34)-(35)", "the state bound sqrt((V_x(0) + W/ell)/lambda_min(P)) "
       "bounds |x3|, |x4| for any Q > 0 (so also for sQ, s > 0)",
       "As eq34_last.", check=_check_scale, mutate=lambda s: "valid")
def _eq34_scale():
    return "printed"


def _check_state_bound(lam) -> Verdict:
    P = tyre_load_bound()["P"]
    d = lam(P)
    rng = np.random.default_rng(0)
    for x in rng.normal(size=(2000, 2)) * np.array([1e-2, 1.0]):
        V = float(x @ P @ x)
        if max(abs(x)) ** 2 > V / d * (1 + 1e-12):
            return Verdict("refuted", f"x = {np.round(x, 5).tolist()}: max|x_i|^2 = "
                           f"{fmt(max(abs(x)) ** 2)} > V_x/{fmt(d)} = {fmt(V / d)}.",
                           {"counterexample": x.tolist()})
    return Verdict("proved", f"x_i^2 <= |x|^2 <= x^T P x / lambda_min(P) (Rayleigh; "
                   f"lambda_min(P) = {fmt(d)} for Q = I); no counterexample in 2000 samples.")


@claim("eq35_state", "eq. (35), after", "|x_i| <= sqrt((V_x(0) + W/ell)/lambda_min(P)), i = 3, 4",
       "None needed (given a valid bound on V_x).", check=_check_state_bound,
       mutate=lambda lam: (lambda P: float(np.linalg.eigvalsh(P).max())))
def _eq35_state():
    return lambda P: float(np.linalg.eigvalsh(P).min())


V0, W, ell, tt = sp.symbols("V0 W ell t", positive=True)


def _check_eq35(bound) -> Verdict:
    exact = V0 * sp.exp(-ell * tt) + W / ell * (1 - sp.exp(-ell * tt))
    above = sp.simplify(bound - exact)
    tau = sp.Symbol("tau", positive=True)            # tau = e^{-ell t} in (0, 1]
    below = sp.expand(V0 + W / ell - bound).subs(sp.exp(-ell * tt), tau)
    ok_above = bool(above.is_nonnegative)
    ok_below = all(sp.simplify(below.subs(tau, v)).is_nonnegative for v in (0, 1)) and \
        sp.degree(below, tau) <= 1
    status = "proved" if ok_above and ok_below else "refuted"
    return Verdict(status, f"V' = -ell V + W, V(0) = V0 solves to {exact}; printed bound minus "
                   f"it = {above} ({'>= 0' if ok_above else 'can be < 0'}); V0 + W/ell minus the "
                   f"printed bound = {below.subs(tau, sp.exp(-ell * tt))} "
                   f"({'>= 0' if ok_below else 'can be < 0'}) for t >= 0 (comparison lemma).")


@claim("eq35", "eq. (35)", "V_x(t) <= V_x(0) e^{-ell t} + W/ell <= V_x(0) + W/ell",
       "None needed (given a valid eq. 34).", check=_check_eq35,
       mutate=lambda b: V0 * sp.exp(-ell * tt))
def _eq35():
    return V0 * sp.exp(-ell * tt) + W / ell


@claim("eq36", "eq. (36), first line", "F_t + F_b = k_t (x3 - z_r) + c_t (x3 - z_r)",
       "ppfctl uses F_b = c_t (x4 - zr_dot) (eq. 1). The bound survives: |F_t + F_b| <= "
       "k_t |x3| + c_t |x4| + k_t zr1_bar + c_t zr2_bar, each |x_i| by the state bound.",
       check=lambda p: identity(kt * (x3 - zr) + ct * (x4 - zrd), p,
                                "F_t + F_b of eq. (1) minus the printed form"),
       mutate=lambda p: kt * (x3 - zr) + ct * (x4 - zrd))
def _eq36():
    return kt * (x3 - zr) + ct * (x3 - zr)


def _check_road_term(st) -> Verdict:
    rows, over = [], []
    for name, (z1b, z2b) in st["roads"].items():
        term = st["k_t"] * z1b + st["c_t"] * z2b
        rows.append(f"{name}: zr1_bar = {fmt(z1b)} m, zr2_bar = {fmt(z2b)} m/s, "
                    f"k_t zr1_bar + c_t zr2_bar = {fmt(term)} N")
        over.append(term >= st["weight"])
    text = "; ".join(rows) + f"; (m_s + m_u) g = {fmt(st['weight'])} N."
    if all(over):
        return Verdict("refuted", text + " The bound of eq. (36) is the state term (>= 0 for "
                       "every P, eta) plus the road term, which alone exceeds the weight on "
                       "every road of the paper: with |w2| <= w_bar as the only knowledge no "
                       "P, eta can satisfy the closing inequality of Sec. 3.3. The tyre-load "
                       "guarantee is empty for the paper's roads.",
                       {"road_terms": rows, "holds": False})
    return Verdict("numeric", text + " The road term leaves room below the weight; the state "
                   "term decides (claim eq33_35).", {"road_terms": rows, "holds": True})


@claim("eq36_road", "eq. (36), Sec. 3.3", "suitable eta, P satisfy (k_t + c_t) "
       "sqrt((V_x(0) + W/ell)/lambda_min(P)) + k_t zr1_bar + c_t zr2_bar <= (m_u + m_s) g",
       "ppfctl.analysis.verify checks the tyre load along each run (condition tyre_load) instead of "
       "relying on this guarantee.", check=_check_road_term,
       mutate=lambda st: {**st, "roads": {k: (z1 / 100, z2 / 100)
                                          for k, (z1, z2) in st["roads"].items()}})
def _eq36_road():
    p = SuspensionParams()
    return {"k_t": p.k_t, "c_t": p.c_t, "weight": p.weight,
            "roads": {name: road_bounds(name) for name in ("random", "bump", "sine")}}


def _check_numeric_bound(st) -> Verdict:
    if not all(math.isfinite(st[k]) for k in ("w_bar", "zr1", "zr2")):
        return Verdict("undecided", f"non-finite input: w_bar = {st['w_bar']}, zr1_bar = "
                       f"{st['zr1']}, zr2_bar = {st['zr2']} (did the passive run fail?)")
    b = tyre_load_bound(st["plant"], w_bar=st["w_bar"], zr1_bar=st["zr1"], zr2_bar=st["zr2"],
                        x0=st["x0"])
    pr = tyre_load_bound(st["plant"], w_bar=st["w_bar"], zr1_bar=st["zr1"], zr2_bar=st["zr2"],
                         x0=st["x0"], step="printed")
    data = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in b.items()}
    data |= {"w_bar": st["w_bar"], "printed_force_bound": pr["force_bound"],
             "peak_tyre_force": st.get("peak", math.nan)}
    return Verdict("numeric", f"A = [[0, 1], [{fmt(b['A'][1, 0])}, {fmt(b['A'][1, 1])}]] is "
                   f"Hurwitz ({b['hurwitz']}); P (Q = I) from solve_continuous_lyapunov "
                   f"matches SymPy's closed form ({b['P_symbolic_matches']}), lambda(P) = "
                   f"{[fmt(v) for v in b['lambda_P']]}. With w_bar = {fmt(st['w_bar'])} m/s^2, "
                   f"zr1_bar = {fmt(st['zr1'])} m, zr2_bar = {fmt(st['zr2'])} m/s (passive 50 s "
                   f"run, 100 km/h, seed 0), eta = {fmt(b['eta'])}, the valid step gives "
                   f"|F_t + F_b| <= {fmt(b['force_bound'])} N (the printed step: "
                   f"{fmt(pr['force_bound'])} N) against (m_s + m_u) g = {fmt(b['weight'])} N: "
                   f"the guarantee {'holds' if b['holds'] else 'does not hold'} (the run "
                   f"itself peaks at {fmt(st.get('peak', math.nan))} N).", data)


@claim("eq33_35", "eq. (33)-(36)", "the tyre load satisfies eq. (4) by eq. (33)-(36), "
       "recomputed with the valid step, Q = I and the best eta",
       "As eq36_road.", check=_check_numeric_bound,
       mutate=lambda st: {**st, "w_bar": 0.0, "zr1": 0.0, "zr2": 0.0, "x0": (0.0, 0.0)})
def _eq33_35():
    r = passive_run()
    p = r.scenario.plant
    y = r.outputs
    # w of eq. (33) with the road terms' correct sign (claim eq33)
    w = (p.k_t * y["zr"] + p.c_t * y["zr_dot"] + y["F_d"] + y["F_s"] - y["u"]) / p.m_u
    return {"plant": p, "w_bar": float(np.max(np.abs(w))),
            "zr1": float(np.max(np.abs(y["zr"]))), "zr2": float(np.max(np.abs(y["zr_dot"]))),
            "x0": (0.0, 0.0), "peak": float(np.max(np.abs(y["F_tyre"])))}
