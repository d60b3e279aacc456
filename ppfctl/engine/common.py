"""Numerics the methods share: finite checks, copies without views, the error
norm, the finite-difference Jacobian and a small LU factorisation (numba has
no LAPACK call that keeps no reference counts).
"""
from __future__ import annotations

import math

from ..jit import jit
from .rhs import rhs_into


# --------------------------------------------------------------------------
# Steppers
# --------------------------------------------------------------------------
@jit
def _finite(v):
    for i in range(v.size):
        if not math.isfinite(v[i]):
            return False
    return True


@jit
def _copy(dst, src):
    """``dst[:] = src`` without creating a view (see ``ppfctl.jit``)."""
    for j in range(src.size):
        dst[j] = src[j]


@jit
def _rms_norm(err, y0, y1, rtol, atol):
    s = 0.0
    for i in range(err.size):
        sc = atol + rtol * max(abs(y0[i]), abs(y1[i]))
        s += (err[i] / sc) ** 2
    return math.sqrt(s / err.size)


@jit
def _jacobian_into(J, t, X, f0, omega, kinds, pp, pr, pc, pw, pd, work, full, Xp, fp,
                   atol, rtol):
    """Forward-difference Jacobian of ``rhs_into`` at ``(t, X)`` (``f0`` its
    value) into ``J``; ``Xp`` and ``fp`` are work vectors."""
    n = X.size
    thresh = atol / rtol
    for j in range(n):
        dj = 1.5e-8 * max(abs(X[j]), thresh)
        _copy(Xp, X)
        Xp[j] += dj
        rhs_into(fp, t, Xp, omega, kinds, pp, pr, pc, pw, pd, work, full)
        for i in range(n):
            J[i, j] = (fp[i] - f0[i]) / dj


@jit
def _lu_factor(A, piv):
    """In-place LU with partial pivoting of a small dense matrix; pivots into ``piv``."""
    n = A.shape[0]
    for k in range(n):
        piv[k] = k
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
            tmpi = piv[k]
            piv[k] = piv[p]
            piv[p] = tmpi
        if A[k, k] == 0.0:
            continue
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            lik = A[i, k]
            for j in range(k + 1, n):
                A[i, j] -= lik * A[k, j]


@jit(inline=True)
def _lu_solve_into(x, LU, piv, b):
    """Solve ``LU x = b`` (factors of :func:`_lu_factor`) into ``x``, ``x`` not ``b``."""
    n = b.size
    for i in range(n):
        x[i] = b[piv[i]]
    for i in range(n):
        for j in range(i):
            x[i] -= LU[i, j] * x[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= LU[i, j] * x[j]
        x[i] /= LU[i, i]
