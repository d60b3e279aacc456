"""The reproduction of the paper's Sec. 4: its tables, the readings grid, the
figures and the report that sets them side by side with the paper.

:data:`TARGETS` is here, not in :mod:`~ppfctl.studies.reproduce.report`, so that
the command line lists them without importing the simulation.
"""

__all__ = ["TARGETS"]

#: What ``ppfctl reproduce`` can regenerate (``all`` is every one, in this order).
TARGETS = ("table3", "table4", "table5", "table6", "fig4", "fig5", "fig6", "fig7",
           "fig8", "readings", "fac")
