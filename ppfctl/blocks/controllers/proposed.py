"""Controllers: the approximation-free controller (eq. 13-18), passive, the
fuzzy adaptive comparators (FAC, eq. 38-39; FAC with PPF, eq. 42-46), and the
held command of a sampled-data controller through an actuator lag.

The approximation-free controller is static (no states): at time t it maps
the measured plant state and the reference state to the force ``u`` through
three funnel-transformed errors,

* Step 1: :math:`e_1 = z_1 - y_1`, :math:`u_1 = -k_1\\varepsilon_1` (eq. 13-14);
* Step 2: :math:`e_2 = z_2 - y_2 - u_1`, :math:`u_2 = -k_2\\varepsilon_2/\\theta`
  (eq. 15-16; ``u2_form="remark4"`` drops the :math:`1/\\theta`);
* Step 3: :math:`e_3 = x_2 - u_2`, :math:`u = -k_3\\varepsilon_3/\\theta` (eq. 17-18),

with :math:`\\xi_i` the normalised error of funnel i (Remark 1) and
:math:`\\varepsilon_i` its transformation (eq. 12).
"""
from __future__ import annotations

import math
from typing import Mapping

import control
import numpy as np

from ...jit import jit
from ..nlsys import make_block
from ...params.model import ControllerParams
from ..plant import PLANT_STATES
from ..ppf import (normalized_error, normalized_error_dot, performance, performance_dot,
                   transform, transform_derivative)
from ..reference import REFERENCE_OUTPUTS

__all__ = [
    "CONTROLLER_INPUTS", "PROPOSED_OUTPUTS", "PASSIVE_OUTPUTS",
    "proposed_params", "pack_proposed", "proposed_law", "proposed_output",
    "proposed_xi",
    "proposed_block", "passive_output", "passive_block", "FAC_OUTPUTS",
    "FAC_PPF_OUTPUTS", "fac_params", "pack_fac", "fac_nstates", "fac_basis", "fac_funnel",
    "fac_law", "fac_update", "fac_output", "fac_block",
    "HELD_OUTPUTS", "held_params", "pack_held", "unpack_held", "held_force", "held_output",
    "held_block",
]

#: Measured signals every feedback controller receives.
CONTROLLER_INPUTS = PLANT_STATES + REFERENCE_OUTPUTS
PROPOSED_OUTPUTS = ("u", "u1", "u2", "e1", "e2", "e3", "xi1", "xi2", "xi3",
                    "eps1", "eps2", "eps3")
PASSIVE_OUTPUTS = ("u",)

# packed layout: gains and options, then 8 numbers per funnel
C_K1, C_K2, C_K3, C_THETA, C_U2_EQ16, C_EXACT, C_CLIP, C_MARGIN = range(8)
C_PPF = 8
_PPF_LEN = 8  # rhoU0, rhoUinf, lU, rhoL0, rhoLinf, lL, delta_L, delta_U
C_UMAX = C_PPF + 3 * _PPF_LEN  # actuator limit after the funnels (0: none)


def proposed_params(p: ControllerParams, theta: float,
                    prefix: str = "controller") -> dict:
    """Block parameters of the approximation-free controller.

    Parameters
    ----------
    p : ControllerParams
        Gains, funnels and readings.
    theta : float
        :math:`1/m_s` the controller uses (nominal mass, not necessarily the
        plant's).
    """
    out = {f"{prefix}.k1": p.k1, f"{prefix}.k2": p.k2, f"{prefix}.k3": p.k3,
           f"{prefix}.theta": theta, f"{prefix}.u2_form": p.u2_form,
           f"{prefix}.transform": p.transform, f"{prefix}.on_breach": p.on_breach,
           f"{prefix}.clip_margin": p.clip_margin, f"{prefix}.u_max": p.u_max}
    for i, f in enumerate(p.ppfs(), start=1):
        out[f"{prefix}.ppf{i}"] = f.upper() + f.lower() + (f.delta_L, f.delta_U)
    return out


def pack_proposed(params: Mapping, prefix: str = "controller") -> np.ndarray:
    """Packed parameter vector read from a python-control ``params`` dict."""
    g = lambda k: params[f"{prefix}.{k}"]  # noqa: E731
    head = [g("k1"), g("k2"), g("k3"), g("theta"),
            1.0 if g("u2_form") == "eq16" else 0.0,
            1.0 if g("transform") == "exact" else 0.0,
            1.0 if g("on_breach") == "clip" else 0.0,
            g("clip_margin")]
    for i in (1, 2, 3):
        head.extend(g(f"ppf{i}"))
    head.append(g("u_max") or 0.0)
    return np.array(head, dtype=float)


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def _saturate(force, u_max):
    """``force`` limited to ``[-u_max, u_max]`` (``u_max = 0``: no limit); a NaN
    (a breached funnel) stays NaN so that the breach is still seen."""
    if u_max > 0.0 and force == force:
        return min(max(force, -u_max), u_max)
    return force


@jit
def _funnel_xi(t, e, p, i):
    """Normalised error of funnel ``i`` (0-based) and its bounds."""
    b = C_PPF + _PPF_LEN * i
    ru = performance(t, p[b], p[b + 1], p[b + 2])
    rl = performance(t, p[b + 3], p[b + 4], p[b + 5])
    return normalized_error(e, ru, rl), p[b + 6], p[b + 7]


@jit
def _step(t, e, p, i):
    """``(xi, eps)`` of step ``i``; clipped inside the funnel if asked to."""
    xi, dl, du = _funnel_xi(t, e, p, i)
    if p[C_CLIP] != 0.0:
        m = 1.0 - p[C_MARGIN]
        xi = min(max(xi, -dl * m), du * m)
    return xi, transform(xi, dl, du, p[C_EXACT] != 0.0)


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def proposed_law(t, u, p):
    """Eq. (13)-(18) as a tuple of scalars (the kernel of :func:`proposed_output`).

    Returns ``(u, u1, u2, e1, e2, e3, xi1, xi2, xi3, eps1, eps2, eps3)`` for
    the measurements ``u = [x1, x2, x3, x4, y1, y2]``.
    """
    theta = p[C_THETA]
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    e1 = z1 - u[4]
    xi1, eps1 = _step(t, e1, p, 0)
    u1 = -p[C_K1] * eps1
    e2 = z2 - u[5] - u1
    xi2, eps2 = _step(t, e2, p, 1)
    u2 = -p[C_K2] * eps2
    if p[C_U2_EQ16] != 0.0:
        u2 = u2 / theta
    e3 = u[1] - u2
    xi3, eps3 = _step(t, e3, p, 2)
    force = _saturate(-p[C_K3] * eps3 / theta, p[C_UMAX])
    return force, u1, u2, e1, e2, e3, xi1, xi2, xi3, eps1, eps2, eps3


@jit
def proposed_output(t, x, u, p):
    """Control force and intermediate signals of eq. (13)-(18).

    Parameters
    ----------
    t : float
        Time [s] (the funnels depend on it).
    x : ndarray, shape (0,)
        No states.
    u : ndarray, shape (6,)
        ``[x1, x2, x3, x4, y1, y2]``.
    p : ndarray
        Packed parameters (:func:`pack_proposed`).

    Returns
    -------
    ndarray, shape (12,)
        :data:`PROPOSED_OUTPUTS`; NaN from the first step whose
        :math:`\\xi` is outside its funnel (unless clipping).
    """
    r = proposed_law(t, u, p)
    y = np.empty(12)
    for i in range(12):
        y[i] = r[i]
    return y


@jit
def _wall_ratio(xi, dl, du):
    """:math:`\\xi/\\delta_U` for positive and :math:`-\\xi/\\delta_L` for negative
    :math:`\\xi` (a breach is >= 1); NaN (a step after a breached one) is inf."""
    r = xi / du if xi >= 0 else -xi / dl
    return math.inf if math.isnan(r) else r


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def proposed_xi(t, u, p):
    """Unclipped ``(xi1, xi2, xi3)`` relative to their bounds, for breach checks.

    Returns the tuple ``(r_1, r_2, r_3)`` with ``r_i = xi_i / delta_U`` for
    positive and ``xi_i / delta_L`` for negative :math:`\\xi_i`, so that a
    breach is ``r_i >= 1``; a step after a breached one is inf.
    """
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    exact = p[C_EXACT] != 0.0
    xi1, dl, du = _funnel_xi(t, z1 - u[4], p, 0)
    r1 = _wall_ratio(xi1, dl, du)
    u1 = -p[C_K1] * transform(xi1, dl, du, exact)
    xi2, dl, du = _funnel_xi(t, z2 - u[5] - u1, p, 1)
    r2 = _wall_ratio(xi2, dl, du)
    u2 = -p[C_K2] * transform(xi2, dl, du, exact)
    if p[C_U2_EQ16] != 0.0:
        u2 = u2 / p[C_THETA]
    xi3, dl, du = _funnel_xi(t, u[1] - u2, p, 2)
    return r1, r2, _wall_ratio(xi3, dl, du)


def proposed_block(params: ControllerParams | None = None, theta: float = 1 / 240.0,
                   name: str = "controller") -> control.NonlinearIOSystem:
    """The approximation-free controller as a static :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    params : ControllerParams, optional
        Default: the random-road set of Sec. 4.1.
    theta : float
        :math:`\\theta = 1/m_s` used by eq. (16) and (18).
    name : str
        System name and parameter-key prefix.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs :data:`CONTROLLER_INPUTS`, outputs :data:`PROPOSED_OUTPUTS`,
        no states.

    Examples
    --------
    >>> from ppfctl.blocks.controllers.proposed import proposed_block
    >>> c = proposed_block()
    >>> abs(float(c.output(0.0, [], [0, 0, 0, 0, 0, 0])[0]))   # zero error, zero force
    0.0
    """
    params = ControllerParams() if params is None else params

    return make_block(None, proposed_output, lambda prm: pack_proposed(prm, name),
                      name=name, inputs=CONTROLLER_INPUTS, outputs=PROPOSED_OUTPUTS,
                      params=proposed_params(params, theta, name))


@jit
def passive_output(t, x, u, p):
    """Passive suspension: no actuator force, ``u = 0``."""
    y = np.zeros(1)
    return y


def passive_block(name: str = "controller") -> control.NonlinearIOSystem:
    """The passive suspension (u = 0) as a static block with output ``u``."""
    def outfcn(t, x, u, prm):
        return passive_output(float(t), np.zeros(0), np.zeros(0), np.zeros(0))

    return control.NonlinearIOSystem(None, outfcn, inputs=0, outputs=PASSIVE_OUTPUTS, name=name)


# --------------------------------------------------------------------------
# Fuzzy adaptive comparator, eq. (38)-(39) (ref. [31]), and FAC with PPF,
# eq. (42)-(46)
# --------------------------------------------------------------------------
FAC_OUTPUTS = ("u", "e1", "e2", "fls")
#: Outputs of the FAC with PPF: s1, s2 of eq. (45) and the normalised error.
FAC_PPF_OUTPUTS = ("u", "s1", "s2", "fls", "xi1")
# packed: lambda1, lambda2, theta, n_sets, range_z1, range_z2, width, gamma, sigma,
# the FLS inputs (0: x_s1, x_s2; 1: z1, z2), then the PPF of eq. (42) (flag, clip, clip margin, and the 8 funnel numbers of
# the proposed controller's layout: rhoU0, rhoUinf, lU, rhoL0, rhoLinf, lL, dL, dU),
# then the force limit (0: none)
F_L1, F_L2, F_THETA, F_N, F_R1, F_R2, F_W, F_GAMMA, F_SIGMA = range(9)
F_INPUTS, F_PPF_ON, F_CLIP, F_MARGIN, F_RHO = 9, 10, 11, 12, 13
F_UMAX = F_RHO + _PPF_LEN
#: FLS input choices of :class:`~ppfctl.params.model.FACParams` (packed codes).
FLS_INPUTS = {"tracking": 0.0, "suspension": 1.0}
_F_LEN = F_UMAX + 1


def fac_params(p, theta: float, prefix: str = "fac", ppf=None,
               on_breach: str = "stop", clip_margin: float = 1e-6,
               u_max: float | None = None) -> dict:
    """Block parameters of the fuzzy adaptive comparator (:class:`~ppfctl.params.model.FACParams`).

    Parameters
    ----------
    p : FACParams
        Gains and the fuzzy logic system.
    theta : float
        :math:`1/m_s` the controller uses.
    prefix : str
        Key prefix.
    ppf : PPF, optional
        The funnel of eq. (42) on :math:`x_{s1}`; given, the block is the FAC
        with PPF of eq. (45)-(46).
    on_breach, clip_margin :
        As :class:`~ppfctl.params.model.ControllerParams` (with `ppf` only).
    u_max : float, optional
        Force limit [N] (``controller.u_max``); None: none.
    """
    out = {f"{prefix}.lambda1": p.lambda1, f"{prefix}.lambda2": p.lambda2,
           f"{prefix}.theta": theta, f"{prefix}.n_sets": p.n_sets,
           f"{prefix}.range_z1": p.range_z1, f"{prefix}.range_z2": p.range_z2,
           f"{prefix}.width": p.width, f"{prefix}.gamma": p.gamma,
           f"{prefix}.sigma": p.sigma, f"{prefix}.fls_inputs": p.fls_inputs,
           f"{prefix}.u_max": u_max}
    if ppf is not None:
        out |= {f"{prefix}.ppf": ppf.upper() + ppf.lower() + (ppf.delta_L, ppf.delta_U),
                f"{prefix}.on_breach": on_breach, f"{prefix}.clip_margin": clip_margin}
    return out


def pack_fac(params: Mapping, prefix: str = "fac") -> np.ndarray:
    """Packed parameter vector of the FAC (with its PPF when the keys hold one)."""
    keys = ("lambda1", "lambda2", "theta", "n_sets", "range_z1", "range_z2", "width",
            "gamma", "sigma")
    p = np.zeros(_F_LEN)
    p[:F_INPUTS] = [params[f"{prefix}.{k}"] for k in keys]
    p[F_INPUTS] = FLS_INPUTS[params[f"{prefix}.fls_inputs"]]
    p[F_UMAX] = params[f"{prefix}.u_max"] or 0.0
    if f"{prefix}.ppf" in params:
        p[F_PPF_ON] = 1.0
        p[F_CLIP] = 1.0 if params[f"{prefix}.on_breach"] == "clip" else 0.0
        p[F_MARGIN] = params[f"{prefix}.clip_margin"]
        p[F_RHO:F_UMAX] = params[f"{prefix}.ppf"]
    return p


def fac_nstates(n_sets: int) -> int:
    """Number of adaptive weights (one per rule)."""
    return int(n_sets) ** 2


@jit
def fac_basis(xs1, xs2, p, phi):
    """Fuzzy basis functions into ``phi`` (a partition of unity over the rules).

    Gaussian memberships :math:`\\mu_i(x) = \\exp(-((x - c_i)/s)^2)`, product
    inference and centre-average defuzzification:
    :math:`\\phi_{ij} = \\mu_i(x_{s1})\\mu_j(x_{s2}) / \\sum_{kl}\\mu_k\\mu_l`.
    """
    n = int(p[F_N])
    d1 = 2.0 * p[F_R1] / (n - 1)
    d2 = 2.0 * p[F_R2] / (n - 1)
    total = 0.0
    for i in range(n):
        a = (xs1 - (-p[F_R1] + i * d1)) / (p[F_W] * d1)
        mi = math.exp(-a * a)
        for j in range(n):
            b = (xs2 - (-p[F_R2] + j * d2)) / (p[F_W] * d2)
            v = mi * math.exp(-b * b)
            phi[i * n + j] = v
            total += v
    if total > 0.0:
        for k in range(n * n):
            phi[k] /= total
    else:  # far outside every set: the nearest rule takes all
        i = min(max(int(round((xs1 + p[F_R1]) / d1)), 0), n - 1)
        j = min(max(int(round((xs2 + p[F_R2]) / d2)), 0), n - 1)
        phi[i * n + j] = 1.0


@jit
def fac_funnel(t, xs1, xs2, p):
    """The PPF coordinates of eq. (42)-(44): ``(xi, eps_s1, eps_s2, r)``.

    :math:`\\xi` is the normalised :math:`x_{s1}` (Remark 1's form, so an
    asymmetric funnel is honoured; :math:`x_{s1}/\\rho` when symmetric),
    :math:`\\varepsilon_{s1} = \\ln((a+\\xi)/(b-\\xi))` (eq. 42),
    :math:`\\varepsilon_{s2} = \\dot\\varepsilon_{s1}` (eq. 43) and
    :math:`r = \\partial\\varepsilon_{s2}/\\partial\\dot x_{s2}`, the factor of
    :math:`\\theta u` in eq. (44). NaN beyond the funnel unless clipping.
    """
    b = F_RHO
    ru = performance(t, p[b], p[b + 1], p[b + 2])
    rl = performance(t, p[b + 3], p[b + 4], p[b + 5])
    ru_dot = performance_dot(t, p[b], p[b + 1], p[b + 2])
    rl_dot = performance_dot(t, p[b + 3], p[b + 4], p[b + 5])
    dl, du = p[b + 6], p[b + 7]
    xi = normalized_error(xs1, ru, rl)
    if p[F_CLIP] != 0.0:
        m = 1.0 - p[F_MARGIN]
        xi = min(max(xi, -dl * m), du * m)
    xi_dot = normalized_error_dot(xs1, xs2, ru, rl, ru_dot, rl_dot)
    d = transform_derivative(xi, dl, du, False)
    return xi, transform(xi, dl, du, False), d * xi_dot, d / (0.5 * (ru + rl))


@jit
def fac_law(t, u, w, p, phi):
    """Eq. (38), or eq. (45) with the PPF: ``(force, e1, e2, w.phi, xi)``; ``phi``
    receives the basis.

    FAC: :math:`e_1 = x_{s1}`, :math:`e_2 = x_{s2} - \\alpha_1`,
    :math:`\\alpha_1 = -\\lambda_1 e_1`,
    :math:`u = (-\\lambda_2 e_2 - e_1 - \\hat w^T\\phi + \\dot\\alpha_1)/\\theta` with
    :math:`\\dot\\alpha_1 = -\\lambda_1 x_{s2}`; ``xi`` is 0.

    FAC with PPF (:func:`fac_funnel`): :math:`s_1 = \\varepsilon_{s1}`,
    :math:`s_2 = \\varepsilon_{s2} - \\alpha_2`, :math:`\\alpha_2 = -\\gamma_1 s_1`,
    :math:`u = (-\\gamma_2 s_2 - s_1 - \\hat w^T\\phi + \\dot\\alpha_2)/(r\\theta)` with
    :math:`\\dot\\alpha_2 = -\\gamma_1\\varepsilon_{s2}`; :math:`\\gamma_{1,2}` are
    ``lambda1, lambda2`` and ``(e1, e2)`` carry :math:`(s_1, s_2)`. The FLS
    inputs are :math:`(x_{s1}, x_{s2})` or the suspension's :math:`(z_1, z_2)`
    (``fls_inputs``), in both. The force is saturated at ``u_max`` when one
    is packed (a NaN beyond the funnel stays NaN).
    """
    z1 = u[0] - u[2]
    z2 = u[1] - u[3]
    xs1 = z1 - u[4]
    xs2 = z2 - u[5]
    if p[F_INPUTS] == 0.0:
        fac_basis(xs1, xs2, p, phi)
    else:
        fac_basis(z1, z2, p, phi)
    wphi = 0.0
    for k in range(phi.size):
        wphi += w[k] * phi[k]
    if p[F_PPF_ON] == 0.0:
        e1 = xs1
        e2 = xs2 + p[F_L1] * xs1
        force = (-p[F_L2] * e2 - e1 - wphi - p[F_L1] * xs2) / p[F_THETA]
        return _saturate(force, p[F_UMAX]), e1, e2, wphi, 0.0
    xi, s1, eps2, r = fac_funnel(t, xs1, xs2, p)
    s2 = eps2 + p[F_L1] * s1
    force = (-p[F_L2] * s2 - s1 - wphi - p[F_L1] * eps2) / (r * p[F_THETA])
    return _saturate(force, p[F_UMAX]), s1, s2, wphi, xi


@jit
def fac_update_into(dw, t, w, u, p, phi):
    """Adaptive law, :math:`\\dot{\\hat w} = \\gamma(e_2\\phi - \\sigma\\hat w)`
    (eq. 39, sign fixed), or with :math:`s_2` for :math:`e_2` (eq. 46, sign fixed)."""
    e2 = fac_law(t, u, w, p, phi)[2]
    for k in range(w.size):
        dw[k] = p[F_GAMMA] * (e2 * phi[k] - p[F_SIGMA] * w[k])


@jit
def fac_update(t, x, u, p):
    """State derivative of the FAC block (its weights ``x``)."""
    phi = np.empty(x.size)
    dw = np.empty(x.size)
    fac_update_into(dw, t, x, u, p, phi)
    return dw


@jit
def fac_output(t, x, u, p):
    """Outputs :data:`FAC_OUTPUTS`, or :data:`FAC_PPF_OUTPUTS` with the PPF."""
    phi = np.empty(x.size)
    r = fac_law(t, u, x, p, phi)
    n = 5 if p[F_PPF_ON] != 0.0 else 4
    y = np.empty(n)
    for i in range(n):
        y[i] = r[i]
    return y


def fac_block(params=None, theta: float = 1 / 240.0, name: str = "controller",
              prefix: str = "fac", ppf=None, on_breach: str = "stop",
              clip_margin: float = 1e-6, u_max: float | None = None
              ) -> control.NonlinearIOSystem:
    """The fuzzy adaptive comparator as a :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    params : FACParams, optional
        Gains and fuzzy logic system (default :class:`~ppfctl.params.model.FACParams`).
    theta : float
        :math:`1/m_s` the controller uses.
    name, prefix : str
        System name and parameter-key prefix (``fac.*``).
    ppf : PPF, optional
        With a funnel on :math:`x_{s1}`, the FAC with PPF of eq. (42)-(46).
    on_breach, clip_margin :
        Breach handling of the PPF (:class:`~ppfctl.params.model.ControllerParams`).
    u_max : float, optional
        Force limit [N]; None: none.

    Returns
    -------
    control.NonlinearIOSystem
        States: the rule weights ``w0 .. w{n^2-1}``; inputs
        :data:`CONTROLLER_INPUTS`; outputs :data:`FAC_OUTPUTS` (with `ppf`:
        :data:`FAC_PPF_OUTPUTS`).

    Examples
    --------
    >>> from ppfctl.blocks.controllers.proposed import fac_block
    >>> from ppfctl.params.model import PPF
    >>> fac_block().nstates, fac_block(ppf=PPF(0.1, 0.01, 5.0)).output_labels[-1]
    (25, 'xi1')
    """
    from ...params.model import FACParams

    params = FACParams() if params is None else params
    n = fac_nstates(params.n_sets)
    return make_block(fac_update, fac_output, lambda prm: pack_fac(prm, prefix),
                      name=name, inputs=CONTROLLER_INPUTS,
                      outputs=FAC_OUTPUTS if ppf is None else FAC_PPF_OUTPUTS,
                      states=tuple(f"w{k}" for k in range(n)),
                      params=fac_params(params, theta, prefix, ppf, on_breach, clip_margin,
                                        u_max))


# --------------------------------------------------------------------------
# Sampled-data controller: the held command through a first-order actuator
# --------------------------------------------------------------------------
HELD_OUTPUTS = ("u",)
# packed: sample instant t_k, held command u_k, force F_k at t_k, lag rate 2 pi f_a
# (0: no lag)
H_T0, H_U, H_F0, H_RATE = range(4)
_HELD_KEYS = ("t0", "u_cmd", "f0", "lag_rate")


def held_params(t0: float = 0.0, u: float = 0.0, f0: float = 0.0,
                lag_hz: float | None = None, prefix: str = "controller") -> dict:
    """Block parameters of the held command of one sample interval.

    Parameters
    ----------
    t0 : float
        Sample instant :math:`t_k` [s].
    u : float
        Command :math:`u_k` computed at :math:`t_k` and held [N].
    f0 : float
        Applied force :math:`F(t_k)` [N] (the lag's state at the sample).
    lag_hz : float or None
        Actuator bandwidth :math:`f_a` [Hz]; None: the force is the command.
    prefix : str
        Key prefix (the block's name).
    """
    rate = 0.0 if lag_hz is None else 2.0 * math.pi * lag_hz
    return unpack_held(np.array([t0, u, f0, rate]), prefix)


def pack_held(params: Mapping, prefix: str = "controller") -> np.ndarray:
    """Packed vector ``[t_k, u_k, F_k, 2 pi f_a]`` of :func:`held_force`."""
    return np.array([params[f"{prefix}.{k}"] for k in _HELD_KEYS], dtype=float)


def unpack_held(p: np.ndarray, prefix: str = "controller") -> dict:
    """Block parameters of a packed held command (inverse of :func:`pack_held`)."""
    return {f"{prefix}.{k}": float(v) for k, v in zip(_HELD_KEYS, p)}


@jit(inline=True)  # on the engine's per-step path (see ppfctl.jit)
def held_force(t, p):
    """Applied force on a sample interval: the zero-order-held command through
    the first-order lag :math:`\\dot F = 2\\pi f_a (u_k - F)`.

    The lag is solved exactly,
    :math:`F(t) = u_k + (F_k - u_k) e^{-2\\pi f_a (t - t_k)}`, so it adds
    no state and no stiffness to the integrated loop; without a lag (rate 0)
    :math:`F = u_k`. ``p`` is :func:`pack_held`'s vector.
    """
    t0, u, f0, rate = p[H_T0], p[H_U], p[H_F0], p[H_RATE]  # read before the branch
    if rate <= 0.0:
        return u
    return u + (f0 - u) * math.exp(-rate * (t - t0))


@jit
def held_output(t, x, u, p):
    """Output ``u`` (the applied force) of the held-command block."""
    y = np.empty(1)
    y[0] = held_force(t, p)
    return y


def held_block(name: str = "controller", **held) -> control.NonlinearIOSystem:
    """The held command of a sampled-data controller as a static block of time.

    A sampled run changes its parameters (:func:`held_params`) at every
    sample; in between it is a known function of time, like a road block.

    Parameters
    ----------
    name : str
        System name and parameter-key prefix.
    **held
        Initial :func:`held_params` (``t0``, ``u``, ``f0``, ``lag_hz``).

    Returns
    -------
    control.NonlinearIOSystem
        No inputs or states; output :data:`HELD_OUTPUTS`.

    Examples
    --------
    >>> from ppfctl.blocks.controllers.proposed import held_block
    >>> b = held_block(u=100.0, lag_hz=10.0)
    >>> round(float(b.output(0.1, [], [])[0]), 3)        # 100 (1 - e^{-2 pi})
    99.813
    """
    return make_block(None, held_output, lambda prm: pack_held(prm, name), name=name,
                      inputs=0, outputs=HELD_OUTPUTS, params=held_params(prefix=name, **held))
