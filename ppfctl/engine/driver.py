"""The driver of the default engine: :func:`integrate` runs a method over the
loop's right-hand side interval by interval between *stops*.

Stops are the discontinuities of the input (the hold instants of the random
road, the update instants of a sampled controller) and, for the methods
without dense output, the output instants. A held value is constant on each
interval, so no step straddles a jump. dopri5's steps may cross output
instants, which it interpolates (cubic Hermite on the step's end values and
slopes). Each method is a module of this package with the step contract of
:mod:`ppfctl.engine.contract`; the right-hand side is
:mod:`ppfctl.engine.rhs`.

Methods
-------
``"radau"``
    Radau IIA of order 5 (RADAU5 / SciPy's ``Radau``), simplified Newton with a
    finite-difference Jacobian reused while Newton converges: for the stiff
    PPF loops, whose log barriers make the stiffness strongly nonlinear
    (:mod:`ppfctl.engine.radau`).
``"ros23"``
    Rosenbrock 2(3) pair of Shampine & Reichelt (MATLAB's ``ode23s``), L-stable.
    Linearly implicit, it needs 20-30x more steps than Radau near a funnel
    wall; kept for comparisons with MATLAB runs (:mod:`ppfctl.engine.rosenbrock`).
``"dopri5"``
    Dormand-Prince 5(4) (``ode45``) with step-size control: for non-stiff loops
    (:mod:`ppfctl.engine.explicit`).
``"rk4"``, ``"euler"``
    Fixed steps of size ``h``, as a Simulink user would run them (the
    numerical artefacts they produce are in the readings grid of
    :doc:`/readings`; :mod:`ppfctl.engine.explicit`).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import jit, load
from .common import _copy, _finite
from .contract import BREACH, COMMON, FULL, MAX_STEPS, NONFINITE, OK, STEP_UNDERFLOW
from .explicit import _dopri5_step, _fixed_step, _hermite_into
from .radau import _radau_attempt, _radau_start, _radau_work
from .rhs import _FAC, _FILE_ROAD, _work_len, rhs_into, sample_outputs, step_funnel_ratio
from .rosenbrock import _ros23_step

__all__ = ["Integration", "integrate", "load_integrate"]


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


class Integration(NamedTuple):
    """What :func:`integrate` returns: the record of a run and how it ended."""

    #: Recorded times, up to the last output instant reached.
    T: np.ndarray
    #: Outputs at those times, ``(nout, n)``.
    Y: np.ndarray
    #: States at those times, ``(nstates, n)``.
    X: np.ndarray
    #: ``OK``, ``BREACH``, ``STEP_UNDERFLOW``, ``NONFINITE`` or ``MAX_STEPS``
    #: (:mod:`ppfctl.engine.contract`).
    status: int
    #: Time at which the run stopped early; NaN if it did not.
    t_event: float
    #: Funnel step (1-3) that stopped it, or the one nearest its wall.
    step_index: int
    #: First instant a funnel was breached (NaN if never); with ``clip`` the run
    #: goes on after it.
    breach_t: float
    #: The funnel step of that breach (0 if never).
    breach_step: int
    #: Largest :math:`|\\xi_i|/\\delta_i` seen at accepted steps.
    worst_ratio: float
    #: ``[accepted, rejected, rhs evaluations]``.
    counters: np.ndarray


def integrate(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
              max_steps, clip, kinds, pp, pr, pc, pw, pd, nout, callbacks=None):
    """Integrate the closed loop from ``stops[0]`` to ``stops[-1]``.

    Parameters
    ----------
    method : int
        Index into :data:`~ppfctl.engine.contract.METHODS`.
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
        Road and controller kernel codes (:data:`~ppfctl.blocks.signals.ROAD_KINDS`, :data:`~ppfctl.loop.layout.KERNELS`)
        and the packed parameters of the plant, reference, controller, road
        and disturbance.
    nout : int
        Number of outputs.
    callbacks : tuple, optional
        A user's controller's ``(update, output)`` callbacks (``(update,
        output, output)`` with funnel signals, tested after each step)
        (:func:`ppfctl.loop.userkernels.compile_kernels`), for the kernel ``"user"``.

    Returns
    -------
    Integration
        The record and how the run ended (the compiled entry points return
        the same fields as a plain tuple: numba takes no class here).
    """
    args = (method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max, max_steps,
            clip, kinds, pp, pr, pc, pw, pd, nout)
    if callbacks is not None:
        return Integration(*_integrate_user(*args, callbacks))
    return Integration(*_entry(method, kinds)(*args))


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
# (two of them compiled: with and without funnel outputs)
@jit(nogil=True)
def _integrate_user(method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
                    max_steps, clip, kinds, pp, pr, pc, pw, pd, nout, callbacks):
    return _integrate(callbacks, method, stops, seg_omega, t_out, X0, rtol, atol, h_init,
                      h_max, max_steps, clip, kinds, pp, pr, pc, pw, pd, nout)


@jit
def _integrate(full, method, stops, seg_omega, t_out, X0, rtol, atol, h_init, h_max,
               max_steps, clip, kinds, pp, pr, pc, pw, pd, nout):
    """:func:`integrate`, compiled once for :data:`~ppfctl.engine.contract.FULL` and once for :data:`~ppfctl.engine.contract.COMMON`."""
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
    worst, idx = step_funnel_ratio(t, X, seg_omega[0], kinds, pc, pw, pd, work, full)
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
    rw = _radau_work(n)
    if method == 4:
        _radau_start(rw, t, X, f, seg_omega[0], kinds, pp, pr, pc, pw, pd, work, full, atol,
                     rtol)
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
                acc, h_next, nf = _radau_attempt(t, X, f, hs, Xn, fn, rw, rtol, atol,
                                                 newton_tol, om, kinds, pp, pr, pc, pw, pd,
                                                 work, full)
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
                r, idx = step_funnel_ratio(t, X, om, kinds, pc, pw, pd, work, full)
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
                    r, idx = step_funnel_ratio(t, X, om, kinds, pc, pw, pd, work, full)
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
