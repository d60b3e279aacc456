"""ppfctl -- approximation-free (prescribed-performance) control of nonlinear
active suspensions tracking a bioinspired reference model (Hu et al.), on
python-control.
"""
from .params.scenario import paper_scenario
from .loop.closedloop import closed_loop
from .loop.registry import ControllerSpec, register_controller
from .simulation.result import SimulationResult
from .simulation.simulate import simulate
from .studies.sweep import SweepGrid, run_batch, sweep

__version__ = "0.1.0"

__all__ = ["paper_scenario", "closed_loop", "ControllerSpec", "register_controller",
           "SimulationResult", "simulate",
           "SweepGrid", "run_batch", "sweep"]
