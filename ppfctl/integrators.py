"""The closed loop's right-hand side, composed from the block functions, and
the integrators of the default engine.

The composed functions call exactly the block functions that the
python-control blocks wrap (:mod:`ppfctl.plant`, :mod:`ppfctl.reference`,
:mod:`ppfctl.controllers`, :mod:`ppfctl.roads`), in the order of the signal
flow of :func:`ppfctl.closed_loop`. Everything here compiles with numba (or
runs as plain Python when numba is absent).

Integration runs interval by interval between *stops* (output instants and
the discontinuities of the input: the hold instants of the random road). A
held noise value is constant on each interval, so no step straddles a jump.

Methods
-------
``"radau"``
    Radau IIA of order 5 (RADAU5 / SciPy's ``Radau``), simplified Newton with a
    finite-difference Jacobian reused while Newton converges: for the stiff
    PPF loops, whose log barriers make the stiffness strongly nonlinear.
``"ros23"``
    Rosenbrock 2(3) pair of Shampine & Reichelt (MATLAB's ``ode23s``), L-stable.
    Linearly implicit, it needs 20-30x more steps than Radau near a funnel
    wall; kept for comparisons with MATLAB runs.
``"dopri5"``
    Dormand-Prince 5(4) (``ode45``) with step-size control: for non-stiff loops.
``"rk4"``, ``"euler"``
    Fixed steps of size ``h``, as a Simulink user would run them (issue 4's
    study of numerical artefacts).
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .controllers import (F_CLIP, F_PPF_ON, F_RHO, fac_funnel, fac_law, fac_update_into,
                          held_force, proposed_law, proposed_xi)
from .plant import plant_accelerations, plant_output_into
from .reference import R_BASE, reference_acceleration
from .roads import (bump_road, disturbance, random_road_rate, road_acceleration, sine_road,
                    table_road)

__all__ = ["ROAD_KINDS", "CONTROLLER_KINDS", "METHODS", "rhs", "outputs", "outputs_into",
           "funnel_ratio", "integrate"]

ROAD_KINDS = {"random": 0, "bump": 1, "sine": 2, "file": 3}
# the FAC with PPF is the FAC's kernel with its funnel switched on in the packed vector;
# "held" is a sampled-data controller's command between two samples (ppfctl.sampled)
CONTROLLER_KINDS = {"passive": 0, "proposed": 1, "fac": 2, "fac-ppf": 2, "held": 3}
METHODS = {"ros23": 0, "dopri5": 1, "rk4": 2, "euler": 3, "radau": 4}

#: Integration status codes.
OK, BREACH, STEP_UNDERFLOW, NONFINITE, MAX_STEPS = 0, 1, 2, 3, 4


@jit
def _road(t, X, omega, road_kind, pw):
    """``(zr, zr_dot)`` of the road at t (random road: the last state)."""
    if road_kind == 0:
        zr = X[X.size - 1]
        return zr, random_road_rate(zr, omega, pw)
    if road_kind == 1:
        return bump_road(t, pw)
    if road_kind == 2:
        return sine_road(t, pw)
    return table_road(t, pw)


@jit
def _n_ctrl(X, road_kind):
    """Number of controller states (between the reference's and the road's)."""
    return X.size - 6 - (1 if road_kind == 0 else 0)


@jit
def _fac_force(t, X, kinds, pc):
    """The FAC's force (out of line: it allocates its basis vector)."""
    nc = _n_ctrl(X, kinds[0])
    phi = np.empty(nc)
    return fac_law(t, X, X[6:6 + nc], pc, phi)[0]


@jit
def _fac_rates(dX, t, X, kinds, pc):
    """The FAC's weight rates into ``dX`` (kept out of :func:`rhs_into`, whose
    cost doubles when it holds an allocation, even on a branch not taken)."""
    nc = _n_ctrl(X, kinds[0])
    phi = np.empty(nc)
    fac_update_into(dX[6:6 + nc], t, X[6:6 + nc], X, pc, phi)


@jit
def rhs_into(dX, t, X, omega, kinds, pp, pr, pc, pw, pd):
    """Closed-loop state derivative written into ``dX``; ``kinds = [road_kind, controller_kind]``.

    The signal flow of :func:`ppfctl.closed_loop`, through the blocks' own
    kernels, without allocating intermediate arrays. The common cases (random
    road, passive or proposed controller) call their kernels here; the others
    go through :func:`_road`, :func:`_fac_force` and :func:`_fac_rates`,
    because code that may allocate or raise (``np.interp``, ``np.empty``)
    makes this function about twice as slow even on branches not taken.
    """
    if kinds[0] == 0:
        zr = X[X.size - 1]
        zr_dot = random_road_rate(zr, omega, pw)
    else:
        zr, zr_dot = _road(t, X, omega, kinds[0], pw)
    if kinds[1] == 1:
        force = proposed_law(t, X, pc)[0]
    elif kinds[1] == 2:
        force = _fac_force(t, X, kinds, pc)
    elif kinds[1] == 3:
        force = held_force(t, pc)
    else:
        force = 0.0
    a_s, a_u = plant_accelerations(X, force, zr, zr_dot, disturbance(t, pd), pp)
    dX[0] = X[1]
    dX[1] = a_s
    dX[2] = X[3]
    dX[3] = a_u
    dX[4] = X[5]
    # the reference is driven by the unsprung acceleration (eq. 6, 8), or by the
    # road's in the reading reference.base = "road"
    a_base = a_u if pr[R_BASE] == 0.0 else road_acceleration(t, zr_dot, kinds[0], pw)
    dX[5] = reference_acceleration(X[4], X[5], a_base, pr)
    if kinds[1] == 2:
        _fac_rates(dX, t, X, kinds, pc)
    if kinds[0] == 0:
        dX[X.size - 1] = zr_dot


@jit
def rhs(t, X, omega, kinds, pp, pr, pc, pw, pd):
    """Closed-loop state derivative as a new array (see ``rhs_into``)."""
    dX = np.empty(X.size)
    rhs_into(dX, t, X, omega, kinds, pp, pr, pc, pw, pd)
    return dX


@jit
def _fac_outputs(y, k, t, X, kinds, pc):
    """The FAC's outputs into ``y[k:]`` (out of line, as in :func:`_fac_rates`);
    returns their number (4, or 5 with the PPF)."""
    nc = _n_ctrl(X, kinds[0])
    phi = np.empty(nc)
    cf = fac_law(t, X, X[6:6 + nc], pc, phi)
    n = 5 if pc[F_PPF_ON] != 0.0 else 4
    for j in range(n):
        y[k + j] = cf[j]
    return n


@jit
def outputs_into(y, t, X, omega, kinds, pp, pr, pc, pw, pd):
    """Fill ``y`` with all closed-loop outputs, in the order of
    :func:`ppfctl.closedloop.output_labels`, from the blocks' kernels
    (the quantities of :func:`~ppfctl.plant.plant_output`,
    :func:`~ppfctl.controllers.proposed_output` and the road blocks)."""
    zr, zr_dot = _road(t, X, omega, kinds[0], pw)
    w = disturbance(t, pd)
    k = 14
    if kinds[1] == 1:
        c = proposed_law(t, X, pc)
        for j in range(12):
            y[k + j] = c[j]
        k += 12
    elif kinds[1] == 2:
        k += _fac_outputs(y, k, t, X, kinds, pc)
    elif kinds[1] == 3:
        y[k] = held_force(t, pc)
        k += 1
    else:
        y[k] = 0.0
        k += 1
    plant_output_into(y, X, y[14], zr, zr_dot, w, pp)
    y[12] = X[4]
    y[13] = X[5]
    y[k] = zr
    y[k + 1] = zr_dot
    y[k + 2] = w
    if kinds[0] == 0:
        y[k + 3] = omega


@jit
def outputs(t, X, omega, kinds, pp, pr, pc, pw, pd, nout):
    """All closed-loop outputs as a new array (see :func:`outputs_into`)."""
    y = np.empty(nout)
    outputs_into(y, t, X, omega, kinds, pp, pr, pc, pw, pd)
    return y


@jit
def _fac_funnel_ratio(t, X, pc):
    """:math:`|\\xi|/\\delta` of the FAC with PPF (unclipped: a breach is >= 1)."""
    p = pc.copy()
    p[F_CLIP] = 0.0
    xi = fac_funnel(t, (X[0] - X[2]) - X[4], (X[1] - X[3]) - X[5], p)[0]
    dl, du = p[F_RHO + 6], p[F_RHO + 7]
    return xi / du if xi >= 0 else -xi / dl


@jit
def funnel_ratio(t, X, kinds, pc):
    """Funnel usage: ``(r, i)`` with r the largest :math:`|\\xi_i|/\\delta_i`.

    ``i`` is the first step (1-3) at or beyond its wall if there is one (a
    later step is then NaN), else the step nearest its wall; ``(0, 0)``
    without a PPF controller. The FAC with PPF has one funnel (step 1).
    """
    if kinds[1] == 2 and pc[F_PPF_ON] != 0.0:
        return _fac_funnel_ratio(t, X, pc), 1
    if kinds[1] != 1:
        return 0.0, 0
    r = proposed_xi(t, X[0:6].copy(), pc)
    worst = 0
    for i in range(3):
        if r[i] >= 1.0:
            return r[i], i + 1
        if r[i] > r[worst]:
            worst = i
    return r[worst], worst + 1


# --------------------------------------------------------------------------
# Steppers
# --------------------------------------------------------------------------
@jit
def _finite(v):
    for x in v:
        if not math.isfinite(x):
            return False
    return True


@jit
def _rms_norm(err, y0, y1, rtol, atol):
    s = 0.0
    for i in range(err.size):
        sc = atol + rtol * max(abs(y0[i]), abs(y1[i]))
        s += (err[i] / sc) ** 2
    return math.sqrt(s / err.size)


@jit
def _jacobian(t, X, f0, omega, kinds, pp, pr, pc, pw, pd, atol, rtol):
    n = X.size
    J = np.empty((n, n))
    thresh = atol / rtol
    for j in range(n):
        dj = 1.5e-8 * max(abs(X[j]), thresh)
        Xp = X.copy()
        Xp[j] += dj
        fj = rhs(t, Xp, omega, kinds, pp, pr, pc, pw, pd)
        J[:, j] = (fj - f0) / dj
    return J


@jit
def _ros23_step(t, X, f0, h, omega, kinds, pp, pr, pc, pw, pd, rtol, atol, t_lo):
    """One ode23s step; returns (X_new, f_new, err_norm)."""
    n = X.size
    d = 1.0 / (2.0 + math.sqrt(2.0))
    e32 = 6.0 + math.sqrt(2.0)
    J = _jacobian(t, X, f0, omega, kinds, pp, pr, pc, pw, pd, atol, rtol)
    # time derivative by a one-sided difference that stays inside the interval
    dt = 1e-8 * max(abs(t), 1.0)
    if t - dt < t_lo:
        fT = (rhs(t + dt, X, omega, kinds, pp, pr, pc, pw, pd) - f0) / dt
    else:
        fT = (f0 - rhs(t - dt, X, omega, kinds, pp, pr, pc, pw, pd)) / dt
    # np.linalg.solve raises on NaN; a trial stage outside a funnel is a rejected step
    if not (_finite(J.ravel()) and _finite(fT)):
        return X, f0, math.inf
    W = np.eye(n) - h * d * J
    k1 = np.linalg.solve(W, f0 + h * d * fT)
    f1 = rhs(t + 0.5 * h, X + 0.5 * h * k1, omega, kinds, pp, pr, pc, pw, pd)
    if not _finite(f1):
        return X, f0, math.inf
    k2 = np.linalg.solve(W, f1 - k1) + k1
    Xn = X + h * k2
    f2 = rhs(t + h, Xn, omega, kinds, pp, pr, pc, pw, pd)
    if not _finite(f2):
        return X, f0, math.inf
    k3 = np.linalg.solve(W, f2 - e32 * (k2 - f1) - 2.0 * (k1 - f0) + h * d * fT)
    err = (h / 6.0) * (k1 - 2.0 * k2 + k3)
    return Xn, f2, _rms_norm(err, X, Xn, rtol, atol)


@jit
def _lu_factor(A):
    """In-place LU with partial pivoting of a small dense matrix; returns pivots."""
    n = A.shape[0]
    piv = np.arange(n)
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
    return piv


@jit
def _lu_solve(LU, piv, b):
    n = b.size
    x = np.empty_like(b)
    for i in range(n):
        x[i] = b[piv[i]]
    for i in range(n):
        for j in range(i):
            x[i] -= LU[i, j] * x[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= LU[i, j] * x[j]
        x[i] /= LU[i, i]
    return x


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


@jit
def _radau_newton(t, X, h, Z0, scale, tol, LUr, pivr, LUc, pivc, omega, kinds, pp, pr,
                  pc, pw, pd):
    """Simplified Newton on the collocation system; (converged, iterations, Z, rate)."""
    n = X.size
    Mr = _MU_REAL / h
    Mc = _MU_COMPLEX / h
    W = _RTI @ Z0
    Z = Z0.copy()
    F = np.empty((3, n))
    dW = np.empty((3, n))
    norm_old = -1.0
    rate = -1.0
    converged = False
    k = 0
    for k in range(_NEWTON_MAXITER):
        for i in range(3):
            F[i] = rhs(t + _RC[i] * h, X + Z[i], omega, kinds, pp, pr, pc, pw, pd)
        if not _finite(F.ravel()):
            break
        f_real = F.T @ _RTI[0] - Mr * W[0]
        f_cplx = (F.T @ _RTI[1] + 1j * (F.T @ _RTI[2])) - Mc * (W[1] + 1j * W[2])
        dr = _lu_solve(LUr, pivr, f_real)
        dc = _lu_solve(LUc, pivc, f_cplx)
        dW[0] = dr
        dW[1] = dc.real
        dW[2] = dc.imag
        s = 0.0
        for i in range(3):
            for j in range(n):
                s += (dW[i, j] / scale[j]) ** 2
        dnorm = math.sqrt(s / (3 * n))
        if norm_old >= 0.0:
            rate = dnorm / norm_old
        if rate >= 0.0 and (rate >= 1.0 or
                            rate ** (_NEWTON_MAXITER - k) / (1.0 - rate) * dnorm > tol):
            break
        W += dW
        Z = _RT @ W
        if dnorm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dnorm < tol):
            converged = True
            break
        norm_old = dnorm
    return converged, k + 1, Z, rate


@jit
def _radau_factor(J, h, LUr, LUc):
    n = J.shape[0]
    for i in range(n):
        for j in range(n):
            LUr[i, j] = -J[i, j]
            LUc[i, j] = -J[i, j]
        LUr[i, i] += _MU_REAL / h
        LUc[i, i] += _MU_COMPLEX / h
    return _lu_factor(LUr), _lu_factor(LUc)


@jit
def _radau_attempt(t, X, f, h, st, J, LUr, LUc, pivs, Q, y_old, rtol, atol, newton_tol,
                   omega, kinds, pp, pr, pc, pw, pd):
    """Try one Radau step of size h.

    Returns ``(accepted, X_new, f_new, h_next, rhs_evaluations)``; the
    Jacobian, LU factors, dense output and step history live in ``st``, ``J``,
    ``LUr``, ``LUc``, ``pivs``, ``Q``, ``y_old`` and are updated in place.
    """
    n = X.size
    nfev = 0
    Z0 = np.zeros((3, n))
    if st[_HAVE_SOL] != 0.0:
        for i in range(3):
            x = (t + _RC[i] * h - st[_T_OLD]) / st[_H_PREV]
            Z0[i] = y_old + Q[:, 0] * x + Q[:, 1] * x * x + Q[:, 2] * x * x * x - X
    scale = atol + np.abs(X) * rtol
    converged = False
    n_iter = 0
    rate = -1.0
    Z = Z0
    while True:
        if st[_HAVE_LU] == 0.0 or st[_H_LU] != h:
            pr_, pc_ = _radau_factor(J, h, LUr, LUc)
            pivs[0] = pr_
            pivs[1] = pc_
            st[_HAVE_LU] = 1.0
            st[_H_LU] = h
        converged, n_iter, Z, rate = _radau_newton(
            t, X, h, Z0, scale, newton_tol, LUr, pivs[0], LUc, pivs[1], omega, kinds,
            pp, pr, pc, pw, pd)
        nfev += 3 * n_iter
        if converged or st[_CUR_JAC] != 0.0:
            break
        J[:, :] = _jacobian(t, X, f, omega, kinds, pp, pr, pc, pw, pd, atol, rtol)
        nfev += n
        st[_CUR_JAC] = 1.0
        st[_HAVE_LU] = 0.0
    if not converged:
        st[_HAVE_LU] = 0.0
        return False, X, f, 0.5 * h, nfev
    Xn = X + Z[2]
    ZE = (Z.T @ _RE) / h
    err = _lu_solve(LUr, pivs[0], f + ZE)
    scale = atol + np.maximum(np.abs(X), np.abs(Xn)) * rtol
    en = _rms_norm(err, X, Xn, rtol, atol)
    safety = 0.9 * (2 * _NEWTON_MAXITER + 1) / (2 * _NEWTON_MAXITER + n_iter)
    if st[_REJECTED] != 0.0 and en > 1.0:
        fe = rhs(t, X + err, omega, kinds, pp, pr, pc, pw, pd)
        nfev += 1
        err = _lu_solve(LUr, pivs[0], fe + ZE)
        en = _rms_norm(err, X, Xn, rtol, atol)
    # SciPy's predictive (Gustafsson) step-size factor
    if st[_ERR_OLD] < 0.0 or st[_H_OLD] < 0.0 or en == 0.0:
        mult = 1.0
    else:
        mult = h / st[_H_OLD] * (st[_ERR_OLD] / en) ** 0.25
    factor = min(1.0, mult) * (en ** -0.25 if en > 0.0 else 1e10)
    if not (en <= 1.0) or not _finite(Xn):
        st[_HAVE_LU] = 0.0
        st[_REJECTED] = 1.0
        return False, X, f, h * max(0.2, safety * factor), nfev
    st[_REJECTED] = 0.0
    recompute_jac = n_iter > 2 and rate > 1e-3
    factor = min(10.0, safety * factor)
    if not recompute_jac and factor < 1.2:
        factor = 1.0
    else:
        st[_HAVE_LU] = 0.0
    fn = rhs(t + h, Xn, omega, kinds, pp, pr, pc, pw, pd)
    nfev += 1
    if recompute_jac:
        J[:, :] = _jacobian(t + h, Xn, fn, omega, kinds, pp, pr, pc, pw, pd, atol, rtol)
        nfev += n
        st[_CUR_JAC] = 1.0
    else:
        st[_CUR_JAC] = 0.0
    st[_H_OLD] = h
    st[_ERR_OLD] = en
    Q[:, :] = Z.T @ _RP
    y_old[:] = X
    st[_T_OLD] = t
    st[_H_PREV] = h
    st[_HAVE_SOL] = 1.0
    return True, Xn, fn, h * factor, nfev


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
def _dopri5_step(t, X, h, omega, kinds, pp, pr, pc, pw, pd, rtol, atol, K, Xn):
    """One Dormand-Prince 5(4) step (FSAL) into work arrays; returns the error norm.

    ``K[0]`` holds f(t, X) on entry; on return ``Xn`` is the new state and
    ``K[6]`` its derivative.
    """
    n = X.size
    for s in range(1, 7):
        for j in range(n):
            acc = 0.0
            for m in range(s):
                acc += _DP_A[s, m] * K[m, j]
            Xn[j] = X[j] + h * acc
        rhs_into(K[s], t + _DP_C[s] * h, Xn, omega, kinds, pp, pr, pc, pw, pd)
    # stage 7 was evaluated at the new solution (FSAL): Xn is the new state
    s2 = 0.0
    for j in range(n):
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
def _fixed_step(method, t, X, h, omega, kinds, pp, pr, pc, pw, pd):
    a = (omega, kinds, pp, pr, pc, pw, pd)
    k1 = rhs(t, X, *a)
    if method == 3:
        return X + h * k1
    k2 = rhs(t + h / 2, X + (h / 2) * k1, *a)
    k3 = rhs(t + h / 2, X + (h / 2) * k2, *a)
    k4 = rhs(t + h, X + h * k3, *a)
    return X + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


@jit
def integrate(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
              max_steps, clip, kinds, pp, pr, pc, pw, pd, nout):
    """Integrate the closed loop from ``stops[0]`` to ``stops[-1]``.

    Parameters
    ----------
    method : int
        Index into :data:`METHODS`.
    stops : ndarray
        Increasing instants; no step crosses one (input discontinuities, and
        the output instants for methods without dense output).
    seg_omega : ndarray, same size as `stops`
        Held noise value on each interval ``[stops[i], stops[i+1])``; the last
        entry is the sample at the final instant (outputs are right-continuous).
    t_out : ndarray
        Output instants within ``[stops[0], stops[-1]]``, increasing. Those
        inside a step are interpolated (cubic Hermite on the step's end values
        and slopes); internal steps are not stored.
    X0 : ndarray
        Initial state.
    rtol, atol : float
        Tolerances of the adaptive methods.
    h_init, h_max : float
        First step (the fixed step for ``rk4``/``euler``) and largest step.
    max_steps : int
        Safety limit on accepted + rejected steps.
    clip : bool
        The controller clips xi; a breach is recorded but does not stop.

    Returns
    -------
    T, Y, X : ndarrays
        Recorded times, outputs (nout, n) and states (nstates, n), up to the
        last output instant reached.
    status : int
        ``OK``, ``BREACH``, ``STEP_UNDERFLOW``, ``NONFINITE``, ``MAX_STEPS``.
    t_event : float
        Time at which the run stopped early; NaN if it did not.
    step_index : int
        Funnel step (1-3) that stopped it, or the one nearest its wall.
    breach_t, breach_step : float, int
        First instant a funnel was breached and its step (NaN, 0 if never);
        with ``clip`` the run goes on after it.
    worst_ratio : float
        Largest :math:`|\\xi_i|/\\delta_i` seen at accepted steps.
    counters : ndarray
        ``[accepted, rejected, rhs evaluations]``.
    """
    n = X0.size
    nrec = t_out.size
    T = np.empty(nrec)
    # sample-major storage: each recorded sample is one contiguous row
    Y = np.empty((nrec, nout))
    XS = np.empty((nrec, n))
    X = X0.copy()
    t = stops[0]
    k = 0
    status = OK
    t_event = math.nan
    step_index = 0
    breach_t = math.nan
    breach_step = 0
    counters = np.zeros(3, dtype=np.int64)
    worst, idx = funnel_ratio(t, X, kinds, pc)
    if worst >= 1.0:
        # Theorem 1's initial condition fails
        breach_t = t
        breach_step = idx
        if not clip:  # there is no first sample to keep
            return T[:0], Y[:0].T, XS[:0].T, BREACH, t, idx, breach_t, breach_step, \
                worst, counters
    tol_t = 1e-12 * max(1.0, abs(stops[-1]))
    while k < nrec and t_out[k] <= t + tol_t:
        T[k] = t_out[k]
        outputs_into(Y[k], t, X, seg_omega[0], kinds, pp, pr, pc, pw, pd)
        XS[k] = X
        k += 1
    n_acc = 0
    n_rej = 0
    nfev = 0
    h = h_init
    fixed = method == 2 or method == 3
    order = 3.0 if method == 0 else 5.0
    # Radau state (unused by the other methods)
    st = np.zeros(9)
    st[_H_OLD] = -1.0
    st[_ERR_OLD] = -1.0
    J = np.zeros((n, n))
    if method == 4:
        f0 = rhs(t, X, seg_omega[0], kinds, pp, pr, pc, pw, pd)
        J = _jacobian(t, X, f0, seg_omega[0], kinds, pp, pr, pc, pw, pd, atol, rtol)
        st[_CUR_JAC] = 1.0
    LUr = np.zeros((n, n))
    LUc = np.zeros((n, n), dtype=np.complex128)
    pivs = np.zeros((2, n), dtype=np.int64)
    Q = np.zeros((n, 3))
    y_old = np.zeros(n)
    newton_tol = max(10.0 * 2.220446049250313e-16 / rtol, min(0.03, rtol ** 0.5))
    t_prev = t
    X_prev = X
    f_prev = X
    # dopri5 work arrays (stages, next state, spare derivative)
    K = np.empty((7, n))
    Xbuf = np.empty(n)
    fbuf = np.empty(n)
    for i in range(stops.size - 1):
        t_end = stops[i + 1]
        om = seg_omega[i]
        a = (om, kinds, pp, pr, pc, pw, pd)
        f = rhs(t, X, *a)
        nfev += 1
        while t < t_end:
            span = t_end - t
            fn = f
            if fixed:
                hs = h_init
                if hs >= span * (1 - 1e-9):
                    hs = span
                Xn = _fixed_step(method, t, X, hs, *a)
                nfev += 4 if method == 2 else 1
                ok = _finite(Xn)
                err = 0.0 if ok else math.inf
            else:
                hs = min(h, h_max)
                if hs >= span * (1 - 1e-9):
                    hs = span
                elif hs > 0.5 * span:
                    hs = 0.5 * span  # two even steps rather than a sliver
                if method == 0:
                    Xn, fn, err = _ros23_step(t, X, f, hs, om, kinds, pp, pr, pc, pw,
                                              pd, rtol, atol, stops[i])
                    nfev += n + 4
                elif method == 4:
                    acc, Xn, fn, h_next, nf = _radau_attempt(
                        t, X, f, hs, st, J, LUr, LUc, pivs, Q, y_old, rtol, atol,
                        newton_tol, om, kinds, pp, pr, pc, pw, pd)
                    nfev += nf
                    err = 0.0 if acc else 2.0
                else:
                    K[0] = f
                    err = _dopri5_step(t, X, hs, om, kinds, pp, pr, pc, pw, pd, rtol,
                                       atol, K, Xbuf)
                    Xn = Xbuf
                    fn = K[6]
                    nfev += 6
                ok = _finite(Xn) and math.isfinite(err)
            if ok and err <= 1.0:
                t_prev = t
                X_prev = X
                f_prev = f
                t = t_end if hs == span else t + hs
                if method == 1:
                    # swap the work buffers: the old state becomes the next target
                    Xbuf = X
                    X = Xn
                    f = fbuf
                    fbuf = f_prev
                    f[:] = fn
                else:
                    X = Xn
                    f = fn  # (stale for fixed steps, whose outputs are all stops)
                n_acc += 1
                if method == 4:
                    h = h_next
                elif not fixed:
                    fac = 0.9 * (1.0 / max(err, 1e-10)) ** (1.0 / order)
                    h = hs * min(5.0, max(0.2, fac))
                # outputs inside the step (dense output) and at its end
                while k < nrec and t_out[k] <= t + tol_t:
                    if t_out[k] >= t - tol_t:
                        om_k = seg_omega[i + 1] if t == t_end else om
                        outputs_into(Y[k], t, X, om_k, kinds, pp, pr, pc, pw, pd)
                        XS[k] = X
                    else:
                        _hermite_into(XS[k], t_prev, X_prev, f_prev, t, X, f, t_out[k])
                        outputs_into(Y[k], t_out[k], XS[k], om, kinds, pp, pr, pc, pw, pd)
                    T[k] = t_out[k]
                    k += 1
                r, idx = funnel_ratio(t, X, kinds, pc)
                if r > worst:
                    worst = r
                if r >= 1.0 and breach_step == 0:
                    breach_t = t
                    breach_step = idx
                    if not clip:
                        status = BREACH
                        step_index = idx
                        t_event = t
                        break
            else:
                n_rej += 1
                if method == 4:
                    h = h_next
                elif not (ok and math.isfinite(err)):
                    h = 0.25 * hs
                else:
                    h = hs * max(0.1, 0.9 * (1.0 / err) ** (1.0 / order))
                if fixed or h < 1e-13 * max(1.0, abs(t)):
                    r, idx = funnel_ratio(t, X, kinds, pc)
                    status = NONFINITE if fixed else STEP_UNDERFLOW
                    step_index = idx
                    t_event = t
                    break
            if n_acc + n_rej >= max_steps:
                status = MAX_STEPS
                t_event = t
                break
        if status != OK:
            break
    counters[0] = n_acc
    counters[1] = n_rej
    counters[2] = nfev
    if status == BREACH:
        # the last sample must not be past the wall: drop those after the
        # last accepted step before the breach
        while k > 0 and T[k - 1] > t_prev + tol_t:
            k -= 1
    return T[:k], Y[:k].T, XS[:k].T, status, t_event, step_index, breach_t, \
        breach_step, worst, counters
