"""Simulation of the closed loop: :func:`simulate`, and the summaries and
warm-up of many runs.

Two engines run the same block functions:

``engine="default"``
    The closed loop composed from the block functions
    (:mod:`ppfctl.engine.rhs`), compiled with numba, integrated interval by
    interval between the hold instants of the road noise (and the output
    instants, for the methods without dense output). ``method="auto"`` is
    Radau IIA (order 5) for the stiff loops -- the PPF controllers and the
    FAC -- and Dormand-Prince 5(4) for the passive loop.
``engine="control"``
    :func:`control.input_output_response` on :func:`ppfctl.closed_loop`, i.e.
    python-control's own path through the interconnected system, with SciPy's
    ``solve_ivp``. The road noise reaches it through the ``noise`` block, held
    exactly; python-control interpolates nothing.

A continuous controller's run is :mod:`ppfctl.simulation.continuous`'s, a
sampled one's :mod:`ppfctl.simulation.sampled`'s; both return a
:class:`~ppfctl.simulation.result.SimulationResult`.
"""
from __future__ import annotations

from typing import Any, Mapping


from ..params.roads import RandomRoad
from ..params.scenario import Scenario, paper_scenario
from ..loop.registry import resolve_controller
from .continuous import simulate_continuous
from .sampled import simulate_sampled
from .options import validate_options
from .result import SimulationResult, _metrics, _summary

__all__ = ["simulate", "simulate_summary", "resolve_scenario", "warm_up"]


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
    >>> from ppfctl.simulation.simulate import warm_up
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
    :class:`~ppfctl.simulation.result.SimulationResult` (a copy of every output and state) is not
    built, which is what a sweep's runs save.

    Examples
    --------
    >>> import ppfctl
    >>> from ppfctl.simulation.simulate import simulate_summary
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
    """One run of :func:`simulate`: a continuous controller's as the keyword
    arguments of :class:`~ppfctl.simulation.result.SimulationResult` (:func:`~ppfctl.simulation.continuous.simulate_continuous`), a
    sampled controller's as the result itself
    (:func:`ppfctl.simulation.sampled.simulate_sampled`)."""
    spec, overrides = resolve_controller(controller).split_overrides(overrides)
    validate_options(engine, method, rtol, atol, output_dt, h, h_max, max_steps)
    scn = resolve_scenario(scenario, speed_kmh=speed_kmh, duration=duration, seed=seed,
                           x0=x0, disturbance=disturbance, overrides=overrides)
    run = simulate_sampled if scn.actuator.sampled else simulate_continuous
    return run(scn, spec, engine=engine, method=method, rtol=rtol, atol=atol,
               output_dt=output_dt, h=h, h_max=h_max, max_steps=max_steps)
