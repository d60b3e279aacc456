"""The closed loop as a description: which controller (the registry), how the
blocks are wired (:mod:`ppfctl.loop.layout`: the codes and offsets the engine
takes), and the python-control block diagram.

Everything that says *what* is simulated, not *how*: the engine
(:mod:`ppfctl.engine`) integrates what is described here, and a user's
controller is compiled for it here (:mod:`ppfctl.loop.userkernels`).

Importing the package registers the built-in controllers
(:mod:`ppfctl.loop.builtins`), so that any look-up in the registry sees them.
"""
from . import builtins  # noqa: F401  (registers the built-in controllers)
