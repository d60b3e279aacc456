"""The reproduction of the paper's Sec. 4: its tables, the readings grid, the
figures and the report that sets them side by side with the paper.

:data:`TARGETS` is here, not in :mod:`~ppfctl.studies.reproduce.report`, so that
the command line lists them without importing the simulation.
"""

__all__ = ["TARGETS", "PASSIVE", "FAC", "PROPOSED", "PAPER_CONTROLLERS"]

#: The paper's controllers, by the columns of its tables (the keys of
#: ``ppfctl/data/paper_values.json``) and the curves of its figures: the
#: reproduction selects rows and runs by them (data), and what a controller
#: does is read from its spec (:mod:`ppfctl.loop.registry`), not its name.
PASSIVE, FAC, PROPOSED = "passive", "fac", "proposed"

#: The controlled columns of Tables 3-6, in the paper's order.
PAPER_CONTROLLERS = (FAC, PROPOSED)

#: What ``ppfctl reproduce`` can regenerate (``all`` is every one, in this order).
TARGETS = ("table3", "table4", "table5", "table6", "fig4", "fig5", "fig6", "fig7",
           "fig8", "readings", "fac")
