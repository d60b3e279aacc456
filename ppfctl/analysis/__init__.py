"""What is computed from a loop or a run: metrics, ride comfort, the verification
of the paper's theorems, the symbolic checks of its claims and the linear
comfort-road-holding frontier.

A layer above :mod:`ppfctl.simulation` (it reads its results) and below
:mod:`ppfctl.plotting` and :mod:`ppfctl.studies` (which draw and aggregate it
over many runs). One exception, by design: every
:class:`~ppfctl.simulation.result.SimulationResult` computes its metrics when
it is made, so :mod:`ppfctl.analysis.metrics` (with
:mod:`~ppfctl.analysis.signals` and :mod:`~ppfctl.analysis.comfort`, which it
builds on) is imported by the simulation; none of the three imports it back.
"""
