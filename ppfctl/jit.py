"""Optional numba compilation of the model functions.

The block dynamics are written once as plain Python on floats and small NumPy
arrays. :func:`jit` compiles them with numba when it is installed (and
``PPFCTL_DISABLE_JIT`` is not set); otherwise it returns the function
unchanged, so the python-control blocks and the fast engine always run the
very same code.

At the package's root, not in :mod:`ppfctl.engine`: the blocks, a user's
kernels (:mod:`ppfctl.loop.userkernels`) and the engine all compile with it,
and the engine builds on the blocks, so the engine is no place for what the
blocks need.
"""
from __future__ import annotations

import glob
import hashlib
import os
import time

__all__ = ["JIT_ENABLED", "jit", "load"]

try:  # numba is a hard requirement of setup.cfg; the fallback keeps the code importable
    if os.environ.get("PPFCTL_DISABLE_JIT", "") not in ("", "0"):
        raise ImportError("disabled by PPFCTL_DISABLE_JIT")
    import numba as _numba
except ImportError:  # pragma: no cover - exercised by the pure-Python CI leg
    _numba = None

#: True when model functions are compiled.
JIT_ENABLED = _numba is not None


def _sources_digest(root: str) -> str:
    """SHA-256 over every ``*.py`` below `root`, at any depth, with its path."""
    digest = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(root, "**", "*.py"), recursive=True)):
        with open(path, "rb") as fh:
            digest.update(os.path.relpath(path, root).encode() + b"\0" + fh.read())
    return digest.hexdigest()


def _drop_stale_cache() -> None:
    """Delete numba's cached machine code when any source of the package changed.

    numba keys a cache entry on the timestamp of the function's own file only;
    a constant or kernel imported from another module is frozen into the
    compiled code, so editing a controller family's kernel, or a constant of
    ``loop/layout.py`` or ``engine/contract.py`` that holds no compiled
    function itself, would leave a stale ``engine`` entry behind. A hash over
    every module of the package, at any depth, and its path decides instead.
    """
    here = os.path.dirname(os.path.abspath(__file__))
    digest = _sources_digest(here)
    stamp = os.path.join(here, "__pycache__", "numba-sources.sha256")
    try:
        with open(stamp) as fh:
            if fh.read() == digest:
                return
    except OSError:
        pass
    try:  # a read-only install keeps its cache: it cannot have been edited either
        for path in glob.glob(os.path.join(here, "**", "__pycache__", "*.nb[ic]"),
                              recursive=True):
            os.remove(path)
        os.makedirs(os.path.dirname(stamp), exist_ok=True)
        with open(stamp, "w") as fh:
            fh.write(digest)
    except OSError:
        pass


if JIT_ENABLED:
    _drop_stale_cache()


def jit(func=None, *, inline=False, nogil=False):
    """Compile `func` in nopython mode with an on-disk cache, or return it.

    ``@jit(inline=True)`` makes numba inline the function's body at every
    call site (``inline="always"``), for kernels on the engine's per-step
    path that LLVM finds too large to inline by itself. ``nogil=True``
    releases the GIL while the function runs (the engine's entry points, so
    that runs in threads proceed in parallel).

    Notes
    -----
    numba 0.68 on the project's machine was measured at 20-40 ns for each
    reference-count update (an atomic operation on an array's memory
    record), against ~1 ns for a floating-point operation. A function keeps
    the reference counts of its array arguments (one update on entry, one
    on exit) whenever it can leave through an error: when it may raise, and
    after every call it makes that is not inlined (numba checks the callee's
    status). Hence, on the per-step path:

    * ``error_model="numpy"``: a division by zero gives inf/NaN as in NumPy
      (the engine rejects non-finite steps) instead of raising
      ``ZeroDivisionError``;
    * every callee is inlined (small kernels by LLVM, larger ones with
      ``inline=True``); code for rare cases is compiled out
      (:data:`ppfctl.engine.contract.COMMON`);
    * no array is read for the last time inside an ``if`` that rejoins or
      next to a call (read parameters into locals first), no view is taken
      (``a[k]`` of a 2-D array, ``a[:]``) and no array variable is rebound.
    """
    if func is None:
        return lambda f: jit(f, inline=inline, nogil=nogil)
    if _numba is None:
        return func
    return _numba.njit(cache=True, fastmath=False, error_model="numpy", nogil=nogil,
                       inline="always" if inline else "never")(func)


def load(func, *args) -> float:
    """Compile `func` for the types of `args`, or load that from numba's cache.

    Parameters
    ----------
    func : callable
        A function made by :func:`jit`.
    *args
        Arguments of the call to come (only their types matter).

    Returns
    -------
    float
        Seconds spent; 0 when the machine code was already in this process's
        memory or numba is not in use. Calling this before a timed call keeps
        the compilation (or the cache load, a fraction of a second per entry
        point) out of the timing.
    """
    if _numba is None or not hasattr(func, "overloads"):
        return 0.0
    sig = tuple(_numba.typeof(a) for a in args)
    if sig in func.overloads:
        return 0.0
    t0 = time.perf_counter()
    func.compile(sig)
    return time.perf_counter() - t0
