"""Figures of runs, sweeps and spectra, in python-control's idioms (``ax=``, no
global state).

A subpackage above :mod:`ppfctl.analysis` (it draws its spectra) and below the
studies that draw their figures with it.
"""
