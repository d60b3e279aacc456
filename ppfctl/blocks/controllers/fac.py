"""The fuzzy adaptive comparators: the FAC of eq. (38)-(39) and the FAC with
PPF of eq. (42)-(46), which shares its fuzzy logic system and adaptation and
adds the proposed controller's first funnel.
"""
from __future__ import annotations

import math
from typing import Mapping

import control
import numpy as np

from ...jit import jit
from ..nlsys import make_block
from ..ppf import (normalized_error, normalized_error_dot, performance, performance_dot,
                   transform, transform_derivative)
from ..signals import CONTROLLER_INPUTS
from ..packing import PackedLayout
from .common import _DL, _DU, _LL, _LU, _PPF_LEN, _RL0, _RLINF, _RU0, _RUINF, saturate
from ..signals import FAC_OUTPUTS, FAC_PPF_OUTPUTS

__all__ = ["FAC", "fac_params", "pack_fac", "fac_nstates", "fac_basis", "fac_funnel", "fac_law",
           "fac_update", "fac_output", "fac_block"]


# --------------------------------------------------------------------------
# Fuzzy adaptive comparator, eq. (38)-(39) (ref. [31]), and FAC with PPF,
# eq. (42)-(46)
# --------------------------------------------------------------------------
#: FLS input choices of :class:`~ppfctl.params.model.FACParams` (packed codes).
FLS_INPUTS = {"tracking": 0.0, "suspension": 1.0}
#: The FAC's keys ``<prefix>.<key>``, in packed order: gains, the fuzzy logic
#: system and its inputs (``FLS_INPUTS``), the force limit (None: 0,
#: none), then the PPF of eq. (42) that only the FAC with PPF has (the funnel's
#: eight numbers, ``on_breach``: 1 for ``"clip"``, the clip margin; zeros
#: without), and derived from them ``ppf_on``, 1 when the funnel is there.
FAC = PackedLayout(("lambda1", "lambda2", "theta", "n_sets", "range_z1", "range_z2", "width",
                    "gamma", "sigma", "fls_inputs", "u_max", "ppf", "on_breach", "clip_margin"),
                   widths={"ppf": _PPF_LEN}, derived=("ppf_on",),
                   optional=("ppf", "on_breach", "clip_margin"))
(F_L1, F_L2, F_THETA, F_N, F_R1, F_R2, F_W, F_GAMMA, F_SIGMA, F_INPUTS, F_UMAX, F_RHO,
 F_CLIP, F_MARGIN, F_PPF_ON) = (FAC.offset(k) for k in FAC.labels)
_CODES = {"fls_inputs": FLS_INPUTS.__getitem__, "u_max": lambda v: v or 0.0,
          "on_breach": lambda v: 1.0 if v == "clip" else 0.0}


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
    values = {k: getattr(p, k) for k in FAC.keys[:10] if k != "theta"}
    values |= {"theta": theta, "u_max": u_max}
    if ppf is not None:
        values |= {"ppf": ppf.upper() + ppf.lower() + (ppf.delta_L, ppf.delta_U),
                   "on_breach": on_breach, "clip_margin": clip_margin}
    return FAC.keyed(prefix, values)


def pack_fac(params: Mapping, prefix: str = "fac") -> np.ndarray:
    """Packed parameter vector (:data:`FAC`) of the FAC (with its PPF when the keys hold one)."""
    return FAC.pack(params, prefix, codes=_CODES,
                    derived={"ppf_on": 1.0 if f"{prefix}.ppf" in params else 0.0})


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
    ru = performance(t, p[b + _RU0], p[b + _RUINF], p[b + _LU])
    rl = performance(t, p[b + _RL0], p[b + _RLINF], p[b + _LL])
    ru_dot = performance_dot(t, p[b + _RU0], p[b + _RUINF], p[b + _LU])
    rl_dot = performance_dot(t, p[b + _RL0], p[b + _RLINF], p[b + _LL])
    dl, du = p[b + _DL], p[b + _DU]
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
        return saturate(force, p[F_UMAX]), e1, e2, wphi, 0.0
    xi, s1, eps2, r = fac_funnel(t, xs1, xs2, p)
    s2 = eps2 + p[F_L1] * s1
    force = (-p[F_L2] * s2 - s1 - wphi - p[F_L1] * eps2) / (r * p[F_THETA])
    return saturate(force, p[F_UMAX]), s1, s2, wphi, xi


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
    """Outputs :data:`~ppfctl.blocks.signals.FAC_OUTPUTS`, or :data:`~ppfctl.blocks.signals.FAC_PPF_OUTPUTS` with the PPF."""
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
        :data:`~ppfctl.blocks.signals.CONTROLLER_INPUTS`; outputs :data:`~ppfctl.blocks.signals.FAC_OUTPUTS` (with `ppf`:
        :data:`~ppfctl.blocks.signals.FAC_PPF_OUTPUTS`).

    Examples
    --------
    >>> from ppfctl.blocks.controllers.fac import fac_block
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
