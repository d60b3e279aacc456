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
``"ros23"``
    Rosenbrock 2(3) pair of Shampine & Reichelt (MATLAB's ``ode23s``), L-stable,
    with a finite-difference Jacobian: for the stiff PPF loops.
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
from .controllers import passive_output, proposed_output, proposed_xi
from .plant import plant_output, plant_update
from .reference import reference_update
from .roads import (bump_road_output, disturbance_output, random_road_output,
                    random_road_update, sine_road_output, table_road_output)

__all__ = ["ROAD_KINDS", "CONTROLLER_KINDS", "METHODS", "rhs", "outputs",
           "funnel_ratio", "integrate"]

ROAD_KINDS = {"random": 0, "bump": 1, "sine": 2, "file": 3}
CONTROLLER_KINDS = {"passive": 0, "proposed": 1}
METHODS = {"ros23": 0, "dopri5": 1, "rk4": 2, "euler": 3, "rodas4": 4}

#: Integration status codes.
OK, BREACH, STEP_UNDERFLOW, NONFINITE, MAX_STEPS, DOMAIN = 0, 1, 2, 3, 4, 5


@jit
def _road(t, X, omega, road_kind, pw):
    """``(zr, zr_dot)`` of the road at t (random road: state X[6])."""
    if road_kind == 0:
        xr = X[6:7]
        ur = np.empty(1)
        ur[0] = omega
        y = random_road_output(t, xr, ur, pw)
    elif road_kind == 1:
        y = bump_road_output(t, X[0:0], X[0:0], pw)
    elif road_kind == 2:
        y = sine_road_output(t, X[0:0], X[0:0], pw)
    else:
        y = table_road_output(t, X[0:0], X[0:0], pw)
    return y[0], y[1]


@jit
def _controller(t, X, ctrl_kind, pc):
    """Controller output vector (``u`` first)."""
    uc = X[0:6].copy()
    if ctrl_kind == 1:
        return proposed_output(t, X[0:0], uc, pc)
    return passive_output(t, X[0:0], uc, pc)


@jit
def _plant_inputs(t, X, omega, kinds, pp, pc, pw, pd):
    yc = _controller(t, X, kinds[1], pc)
    zr, zr_dot = _road(t, X, omega, kinds[0], pw)
    w = disturbance_output(t, X[0:0], X[0:0], pd)[0]
    up = np.empty(4)
    up[0] = yc[0]
    up[1] = zr
    up[2] = zr_dot
    up[3] = w
    return up, yc


@jit
def rhs(t, X, omega, kinds, pp, pr, pc, pw, pd):
    """Closed-loop state derivative; ``kinds = [road_kind, controller_kind]``."""
    up, yc = _plant_inputs(t, X, omega, kinds, pp, pc, pw, pd)
    dx = plant_update(t, X[0:4], up, pp)
    ur = np.empty(1)
    ur[0] = dx[3]  # the reference is driven by the unsprung acceleration
    dy = reference_update(t, X[4:6], ur, pr)
    dX = np.empty(X.size)
    dX[0:4] = dx
    dX[4:6] = dy
    if kinds[0] == 0:
        upr = np.empty(1)
        upr[0] = omega
        dX[6:7] = random_road_update(t, X[6:7], upr, pw)
    return dX


@jit
def outputs(t, X, omega, kinds, pp, pr, pc, pw, pd, nout):
    """All closed-loop outputs in the order of :func:`ppfctl.closedloop.output_labels`."""
    up, yc = _plant_inputs(t, X, omega, kinds, pp, pc, pw, pd)
    yp = plant_output(t, X[0:4], up, pp)
    y = np.empty(nout)
    k = 0
    for v in yp:
        y[k] = v
        k += 1
    y[k] = X[4]
    y[k + 1] = X[5]
    k += 2
    for v in yc:
        y[k] = v
        k += 1
    y[k] = up[1]
    y[k + 1] = up[2]
    y[k + 2] = up[3]
    k += 3
    if kinds[0] == 0:
        y[k] = omega
    return y


@jit
def funnel_ratio(t, X, kinds, pc):
    """Funnel usage: ``(r, i)`` with r the largest :math:`|\\xi_i|/\\delta_i`.

    ``i`` is the first step (1-3) at or beyond its wall if there is one (a
    later step is then NaN), else the step nearest its wall; ``(0, 0)``
    without a PPF controller.
    """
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


# Hairer & Wanner's RODAS (order 4, embedded 3, stiffly accurate, L-stable),
# in the form G K_i = f(t + alpha_i h, Y_i) + sum_j C_ij/h K_j + h gamma_i f_t,
# G = I/(h gamma) - J, Y_i = y + sum_j A_ij K_j, y_new = y + sum_j M_j K_j,
# error = K_6.
_RA = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.544, 0.0, 0.0, 0.0, 0.0],
    [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
    [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0],
    [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895, 0.0],
    [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895, 1.0]])
_RC = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [-5.6688, 0.0, 0.0, 0.0, 0.0],
    [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0],
    [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0],
    [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.7089089320616, 0.0],
    [8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
     -6.058818238834054]])
_RM = np.array([1.221224509226641, 6.019134481288629, 12.53708332932087,
                -0.687886036105895, 1.0, 1.0])
_RALPHA = np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0])
_RGAMMA = np.array([0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0])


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
    x = np.empty(n)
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


@jit
def _rodas4_step(t, X, f0, h, omega, kinds, pp, pr, pc, pw, pd, rtol, atol, t_lo):
    """One RODAS step; returns (X_new, f_new, err_norm)."""
    n = X.size
    J = _jacobian(t, X, f0, omega, kinds, pp, pr, pc, pw, pd, atol, rtol)
    dt = 1e-8 * max(abs(t), 1.0)
    if t - dt < t_lo:
        fT = (rhs(t + dt, X, omega, kinds, pp, pr, pc, pw, pd) - f0) / dt
    else:
        fT = (f0 - rhs(t - dt, X, omega, kinds, pp, pr, pc, pw, pd)) / dt
    if not (_finite(J.ravel()) and _finite(fT)):
        return X, f0, math.inf
    G = -J
    g = 1.0 / (h * _RGAMMA[0])
    for i in range(n):
        G[i, i] += g
    piv = _lu_factor(G)
    K = np.zeros((6, n))
    for s in range(6):
        if s == 0:
            Fs = f0
        else:
            Ys = X.copy()
            for j in range(s):
                Ys += _RA[s, j] * K[j]
            Fs = rhs(t + _RALPHA[s] * h, Ys, omega, kinds, pp, pr, pc, pw, pd)
            if not _finite(Fs):
                return X, f0, math.inf
        b = Fs + (h * _RGAMMA[s]) * fT
        for j in range(s):
            b += (_RC[s, j] / h) * K[j]
        K[s] = _lu_solve(G, piv, b)
    Xn = X.copy()
    for j in range(6):
        Xn += _RM[j] * K[j]
    if not _finite(Xn):
        return X, f0, math.inf
    fn = rhs(t + h, Xn, omega, kinds, pp, pr, pc, pw, pd)
    return Xn, fn, _rms_norm(K[5], X, Xn, rtol, atol)


@jit
def _dopri5_step(t, X, f0, h, omega, kinds, pp, pr, pc, pw, pd, rtol, atol):
    """One Dormand-Prince 5(4) step (FSAL); returns (X_new, f_new, err_norm)."""
    a = (omega, kinds, pp, pr, pc, pw, pd)
    k1 = f0
    k2 = rhs(t + h / 5, X + h * (k1 / 5), *a)
    k3 = rhs(t + 3 * h / 10, X + h * (3 * k1 / 40 + 9 * k2 / 40), *a)
    k4 = rhs(t + 4 * h / 5, X + h * (44 * k1 / 45 - 56 * k2 / 15 + 32 * k3 / 9), *a)
    k5 = rhs(t + 8 * h / 9, X + h * (19372 * k1 / 6561 - 25360 * k2 / 2187
                                     + 64448 * k3 / 6561 - 212 * k4 / 729), *a)
    k6 = rhs(t + h, X + h * (9017 * k1 / 3168 - 355 * k2 / 33 + 46732 * k3 / 5247
                             + 49 * k4 / 176 - 5103 * k5 / 18656), *a)
    Xn = X + h * (35 * k1 / 384 + 500 * k3 / 1113 + 125 * k4 / 192
                  - 2187 * k5 / 6784 + 11 * k6 / 84)
    k7 = rhs(t + h, Xn, *a)
    err = h * (71 * k1 / 57600 - 71 * k3 / 16695 + 71 * k4 / 1920
               - 17253 * k5 / 339200 + 22 * k6 / 525 - k7 / 40)
    return Xn, k7, _rms_norm(err, X, Xn, rtol, atol)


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
def integrate(method, stops, seg_omega, record, X0, rtol, atol, h_init, h_max,
              max_steps, clip, kinds, pp, pr, pc, pw, pd, nout):
    """Integrate the closed loop from ``stops[0]`` to ``stops[-1]``.

    Parameters
    ----------
    method : int
        Index into :data:`METHODS`.
    stops : ndarray
        Increasing instants; no step crosses one.
    seg_omega : ndarray
        Held noise value on each interval ``[stops[i], stops[i+1])``.
    record : ndarray of bool
        Whether to store outputs at each stop.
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
        Recorded times, outputs (nout, n) and states (nstates, n), truncated
        at the last recorded instant.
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
        Largest |xi_i| / delta_i seen at accepted steps.
    counters : ndarray
        ``[accepted, rejected, rhs evaluations]``.
    """
    n = X0.size
    nrec = 0
    for r in record:
        if r:
            nrec += 1
    T = np.empty(nrec)
    Y = np.empty((nout, nrec))
    XS = np.empty((n, nrec))
    X = X0.copy()
    t = stops[0]
    k = 0
    status = OK
    t_event = math.nan
    step_index = 0
    breach_t = math.nan
    breach_step = 0
    worst, idx = funnel_ratio(t, X, kinds, pc)
    if worst >= 1.0:
        # Theorem 1's initial condition fails
        breach_t = t
        breach_step = idx
        if not clip:  # there is no first sample to keep
            return T[:0], Y[:, :0], XS[:, :0], BREACH, t, idx, breach_t, breach_step, \
                worst, np.zeros(3, dtype=np.int64)
    if record[0]:
        T[0] = t
        Y[:, 0] = outputs(t, X, seg_omega[0], kinds, pp, pr, pc, pw, pd, nout)
        XS[:, 0] = X
        k = 1
    n_acc = 0
    n_rej = 0
    nfev = 0
    h = h_init
    fixed = method == 2 or method == 3
    order = 3.0 if method == 0 else (4.0 if method == 4 else 5.0)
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
                    Xn, fn, err = _rodas4_step(t, X, f, hs, om, kinds, pp, pr, pc, pw,
                                               pd, rtol, atol, stops[i])
                    nfev += n + 7
                else:
                    Xn, fn, err = _dopri5_step(t, X, f, hs, om, kinds, pp, pr, pc, pw,
                                               pd, rtol, atol)
                    nfev += 6
                ok = _finite(Xn) and math.isfinite(err)
            if ok and err <= 1.0:
                t = t_end if hs == span else t + hs
                X = Xn
                n_acc += 1
                f = fn
                if not fixed:
                    fac = 0.9 * (1.0 / max(err, 1e-10)) ** (1.0 / order)
                    h = hs * min(5.0, max(0.2, fac))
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
                if fixed:
                    r, idx = funnel_ratio(t, X, kinds, pc)
                    status = NONFINITE
                    step_index = idx
                    t_event = t
                    break
                if not (ok and math.isfinite(err)):
                    h = 0.25 * hs
                else:
                    h = hs * max(0.1, 0.9 * (1.0 / err) ** (1.0 / order))
                if h < 1e-13 * max(1.0, abs(t)):
                    r, idx = funnel_ratio(t, X, kinds, pc)
                    status = STEP_UNDERFLOW
                    step_index = idx
                    t_event = t
                    break
            if n_acc + n_rej >= max_steps:
                status = MAX_STEPS
                t_event = t
                break
        if status != OK:
            break
        if record[i + 1]:
            T[k] = t
            Y[:, k] = outputs(t, X, om, kinds, pp, pr, pc, pw, pd, nout)
            XS[:, k] = X
            k += 1
    counters = np.empty(3, dtype=np.int64)
    counters[0] = n_acc
    counters[1] = n_rej
    counters[2] = nfev
    return T[:k], Y[:, :k], XS[:, :k], status, t_event, step_index, breach_t, \
        breach_step, worst, counters
