"""Prescribed performance functions and error transformations (Sec. 3.1).

Scalar functions (compiled with numba when available) used inside the
controller blocks, and :class:`PrescribedPerformance`, an array-friendly view of
one :class:`~ppfctl.params.model.PPF` for analysis and plotting.

The transformation of eq. (12) as printed is
:math:`\\varepsilon = \\ln((\\delta_L+\\xi)/(\\delta_U-\\xi))`; the exact inverse of
eq. (11) is half of it (:doc:`reading 7 </readings>`; errata ``eq12``). Both are available: ``exact=False`` is the
printed form.
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import jit
from ..params.model import PPF

__all__ = [
    "performance", "performance_dot", "normalized_error", "normalized_error_dot",
    "transform", "transform_derivative", "S", "PrescribedPerformance",
]


@jit
def performance(t: float, rho0: float, rho_inf: float, l: float) -> float:
    """:math:`\\rho(t) = (\\rho_0 - \\rho_\\infty) e^{-l t} + \\rho_\\infty` (Sec. 3.1)."""
    return (rho0 - rho_inf) * math.exp(-l * t) + rho_inf


@jit
def performance_dot(t: float, rho0: float, rho_inf: float, l: float) -> float:
    """:math:`\\dot\\rho(t) = -l(\\rho_0 - \\rho_\\infty) e^{-l t}`."""
    return -l * (rho0 - rho_inf) * math.exp(-l * t)


@jit
def normalized_error(e: float, rho_u: float, rho_l: float) -> float:
    """:math:`\\xi` of Remark 1; equals :math:`e/\\rho` when ``rho_u == rho_l``.

    :math:`\\xi = (e - (\\rho_U - \\rho_L)/2) / ((\\rho_U + \\rho_L)/2)`, so that
    :math:`-1 < \\xi < 1` is :math:`-\\rho_L < e < \\rho_U`.
    """
    return (e - 0.5 * (rho_u - rho_l)) / (0.5 * (rho_u + rho_l))


@jit
def normalized_error_dot(e: float, e_dot: float, rho_u: float, rho_l: float,
                         rho_u_dot: float, rho_l_dot: float) -> float:
    """Time derivative of :func:`normalized_error` (used by eq. 19-21)."""
    c = 0.5 * (rho_u - rho_l)
    s = 0.5 * (rho_u + rho_l)
    c_dot = 0.5 * (rho_u_dot - rho_l_dot)
    s_dot = 0.5 * (rho_u_dot + rho_l_dot)
    return ((e_dot - c_dot) * s - (e - c) * s_dot) / (s * s)


@jit
def transform(xi: float, delta_l: float, delta_u: float, exact: bool) -> float:
    """Transformed error :math:`\\varepsilon(\\xi)`, eq. (12).

    Returns NaN outside :math:`(-\\delta_L, \\delta_U)` -- the callers detect the
    breach; nothing is raised inside compiled code.
    """
    if not (-delta_l < xi < delta_u):
        return math.nan
    eps = math.log((delta_l + xi) / (delta_u - xi))
    return 0.5 * eps if exact else eps


@jit
def transform_derivative(xi: float, delta_l: float, delta_u: float,
                         exact: bool) -> float:
    """:math:`d\\varepsilon/d\\xi = (\\delta_L+\\delta_U)/((\\delta_L+\\xi)(\\delta_U-\\xi))` (eq. 24)."""
    if not (-delta_l < xi < delta_u):
        return math.nan
    d = (delta_l + delta_u) / ((delta_l + xi) * (delta_u - xi))
    return 0.5 * d if exact else d


@jit
def S(eps: float, delta_l: float, delta_u: float) -> float:
    """:math:`S(\\varepsilon) = (\\delta_U e^{\\varepsilon} - \\delta_L e^{-\\varepsilon})/(e^{\\varepsilon}+e^{-\\varepsilon})`, eq. (11).

    With ``exact=True``, ``S(transform(xi)) == xi``; with the printed eq. (12),
    ``S(transform(xi) / 2) == xi``.
    """
    # tanh form avoids overflow for large |eps|
    th = math.tanh(eps)
    return 0.5 * (delta_u - delta_l) + 0.5 * (delta_u + delta_l) * th


class PrescribedPerformance:
    """Vectorised view of a funnel (:class:`~ppfctl.params.model.PPF`).

    Parameters
    ----------
    ppf : PPF
        The funnel parameters.
    exact : bool, optional
        Use the exact inverse of eq. (11) instead of eq. (12) as printed.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.params.model import PPF
    >>> from ppfctl.blocks.ppf import PrescribedPerformance
    >>> f = PrescribedPerformance(PPF(0.55, 0.1, 15.0))
    >>> float(f.rho(0.0)), float(f.rho(np.inf))
    (0.55, 0.1)
    >>> lo, hi = f.bounds(0.0)
    >>> float(lo), float(hi)
    (-0.55, 0.55)
    """

    def __init__(self, ppf: PPF, exact: bool = False) -> None:
        self.ppf = ppf
        self.exact = bool(exact)

    def rho(self, t):
        """Upper performance function :math:`\\rho_U(t)` (= :math:`\\rho(t)`)."""
        r0, ri, l = self.ppf.upper()
        return (r0 - ri) * np.exp(-l * np.asarray(t, dtype=float)) + ri

    def rho_lower(self, t):
        """Lower performance function :math:`\\rho_L(t)` (Remark 1)."""
        r0, ri, l = self.ppf.lower()
        return (r0 - ri) * np.exp(-l * np.asarray(t, dtype=float)) + ri

    def rho_dot(self, t):
        """:math:`\\dot\\rho_U(t)`."""
        r0, ri, l = self.ppf.upper()
        return -l * (r0 - ri) * np.exp(-l * np.asarray(t, dtype=float))

    def bounds(self, t):
        """Error bounds ``(lower, upper)`` such that :math:`-\\delta_L<\\xi<\\delta_U`.

        For the symmetric funnel these are :math:`-\\delta_L\\rho` and
        :math:`\\delta_U\\rho` (eq. 10).
        """
        ru, rl = self.rho(t), self.rho_lower(t)
        c, s = 0.5 * (ru - rl), 0.5 * (ru + rl)
        return c - self.ppf.delta_L * s, c + self.ppf.delta_U * s

    def xi(self, t, e):
        """Normalised error :math:`\\xi(t)` for an error signal ``e``."""
        ru, rl = self.rho(t), self.rho_lower(t)
        return (np.asarray(e, dtype=float) - 0.5 * (ru - rl)) / (0.5 * (ru + rl))

    def epsilon(self, xi):
        """Transformed error; NaN outside the funnel."""
        xi = np.asarray(xi, dtype=float)
        dl, du = self.ppf.delta_L, self.ppf.delta_U
        with np.errstate(invalid="ignore", divide="ignore"):
            eps = np.log((dl + xi) / (du - xi))
        eps = np.where((xi > -dl) & (xi < du), eps, np.nan)
        return 0.5 * eps if self.exact else eps

    def margin(self, xi):
        """Distance of :math:`\\xi` to the nearer bound relative to that bound (0 on the wall)."""
        xi = np.asarray(xi, dtype=float)
        return np.minimum((self.ppf.delta_U - xi) / self.ppf.delta_U,
                          (xi + self.ppf.delta_L) / self.ppf.delta_L)
