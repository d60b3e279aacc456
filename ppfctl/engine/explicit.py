"""The explicit methods: Dormand-Prince 5(4) with its dense output (cubic
Hermite), and the fixed-step rk4 and Euler, with the step contract of
:mod:`ppfctl.engine.contract`.
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import jit
from .rhs import _rhs_new, rhs_into


_DP_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]])
_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_DP_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525,
                  -1 / 40])


@jit
def _dopri5_step(t, X, f, h, Xn, fn, K, ks, omega, kinds, pp, pr, pc, pw, pd, work, full,
                 rtol, atol):
    """One Dormand-Prince 5(4) step (FSAL) from ``(t, X)`` with ``f = f(t, X)``.

    Writes the new state and its derivative into ``Xn`` and ``fn``; ``K``
    (7 x n) holds the stage slopes and ``ks`` is a work vector. Returns the
    error norm.
    """
    n = X.size
    for j in range(n):
        K[0, j] = f[j]
    for s in range(1, 7):
        for j in range(n):
            acc = 0.0
            for m in range(s):
                acc += _DP_A[s, m] * K[m, j]
            Xn[j] = X[j] + h * acc
        rhs_into(ks, t + _DP_C[s] * h, Xn, omega, kinds, pp, pr, pc, pw, pd, work, full)
        for j in range(n):
            K[s, j] = ks[j]
    # stage 7 was evaluated at the new solution (FSAL): Xn is the new state
    s2 = 0.0
    for j in range(n):
        fn[j] = K[6, j]
        acc = 0.0
        for m in range(7):
            acc += _DP_E[m] * K[m, j]
        sc = atol + rtol * max(abs(X[j]), abs(Xn[j]))
        s2 += (h * acc / sc) ** 2
    return math.sqrt(s2 / n)


@jit
def _hermite_into(out, t0, x0, f0, t1, x1, f1, t):
    """Cubic Hermite interpolation between two accepted steps (dense output)."""
    h = t1 - t0
    s = (t - t0) / h
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2 * h
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1) * h
    for j in range(out.size):
        out[j] = h00 * x0[j] + h10 * f0[j] + h01 * x1[j] + h11 * f1[j]


@jit
def _fixed_step(method, t, X, h, omega, kinds, pp, pr, pc, pw, pd, full):
    a = (omega, kinds, pp, pr, pc, pw, pd, full)
    k1 = _rhs_new(t, X, *a)
    if method == 3:
        return X + h * k1
    k2 = _rhs_new(t + h / 2, X + (h / 2) * k1, *a)
    k3 = _rhs_new(t + h / 2, X + (h / 2) * k2, *a)
    k4 = _rhs_new(t + h, X + h * k3, *a)
    return X + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
