"""The ``ppfctl`` command: :mod:`ppfctl.cli.app` builds the parser and
dispatches to the command's module.

``main`` is importable from here because the console script is
``ppfctl.cli:main``; the module that defines it is ``app``, not ``main``, so
that the function does not shadow a submodule of the same name. Building the
parser imports neither numba nor python-control, so that ``ppfctl --help``
answers at once; a command imports what it runs.
"""
from .app import main  # noqa: F401  (the console script's entry point)
