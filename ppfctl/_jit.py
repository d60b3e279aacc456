"""Optional numba compilation of the model functions.

The block dynamics are written once as plain Python on floats and small NumPy
arrays. :func:`jit` compiles them with numba when it is installed (and
``PPFCTL_DISABLE_JIT`` is not set); otherwise it returns the function
unchanged, so the python-control blocks and the fast engine always run the
very same code.
"""
from __future__ import annotations

import os

try:  # numba is a hard requirement of setup.cfg; the fallback keeps the code importable
    if os.environ.get("PPFCTL_DISABLE_JIT", "") not in ("", "0"):
        raise ImportError("disabled by PPFCTL_DISABLE_JIT")
    import numba as _numba
except ImportError:  # pragma: no cover - exercised by the pure-Python CI leg
    _numba = None

#: True when model functions are compiled.
JIT_ENABLED = _numba is not None


def jit(func):
    """Compile `func` in nopython mode with an on-disk cache, or return it."""
    if _numba is None:
        return func
    return _numba.njit(cache=True, fastmath=False)(func)
