"""ppfctl -- approximation-free (prescribed-performance) control of nonlinear
active suspensions tracking a bioinspired reference model (Hu et al.), on
python-control.
"""
from .params import paper_scenario
from .closedloop import closed_loop
from .registry import ControllerSpec, register_controller
from .simulate import SimulationResult, simulate
from .sweep import SweepGrid, run_batch, sweep
from . import ppfh2  # noqa: F401,E402  (registers "ppf-h2")

__version__ = "0.1.0"

__all__ = ["paper_scenario", "closed_loop", "ControllerSpec", "register_controller",
           "SimulationResult", "simulate",
           "SweepGrid", "run_batch", "sweep"]
