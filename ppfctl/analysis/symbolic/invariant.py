"""The invariant point of the quarter car: what no force between the masses can change.

Not a claim of the paper but the classical limit of every active suspension
it compares: with the actuator between the masses and no tyre damping, the
body acceleration's response to the road at the wheel-hop frequency
:math:`\\sqrt{k_t/m_u}` is :math:`k_t/m_s`, whatever the controller.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp

from ...params.model import SuspensionParams
from ...params.scenario import paper_scenario
from .core import Verdict, claim, fmt

s = sp.Symbol("s")
ms, mu, kt = sp.symbols("m_s m_u k_t", positive=True)
Ks, Ku = sp.Function("K_s")(s), sp.Function("K_u")(s)
Zs, Zu, Zr = sp.symbols("Z_s Z_u Z_r")


def body_transfer(c_t) -> sp.Expr:
    """:math:`s^2 Z_s/Z_r` of the linear quarter car with any force law between the masses.

    The suspension force (spring, damper and actuator together) is
    :math:`-(K_s(s)Z_s + K_u(s)Z_u)` with arbitrary transfer functions
    :math:`K_s, K_u` (any linear controller measuring the car), the tyre
    :math:`k_t + c_t s`.

    Parameters
    ----------
    c_t : sympy expression or number
        Tyre damping.

    Returns
    -------
    sympy.Expr
        In ``s``, ``m_s, m_u, k_t``, ``K_s(s)``, ``K_u(s)``.

    Examples
    --------
    >>> import sympy as sp
    >>> from ppfctl.analysis.symbolic.invariant import body_transfer, kt, ms, mu
    >>> H = body_transfer(0).subs(sp.Symbol("s"), sp.I * sp.sqrt(kt / mu))
    >>> sp.simplify(H.doit() - kt / ms)
    0
    """
    force = -(Ks * Zs + Ku * Zu)
    eqs = [ms * s ** 2 * Zs - force,
           mu * s ** 2 * Zu + force + (kt + c_t * s) * (Zu - Zr)]
    sol = sp.solve(eqs, [Zs, Zu], dict=True)[0]
    return sp.simplify(s ** 2 * sol[Zs] / Zr)


@functools.lru_cache(maxsize=None)
def wheel_hop_share(band_hz: float = 1.0) -> dict:
    """Share of the passive car's acceleration variance within ``band_hz`` of
    :math:`\\sqrt{k_t/m_u}/2\\pi`, paper road at 100 km/h, held noise.

    Also the linearised car's :math:`|\\ddot z_s/z_r|` at that frequency for
    the passive car and for a frontier LQR (the controller dependence that
    :math:`c_t = 13.8` N s/m leaves).

    Examples
    --------
    >>> from ppfctl.analysis.symbolic.invariant import wheel_hop_share
    >>> round(wheel_hop_share()["f_hz"], 2)
    13.97
    """
    from ..covariance import covariance_metrics, output_psd, road_to_acceleration
    from ...blocks.controllers.lqr import lqr_design, passive_design

    scn = paper_scenario("random", speed_kmh=100.0)
    p = scn.plant
    f0 = math.sqrt(p.k_t / p.m_u) / (2 * math.pi)
    f = np.linspace(f0 - band_hz, f0 + band_hz, 2001)
    rms_passive = covariance_metrics(scn)["rms_acc"]
    lqr = lqr_design(scn, q_acc=1.0, q_tyre=0.0316, q_defl=0.1, r_force=1e-3)
    gain = [float(abs(road_to_acceleration(scn, d, f0)[0])) for d in (passive_design(scn), lqr)]
    return {"f_hz": f0, "band_hz": band_hz,
            "share": float(np.trapezoid(output_psd(scn, None, f), f) / rms_passive ** 2),
            "rms_passive": rms_passive, "gain_passive": gain[0], "gain_lqr": gain[1],
            "k_t_over_m_s": p.k_t / p.m_s}


def _check_invariant(stmt) -> Verdict:
    H = body_transfer(stmt["c_t"])
    at = sp.simplify(H.subs(s, sp.I * sp.sqrt(stmt["omega2"])).doit())
    dep = [sp.simplify(sp.diff(at, k)) for k in (Ks.subs(s, sp.I * sp.sqrt(stmt["omega2"])),
                                               Ku.subs(s, sp.I * sp.sqrt(stmt["omega2"])))]
    gap = sp.simplify(at - stmt["value"])
    w, wide = wheel_hop_share(), wheel_hop_share(3.0)
    p = SuspensionParams()
    tail = (f" For this car (Table 1, corrected reading) sqrt(k_t/m_u)/2pi = {w['f_hz']:.2f} Hz "
            f"and |zs_ddot/zr| = k_t/m_s = {fmt(w['k_t_over_m_s'])} s^-2 there. On the paper's "
            f"road at 100 km/h (held noise) the linearised passive car has "
            f"{100 * w['share']:.1f} % of its acceleration variance within +-{w['band_hz']:g} Hz "
            f"of it and {100 * wide['share']:.1f} % within +-{wide['band_hz']:g} Hz (RMS "
            f"{fmt(w['rms_passive'])} m/s^2): a large share, not a dominant one, and because "
            "the invariance holds at one frequency only, a controller can still remove most "
            "of the band (the frontier does). With c_t = "
            f"{p.c_t:g} N s/m the sum leaves -c_t s Z_u, which grows with the wheel's "
            f"resonance: |zs_ddot/zr| at {w['f_hz']:.2f} Hz is {fmt(w['gain_passive'])} s^-2 "
            f"for the passive car and {fmt(w['gain_lqr'])} s^-2 for a frontier LQR "
            "(q_tyre = 0.0316, whose lightly damped wheel moves more).")
    data = {"value": str(at), "dependence": [str(d) for d in dep], **w}
    if all(d == 0 for d in dep) and gap == 0:
        return Verdict("proved", "The two masses' equations sum to m_s s^2 Z_s + m_u s^2 Z_u "
                       "= -(k_t + c_t s)(Z_u - Z_r), free of the suspension force; at "
                       f"s^2 = -{stmt['omega2']} with c_t = {stmt['c_t']} the Z_u terms cancel "
                       f"and s^2 Z_s/Z_r = {at} for any K_s(s), K_u(s) (both partial "
                       "derivatives simplify to 0)." + tail, data)
    return Verdict("refuted", f"at s = j sqrt({stmt['omega2']}) with c_t = {stmt['c_t']} the "
                   f"response depends on the controller: d/dK_s = {dep[0]}, d/dK_u = {dep[1]}; "
                   f"value - {stmt['value']} = {gap}." + tail, data)


@claim("invariant_point", "quarter-car theory (invariant point)",
       "with the actuator between the masses and c_t = 0, zs_ddot/zr at the wheel-hop "
       "frequency sqrt(k_t/m_u) is k_t/m_s for every controller",
       "ppfctl.analysis.frontier computes the best any force between the masses can do (the LQR "
       "frontier); no controller can lower the acceleration at the invariant point.",
       check=_check_invariant,
       mutate=lambda st: {**st, "c_t": sp.Symbol("c_t", positive=True)})
def _invariant_point():
    return {"c_t": sp.Integer(0), "omega2": kt / mu, "value": kt / ms}
