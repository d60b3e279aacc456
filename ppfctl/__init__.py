"""ppfctl -- approximation-free (prescribed-performance) control of nonlinear
active suspensions tracking a bioinspired reference model.
"""
from .params import paper_scenario  # noqa: F401
from .closedloop import closed_loop  # noqa: F401

__version__ = "0.1.0"
from .simulate import SimulationResult, simulate  # noqa: F401,E402
from .sweep import SweepGrid, run_batch, sweep  # noqa: F401,E402
