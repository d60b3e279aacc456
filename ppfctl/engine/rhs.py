"""The closed loop's right-hand side, composed from the block functions.

The composed functions call exactly the block functions that the
python-control blocks wrap (:mod:`ppfctl.blocks.plant`,
:mod:`ppfctl.blocks.reference`, :mod:`ppfctl.blocks.controllers`,
:mod:`ppfctl.blocks.roads`), in the order of the signal flow of
:func:`ppfctl.closed_loop`. Everything here compiles with numba (or runs as
plain Python when numba is absent).

Controllers
-----------
The controller's kernel is chosen by its spec (:mod:`ppfctl.loop.registry`), not
by its name: the built-ins' kernels (:data:`~ppfctl.loop.layout.KERNELS`) are compiled into the
engine and inlined into the right-hand side, as before the registry; a
user's kernels reach it as numba first-class functions, C callbacks of one
signature (:mod:`ppfctl.loop.userkernels`), carried in place of ``full``. The
built-ins keep their inlined path because it is their measured speed (the
passive and proposed loops' per-step code keeps no reference counts, see
:mod:`ppfctl.jit`); routing them through callbacks would only add a call per
evaluation. Every user's controller shares one compiled entry point
(``_integrate_user`` of :mod:`ppfctl.engine.driver`, cached on disk), so a new
controller costs the compilation of its own small kernels only. The loop's
offsets (the reference's and the controller's states, the controller's
outputs) are taken from the blocks' labels, the order of
:func:`ppfctl.closed_loop`.
"""
from __future__ import annotations

import math

import numpy as np

from ..blocks.controllers.common import FUNNEL
from ..blocks.controllers.fac import (F_CLIP, F_PPF_ON, F_RHO, fac_funnel, fac_law,
                                      fac_update_into)
from ..blocks.controllers.held import held_force
from ..blocks.controllers.proposed import proposed_law, proposed_xi
from ..blocks.plant import plant_accelerations, plant_output_into
from ..blocks.reference import R_BASE, reference_acceleration
from ..blocks.roads import (bump_road, disturbance, random_road_rate, road_acceleration,
                            sine_road, table_road)
from ..jit import jit
from ..blocks.signals import ROAD_KINDS
from ..loop.layout import KERNELS, X_CONTROLLER, X_REFERENCE, Y_CONTROLLER, Y_REFERENCE
from ..loop.userkernels import JIT_ENABLED, U_HEAD, U_NF, U_NP, U_NU, U_NY
from .contract import FULL

__all__ = ["rhs", "rhs_into", "sample_outputs", "funnel_ratio", "step_funnel_ratio"]


_USER = KERNELS["user"]
_PROPOSED = KERNELS["proposed"]
_HELD = KERNELS["held"]
_RANDOM = ROAD_KINDS["random"]
_BUMP = ROAD_KINDS["bump"]
# the kinds that need FULL
_FILE_ROAD = ROAD_KINDS["file"]
_FAC = KERNELS["fac"]
_FUNNEL_DL, _FUNNEL_DU = FUNNEL.offset("delta_L"), FUNNEL.offset("delta_U")


@jit
def _road(t, X, omega, road_kind, pw, full):
    """``(zr, zr_dot)`` of the road at t (random road: the last state)."""
    if road_kind == _RANDOM:
        zr = X[X.size - 1]
        return zr, random_road_rate(zr, omega, pw)
    if road_kind == _BUMP:
        return bump_road(t, pw)
    if full is not None:  # FULL
        if _builtin_full(full) and road_kind == _FILE_ROAD:
            return table_road(t, pw)
    return sine_road(t, pw)


@jit
def _n_ctrl(X, road_kind):
    """Number of controller states (between the reference's and the road's)."""
    return X.size - X_CONTROLLER - (1 if road_kind == _RANDOM else 0)


@jit
def _fac_force(t, X, road_kind, pc, work):
    """The FAC's force; its basis vector goes to ``work``."""
    nc = _n_ctrl(X, road_kind)
    return fac_law(t, X, X[X_CONTROLLER:X_CONTROLLER + nc], pc, work[:nc])[0]


def _builtin_full(full):
    """True for :data:`~ppfctl.engine.contract.FULL`: the FAC, the file road and the other methods are
    compiled in. False for a user's callbacks, so that their loop compiles
    none of the FAC's out-of-line calls (whose reference counts would cost
    the loop 3x its time, measured in ``benchmarks/``), and for COMMON."""
    return full is not None and not isinstance(full, tuple)


def _user_full(full):
    """True for a user's callbacks, whose loop has no other controller
    (:func:`ppfctl.engine.driver.integrate` takes callbacks only for the
    kernel ``"user"``).

    The choice is made on the type, not on the kernel code: a branch on the
    code left the built-ins' kernels in the user's loop, with the arrays
    read for the last time in each of its branches, which kept their
    reference counts (54 increments and as many decrements per dopri5 step,
    counted in the compiled code; 1.5x the user's loop's time)."""
    return isinstance(full, tuple)


def _callback(full, i, t, X, work, pc, out):
    """Call callback ``full[i]`` of a user's kernels (:mod:`ppfctl.loop.userkernels`)
    on the arrays; nothing when ``full`` is :data:`~ppfctl.engine.contract.COMMON` or :data:`~ppfctl.engine.contract.FULL`.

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
    def _c_call(typingctx, fn, t, X, work, pc, out):
        """Call first-class function ``fn`` (a :func:`~numba.cfunc` of
        :data:`~ppfctl.loop.userkernels.SIGNATURE`) at its C address with the
        arrays' data pointers. numba's own call of a first-class function
        also compiles a call through the numba calling convention and a
        fallback that looks the address up under the GIL, both of which can
        raise: the functions the call is inlined into would then keep the
        reference counts of all their arrays (measured at 3x the passive
        loop's time); a C callback cannot raise. The data pointers are read
        from the arrays' structs: unlike ``arr.ctypes`` that takes no
        reference."""
        sig = _types.void(fn, t, X, work, pc, out)

        def codegen(context, builder, signature, args):
            addr = builder.extract_value(args[0], 0)  # the cfunc's C address
            ptrs = [context.make_array(a)(context, builder, v).data
                    for a, v in zip(signature.args[2:], args[2:])]
            fnptr = builder.bitcast(addr, context.get_value_type(signature.args[0].ftype))
            builder.call(fnptr, [args[1]] + ptrs)
            return context.get_dummy_value()
        return sig, codegen

    @_overload(_builtin_full, inline="always")
    def _builtin_full_typed(full):
        if isinstance(full, (_types.NoneType, _types.BaseTuple)):
            return lambda full: False
        return lambda full: True

    @_overload(_user_full, inline="always")
    def _user_full_typed(full):
        if isinstance(full, _types.BaseTuple):
            return lambda full: True
        return lambda full: False

    @_overload(_callback, inline="always")
    def _callback_typed(full, i, t, X, work, pc, out):
        if isinstance(full, _types.BaseTuple):
            def call(full, i, t, X, work, pc, out):
                _c_call(full[i], t, X, work, pc, out)
            return call
        return lambda full, i, t, X, work, pc, out: None


@jit(inline=True)
def _measure(work, X, zr, zr_dot, w, pc):
    """A user's controller's measurements into ``work[:n]`` (codes :data:`~ppfctl.loop.layout.SIGNAL_CODES`)."""
    for i in range(int(pc[U_NU])):
        c = int(pc[U_HEAD + i])
        if c < X_CONTROLLER:
            work[i] = X[c]
        elif c == X_CONTROLLER:
            work[i] = zr
        elif c == X_CONTROLLER + 1:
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

    ``full`` is :data:`~ppfctl.engine.contract.COMMON`, :data:`~ppfctl.engine.contract.FULL`, or a user's ``(update, output)``
    callbacks, which compile the FULL code as well.
    """
    if full is not None:  # FULL
        if _user_full(full):
            return _user_outputs(t, X, zr, zr_dot, w, pc, work, full)
    if ctrl_kind == _PROPOSED:
        return proposed_law(t, X, pc)[0]
    if ctrl_kind == _HELD:
        return held_force(t, pc)
    if full is not None:  # FULL
        if _builtin_full(full) and ctrl_kind == _FAC:
            return _fac_force(t, X, road_kind, pc, work)
    return 0.0


@jit(inline=True)
def _controller_rates(dX, t, X, road_kind, ctrl_kind, pc, work, full):
    """The controller's state rates into ``dX`` (the FAC's weights; a user's
    controller's states, its measurements still in ``work`` from :func:`_force`)."""
    if full is not None:  # FULL
        if _user_full(full):
            _callback(full, 0, t, X, work, pc, dX)
        elif _builtin_full(full) and ctrl_kind == _FAC:
            nc = _n_ctrl(X, road_kind)
            fac_update_into(dX[X_CONTROLLER:X_CONTROLLER + nc], t, X[X_CONTROLLER:X_CONTROLLER + nc], X, pc, work[:nc])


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
    the FAC's basis vector. ``full`` (:data:`~ppfctl.engine.contract.FULL` or :data:`~ppfctl.engine.contract.COMMON`) says
    whether the FAC and the file road are compiled in.
    """
    road_kind = kinds[0]
    ctrl_kind = kinds[1]
    zr, zr_dot = _road(t, X, omega, road_kind, pw, full)
    w = disturbance(t, pd)
    force = _force(t, X, zr, zr_dot, w, road_kind, ctrl_kind, pc, work, full)
    a_s, a_u = plant_accelerations(X, force, zr, zr_dot, w, pp)
    if road_kind == _RANDOM:
        dX[X.size - 1] = zr_dot
    dX[0] = X[1]
    dX[1] = a_s
    dX[2] = X[3]
    dX[3] = a_u
    dX[X_REFERENCE] = X[X_REFERENCE + 1]
    dX[X_REFERENCE + 1] = reference_acceleration(
        X[X_REFERENCE], X[X_REFERENCE + 1], _base_acceleration(a_u, t, zr_dot, road_kind, pr, pw), pr)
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
    cf = fac_law(t, X, X[X_CONTROLLER:X_CONTROLLER + nc], pc, work[:nc])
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
        if ctrl_kind == _PROPOSED:
            n_c = 0
            for v in proposed_law(t, x, pc):  # iterated: an index could raise IndexError
                y[Y_CONTROLLER + n_c] = v
                n_c += 1
        else:
            # the passive and held controllers' only output, u
            y[Y_CONTROLLER] = held_force(t, pc) if ctrl_kind == _HELD else 0.0
            n_c = 1
            if full is not None:  # FULL
                if ctrl_kind == _FAC:
                    n_c = _fac_outputs(y, Y_CONTROLLER, t, x, road_kind, pc, work)
                if ctrl_kind == _USER:
                    _user_outputs(t, x, zr, zr_dot, w, pc, work, full)
                    n_u = int(pc[U_NU])
                    n_c = int(pc[U_NY])
                    for j in range(n_c):
                        y[Y_CONTROLLER + j] = work[n_u + j]
        plant_output_into(y, x, y[Y_CONTROLLER], zr, zr_dot, w, pp)
        y[Y_REFERENCE] = x[X_REFERENCE]
        y[Y_REFERENCE + 1] = x[X_REFERENCE + 1]
        m = Y_CONTROLLER + n_c
        y[m] = zr
        y[m + 1] = zr_dot
        y[m + 2] = w
        if road_kind == _RANDOM:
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
    xi = fac_funnel(t, (X[0] - X[2]) - X[X_REFERENCE], (X[1] - X[3]) - X[X_REFERENCE + 1], p)[0]
    dl, du = p[F_RHO + _FUNNEL_DL], p[F_RHO + _FUNNEL_DU]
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
    if ctrl_kind == _PROPOSED:
        return _proposed_funnel_ratio(t, X, pc)
    if full is not None:  # FULL
        if _builtin_full(full) and ctrl_kind == _FAC:
            return _fac_funnel_ratio(t, X, pc)
    return 0.0, 0


@jit
def _user_funnel_ratio(t, X, omega, road_kind, pc, pw, pd, work, full):
    """``(r, i)`` of a user's funnel outputs: the largest ``|value|`` and its
    1-based place in the spec's funnels, the first at or beyond 1 if there
    is one (NaN counts as inf).

    Out of line: inlined in the IR (``inline=True``), its loop trips numba's
    IR scope checks (NumbaIRAssumptionWarning); called once per accepted
    step, it costs the loop about 15 % (``benchmarks/``)."""
    n_u = int(pc[U_NU])
    zr, zr_dot = _road(t, X, omega, road_kind, pw, full)
    _user_outputs(t, X, zr, zr_dot, disturbance(t, pd), pc, work, full)
    base = U_HEAD + n_u + int(pc[U_NP])
    r = 0.0
    k = 1
    hit = False
    for i in range(int(pc[U_NF])):
        v = abs(work[n_u + int(pc[base + i])])
        if v != v:
            v = math.inf
        if not hit and (v >= 1.0 or v > r):
            r = v
            k = i + 1
            hit = v >= 1.0
    return r, k


def step_funnel_ratio(t, X, omega, kinds, pc, pw, pd, work, full):
    """:func:`funnel_ratio` of the loop's state, for the integrator's test
    after each step (``work`` may be overwritten).

    A user's funnel outputs are evaluated through its callbacks: their
    tuple then has three entries (:meth:`~ppfctl.loop.registry.ControllerSpec.callbacks`),
    two without funnels, so that the choice is made on the type (an
    overload, as ``_callback``): a run-time branch would keep the
    arrays' reference counts in the user's loop (measured at 3x its time).
    """
    if isinstance(full, tuple):
        if len(full) == 3:
            return _user_funnel_ratio(t, X, omega, kinds[0], pc, pw, pd, work, full)
        return 0.0, 0
    return _funnel_ratio(t, X, kinds, pc, full)


if JIT_ENABLED:
    @_overload(step_funnel_ratio, inline="always")
    def _step_funnel_ratio_typed(t, X, omega, kinds, pc, pw, pd, work, full):
        if isinstance(full, _types.BaseTuple):
            if len(full.types) == 3:
                def user(t, X, omega, kinds, pc, pw, pd, work, full):
                    return _user_funnel_ratio(t, X, omega, kinds[0], pc, pw, pd, work, full)
                return user
            return lambda t, X, omega, kinds, pc, pw, pd, work, full: (0.0, 0)
        return lambda t, X, omega, kinds, pc, pw, pd, work, full: _funnel_ratio(
            t, X, kinds, pc, full)


@jit
def funnel_ratio(t, X, kinds, pc):
    """Funnel usage: ``(r, i)`` with r the largest :math:`|\\xi_i|/\\delta_i`.

    ``i`` is the first step (1-3) at or beyond its wall if there is one (a
    later step is then NaN), else the step nearest its wall; ``(0, 0)``
    without a PPF controller. The FAC with PPF has one funnel (step 1).
    """
    return _funnel_ratio(t, X, kinds, pc, FULL)
