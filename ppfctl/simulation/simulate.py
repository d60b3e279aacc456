"""Simulation of the closed loop: :func:`simulate` and :class:`SimulationResult`.

Two engines run the same block functions:

``engine="default"``
    The closed loop composed from the block functions
    (:mod:`ppfctl.engine.driver`), compiled with numba, integrated interval by
    interval between the hold instants of the road noise (and the output
    instants, for the methods without dense output). ``method="auto"`` is
    Radau IIA (order 5) for the stiff loops -- the PPF controllers and the
    FAC -- and Dormand-Prince 5(4) for the passive loop.
``engine="control"``
    :func:`control.input_output_response` on :func:`ppfctl.closed_loop`, i.e.
    python-control's own path through the interconnected system, with SciPy's
    ``solve_ivp``. The road noise reaches it through the ``noise`` block, held
    exactly; python-control interpolates nothing.
"""
from __future__ import annotations

import math
import time
from typing import Any, Mapping

import control
import numpy as np

from ..engine.contract import BREACH, MAX_STEPS, OK, STEP_UNDERFLOW
from ..engine.rhs import KERNELS, ROAD_KINDS, funnel_ratio
from ..engine.driver import integrate, load_integrate
from ..engine.contract import METHODS as METHOD_CODES
from ..jit import load as _jit_load
from ..loop.closedloop import closed_loop, loop_params, output_labels, state_labels
from ..analysis.metrics import METRIC_NAMES, run_metrics
from ..params.roads import BumpRoad, FileRoad, RandomRoad
from ..params.scenario import Scenario, paper_scenario
from ..blocks.plant import pack_plant
from ..blocks.reference import pack_reference
from ..loop.registry import ControllerSpec, resolve_controller

__all__ = ["SimulationResult", "simulate", "simulate_summary", "ENGINES", "METHODS",
           "SCIPY_METHODS", "DENSE_METHODS", "resolve_scenario", "TIMING_FIELDS", "warm_up",
           "Stopwatch", "output_grid", "packed_loop", "validate_options", "stop_report",
           "funnel_ratios"]

ENGINES = ("default", "control")

#: What a run's cost is reported as (``SimulationResult.metrics``, summaries).
TIMING_FIELDS = ("engine_time_s", "engine_cpu_time_s", "compile_time_s")
#: Values of :func:`simulate`'s ``method``.
METHODS = ("auto",) + tuple(METHOD_CODES)
#: SciPy's ``solve_ivp`` method behind each method ``engine="control"`` offers:
#: both are the same Runge-Kutta pairs (Radau IIA order 5, Dormand-Prince 5(4)).
SCIPY_METHODS = {"radau": "Radau", "dopri5": "RK45"}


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
        The integrator, in :func:`simulate`'s vocabulary for both engines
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


def resolve_scenario(scenario: Scenario | str = "random", *,
                     speed_kmh: float | None = None, duration: float | None = None,
                     seed: int | None = None, x0=None, disturbance: bool | None = None,
                     overrides: Mapping[str, Any] | None = None) -> Scenario:
    """A :class:`~ppfctl.params.scenario.Scenario` from a name or object plus the common overrides.

    Explicit arguments are applied first, then `overrides` (dotted keys).
    """
    if isinstance(scenario, str):
        scn = paper_scenario(scenario, speed_kmh=speed_kmh)
    elif isinstance(scenario, Scenario):
        scn = scenario
        if speed_kmh is not None:
            scn = scn.with_overrides({"road.speed_kmh": speed_kmh})
    else:
        raise TypeError(f"scenario = {scenario!r} is invalid: must be a Scenario or "
                        "a name")
    extra: dict = {}
    if duration is not None:
        extra["duration"] = duration
    if seed is not None:
        if not isinstance(scn.road, RandomRoad):
            raise ValueError(f"seed = {seed!r} is invalid: only a random road takes a "
                             f"seed (road is {scn.road.kind!r})")
        extra["road.seed"] = seed
    if x0 is not None:
        extra["x0"] = tuple(x0)
    if disturbance is not None:
        extra["disturbance.enabled"] = bool(disturbance)
    scn = scn.with_overrides(extra)
    if overrides:
        scn = scn.with_overrides(overrides)
    return scn


# Loops integrated by Radau IIA under ``method="auto"`` are those whose spec is
# ``stiff``: the PPF loops, whose barrier makes them stiff near a funnel wall,
# and the FAC, whose lambda2 = 1e4 1/s is: dopri5 runs at its stability limit
# there and its step-size chatter reaches the acceleration (measured on the
# engines page of the user guide and in the benchmarks).

#: Methods whose steps may cross output instants (cubic Hermite dense output).
DENSE_METHODS = ("dopri5",)


def output_grid(scn: Scenario, output_dt: float, dense: bool, params: dict,
                extra_breaks: np.ndarray | None = None) -> tuple:
    """Output instants, integration stops and the held noise value on each interval.

    `params` is the run's :func:`~ppfctl.loop.closedloop.loop_params` (the noise
    samples come from it, so they are drawn once per run).

    The stops are the input discontinuities (hold instants of the random road,
    the end of the bump, the samples of a file road, and `extra_breaks`: the
    instants of a sampled controller) and, unless `dense`, the output instants
    as well.
    """
    T = scn.duration
    n = int(math.floor(T / output_dt + 1e-9))
    t_out = np.arange(n + 1) * output_dt
    if T - t_out[-1] > 1e-12 * max(1.0, T):
        t_out = np.append(t_out, T)
    road = scn.road
    breaks = np.zeros(0)
    if isinstance(road, RandomRoad):
        nh = int(math.floor(T / road.hold_time + 1e-9))
        breaks = np.arange(1, nh + 1) * road.hold_time
    elif isinstance(road, BumpRoad):
        breaks = np.array([road.length / road.speed])
    elif isinstance(road, FileRoad):
        breaks = road.t
    if extra_breaks is not None:
        breaks = np.concatenate((breaks, extra_breaks))
    breaks = breaks[(breaks > 0) & (breaks < T)]
    base = t_out if not dense else np.array([0.0, T])
    stops = np.sort(np.concatenate((base, breaks)))
    # merge instants closer than round-off (an output instant on a hold instant)
    keep = np.ones(stops.size, bool)
    keep[1:] = np.diff(stops) > 1e-11 * max(1.0, T)
    stops = stops[keep]
    stops[-1] = T
    if isinstance(road, RandomRoad):
        omega = params["noise.p"][1:]
        # the midpoint of each interval picks its sample robustly; the final
        # instant gets the sample that starts there
        idx = np.append((0.5 * (stops[:-1] + stops[1:]) / road.hold_time).astype(int),
                        int(math.floor(stops[-1] / road.hold_time + 1e-9)))
        seg = omega[np.minimum(idx, omega.size - 1)]
    else:
        seg = np.zeros(stops.size)
    return t_out, stops, np.ascontiguousarray(seg, dtype=float)


def packed_loop(spec: ControllerSpec, scn: Scenario, params: dict) -> tuple:
    """The compiled engine's ``(kinds, pp, pr, pc, pw, pd)`` of a loop.

    From the loop's ``params`` (:func:`~ppfctl.loop.closedloop.loop_params`): the
    road and controller kernel codes (:data:`ppfctl.engine.rhs.ROAD_KINDS`,
    :data:`~ppfctl.engine.rhs.KERNELS`) and the packed vectors of the plant,
    reference, controller (:meth:`~ppfctl.loop.registry.ControllerSpec.packed`),
    road and disturbance.
    """
    pp = pack_plant(params)
    pr = pack_reference(params)
    pc = spec.packed(scn, params)
    pw = np.asarray(params["road.p"], dtype=float)
    pd = np.asarray(params["disturbance.p"], dtype=float)
    kinds = np.array([ROAD_KINDS[scn.road.kind], KERNELS[spec.kernel]],
                     dtype=np.int64)
    return kinds, pp, pr, pc, pw, pd


def validate_options(engine: str, method: str, rtol: float, atol: float, output_dt: float,
                     h: float | None, h_max: float | None, max_steps: int) -> None:
    """ValueError naming the first invalid option of :func:`simulate`."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is invalid: must be one of "
                         + ", ".join(repr(e) for e in ENGINES))
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is invalid: must be one of "
                         + ", ".join(repr(m) for m in METHODS))
    for name, v in (("rtol", rtol), ("atol", atol), ("output_dt", output_dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    for name, v in (("h", h), ("h_max", h_max)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    if engine == "control" and method not in ("auto",) + tuple(SCIPY_METHODS):
        raise ValueError(f"method = {method!r} is invalid for engine = 'control': must be "
                         "one of 'auto', " + ", ".join(repr(m) for m in SCIPY_METHODS)
                         + " (SciPy's solve_ivp has no counterpart of the others)")
    if method in ("rk4", "euler") and h is None:
        raise ValueError(f"h = None is invalid for method = {method!r}: a fixed-step "
                         "method needs a step size")
    if not (isinstance(max_steps, (int, np.integer)) and max_steps > 0):
        raise ValueError(f"max_steps = {max_steps!r} is invalid: must be an integer > 0")


def stop_report(status: int, t_event: float, step_index: int, worst: float, scn: Scenario,
                X_last: np.ndarray | None, clip: bool) -> tuple:
    """Turn the integrator's status into ``(completed, message, funnel_breach)``.

    `X_last` is the last recorded state (None: nothing recorded), `clip`
    whether the controller clips a breach.
    """
    if status == OK:
        return True, "reached the end of the horizon", None
    if status == MAX_STEPS:
        return False, f"stopped at t = {t_event:.6g} s: max_steps reached", None
    # a failing step with a funnel at (or within 0.1 % of) its wall is a breach
    if status == BREACH or (step_index > 0 and worst >= 0.999 and not clip):
        sig = f"xi{step_index}"
        breach = {"signal": sig, "time": float(t_event)}
        if X_last is None:
            return False, (f"initial condition violates Theorem 1: {sig}(0) is outside "
                           "(-delta_L, delta_U), nothing simulated"), breach
        return False, (f"funnel breach: {sig} left (-delta_L, delta_U) at "
                       f"t = {t_event:.6g} s"), breach
    lo, hi = scn.reference.y1_domain
    y1 = float(X_last[4]) if X_last is not None else math.nan
    if not lo < y1 < hi or min(y1 - lo, hi - y1) < 1e-3 * (hi - lo):
        return False, (f"reference left the domain of eq. (7): y1 = {y1:.6g} at "
                       f"t = {t_event:.6g} s, domain ({lo:.4g}, {hi:.4g})"), \
            {"signal": "y1", "time": float(t_event)}
    what = "step size underflow" if status == STEP_UNDERFLOW else "non-finite state"
    extra = (f"; xi{step_index} at {worst:.4f} of its bound" if step_index else "")
    return False, f"integration failed at t = {t_event:.6g} s: {what}{extra}", None


def simulate(scenario: Scenario | str = "random", controller: str = "proposed", *,
             speed_kmh: float | None = None, duration: float | None = None,
             seed: int | None = None, x0=None, disturbance: bool | None = None,
             overrides: Mapping[str, Any] | None = None, engine: str = "default",
             method: str = "auto", rtol: float = 1e-6, atol: float = 1e-9,
             output_dt: float = 1e-3, h: float | None = None,
             h_max: float | None = None, max_steps: int = 50_000_000
             ) -> SimulationResult:
    """Simulate the closed loop of :func:`ppfctl.closed_loop`.

    Parameters
    ----------
    scenario : Scenario or {"random", "bump", "sine"}
        Parameter set, road and initial state (:func:`~ppfctl.params.scenario.paper_scenario`).
    controller : str, ControllerSpec, control.StateSpace or (K, measurements)
        Controller (:func:`~ppfctl.loop.closedloop.closed_loop`): a registered name
        (``"proposed"``, ``"passive"``, ``"fac"``, ``"fac-ppf"`` or a user's),
        or a user's controller (:mod:`ppfctl.loop.registry`), whose parameters
        take `overrides` as ``controller.<name>``.
    speed_kmh, duration, seed, x0, disturbance : optional
        Shorthands for the overrides ``road.speed_kmh``, ``duration``,
        ``road.seed``, ``x0`` and ``disturbance.enabled``.
    overrides : mapping, optional
        Dotted keys, e.g. ``{"plant.m_s": 250, "controller.k1": 0.02}``.
    engine : {"default", "control"}
        The compiled engine, or python-control's ``input_output_response``.
    method : {"auto", "radau", "ros23", "dopri5", "rk4", "euler"}
        Integrator of the default engine; ``"auto"`` is ``"radau"`` (Radau IIA,
        order 5, for stiff problems) for the loops whose controller's spec is
        ``stiff`` (the proposed, FAC and FAC-with-PPF loops) and ``"dopri5"``
        for the others (the passive loop). The control engine takes
        ``"auto"``, ``"radau"`` or ``"dopri5"`` and integrates with SciPy's
        counterparts, ``"Radau"`` and ``"RK45"`` (``stats["solve_ivp_method"]``);
        ``result.method`` names the method in this vocabulary for both engines.
    rtol, atol : float
        Tolerances (both engines).
    output_dt : float
        Output sampling period [s] (default 1 kHz); internal steps are not
        stored.
    h : float, optional
        Step of ``rk4``/``euler`` (required) or first step of adaptive methods.
    h_max : float, optional
        Largest step (adaptive methods; default: no limit beyond the stops).
    max_steps : int
        Safety limit on the number of steps.

    Returns
    -------
    SimulationResult
        Outputs at the sampling instants up to the end or up to the last
        instant before a failure; ``completed``, ``message`` and
        ``funnel_breach`` say which.

    Raises
    ------
    ValueError
        Invalid arguments or parameters (the message names them).

    Notes
    -----
    A scenario with a sampled controller (``actuator.period``, see
    :class:`~ppfctl.params.model.ActuatorParams`) runs sample by sample in
    :func:`ppfctl.simulation.sampled.simulate_sampled`, with the same arguments.

    A normalised error leaving its funnel makes the log barrier of eq. (12)
    singular. The run then stops at the last accepted step and reports the
    signal and time (``funnel_breach``); with
    ``overrides={"controller.on_breach": "clip"}`` the controller clips
    :math:`\\xi` inside the funnel instead, the run continues, and the result
    is flagged ``clipped``. No NaN reaches the outputs.

    Examples
    --------
    >>> import ppfctl
    >>> r = ppfctl.simulate("random", "passive", speed_kmh=20, duration=2.0)
    >>> r.completed, r.method
    (True, 'dopri5')
    >>> [k for k in sorted(r.metrics) if k.startswith("max_")]
    ['max_deflection', 'max_force', 'max_tyre_load_ratio']
    """
    run = _run(scenario, controller, speed_kmh=speed_kmh, duration=duration, seed=seed,
               x0=x0, disturbance=disturbance, overrides=overrides, engine=engine,
               method=method, rtol=rtol, atol=atol, output_dt=output_dt, h=h, h_max=h_max,
               max_steps=max_steps)
    return run if isinstance(run, SimulationResult) else SimulationResult(**run)


def warm_up(controllers: tuple = ("passive", "proposed", "fac")) -> dict:
    """Load the compiled engine of each controller's runs; the seconds each took.

    One run of a single output step per controller loads the entry points of
    :func:`ppfctl.engine.driver.integrate` its runs use (numba's compilation
    the first time, a cache load after), so that the runs after it, and the
    processes forked after it, time warm code.

    Parameters
    ----------
    controllers : tuple of str
        Controllers whose default runs are warmed, in order (a controller
        sharing an entry point with an earlier one takes about 0 s).

    Returns
    -------
    dict
        Controller -> ``compile_time_s`` of its warm-up run.

    Examples
    --------
    >>> from ppfctl.simulate import warm_up
    >>> warm_up(("passive",))["passive"] >= 0.0
    True
    """
    return {c: simulate("random", c, duration=1e-3).metrics["compile_time_s"]
            for c in controllers}


def simulate_summary(scenario: Scenario | str = "random", controller: str = "proposed",
                     **kwargs) -> dict:
    """``simulate(scenario, controller, **kwargs).summary()``, without keeping
    the time response.

    The metrics come from the same outputs at the same instants; only the
    :class:`SimulationResult` (a copy of every output and state) is not
    built, which is what a sweep's runs save.

    Examples
    --------
    >>> import ppfctl
    >>> from ppfctl.simulate import simulate_summary
    >>> s = simulate_summary("random", "passive", duration=1.0)
    >>> s["rms_acc"] == ppfctl.simulate("random", "passive", duration=1.0).metrics["rms_acc"]
    True
    """
    r = _run(scenario, controller, **kwargs)
    if isinstance(r, SimulationResult):
        return r.summary()
    m = _metrics(r["time_"], r["outputs"], r["output_labels"], r["timing"])
    t_end = r["time_"][-1] if len(r["time_"]) else 0.0
    return _summary(m, r["completed"], t_end, r["funnel_breach"], r["clipped"],
                    r["message"])


def _run(scenario, controller, *, speed_kmh=None, duration=None, seed=None, x0=None,
         disturbance=None, overrides=None, engine="default", method="auto", rtol=1e-6,
         atol=1e-9, output_dt=1e-3, h=None, h_max=None, max_steps=50_000_000) -> dict:
    """One run of :func:`simulate` as the keyword arguments of :class:`SimulationResult`
    (a sampled controller's run, from :func:`ppfctl.simulation.sampled.simulate_sampled`, as
    the result itself)."""
    spec, overrides = resolve_controller(controller).split_overrides(overrides)
    validate_options(engine, method, rtol, atol, output_dt, h, h_max, max_steps)
    scn = resolve_scenario(scenario, speed_kmh=speed_kmh, duration=duration, seed=seed,
                           x0=x0, disturbance=disturbance, overrides=overrides)
    if scn.actuator.sampled:
        from .sampled import simulate_sampled  # it builds on this module

        return simulate_sampled(scn, spec, engine=engine, method=method, rtol=rtol,
                                atol=atol, output_dt=output_dt, h=h, h_max=h_max,
                                max_steps=max_steps)
    if method == "auto":
        method = "radau" if spec.stiff else "dopri5"
    slabels = state_labels(spec, scn)
    n_ctrl = len(spec.state_names(scn))
    # initial FAC weights are zero (no prior knowledge of the nonlinearity)
    X0 = np.array(scn.x0 + scn.y0 + (0.0,) * n_ctrl
                  + ((0.0,) if isinstance(scn.road, RandomRoad) else ()))
    labels = output_labels(spec, scn)
    if engine == "control":
        return _simulate_control(scn, spec, X0, labels, slabels, method, rtol,
                                 atol, output_dt, h_max)
    params = loop_params(spec, scn)
    t_out, stops, seg = output_grid(scn, output_dt, method in DENSE_METHODS, params)
    kinds, pp, pr, pc, pw, pd = packed_loop(spec, scn, params)
    clip = spec.clips and scn.controller.on_breach == "clip"
    h0 = h if h is not None else (1e-4 if method == "dopri5" else 1e-5)
    hmax = math.inf if h_max is None else h_max
    args = (METHOD_CODES[method], stops, seg, t_out, X0, float(rtol), float(atol), float(h0),
            float(hmax), int(max_steps), clip, kinds, pp, pr, pc, pw, pd, len(labels))
    callbacks, compile_s = spec.callbacks()
    compile_s += load_integrate(*args, callbacks=callbacks)
    with Stopwatch(compile_s) as timing:
        T, Y, XS, status, t_event, step_index, breach_t, breach_step, worst, counters = \
            integrate(*args, callbacks=callbacks)
    X_last = XS[:, -1] if XS.shape[1] else None
    completed, message, breach = stop_report(status, t_event, step_index, worst,
                                             scn, X_last, clip)
    if spec.kernel == "user" and spec.funnels:
        T, Y, XS, worst, cut = _cut_at_user_breach(spec, scn, labels, T, Y, XS)
        if cut is not None:
            completed, breach = False, cut
            message = (f"funnel breach: {cut['signal']} reached its wall at "
                       f"t = {cut['time']:.6g} s")
    if clip and breach_step:
        breach = {"signal": f"xi{breach_step}", "time": float(breach_t)}
        message += (f"; xi{breach_step} breached its funnel at t = {breach_t:.6g} s "
                    "and was clipped")
    stats = {"accepted_steps": int(counters[0]), "rejected_steps": int(counters[1]),
             "rhs_evaluations": int(counters[2])}
    return dict(time_=T, outputs=Y, states=XS, output_labels=labels, state_labels=slabels,
                scenario=scn, controller=spec.name, controller_spec=spec, engine=engine,
                method=method, completed=completed, message=message, funnel_breach=breach,
                clipped=bool(clip and breach_step), worst_funnel_ratio=worst,
                timing=timing, stats=stats)


def funnel_ratios(spec: ControllerSpec, scn: Scenario, labels, Y: np.ndarray) -> np.ndarray:
    """Each funnel signal's distance to its wall at the recorded samples (a
    breach is >= 1; NaN counts as inf): one row per ``spec.funnels``.

    The built-ins' are :math:`\\xi_i/\\delta_U` or :math:`-\\xi_i/\\delta_L` with
    the funnels of ``controller.ppf1..3``; a user's are ``|value|``.
    """
    rows = []
    deltas = scn.controller.ppfs() if spec.kernel != "user" else ()
    for i, name in enumerate(spec.funnels):
        v = Y[labels.index(name)]
        with np.errstate(invalid="ignore"):
            if deltas:
                f = deltas[i]
                rows.append(np.where(v >= 0, v / f.delta_U, -v / f.delta_L))
            else:
                rows.append(np.abs(v))
    R = np.vstack(rows) if rows else np.zeros((0, Y.shape[1]))
    return np.where(np.isfinite(R), R, np.inf)


def _cut_at_user_breach(spec, scn, labels, T, Y, XS):
    """A user's run cut before the first sample at or beyond a funnel wall;
    ``(T, Y, XS, worst, breach or None)``."""
    R = funnel_ratios(spec, scn, labels, Y)
    bad = np.any(R >= 1.0, axis=0)
    k = int(np.argmax(bad)) if np.any(bad) else T.size
    worst = float(np.max(R[:, :k])) if k else 0.0
    if k == T.size:
        return T, Y, XS, worst, None
    sig = spec.funnels[int(np.argmax(R[:, k]))]
    return T[:k], Y[:, :k], XS[:, :k], worst, {"signal": sig, "time": float(T[k])}


def _simulate_control(scn, spec, X0, labels, slabels, method, rtol, atol,
                      output_dt, h_max):
    """python-control's path: ``input_output_response`` on the interconnect.

    A breach is located by a terminal ``solve_ivp`` event on the unclipped
    funnel ratio; meanwhile the controller block clips xi, so that a trial
    stage beyond the wall cannot put NaN into python-control's static loop
    (which would raise "algebraic loop detected").
    """
    stop_at_wall = spec.clips and scn.controller.on_breach == "stop"
    sim_scn = scn.with_overrides({"controller.on_breach": "clip"}) if stop_at_wall else scn
    sys = closed_loop(spec, sim_scn)
    n = int(math.floor(scn.duration / output_dt + 1e-9))
    T = np.arange(n + 1) * output_dt
    if scn.duration - T[-1] > 1e-12:
        T = np.append(T, scn.duration)
    kw = {"rtol": rtol, "atol": atol}
    if h_max is not None:
        kw["max_step"] = h_max
    elif isinstance(scn.road, RandomRoad):
        kw["max_step"] = scn.road.hold_time  # do not step over a whole held sample
    if stop_at_wall:
        kinds, _, _, pc, _, _ = packed_loop(spec, scn, loop_params(spec, scn))
        calls = []  # (|g|, t, step) of every evaluation: the root is the event

        def wall(t, x):
            r, i = funnel_ratio(float(t), np.asarray(x, dtype=float), kinds, pc)
            g = 1.0 - float(r) if math.isfinite(r) else -1.0
            calls.append((abs(g), float(t), i))
            return g
        wall.terminal = True
        wall.direction = -1
        kw["events"] = [wall]
    ivp = SCIPY_METHODS[method]
    # one evaluation of the loop loads every compiled block function first
    t0 = time.perf_counter()
    sys.dynamics(0.0, X0, np.zeros(sys.ninputs))
    sys.output(0.0, X0, np.zeros(sys.ninputs))
    if stop_at_wall:
        _jit_load(funnel_ratio, 0.0, X0, kinds, pc)
    timing = Stopwatch(time.perf_counter() - t0)
    with timing, np.errstate(invalid="ignore", divide="ignore"):
        try:
            resp = control.input_output_response(
                sys, T, 0.0, X0, solve_ivp_method=ivp, solve_ivp_kwargs=kw,
                return_x=True, ignore_errors=True)
        except RuntimeError as exc:  # NaN in python-control's static-loop iteration
            raise RuntimeError(
                f"engine='control' stopped: {exc} (a block returned NaN, e.g. the "
                "reference left the domain of eq. (7)); engine='default' reports "
                "where and when") from exc
    Y = np.atleast_2d(resp.outputs)
    XS = np.atleast_2d(resp.states)
    tt = np.asarray(resp.time)
    # find the first sample outside a funnel or not finite, and cut there
    bad = ~np.all(np.isfinite(Y), axis=0)
    worst, breach, message = 0.0, None, (resp.message or "")
    if spec.funnels:
        R = funnel_ratios(spec, scn, labels, Y)
        bad |= np.any(R >= 1.0, axis=0)
        good = ~bad
        if np.any(good):
            worst = float(np.max(R[:, good]))
        if np.any(bad):
            k = int(np.argmax(bad))
            sig = spec.funnels[int(np.argmax(R[:, k]))]
            breach = {"signal": sig, "time": float(tt[k])}
            message = (f"funnel breach: {sig} left (-delta_L, delta_U) at t = {tt[k]:.6g} s"
                       if spec.kernel != "user" else
                       f"funnel breach: {sig} reached its wall at t = {tt[k]:.6g} s")
    if stop_at_wall and breach is None and resp.success and tt.size < T.size:
        # the terminal event fired: its time is the evaluation nearest the root
        _, t_ev, step = min(c for c in calls if c[1] >= tt[-1])
        breach = {"signal": f"xi{step}", "time": t_ev}
        message = f"funnel breach: xi{step} left (-delta_L, delta_U) at t = {t_ev:.6g} s"
    k_end = int(np.argmax(bad)) if np.any(bad) else tt.size
    completed = bool(resp.success) and k_end == tt.size and tt.size == T.size
    if completed:
        message = "reached the end of the horizon"
    elif breach is None:
        message = f"integration failed at t = {tt[max(k_end - 1, 0)]:.6g} s: {message}"
    return dict(time_=tt[:k_end], outputs=Y[:, :k_end], states=XS[:, :k_end],
                output_labels=labels, state_labels=slabels, scenario=scn,
                controller=spec.name, controller_spec=spec, engine="control", method=method, completed=completed,
                message=message, funnel_breach=breach, clipped=False,
                worst_funnel_ratio=worst, timing=timing,
                stats={"rhs_evaluations": None, "solve_ivp_method": ivp})
