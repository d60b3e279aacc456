"""Studies over many runs: batches and resumable sweeps, the reproduction of the
paper's Sec. 4, the gain and funnel search, and the digital-realisation study.

The top of the library: each study builds on the simulation and the analysis
and is driven by one CLI command.
"""
