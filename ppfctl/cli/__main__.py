"""``python -m ppfctl.cli``: the ``ppfctl`` command."""
import sys

from .app import main

sys.exit(main())
