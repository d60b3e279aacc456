"""A user's controller kernels, compiled for the default engine.

A controller that is not built into the engine is a pair of plain functions
``update(t, x, u, p)`` (its states' rates) and ``output(t, x, u, p)`` (its
outputs, ``u`` first), where ``x`` are its states, ``u`` its measurements and
``p`` its parameters, each a float64 vector; they may return a tuple (fastest:
nothing is allocated) or an array. :func:`compile_kernels` compiles each with
numba and wraps it in a C callback of the fixed signature
``SIGNATURE``, so that one compiled integrator serves every user's
controller (a numba first-class function type: the integrator is compiled
once for the type and cached on disk, and a call costs a few nanoseconds).

The callback reads its sizes from the head of the packed parameter vector
(:func:`pack_user`): the number of measurements, states and outputs, where
the controller's states begin in the loop's state vector, and the
measurements' signal codes (:data:`ppfctl.loop.closedloop.MEASURABLE`). The
indices of the funnel outputs close the vector, for the engine's breach
test after each step. The
engine gathers the measurements into the first entries of its work vector;
the output callback writes its outputs after them and the update callback
writes the rates into the loop's state derivative at the controller's
offset.
"""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..blocks.controllers.common import saturate
from ..jit import JIT_ENABLED, jit

__all__ = ["U_NU", "U_NX", "U_NY", "U_XOFF", "U_NP", "U_NF", "U_HEAD", "pack_user",
           "compile_kernels",
           "linear_update", "linear_output"]

# head of the packed vector: sizes, the states' offset, the number of funnel
# outputs, then one signal code per measurement, the parameters and the
# funnel outputs' indices
U_NU, U_NX, U_NY, U_XOFF, U_NP, U_NF = range(6)
U_HEAD = 6

if JIT_ENABLED:
    import warnings

    import numba as _nb
    from numba import carray, types
    from numba.core.errors import NumbaExperimentalFeatureWarning

    # the callbacks' type is numba's first-class function type, which it
    # flags as experimental at every compilation of a caller (the message
    # starts with a terminal colour code, hence the leading .*)
    warnings.filterwarnings("ignore", message=".*First-class function type",
                            category=NumbaExperimentalFeatureWarning)

    _PTR = types.CPointer(types.float64)
    #: ``void(t, X, work, pc, out)`` of both callbacks.
    SIGNATURE = types.void(types.float64, _PTR, _PTR, _PTR, _PTR)
else:  # pragma: no cover - the pure-Python leg passes the arrays themselves
    SIGNATURE = None

    def carray(a, n):
        return a[:n]


def pack_user(codes, n_states: int, n_outputs: int, state_offset: int,
              params, funnels=()) -> np.ndarray:
    """The packed vector of a user's controller: head, signal codes,
    parameters, funnel outputs.

    Parameters
    ----------
    codes : sequence of int
        Signal code of each measurement, in the kernel's input order.
    n_states, n_outputs : int
        Sizes of ``x`` and of the output kernel's result.
    state_offset : int
        Index of the controller's first state in the loop's state vector.
    params : sequence of float
        The kernel's ``p``.
    funnels : sequence of int
        Indices in the output kernel's result of the funnel signals (a
        breach is ``|value| >= 1``).
    """
    head = [len(codes), n_states, n_outputs, state_offset, len(params), len(funnels)]
    return np.array(head + [float(c) for c in codes] + [float(v) for v in params]
                    + [float(i) for i in funnels], dtype=float)


def _wrap_output(fn: Callable):
    def cb(t, Xp, wp, pp, outp):
        head = carray(pp, U_HEAD)
        n_u, n_x, n_y = int(head[U_NU]), int(head[U_NX]), int(head[U_NY])
        off, p0 = int(head[U_XOFF]), U_HEAD + int(head[U_NU])
        x = carray(Xp, off + n_x)[off:]
        work = carray(wp, n_u + n_y)
        p = carray(pp, p0 + int(head[U_NP]))[p0:]
        y = fn(t, x, work[:n_u], p)
        out = carray(outp, n_u + n_y)
        for i in range(n_y):
            out[n_u + i] = y[i]
    return cb


def _wrap_update(fn: Callable):
    def cb(t, Xp, wp, pp, outp):
        head = carray(pp, U_HEAD)
        n_u, n_x, off = int(head[U_NU]), int(head[U_NX]), int(head[U_XOFF])
        p0 = U_HEAD + n_u
        x = carray(Xp, off + n_x)[off:]
        work = carray(wp, n_u)
        p = carray(pp, p0 + int(head[U_NP]))[p0:]
        dx = fn(t, x, work, p)
        out = carray(outp, off + n_x)
        for i in range(n_x):
            out[off + i] = dx[i]
    return cb


def _no_update(t, Xp, wp, pp, outp):
    """A static controller's update callback: no states, nothing to write."""


def _linear_update_cb(t, Xp, wp, pp, outp):
    """:func:`linear_update` as a callback, written into the loop's derivative
    in place: the generic wrapper would allocate the kernel's result at every
    call, which costs a gain or StateSpace controller half the passive loop."""
    head = carray(pp, U_HEAD)
    n_u, n_x, off = int(head[U_NU]), int(head[U_NX]), int(head[U_XOFF])
    p0 = U_HEAD + n_u
    _affine_into(carray(outp, off + n_x), off, carray(Xp, off + n_x)[off:], carray(wp, n_u),
                 carray(pp, p0 + n_x * n_x + n_x * n_u)[p0:], 0, n_x * n_x, n_x)


def _linear_output_cb(t, Xp, wp, pp, outp):
    """:func:`linear_output` as a callback, written after the measurements in place."""
    head = carray(pp, U_HEAD)
    n_u, n_x, n_y, off = int(head[U_NU]), int(head[U_NX]), int(head[U_NY]), int(head[U_XOFF])
    p0 = U_HEAD + n_u
    c0 = n_x * n_x + n_x * n_u
    d0 = c0 + n_y * n_x
    out = carray(outp, n_u + n_y)
    p = carray(pp, p0 + d0 + n_y * n_u + 1)[p0:]
    _affine_into(out, n_u, carray(Xp, off + n_x)[off:], carray(wp, n_u), p, c0, d0, n_y)
    out[n_u] = saturate(out[n_u], p[d0 + n_y * n_u])


_COMPILED: dict = {}


def _njit(f: Callable) -> Callable:
    if not JIT_ENABLED or hasattr(f, "py_func"):
        return f
    return _nb.njit(error_model="numpy")(f)


def compile_kernels(update: Callable | None, output: Callable) -> tuple[tuple, float]:
    """The engine's ``(update, output)`` callbacks of a user's kernels, and the
    seconds their compilation took (0 when this process compiled them before).

    `update` None is a static controller. Plain Python functions are
    compiled with numba first (nopython mode: they must be numba-compilable).
    """
    key = (update, output)
    t0 = time.perf_counter()
    if key not in _COMPILED:
        upd = _DIRECT.get(update) or (_no_update if update is None else
                                      _wrap_update(_njit(update)))
        out = _DIRECT.get(output) or _wrap_output(_njit(output))
        if JIT_ENABLED:
            upd = _nb.cfunc(SIGNATURE, error_model="numpy")(upd)
            out = _nb.cfunc(SIGNATURE, error_model="numpy")(out)
        _COMPILED[key] = (upd, out)
        return _COMPILED[key], time.perf_counter() - t0
    return _COMPILED[key], 0.0


@jit
def _linear_sizes(x, u, p):
    n_x, n_u = x.size, u.size
    n_y = (p.size - 1 - n_x * n_x - n_x * n_u) // (n_x + n_u)
    return n_x, n_u, n_y


@jit(inline=True)
def _affine_into(out, o, x, u, p, m0, n0, n_rows):
    """``out[o + i] = M[i] x + N[i] u`` for ``i < n_rows``, with ``M`` and ``N``
    stored row by row in ``p`` from ``m0`` and ``n0``."""
    n_x, n_u = x.size, u.size
    for i in range(n_rows):
        acc = 0.0
        for j in range(n_x):
            acc += p[m0 + i * n_x + j] * x[j]
        for j in range(n_u):
            acc += p[n0 + i * n_u + j] * u[j]
        out[o + i] = acc


@jit
def linear_update(t, x, u, p):
    """``A x + B u`` of a linear controller; ``p`` is ``A, B, C, D`` row by
    row, then the force limit (0: none)."""
    n_x, n_u, _ = _linear_sizes(x, u, p)
    dx = np.zeros(n_x)
    _affine_into(dx, 0, x, u, p, 0, n_x * n_x, n_x)
    return dx


@jit
def linear_output(t, x, u, p):
    """``C x + D u`` of a linear controller (see :func:`linear_update`), its
    first output, the force, limited to ``[-u_max, u_max]``."""
    n_x, n_u, n_y = _linear_sizes(x, u, p)
    c0 = n_x * n_x + n_x * n_u
    y = np.zeros(n_y)
    _affine_into(y, 0, x, u, p, c0, c0 + n_y * n_x, n_y)
    y[0] = saturate(y[0], p[p.size - 1])
    return y


# the kernels whose callbacks are written directly on the engine's buffers
_DIRECT = {linear_update: _linear_update_cb, linear_output: _linear_output_cb}
