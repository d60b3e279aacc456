"""Radau IIA of order 5 (Hairer & Wanner, RADAU5), in the form of SciPy's
``Radau``: simplified Newton iterations on the transformed collocation system,
one real and one complex LU of :math:`(\\mu/h) I - J`, Jacobian and LU reused
while Newton converges fast.
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import jit
from .common import _finite, _jacobian_into, _lu_factor, _lu_solve_into, _rms_norm
from .rhs import _rhs_call, rhs_into


# Radau IIA of order 5 (Hairer & Wanner, RADAU5), in the form of SciPy's
# ``Radau``: simplified Newton iterations on the transformed collocation
# system, one real and one complex LU of (mu/h) I - J, Jacobian and LU reused
# while Newton converges fast.
_S6 = 6.0 ** 0.5
_RC = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
_RE = np.array([-13.0 - 7.0 * _S6, -13.0 + 7.0 * _S6, -1.0]) / 3.0
_MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
_MU_COMPLEX = (3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0))
               - 0.5j * (3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0)))
_RT = np.array([
    [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
    [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
    [1.0, 1.0, 0.0]])
_RTI = np.array([
    [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
    [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
    [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
_RP = np.array([
    [13.0 / 3.0 + 7.0 * _S6 / 3.0, -23.0 / 3.0 - 22.0 * _S6 / 3.0, 10.0 / 3.0 + 5.0 * _S6],
    [13.0 / 3.0 - 7.0 * _S6 / 3.0, -23.0 / 3.0 + 22.0 * _S6 / 3.0, 10.0 / 3.0 - 5.0 * _S6],
    [1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0]])
_NEWTON_MAXITER = 6
# slots of the Radau state vector
_H_LU, _HAVE_LU, _CUR_JAC, _H_OLD, _ERR_OLD, _HAVE_SOL, _T_OLD, _H_PREV, _REJECTED = range(9)
# row blocks of the Radau work matrix: the predicted and the current
# collocation increments Z, their transform W = T^-1 Z, and the stage slopes F
_BZ0, _BZ, _BW, _BF = 0, 3, 6, 9


@jit
def _radau_newton(t, X, h, B, scale, tol, LUr, pivr, LUc, pivc, Xs, fs, fr, dr, fc, dc,
                  omega, kinds, pp, pr, pc, pw, pd, work, full):
    """Simplified Newton on the collocation system from ``Z0`` (rows of ``B``).

    Returns ``(converged, iterations, rate)``; the increments end in the
    ``Z`` rows of ``B``. ``Xs``, ``fs``, ``fr``, ``dr``, ``fc``, ``dc`` are
    work vectors.
    """
    n = X.size
    Mr = _MU_REAL / h
    Mc = _MU_COMPLEX / h
    for a in range(3):
        for j in range(n):
            B[_BW + a, j] = (_RTI[a, 0] * B[_BZ0, j] + _RTI[a, 1] * B[_BZ0 + 1, j]
                             + _RTI[a, 2] * B[_BZ0 + 2, j])
            B[_BZ + a, j] = B[_BZ0 + a, j]
    norm_old = -1.0
    rate = -1.0
    converged = False
    k = 0
    for k in range(_NEWTON_MAXITER):
        finite = True
        for i in range(3):
            for j in range(n):
                Xs[j] = X[j] + B[_BZ + i, j]
            rhs_into(fs, t + _RC[i] * h, Xs, omega, kinds, pp, pr, pc, pw, pd, work, full)
            for j in range(n):
                B[_BF + i, j] = fs[j]
            finite = finite and _finite(fs)
        if not finite:
            break
        for j in range(n):
            f0 = B[_BF, j]
            f1 = B[_BF + 1, j]
            f2 = B[_BF + 2, j]
            fr[j] = (f0 * _RTI[0, 0] + f1 * _RTI[0, 1] + f2 * _RTI[0, 2]) - Mr * B[_BW, j]
            fc[j] = ((f0 * _RTI[1, 0] + f1 * _RTI[1, 1] + f2 * _RTI[1, 2])
                     + 1j * (f0 * _RTI[2, 0] + f1 * _RTI[2, 1] + f2 * _RTI[2, 2])) \
                - Mc * (B[_BW + 1, j] + 1j * B[_BW + 2, j])
        _lu_solve_into(dr, LUr, pivr, fr)
        _lu_solve_into(dc, LUc, pivc, fc)
        s = 0.0
        for j in range(n):
            s += (dr[j] / scale[j]) ** 2
        for j in range(n):
            s += (dc[j].real / scale[j]) ** 2
        for j in range(n):
            s += (dc[j].imag / scale[j]) ** 2
        dnorm = math.sqrt(s / (3 * n))
        if norm_old >= 0.0:
            rate = dnorm / norm_old
        if rate >= 0.0 and (rate >= 1.0 or
                            rate ** (_NEWTON_MAXITER - k) / (1.0 - rate) * dnorm > tol):
            break
        for j in range(n):
            B[_BW, j] += dr[j]
            B[_BW + 1, j] += dc[j].real
            B[_BW + 2, j] += dc[j].imag
        for a in range(3):
            for j in range(n):
                B[_BZ + a, j] = (_RT[a, 0] * B[_BW, j] + _RT[a, 1] * B[_BW + 1, j]
                                 + _RT[a, 2] * B[_BW + 2, j])
        if dnorm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dnorm < tol):
            converged = True
            break
        norm_old = dnorm
    return converged, k + 1, rate


@jit
def _radau_factor(J, h, LUr, LUc, pivr, pivc):
    n = J.shape[0]
    for i in range(n):
        for j in range(n):
            LUr[i, j] = -J[i, j]
            LUc[i, j] = -J[i, j]
        LUr[i, i] += _MU_REAL / h
        LUc[i, i] += _MU_COMPLEX / h
    _lu_factor(LUr, pivr)
    _lu_factor(LUc, pivc)


@jit
def _radau_work(n):
    """Work arrays of :func:`_radau_attempt` for ``n`` states: the state slots
    (``_H_LU`` ...), Jacobian, real and complex LU factors and pivots, dense
    output ``Q`` and ``y_old``, the row blocks ``B``, and the work vectors."""
    st = np.zeros(9)
    st[_H_OLD] = -1.0
    st[_ERR_OLD] = -1.0
    return (st, np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n), dtype=np.complex128),
            np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros((n, 3)),
            np.zeros(n), np.zeros((12, n)), np.empty(n), np.empty(n), np.empty(n),
            np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=np.complex128),
            np.empty(n, dtype=np.complex128))


@jit
def _radau_start(rw, t, X, f, omega, kinds, pp, pr, pc, pw, pd, work, full, atol, rtol):
    """Start Radau at ``(t, X)``: ``f = f(t, X)`` and the Jacobian there, into
    ``f`` and :func:`_radau_work`'s ``rw``."""
    st, J, Xs, fs = rw[0], rw[1], rw[11], rw[12]
    _rhs_call(f, t, X, omega, kinds, pp, pr, pc, pw, pd, work, full)
    _jacobian_into(J, t, X, f, omega, kinds, pp, pr, pc, pw, pd, work, full, Xs, fs, atol,
                   rtol)
    st[_CUR_JAC] = 1.0


@jit
def _radau_attempt(t, X, f, h, Xn, fn, rw, rtol, atol, newton_tol, omega, kinds, pp, pr, pc,
                   pw, pd, work, full):
    """Try one Radau step of size h from ``(t, X)`` with ``f = f(t, X)``.

    Returns ``(accepted, h_next, rhs_evaluations)``; an accepted step leaves
    the new state and its derivative in ``Xn`` and ``fn``. ``rw`` is the
    method's state, :func:`_radau_work`'s tuple: the Jacobian, LU factors,
    dense output and step history (``st``, ``J``, ``LUr``, ``LUc``, ``pivr``,
    ``pivc``, ``Q``, ``y_old``) are updated in place; the others are work
    arrays.
    """
    st, J, LUr, LUc, pivr, pivc, Q, y_old, B, scale, ZE, Xs, fs, fr, dr, fc, dc = rw
    n = X.size
    nfev = 0
    # Newton's starting point: the previous step's collocation polynomial
    for i in range(3):
        if st[_HAVE_SOL] != 0.0:
            x = (t + _RC[i] * h - st[_T_OLD]) / st[_H_PREV]
            for j in range(n):
                B[_BZ0 + i, j] = (y_old[j] + Q[j, 0] * x + Q[j, 1] * x * x
                                  + Q[j, 2] * x * x * x - X[j])
        else:
            for j in range(n):
                B[_BZ0 + i, j] = 0.0
    for j in range(n):
        scale[j] = atol + abs(X[j]) * rtol
    converged = False
    n_iter = 0
    rate = -1.0
    while True:
        if st[_HAVE_LU] == 0.0 or st[_H_LU] != h:
            _radau_factor(J, h, LUr, LUc, pivr, pivc)
            st[_HAVE_LU] = 1.0
            st[_H_LU] = h
        converged, n_iter, rate = _radau_newton(
            t, X, h, B, scale, newton_tol, LUr, pivr, LUc, pivc, Xs, fs, fr, dr, fc, dc,
            omega, kinds, pp, pr, pc, pw, pd, work, full)
        nfev += 3 * n_iter
        if converged or st[_CUR_JAC] != 0.0:
            break
        _jacobian_into(J, t, X, f, omega, kinds, pp, pr, pc, pw, pd, work, full, Xs, fs,
                       atol, rtol)
        nfev += n
        st[_CUR_JAC] = 1.0
        st[_HAVE_LU] = 0.0
    if not converged:
        st[_HAVE_LU] = 0.0
        return False, 0.5 * h, nfev
    # error estimate: (Z^T e / h + f) through the real factor
    for j in range(n):
        Xn[j] = X[j] + B[_BZ + 2, j]
        ZE[j] = (B[_BZ, j] * _RE[0] + B[_BZ + 1, j] * _RE[1] + B[_BZ + 2, j] * _RE[2]) / h
        fr[j] = f[j] + ZE[j]
    _lu_solve_into(dr, LUr, pivr, fr)
    en = _rms_norm(dr, X, Xn, rtol, atol)
    safety = 0.9 * (2 * _NEWTON_MAXITER + 1) / (2 * _NEWTON_MAXITER + n_iter)
    if st[_REJECTED] != 0.0 and en > 1.0:
        for j in range(n):
            Xs[j] = X[j] + dr[j]
        _rhs_call(fs, t, Xs, omega, kinds, pp, pr, pc, pw, pd, work, full)
        nfev += 1
        for j in range(n):
            fr[j] = fs[j] + ZE[j]
        _lu_solve_into(dr, LUr, pivr, fr)
        en = _rms_norm(dr, X, Xn, rtol, atol)
    # SciPy's predictive (Gustafsson) step-size factor
    if st[_ERR_OLD] < 0.0 or st[_H_OLD] < 0.0 or en == 0.0:
        mult = 1.0
    else:
        mult = h / st[_H_OLD] * (st[_ERR_OLD] / en) ** 0.25
    factor = min(1.0, mult) * (en ** -0.25 if en > 0.0 else 1e10)
    if not (en <= 1.0) or not _finite(Xn):
        st[_HAVE_LU] = 0.0
        st[_REJECTED] = 1.0
        return False, h * max(0.2, safety * factor), nfev
    st[_REJECTED] = 0.0
    recompute_jac = n_iter > 2 and rate > 1e-3
    factor = min(10.0, safety * factor)
    if not recompute_jac and factor < 1.2:
        factor = 1.0
    else:
        st[_HAVE_LU] = 0.0
    _rhs_call(fn, t + h, Xn, omega, kinds, pp, pr, pc, pw, pd, work, full)
    nfev += 1
    if recompute_jac:
        _jacobian_into(J, t + h, Xn, fn, omega, kinds, pp, pr, pc, pw, pd, work, full, Xs,
                       fs, atol, rtol)
        nfev += n
        st[_CUR_JAC] = 1.0
    else:
        st[_CUR_JAC] = 0.0
    st[_H_OLD] = h
    st[_ERR_OLD] = en
    # dense output for the next predictor: Q = Z^T P
    for j in range(n):
        for c in range(3):
            Q[j, c] = (B[_BZ, j] * _RP[0, c] + B[_BZ + 1, j] * _RP[1, c]
                       + B[_BZ + 2, j] * _RP[2, c])
        y_old[j] = X[j]
    st[_T_OLD] = t
    st[_H_PREV] = h
    st[_HAVE_SOL] = 1.0
    return True, h * factor, nfev
