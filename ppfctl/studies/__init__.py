"""Studies over many runs: batches and resumable sweeps, the reproduction of the
paper's Sec. 4, the gain and funnel search, and the digital-realisation study.

The top of the library: each study builds on the simulation, the analysis
and the figures of :mod:`ppfctl.plotting`, and is driven by one CLI command.
"""
