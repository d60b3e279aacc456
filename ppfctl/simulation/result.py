"""The result of a run: :class:`SimulationResult`, a
:class:`control.TimeResponseData` with the run's metrics, and the timing of its
engine.
"""
from __future__ import annotations

import time
from typing import Mapping

import control

from ..analysis.metrics import METRIC_NAMES, run_metrics
from ..loop.registry import resolve_controller

__all__ = ["SimulationResult", "TIMING_FIELDS", "Stopwatch"]


#: What a run's cost is reported as (``SimulationResult.metrics``, summaries).
TIMING_FIELDS = ("engine_time_s", "engine_cpu_time_s", "compile_time_s")


class SimulationResult(control.TimeResponseData):
    """Time response of one closed-loop run, with its metrics and status.

    A :class:`control.TimeResponseData` (``time``, ``outputs``, ``states``,
    ``output_labels``, ``state_labels``, ``success``, ``message``), indexed
    as python-control's: a signal by name through the named arrays,
    ``r.outputs["zs_ddot"]``, ``r.states["zr"]``; ``t, y, x = r`` and
    ``r[0]``, ``r[1]``, ``r[2]`` as in python-control. In addition:

    Attributes
    ----------
    metrics : dict
        :func:`ppfctl.analysis.metrics.run_metrics` over the simulated span, plus the
        run's cost (:data:`TIMING_FIELDS`): ``engine_time_s``, the wall time
        of the integration alone, with the compiled code already in memory;
        ``engine_cpu_time_s``, the CPU time of the same (insensitive to other
        processes sharing the cores); ``compile_time_s``, numba's compilation
        or cache load of the engine's entry points paid by this run before
        the integration started (0 when an earlier run of the process loaded
        them; with ``engine="control"``, one evaluation of the loop, which
        loads its blocks). None covers Python's start-up or the imports.
    completed : bool
        The run reached the requested duration (SciPy's ``success``).
    funnel_breach : dict or None
        ``{"signal": "xi3", "time": 12.3}`` for the first time a normalised
        error left its funnel (or ``{"signal": "y1", ...}`` when the reference
        left the domain of eq. 7); ``None`` if it never happened.
    clipped : bool
        The controller clipped :math:`\\xi` after a breach (``on_breach="clip"``).
    worst_funnel_ratio : float
        Largest :math:`|\\xi_i|/\\delta_i` over the run (1 is the funnel wall).
    scenario : Scenario
        What was simulated.
    controller, engine : str
        How (the controller's registry name).
    controller_spec : ControllerSpec
        The controller's spec (:mod:`ppfctl.loop.registry`).
    method : {"radau", "ros23", "dopri5", "rk4", "euler"}
        The integrator, in :func:`~ppfctl.simulation.simulate.simulate`'s vocabulary for both engines
        (``"auto"`` resolved).
    stats : dict
        Accepted/rejected steps and right-hand-side evaluations (the control
        engine: SciPy's method name, ``"solve_ivp_method"``).

    Examples
    --------
    >>> import ppfctl
    >>> r = ppfctl.simulate("random", "passive", duration=1.0)
    >>> r.completed, r.outputs["zs_ddot"].shape
    (True, (1001,))
    """

    def __init__(self, time_, outputs, states, *, output_labels, state_labels,
                 scenario, controller, engine, method, completed, message,
                 funnel_breach, clipped, worst_funnel_ratio, timing, stats,
                 sysname="closed_loop", controller_spec=None):
        super().__init__(time_, outputs, states, None, issiso=False,
                         output_labels=list(output_labels),
                         state_labels=list(state_labels), title=f"{controller} on "
                         f"{scenario.name} road", sysname=sysname, success=completed,
                         message=message, return_x=True)
        self.scenario = scenario
        self.controller = controller
        self.controller_spec = (resolve_controller(controller) if controller_spec is None
                                else controller_spec)
        self.engine = engine
        self.method = method
        self.completed = bool(completed)
        self.funnel_breach = funnel_breach
        self.clipped = bool(clipped)
        self.worst_funnel_ratio = float(worst_funnel_ratio)
        self.stats = stats
        self.metrics = _metrics(self.time, self.outputs, self.output_labels, timing)

    @property
    def t_end(self) -> float:
        """Last simulated instant [s]."""
        return float(self.time[-1]) if self.time.size else 0.0

    def summary(self) -> dict:
        """The JSON-ready record of ``ppfctl simulate --json``."""
        return _summary(self.metrics, self.completed, self.t_end, self.funnel_breach,
                        self.clipped, self.message)


def _metrics(time_, outputs, labels, timing: Mapping[str, float]) -> dict:
    """:func:`~ppfctl.analysis.metrics.run_metrics` of a run's outputs, plus its `timing`."""
    if len(time_):
        row = lambda label: outputs[labels.index(label)]  # noqa: E731
        m = run_metrics(time_, row("zs_ddot"), row("z1"), row("tyre_load_ratio"), row("u"))
    else:  # nothing was simulated (the initial state is outside a funnel)
        m = dict.fromkeys(METRIC_NAMES)
    m.update({k: float(timing[k]) for k in TIMING_FIELDS})
    return m


class Stopwatch(dict):
    """The :data:`TIMING_FIELDS` of the code inside a ``with`` block.

    `compile_s` is what loading the compiled code took before the block.
    """

    def __init__(self, compile_s: float = 0.0) -> None:
        super().__init__(compile_time_s=float(compile_s))

    def __enter__(self) -> "Stopwatch":
        self._start = (time.perf_counter(), time.thread_time())
        return self

    def __exit__(self, *exc) -> None:
        self["engine_time_s"] = time.perf_counter() - self._start[0]
        self["engine_cpu_time_s"] = time.thread_time() - self._start[1]


def _summary(metrics, completed, t_end, funnel_breach, clipped, message) -> dict:
    out = {k: metrics[k] for k in METRIC_NAMES}
    out.update(completed=bool(completed), t_end=float(t_end), funnel_breach=funnel_breach,
               clipped=bool(clipped), message=message)
    out.update({k: metrics[k] for k in TIMING_FIELDS})
    return out
