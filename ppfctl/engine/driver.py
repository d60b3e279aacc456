"""The closed loop's right-hand side, composed from the block functions, and
the integrators of the default engine.

The composed functions call exactly the block functions that the
python-control blocks wrap (:mod:`ppfctl.blocks.plant`, :mod:`ppfctl.blocks.reference`,
:mod:`ppfctl.blocks.controllers.proposed`, :mod:`ppfctl.blocks.roads`), in the order of the signal
flow of :func:`ppfctl.closed_loop`. Everything here compiles with numba (or
runs as plain Python when numba is absent).

Integration runs interval by interval between *stops*: the discontinuities
of the input (the hold instants of the random road, the update instants of a
sampled controller) and, for the methods without dense output, the output
instants. A held value is constant on each interval, so no step straddles a
jump. dopri5's steps may cross output instants, which it interpolates (cubic
Hermite on the step's end values and slopes).

Controllers
-----------
The controller's kernel is chosen by its spec (:mod:`ppfctl.loop.registry`), not
by its name: the built-ins' kernels (:data:`KERNELS`) are compiled into the
engine and inlined into the right-hand side, as before the registry; a
user's kernels reach it as numba first-class functions, C callbacks of one
signature (:mod:`ppfctl.loop.userkernels`), carried in place of ``full``. The
built-ins keep their inlined path because it is their measured speed (the
passive and proposed loops' per-step code keeps no reference counts, see
``ppfctl.jit``); routing them through callbacks would only add a call per
evaluation. Every user's controller shares one compiled entry point
(``_integrate_user``, cached on disk), so a new controller costs the
compilation of its own small kernels only. The loop's offsets (the
reference's and the controller's states, the controller's outputs) are
taken from the blocks' labels, the order of :func:`ppfctl.closed_loop`.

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
    Fixed steps of size ``h``, as a Simulink user would run them (the
    numerical artefacts they produce are in the readings grid of
    :doc:`/readings`).
"""
from __future__ import annotations

import math

import numpy as np

from ..jit import jit, load
from ..blocks.controllers.proposed import (F_CLIP, F_PPF_ON, F_RHO, fac_funnel, fac_law,
                                           fac_update_into, held_force, proposed_law,
                                           proposed_xi)
from ..blocks.plant import PLANT_OUTPUTS, PLANT_STATES, plant_accelerations, plant_output_into
from ..blocks.reference import (R_BASE, REFERENCE_OUTPUTS, REFERENCE_STATES,
                                reference_acceleration)
from ..blocks.roads import (bump_road, disturbance, random_road_rate, road_acceleration,
                            sine_road, table_road)
from ..loop.userkernels import JIT_ENABLED, U_HEAD, U_NU, U_NY

__all__ = ["ROAD_KINDS", "KERNELS", "SIGNAL_CODES", "METHODS", "COMMON", "FULL", "rhs", "rhs_into",
           "sample_outputs", "funnel_ratio", "integrate"]

ROAD_KINDS = {"random": 0, "bump": 1, "sine": 2, "file": 3}
#: The controller kernels compiled into the engine, by the name a
#: :class:`~ppfctl.loop.registry.ControllerSpec` gives as its ``kernel``: no force,
#: the proposed controller's, the FACs' (the FAC with PPF is the FAC's kernel
#: with its funnel switched on in the packed vector), a sampled-data
#: controller's held command (:mod:`ppfctl.simulation.sampled`), and a user's kernels
#: called through C callbacks (:mod:`ppfctl.loop.userkernels`).
KERNELS = {"zero": 0, "proposed": 1, "fac": 2, "held": 3, "user": 4}
_USER = KERNELS["user"]

# the loop's layout, from the blocks' labels (ppfctl.loop.closedloop stacks the
# states plant, reference, controller, road and the outputs plant, reference,
# controller, road, disturbance, noise): numba freezes these as constants
_R0 = len(PLANT_STATES)                      # first reference state
_C0 = _R0 + len(REFERENCE_STATES)            # first controller state
_YR = len(PLANT_OUTPUTS)                     # first reference output
_YC = _YR + len(REFERENCE_OUTPUTS)           # first controller output ("u")

#: Codes of the loop's signals a user's controller may measure
#: (:data:`ppfctl.loop.closedloop.MEASURABLE`): a plant or reference state is its
#: index in the state vector, the road and the disturbance follow.
SIGNAL_CODES = {s: i for i, s in enumerate(PLANT_STATES + REFERENCE_STATES)}
SIGNAL_CODES |= {"zr": _C0, "zr_dot": _C0 + 1, "w": _C0 + 2}
METHODS = {"ros23": 0, "dopri5": 1, "rk4": 2, "euler": 3, "radau": 4}

#: Values of the ``full`` argument of the per-step functions: ``FULL``
#: compiles every road, controller and method; ``COMMON`` only the random,
#: bump and sine roads with the passive, proposed or held controller,
#: integrated by dopri5 or Radau. The two differ in type, so numba compiles
#: each function once for each and drops the branches ``if full is not None``
#: from the COMMON code, whose per-step functions then make no out-of-line
#: call that takes an array and so keep no reference counts (whose atomic
#: updates would otherwise dominate a step's cost; see ``ppfctl.jit``).
COMMON, FULL = None, True
# the kinds that need FULL
_FILE_ROAD = ROAD_KINDS["file"]
_FAC = KERNELS["fac"]

#: Integration status codes.
OK, BREACH, STEP_UNDERFLOW, NONFINITE, MAX_STEPS = 0, 1, 2, 3, 4


@jit
def _road(t, X, omega, road_kind, pw, full):
    """``(zr, zr_dot)`` of the road at t (random road: the last state)."""
    if road_kind == 0:
        zr = X[X.size - 1]
        return zr, random_road_rate(zr, omega, pw)
    if road_kind == 1:
        return bump_road(t, pw)
    if full is not None:  # FULL
        if _builtin_full(full) and road_kind == 3:
            return table_road(t, pw)
    return sine_road(t, pw)


@jit
def _n_ctrl(X, road_kind):
    """Number of controller states (between the reference's and the road's)."""
    return X.size - _C0 - (1 if road_kind == 0 else 0)


@jit
def _fac_force(t, X, road_kind, pc, work):
    """The FAC's force; its basis vector goes to ``work``."""
    nc = _n_ctrl(X, road_kind)
    return fac_law(t, X, X[_C0:_C0 + nc], pc, work[:nc])[0]


def _builtin_full(full):
    """True for :data:`FULL`: the FAC, the file road and the other methods are
    compiled in. False for a user's callbacks, so that their loop compiles
    none of the FAC's out-of-line calls (whose reference counts would cost
    the loop 3x its time, measured in ``benchmarks/``), and for COMMON."""
    return full is not None and not isinstance(full, tuple)


def _callback(full, i, t, X, work, pc, out):
    """Call callback ``full[i]`` of a user's kernels (:mod:`ppfctl.loop.userkernels`)
    on the arrays; nothing when ``full`` is :data:`COMMON` or :data:`FULL`.

    The pure-Python leg's callbacks take the arrays; compiled, the choice is
    made on the type of ``full`` (an overload), so the built-ins' code has no
    call in it.
    """
    if isinstance(full, tuple):
        full[i](t, X, work, pc, out)


if JIT_ENABLED:
    from numba import types as _types
    from numba.extending import intrinsic as _intrinsic
    from numba.extending import overload as _overload

    @_intrinsic
    def _data(typingctx, arr):
        """The data pointer of a float64 array, read from its struct: unlike
        ``arr.ctypes`` it takes no reference (two atomic updates per array
        and call, measured at 3x a simple loop's time)."""
        sig = _types.CPointer(_types.float64)(arr)

        def codegen(context, builder, signature, args):
            return context.make_array(signature.args[0])(context, builder, args[0]).data
        return sig, codegen

    @_overload(_builtin_full, inline="always")
    def _builtin_full_typed(full):
        if isinstance(full, (_types.NoneType, _types.BaseTuple)):
            return lambda full: False
        return lambda full: True

    @_overload(_callback, inline="always")
    def _callback_typed(full, i, t, X, work, pc, out):
        if isinstance(full, _types.BaseTuple):
            def call(full, i, t, X, work, pc, out):
                full[i](t, _data(X), _data(work), _data(pc), _data(out))
            return call
        return lambda full, i, t, X, work, pc, out: None


@jit(inline=True)
def _measure(work, X, zr, zr_dot, w, pc):
    """A user's controller's measurements into ``work[:n]`` (codes :data:`SIGNAL_CODES`)."""
    for i in range(int(pc[U_NU])):
        c = int(pc[U_HEAD + i])
        if c < _C0:
            work[i] = X[c]
        elif c == _C0:
            work[i] = zr
        elif c == _C0 + 1:
            work[i] = zr_dot
        else:
            work[i] = w


@jit(inline=True)
def _user_outputs(t, X, zr, zr_dot, w, pc, work, full):
    """A user's controller's outputs into ``work[n_u:n_u + n_y]``; returns ``u``, the first."""
    _measure(work, X, zr, zr_dot, w, pc)
    _callback(full, 1, t, X, work, pc, work)
    return work[int(pc[U_NU])]


@jit
def _work_len(n, kinds, pc):
    """Length of the engine's work vector: the FAC's basis (at most the state's
    length), or a user's controller's measurements and outputs after it."""
    if kinds[1] == _USER:
        return n + int(pc[U_NU]) + int(pc[U_NY])
    return n


@jit(inline=True)
def _force(t, X, zr, zr_dot, w, road_kind, ctrl_kind, pc, work, full):
    """The controller's force (passive: 0; held: the sampled command through the lag).

    ``full`` is :data:`COMMON`, :data:`FULL`, or a user's ``(update, output)``
    callbacks, which compile the FULL code as well.
    """
    if ctrl_kind == 1:
        return proposed_law(t, X, pc)[0]
    if ctrl_kind == 3:
        return held_force(t, pc)
    if full is not None:  # FULL
        if _builtin_full(full) and ctrl_kind == 2:
            return _fac_force(t, X, road_kind, pc, work)
        if ctrl_kind == _USER:
            return _user_outputs(t, X, zr, zr_dot, w, pc, work, full)
    return 0.0


@jit(inline=True)
def _controller_rates(dX, t, X, road_kind, ctrl_kind, pc, work, full):
    """The controller's state rates into ``dX`` (the FAC's weights; a user's
    controller's states, its measurements still in ``work`` from :func:`_force`)."""
    if full is not None:  # FULL
        if _builtin_full(full) and ctrl_kind == 2:
            nc = _n_ctrl(X, road_kind)
            fac_update_into(dX[_C0:_C0 + nc], t, X[_C0:_C0 + nc], X, pc, work[:nc])
        if ctrl_kind == _USER:
            _callback(full, 0, t, X, work, pc, dX)


@jit
def _base_acceleration(a_u, t, zr_dot, road_kind, pr, pw):
    """The reference's base acceleration: the unsprung mass's (eq. 6, 8), or
    the road's in the reading ``reference.base = "road"``."""
    if pr[R_BASE] == 0.0:
        return a_u
    return road_acceleration(t, zr_dot, road_kind, pw)


@jit(inline=True)
def rhs_into(dX, t, X, omega, kinds, pp, pr, pc, pw, pd, work, full):
    """Closed-loop state derivative written into ``dX``; ``kinds = [road_kind, controller_kind]``.

    The signal flow of :func:`ppfctl.closed_loop`, through the blocks' own
    kernels, without allocating: ``work`` (at least as long as ``X``) holds
    the FAC's basis vector. ``full`` (:data:`FULL` or :data:`COMMON`) says
    whether the FAC and the file road are compiled in.
    """
    road_kind = kinds[0]
    ctrl_kind = kinds[1]
    zr, zr_dot = _road(t, X, omega, road_kind, pw, full)
    w = disturbance(t, pd)
    force = _force(t, X, zr, zr_dot, w, road_kind, ctrl_kind, pc, work, full)
    a_s, a_u = plant_accelerations(X, force, zr, zr_dot, w, pp)
    if road_kind == 0:
        dX[X.size - 1] = zr_dot
    dX[0] = X[1]
    dX[1] = a_s
    dX[2] = X[3]
    dX[3] = a_u
    dX[_R0] = X[_R0 + 1]
    dX[_R0 + 1] = reference_acceleration(
        X[_R0], X[_R0 + 1], _base_acceleration(a_u, t, zr_dot, road_kind, pr, pw), pr)
    _controller_rates(dX, t, X, road_kind, ctrl_kind, pc, work, full)


@jit
def _rhs_call(dX, t, X, omega, kinds, pp, pr, pc, pw, pd, work, full):
    """:func:`rhs_into` out of line: for callers that are not per-step or keep
    reference counts anyway, so that its body is not compiled into each."""
    rhs_into(dX, t, X, omega, kinds, pp, pr, pc, pw, pd, work, full)


@jit
def _rhs_new(t, X, omega, kinds, pp, pr, pc, pw, pd, full):
    """Closed-loop state derivative as a new array, ``full`` as in :func:`rhs_into`."""
    dX = np.empty(X.size)
    _rhs_call(dX, t, X, omega, kinds, pp, pr, pc, pw, pd,
              np.empty(_work_len(X.size, kinds, pc)), full)
    return dX


@jit
def rhs(t, X, omega, kinds, pp, pr, pc, pw, pd):
    """Closed-loop state derivative as a new array (see :func:`rhs_into`)."""
    return _rhs_new(t, X, omega, kinds, pp, pr, pc, pw, pd, FULL)


@jit
def _fac_outputs(y, k, t, X, road_kind, pc, work):
    """The FAC's outputs into ``y[k:]``; returns their number (4, or 5 with the PPF)."""
    nc = _n_ctrl(X, road_kind)
    cf = fac_law(t, X, X[_C0:_C0 + nc], pc, work[:nc])
    n = 5 if pc[F_PPF_ON] != 0.0 else 4
    for j in range(n):
        y[k + j] = cf[j]
    return n


@jit
def sample_outputs(Y, T, XS, OM, kinds, pp, pr, pc, pw, pd, full):
    """Fill ``Y[:, k]`` with all closed-loop outputs at the samples
    ``(T[k], XS[:, k])``, ``OM[k]`` being the held noise there.

    In the order of :func:`ppfctl.loop.closedloop.output_labels`, from the blocks'
    kernels (the quantities of :func:`~ppfctl.blocks.plant.plant_output`,
    :func:`~ppfctl.blocks.controllers.proposed.proposed_output` and the road blocks); ``full``
    as in :func:`rhs_into`. One call covers a whole run, so that the
    reference counts of its arrays are taken once, not per sample (see
    ``ppfctl.jit``).
    """
    road_kind = kinds[0]
    ctrl_kind = kinds[1]
    n = XS.shape[0]
    x = np.empty(n)
    y = np.empty(Y.shape[0])
    work = np.empty(_work_len(n, kinds, pc))
    for k in range(Y.shape[1]):
        t = T[k]
        for j in range(n):
            x[j] = XS[j, k]
        zr, zr_dot = _road(t, x, OM[k], road_kind, pw, full)
        w = disturbance(t, pd)
        if ctrl_kind == 1:
            n_c = 0
            for v in proposed_law(t, x, pc):  # iterated: an index could raise IndexError
                y[_YC + n_c] = v
                n_c += 1
        else:
            # the passive and held controllers' only output, u
            y[_YC] = held_force(t, pc) if ctrl_kind == 3 else 0.0
            n_c = 1
            if full is not None:  # FULL
                if ctrl_kind == 2:
                    n_c = _fac_outputs(y, _YC, t, x, road_kind, pc, work)
                if ctrl_kind == _USER:
                    _user_outputs(t, x, zr, zr_dot, w, pc, work, full)
                    n_u = int(pc[U_NU])
                    n_c = int(pc[U_NY])
                    for j in range(n_c):
                        y[_YC + j] = work[n_u + j]
        plant_output_into(y, x, y[_YC], zr, zr_dot, w, pp)
        y[_YR] = x[_R0]
        y[_YR + 1] = x[_R0 + 1]
        m = _YC + n_c
        y[m] = zr
        y[m + 1] = zr_dot
        y[m + 2] = w
        if road_kind == 0:
            y[m + 3] = OM[k]
        for j in range(y.size):
            Y[j, k] = y[j]


@jit
def _fac_funnel_ratio(t, X, pc):
    """``(|xi|/delta, 1)`` of the FAC with PPF (unclipped: a breach is >= 1);
    ``(0, 0)`` for the FAC without."""
    if pc[F_PPF_ON] == 0.0:
        return 0.0, 0
    p = pc.copy()
    p[F_CLIP] = 0.0
    xi = fac_funnel(t, (X[0] - X[2]) - X[_R0], (X[1] - X[3]) - X[_R0 + 1], p)[0]
    dl, du = p[F_RHO + 6], p[F_RHO + 7]
    return (xi / du if xi >= 0 else -xi / dl), 1


@jit(inline=True)
def _proposed_funnel_ratio(t, X, pc):
    """``(r, i)`` of :func:`funnel_ratio` for the proposed controller."""
    r = proposed_xi(t, X, pc)
    worst = 0
    for i in range(3):
        if r[i] >= 1.0:
            return r[i], i + 1
        if r[i] > r[worst]:
            worst = i
    return r[worst], worst + 1


@jit
def _funnel_ratio(t, X, kinds, pc, full):
    """:func:`funnel_ratio` with ``full`` as in ``rhs_into``."""
    ctrl_kind = kinds[1]
    if ctrl_kind == 1:
        return _proposed_funnel_ratio(t, X, pc)
    if full is not None:  # FULL
        if _builtin_full(full) and ctrl_kind == 2:
            return _fac_funnel_ratio(t, X, pc)
    return 0.0, 0


@jit
def funnel_ratio(t, X, kinds, pc):
    """Funnel usage: ``(r, i)`` with r the largest :math:`|\\xi_i|/\\delta_i`.

    ``i`` is the first step (1-3) at or beyond its wall if there is one (a
    later step is then NaN), else the step nearest its wall; ``(0, 0)``
    without a PPF controller. The FAC with PPF has one funnel (step 1).
    """
    return _funnel_ratio(t, X, kinds, pc, FULL)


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
def _radau_attempt(t, X, f, h, Xn, fn, st, J, LUr, LUc, pivr, pivc, Q, y_old, B, scale,
                   ZE, Xs, fs, fr, dr, fc, dc, rtol, atol, newton_tol, omega, kinds, pp,
                   pr, pc, pw, pd, work, full):
    """Try one Radau step of size h from ``(t, X)`` with ``f = f(t, X)``.

    Returns ``(accepted, h_next, rhs_evaluations)``; an accepted step leaves
    the new state and its derivative in ``Xn`` and ``fn``. The Jacobian, LU
    factors, dense output and step history live in ``st``, ``J``, ``LUr``,
    ``LUc``, ``pivr``, ``pivc``, ``Q``, ``y_old`` and are updated in place; the
    others are work arrays (:func:`_radau_work`).
    """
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


@jit
def _other_step(method, t, X, f, h, Xn, fn, omega, kinds, pp, pr, pc, pw, pd, rtol, atol,
                t_lo, full):
    """One step of ``ros23``, ``rk4`` or ``euler`` into ``Xn``, ``fn``; returns
    ``(error norm, rhs evaluations)`` (fixed steps: 0, or inf when not finite)."""
    if method == 0:
        X_r, f_r, err = _ros23_step(t, X, f, h, omega, kinds, pp, pr, pc, pw, pd, rtol, atol,
                                    t_lo, full)
        _copy(Xn, X_r)
        _copy(fn, f_r)
        return err, X.size + 4
    _copy(Xn, _fixed_step(method, t, X, h, omega, kinds, pp, pr, pc, pw, pd, full))
    # fixed steps record only at stops: their f stays the interval's
    _copy(fn, f)
    return (0.0 if _finite(Xn) else math.inf), (4 if method == 2 else 1)


@jit
def _record(T, XS, OM, k, t, x, omega):
    """Store sample ``k``: time, state (column ``k``, no view) and held noise."""
    T[k] = t
    for j in range(x.size):
        XS[j, k] = x[j]
    OM[k] = omega


def integrate(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
              max_steps, clip, kinds, pp, pr, pc, pw, pd, nout, callbacks=None):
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
    kinds, pp, pr, pc, pw, pd : ndarrays
        Road and controller kernel codes (:data:`ROAD_KINDS`, :data:`KERNELS`)
        and the packed parameters of the plant, reference, controller, road
        and disturbance.
    nout : int
        Number of outputs.
    callbacks : tuple, optional
        A user's controller's ``(update, output)`` callbacks
        (:func:`ppfctl.loop.userkernels.compile_kernels`), for the kernel ``"user"``.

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
    args = (method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max, max_steps,
            clip, kinds, pp, pr, pc, pw, pd, nout)
    if callbacks is not None:
        return _integrate_user(*args, callbacks)
    return _entry(method, kinds)(*args)


def _entry(method, kinds):
    if kinds[0] == _FILE_ROAD or kinds[1] == _FAC or method not in (1, 4):
        return _integrate_full
    return _integrate_common


def load_integrate(*args, callbacks=None) -> float:
    """Compile (or load from the cache) what :func:`integrate` will run on `args`.

    Takes the arguments of :func:`integrate`; returns the seconds spent, 0
    when that entry point is already in memory (:func:`ppfctl.jit.load`).
    """
    if callbacks is not None:
        return load(_integrate_user, *args, callbacks)
    return load(_entry(args[0], args[11]), *args)


# one compiled entry per value of ``full``, each compiled on its first use
@jit(nogil=True)
def _integrate_common(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
                      max_steps, clip, kinds, pp, pr, pc, pw, pd, nout):
    return _integrate(COMMON, method, stops, seg_omega, t_out, X0, rtol, atol, h_init,
                      h_max, max_steps, clip, kinds, pp, pr, pc, pw, pd, nout)


@jit(nogil=True)
def _integrate_full(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
                    max_steps, clip, kinds, pp, pr, pc, pw, pd, nout):
    return _integrate(FULL, method, stops, seg_omega, t_out, X0, rtol, atol, h_init,
                      h_max, max_steps, clip, kinds, pp, pr, pc, pw, pd, nout)


# every user's controller shares this entry: its callbacks are of one type
@jit(nogil=True)
def _integrate_user(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
                    max_steps, clip, kinds, pp, pr, pc, pw, pd, nout, callbacks):
    return _integrate(callbacks, method, stops, seg_omega, t_out, X0, rtol, atol, h_init,
                      h_max, max_steps, clip, kinds, pp, pr, pc, pw, pd, nout)


@jit
def _integrate(full, method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
               max_steps, clip, kinds, pp, pr, pc, pw, pd, nout):
    """:func:`integrate`, compiled once for :data:`FULL` and once for :data:`COMMON`."""
    n = X0.size
    nrec = t_out.size
    # the samples' times, states (signal-major: each state one contiguous row,
    # as TimeResponseData keeps them) and held noise; the outputs follow from
    # them after the run (sample_outputs)
    T = np.empty(nrec)
    XS = np.empty((n, nrec))
    OM = np.empty(nrec)
    # state, its derivative, the step's result and the previous accepted step
    # live in fixed buffers, copied rather than rebound (see ``ppfctl.jit``)
    X = X0.copy()
    f = np.empty(n)
    Xn = np.empty(n)
    fn = np.empty(n)
    X_prev = np.empty(n)
    f_prev = np.empty(n)
    xs = np.empty(n)
    work = np.empty(_work_len(n, kinds, pc))
    t = stops[0]
    k = 0
    status = OK
    t_event = math.nan
    step_index = 0
    breach_t = math.nan
    breach_step = 0
    counters = np.zeros(3, dtype=np.int64)
    worst, idx = _funnel_ratio(t, X, kinds, pc, full)
    if worst >= 1.0:
        # Theorem 1's initial condition fails
        breach_t = t
        breach_step = idx
        if not clip:  # there is no first sample to keep
            return T[:0], np.empty((nout, 0)), XS[:, :0], BREACH, t, idx, breach_t, \
                breach_step, worst, counters
    tol_t = 1e-12 * max(1.0, abs(stops[-1]))
    while k < nrec and t_out[k] <= t + tol_t:
        _record(T, XS, OM, k, t_out[k], X, seg_omega[0])
        k += 1
    n_acc = 0
    n_rej = 0
    nfev = 0
    h = h_init
    fixed = method == 2 or method == 3
    order = 3.0 if method == 0 else 5.0
    # Radau's state and work arrays (unused by the other methods)
    st, J, LUr, LUc, pivr, pivc, Q, y_old, B, scale, ZE, Xs, fs, fr, dr, fc, dc = \
        _radau_work(n)
    if method == 4:
        _rhs_call(f, t, X, seg_omega[0], kinds, pp, pr, pc, pw, pd, work, full)
        _jacobian_into(J, t, X, f, seg_omega[0], kinds, pp, pr, pc, pw, pd, work, full, Xs,
                       fs, atol, rtol)
        st[_CUR_JAC] = 1.0
    newton_tol = max(10.0 * 2.220446049250313e-16 / rtol, min(0.03, rtol ** 0.5))
    t_prev = t
    K = np.empty((7, n))  # dopri5's stage slopes and work vector
    ks = np.empty(n)
    for i in range(stops.size - 1):
        t_end = stops[i + 1]
        om = seg_omega[i]
        rhs_into(f, t, X, om, kinds, pp, pr, pc, pw, pd, work, full)
        nfev += 1
        while t < t_end:
            span = t_end - t
            hs = h_init if fixed else min(h, h_max)
            if hs >= span * (1 - 1e-9):
                hs = span
            elif hs > 0.5 * span and not fixed:
                hs = 0.5 * span  # two even steps rather than a sliver
            if method == 4:
                acc, h_next, nf = _radau_attempt(
                    t, X, f, hs, Xn, fn, st, J, LUr, LUc, pivr, pivc, Q, y_old, B, scale,
                    ZE, Xs, fs, fr, dr, fc, dc, rtol, atol, newton_tol, om, kinds, pp, pr,
                    pc, pw, pd, work, full)
                nfev += nf
                err = 0.0 if acc else 2.0
            elif method == 1:
                err = _dopri5_step(t, X, f, hs, Xn, fn, K, ks, om, kinds, pp, pr, pc, pw,
                                   pd, work, full, rtol, atol)
                nfev += 6
            elif full is not None:  # FULL
                err, nf = _other_step(method, t, X, f, hs, Xn, fn, om, kinds, pp, pr, pc,
                                      pw, pd, rtol, atol, stops[i], full)
                nfev += nf
            ok = _finite(Xn) and math.isfinite(err)
            if ok and err <= 1.0:
                t_prev = t
                _copy(X_prev, X)
                _copy(f_prev, f)
                t = t_end if hs == span else t + hs
                _copy(X, Xn)
                _copy(f, fn)
                n_acc += 1
                if method == 4:
                    h = h_next
                elif not fixed:
                    fac = 0.9 * (1.0 / max(err, 1e-10)) ** (1.0 / order)
                    h = hs * min(5.0, max(0.2, fac))
                # outputs inside the step (dense output) and at its end
                while k < nrec and t_out[k] <= t + tol_t:
                    if t_out[k] >= t - tol_t:
                        _record(T, XS, OM, k, t_out[k], X,
                                seg_omega[i + 1] if t == t_end else om)
                    else:
                        _hermite_into(xs, t_prev, X_prev, f_prev, t, X, f, t_out[k])
                        _record(T, XS, OM, k, t_out[k], xs, om)
                    k += 1
                r, idx = _funnel_ratio(t, X, kinds, pc, full)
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
                    r, idx = _funnel_ratio(t, X, kinds, pc, full)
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
    Y = np.empty((nout, k))
    sample_outputs(Y, T, XS, OM, kinds, pp, pr, pc, pw, pd, full)
    return T[:k], Y, XS[:, :k], status, t_event, step_index, breach_t, breach_step, \
        worst, counters
