"""The compiled engine: the integrators of the default engine and their driver.

It composes the loop's right-hand side from the blocks' kernels
(:mod:`ppfctl.engine.rhs`) and integrates it interval by interval
(:mod:`ppfctl.engine.driver`), with one module per method family that keeps
the step contract of :mod:`ppfctl.engine.contract`, as SciPy's ``_ivp``
keeps one module per solver; everything but the contract compiles with numba.
A subpackage so that the numerical methods stand apart from the model
(:mod:`ppfctl.blocks`) and from the public entry points that call them
(:mod:`ppfctl.simulation`).
"""
