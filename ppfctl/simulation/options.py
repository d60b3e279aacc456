"""The options of :func:`ppfctl.simulate` and their checks.

Plain values, no numba and no python-control, so that the command line offers
them and a sweep checks them before anything is compiled.
"""
from __future__ import annotations

import math

import numpy as np

from ..engine.contract import METHODS as METHOD_CODES

__all__ = ["ENGINES", "METHODS", "SCIPY_METHODS", "DENSE_METHODS", "validate_options"]


ENGINES = ("default", "control")
#: Values of :func:`~ppfctl.simulation.simulate.simulate`'s ``method``.
METHODS = ("auto",) + tuple(METHOD_CODES)
#: SciPy's ``solve_ivp`` method behind each method ``engine="control"`` offers:
#: both are the same Runge-Kutta pairs (Radau IIA order 5, Dormand-Prince 5(4)).
SCIPY_METHODS = {"radau": "Radau", "dopri5": "RK45"}


#: Methods whose steps may cross output instants (cubic Hermite dense output).
DENSE_METHODS = ("dopri5",)


def validate_options(engine: str, method: str, rtol: float, atol: float, output_dt: float,
                     h: float | None, h_max: float | None, max_steps: int) -> None:
    """ValueError naming the first invalid option of :func:`~ppfctl.simulation.simulate.simulate`."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is invalid: must be one of "
                         + ", ".join(repr(e) for e in ENGINES))
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is invalid: must be one of "
                         + ", ".join(repr(m) for m in METHODS))
    for name, v in (("rtol", rtol), ("atol", atol), ("output_dt", output_dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    for name, v in (("h", h), ("h_max", h_max)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    if engine == "control" and method not in ("auto",) + tuple(SCIPY_METHODS):
        raise ValueError(f"method = {method!r} is invalid for engine = 'control': must be "
                         "one of 'auto', " + ", ".join(repr(m) for m in SCIPY_METHODS)
                         + " (SciPy's solve_ivp has no counterpart of the others)")
    if method in ("rk4", "euler") and h is None:
        raise ValueError(f"h = None is invalid for method = {method!r}: a fixed-step "
                         "method needs a step size")
    if not (isinstance(max_steps, (int, np.integer)) and max_steps > 0):
        raise ValueError(f"max_steps = {max_steps!r} is invalid: must be an integer > 0")
