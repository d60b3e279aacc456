"""The controllers' block functions, one module per family.

A family shares a packed parameter vector and kernels (the engine inlines
them); a new family is a new module here plus its
:class:`~ppfctl.loop.registry.ControllerSpec`.
"""
