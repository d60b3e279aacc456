"""The Rosenbrock 2(3) pair of Shampine & Reichelt (MATLAB's ``ode23s``),
L-stable and linearly implicit, with the step contract of
:mod:`ppfctl.engine.contract`.
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import jit
from .common import _finite, _jacobian_into, _rms_norm
from .rhs import _rhs_new, _work_len


@jit
def _ros23_step(t, X, f0, h, omega, kinds, pp, pr, pc, pw, pd, rtol, atol, t_lo, full):
    """One ode23s step; returns (X_new, f_new, err_norm)."""
    n = X.size
    d = 1.0 / (2.0 + math.sqrt(2.0))
    e32 = 6.0 + math.sqrt(2.0)
    J = np.empty((n, n))
    _jacobian_into(J, t, X, f0, omega, kinds, pp, pr, pc, pw, pd,
                   np.empty(_work_len(n, kinds, pc)), full, np.empty(n), np.empty(n), atol,
                   rtol)
    # time derivative by a one-sided difference that stays inside the interval
    dt = 1e-8 * max(abs(t), 1.0)
    if t - dt < t_lo:
        fT = (_rhs_new(t + dt, X, omega, kinds, pp, pr, pc, pw, pd, full) - f0) / dt
    else:
        fT = (f0 - _rhs_new(t - dt, X, omega, kinds, pp, pr, pc, pw, pd, full)) / dt
    # np.linalg.solve raises on NaN; a trial stage outside a funnel is a rejected step
    if not (_finite(J.ravel()) and _finite(fT)):
        return X, f0, math.inf
    W = np.eye(n) - h * d * J
    k1 = np.linalg.solve(W, f0 + h * d * fT)
    f1 = _rhs_new(t + 0.5 * h, X + 0.5 * h * k1, omega, kinds, pp, pr, pc, pw, pd, full)
    if not _finite(f1):
        return X, f0, math.inf
    k2 = np.linalg.solve(W, f1 - k1) + k1
    Xn = X + h * k2
    f2 = _rhs_new(t + h, Xn, omega, kinds, pp, pr, pc, pw, pd, full)
    if not _finite(f2):
        return X, f0, math.inf
    k3 = np.linalg.solve(W, f2 - e32 * (k2 - f1) - 2.0 * (k1 - f0) + h * d * fT)
    err = (h / 6.0) * (k1 - 2.0 * k2 + k3)
    return Xn, f2, _rms_norm(err, X, Xn, rtol, atol)
