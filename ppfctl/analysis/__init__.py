"""What is computed from a loop or a run: metrics, ride comfort, the verification
of the paper's theorems, the symbolic checks of its claims and the linear
comfort-road-holding frontier.

A layer above :mod:`ppfctl.simulation` (it reads its results) and below
:mod:`ppfctl.studies` (which aggregates it over many runs).
"""
