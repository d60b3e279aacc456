"""ppfctl -- approximation-free (prescribed-performance) control of nonlinear
active suspensions tracking a bioinspired reference model (Hu et al.), on
python-control.

The names below are imported on first use (:pep:`562`), so that ``import
ppfctl`` -- and the ``ppfctl`` command, whose ``--help`` needs none of them --
loads neither numba nor python-control until a name is used.
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Where each name of ``import ppfctl`` is defined.
_HOME = {"paper_scenario": ".params.scenario", "closed_loop": ".loop.closedloop",
         "ControllerSpec": ".loop.registry", "register_controller": ".loop.registry",
         "SimulationResult": ".simulation.result", "simulate": ".simulation.simulate",
         "SweepGrid": ".studies.sweep", "run_batch": ".studies.sweep",
         "sweep": ".studies.sweep"}

__all__ = ["paper_scenario", "closed_loop", "ControllerSpec", "register_controller",
           "SimulationResult", "simulate",
           "SweepGrid", "run_batch", "sweep"]


def __getattr__(name: str):
    if name not in _HOME:
        raise AttributeError(f"module 'ppfctl' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOME[name], __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
