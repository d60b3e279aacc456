"""The compiled engine: the integrators of the default engine and their driver.

It composes the loop's right-hand side from the blocks' kernels and integrates
it interval by interval; everything here compiles with numba. A subpackage so
that the numerical methods stand apart from the model (:mod:`ppfctl.blocks`)
and from the public entry points that call them (:mod:`ppfctl.simulation`).
"""
