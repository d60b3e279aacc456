"""``python -m ppfctl.cli``: the ``ppfctl`` command."""
import sys

from .app import main

if __name__ == "__main__":  # not when a doctest collector imports the module
    sys.exit(main())
