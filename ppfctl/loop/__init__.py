"""The closed loop as a description: which controller (the registry), how the
blocks are wired (the signal layout), and the python-control block diagram.

Everything that says *what* is simulated, not *how*: the engine
(:mod:`ppfctl.engine`) integrates what is described here, and a user's
controller is compiled for it here (:mod:`ppfctl.loop.userkernels`).
"""
