"""What every method of the engine shares: its code, the values of ``full``,
and the status of a run. Plain constants, no numba, so that the command line
and the checks of :func:`ppfctl.simulate`'s options read them without compiling
anything.

The step contract
-----------------
A method's step takes the time ``t``, the state ``X`` and its derivative
``f``, a step ``h`` and the loop's arguments (``omega, kinds, pp, pr, pc, pw,
pd, work, full``: the held noise, the kernel codes, the packed parameters, a
work vector and :data:`COMMON`/:data:`FULL` or a user's callbacks), writes the
new state and its derivative into ``Xn`` and ``fn`` and returns its error
norm relative to the tolerances (accepted when <= 1; inf for a non-finite
step), as the steppers of SciPy's ``solve_ivp`` do. Radau, which carries its
Jacobian and LU factors from step to step, returns the next step size too.
"""
from __future__ import annotations

__all__ = ["METHODS", "COMMON", "FULL", "OK", "BREACH", "STEP_UNDERFLOW", "NONFINITE",
           "MAX_STEPS"]

#: The methods' codes, by the name :func:`ppfctl.simulate` takes as ``method``.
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

#: Integration status codes.
OK, BREACH, STEP_UNDERFLOW, NONFINITE, MAX_STEPS = 0, 1, 2, 3, 4
