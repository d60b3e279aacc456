"""A continuous controller's run, on the compiled engine or python-control's.
"""
from __future__ import annotations

import math
import time

import control
import numpy as np

from ..engine.contract import METHODS as METHOD_CODES
from ..engine.driver import integrate, load_integrate
from ..engine.rhs import funnel_ratio
from ..jit import load as _jit_load
from ..loop.closedloop import closed_loop, loop_params, output_labels, state_labels
from ..loop.registry import ControllerSpec
from ..params.roads import RandomRoad
from ..params.scenario import Scenario
from .grid import breach_message, output_grid, packed_loop, stop_report, user_funnel_ratio
from .options import DENSE_METHODS, SCIPY_METHODS
from .result import Stopwatch

__all__ = ["simulate_continuous", "funnel_ratios"]


def simulate_continuous(scn: Scenario, spec: ControllerSpec, *, engine: str = "default",
                        method: str = "auto", rtol: float = 1e-6, atol: float = 1e-9,
                        output_dt: float = 1e-3, h: float | None = None,
                        h_max: float | None = None, max_steps: int = 50_000_000) -> dict:
    """A continuous controller's run of :func:`ppfctl.simulate`, on either engine.

    Parameters
    ----------
    scn : Scenario
        The resolved scenario (``actuator.period`` None).
    spec : ControllerSpec
        The controller, its own parameters applied.
    engine, method, rtol, atol, output_dt, h, h_max, max_steps
        As :func:`ppfctl.simulate` (already checked).

    Returns
    -------
    dict
        The keyword arguments of :class:`~ppfctl.simulation.result.SimulationResult`.
    """
    # Loops integrated by Radau IIA under ``method="auto"`` are those whose spec is
    # ``stiff``: the PPF loops, whose barrier makes them stiff near a funnel wall,
    # and the FAC, whose lambda2 = 1e4 1/s is: dopri5 runs at its stability limit
    # there and its step-size chatter reaches the acceleration (measured on the
    # engines page of the user guide and in the benchmarks).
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
        run = integrate(*args, callbacks=callbacks)
    T, Y, XS, worst, breach_t, breach_step = (run.T, run.Y, run.X, run.worst_ratio,
                                              run.breach_t, run.breach_step)
    counters = run.counters
    X_last = XS[:, -1] if XS.shape[1] else None
    user_funnels = spec.funnels if spec.kernel == "user" else None
    completed, message, breach = stop_report(run.status, run.t_event, run.step_index, worst,
                                             scn, X_last, clip, user_funnels)
    if user_funnels:
        # the engine tests the funnels at its steps' ends, the samples between
        # them are Hermite-interpolated: cut at the first sample beyond a wall
        T, Y, XS, sample_worst, cut = _cut_at_user_breach(spec, scn, labels, T, Y, XS)
        worst = max(worst, sample_worst)
        if cut is not None and (breach is None or cut["time"] < breach["time"]):
            completed, breach = False, cut
            message = breach_message(cut["signal"], cut["time"], user=True)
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


def _wall_event(ratio):
    """A terminal ``solve_ivp`` event on ``1 - r`` of ``ratio(t, x) -> (r,
    signal)`` (not finite: beyond the wall), and ``root(t0) -> (t, signal)``:
    the evaluation at or after ``t0`` nearest the wall, where the event fired."""
    calls = []  # (|g|, t, signal) of every evaluation

    def event(t, x):
        r, sig = ratio(float(t), np.asarray(x, dtype=float))
        g = 1.0 - float(r) if math.isfinite(r) else -1.0
        calls.append((abs(g), float(t), sig))
        return g
    event.terminal = True
    event.direction = -1

    def root(t0):
        _, t, sig = min(c for c in calls if c[1] >= t0)
        return t, sig
    return event, root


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
    wall_root = None
    user_wall = spec.kernel == "user" and bool(spec.funnels)
    if user_wall:
        idx = [list(sys.output_labels).index(f) for f in spec.funnels]
        u0 = np.zeros(sys.ninputs)

        def user_ratio(t, x):
            r, i = user_funnel_ratio(np.asarray(sys.output(t, x, u0))[idx])
            return r, spec.funnels[i]
        event, wall_root = _wall_event(user_ratio)
        kw["events"] = [event]
    elif stop_at_wall:
        kinds, _, _, pc, _, _ = packed_loop(spec, scn, loop_params(spec, scn))

        def xi_ratio(t, x):
            r, i = funnel_ratio(t, x, kinds, pc)
            return r, f"xi{i}"
        event, wall_root = _wall_event(xi_ratio)
        kw["events"] = [event]
    ivp = SCIPY_METHODS[method]
    # one evaluation of the loop loads every compiled block function first
    t0 = time.perf_counter()
    sys.dynamics(0.0, X0, np.zeros(sys.ninputs))
    sys.output(0.0, X0, np.zeros(sys.ninputs))
    if stop_at_wall and not user_wall:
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
            message = breach_message(sig, tt[k], user=spec.kernel == "user")
    if wall_root is not None and breach is None and resp.success and tt.size < T.size:
        # the terminal event fired: its time is the evaluation nearest the root
        t_ev, sig = wall_root(tt[-1])
        breach = {"signal": sig, "time": t_ev}
        message = breach_message(sig, t_ev, user=user_wall)
        if user_wall:
            worst = max(worst, 1.0)  # the event's root is on the wall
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
