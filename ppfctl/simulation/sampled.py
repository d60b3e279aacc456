"""Sampled-data controllers: zero-order hold, first-order actuator lag, sensor noise.

The paper's controllers are continuous in time. A real one samples the states
every T seconds, computes a command and holds it; a real actuator follows the
command with a lag and saturates. :class:`~ppfctl.params.model.ActuatorParams`
describes such a realisation; :func:`ppfctl.simulate` runs a scenario with
``actuator.period`` set through :func:`simulate_sampled`.

A sampled run is a loop over the sample intervals :math:`[t_k, t_{k+1})`:

1. the states are read at :math:`t_k`, with sensor noise on :math:`x_1..x_4`
   (``actuator.noise_std``, one seeded draw per sample);
2. the funnels are checked on what the controller reads: a breach stops the
   run (or is clipped, ``controller.on_breach``), as in the continuous engine;
   a user's funnel outputs are checked as its output kernel computes them at
   the sample, before the command is applied;
3. the controller's own kernel (:func:`~ppfctl.blocks.controllers.proposed.proposed_law`,
   :func:`~ppfctl.blocks.controllers.fac.fac_law`; passive: 0) computes :math:`u_k`,
   saturated at ``controller.u_max``;
4. the plant, reference and road are integrated over the interval by the
   default engine's :func:`~ppfctl.engine.driver.integrate` with the controller
   kind ``"held"``, whose force is :func:`~ppfctl.blocks.controllers.held.held_force`:
   :math:`u_k`, or the exact lag response
   :math:`F(t) = u_k + (F_k - u_k)e^{-2\\pi f_a(t - t_k)}`;
5. the FAC's weights take one step of their adaptive law with the sampled
   regressors, :math:`\\hat w_{k+1} = \\hat w_k + T\\dot{\\hat w}_k`, as a
   digital controller runs it (for :math:`\\sigma = 0`, the default, this is
   the adaptive law integrated exactly with regressors held over the
   interval).

The reference model stays continuous: it is a sub-hertz filter of the unsprung
acceleration, inside the controller, and exact.

The results have the continuous run's outputs and states: ``u`` is the
applied force; the controller's other outputs (``xi1``, ``e1``, ...) are the
values it computed at the last sample, held; the FAC's weights are its
discrete states.

``engine="control"`` runs the same loop with python-control: each interval is
a :func:`control.input_output_response` of :func:`held_loop`, whose controller
block is the held command (:func:`~ppfctl.blocks.controllers.held.held_block`) with the
interval's parameters. It is slow (tens of milliseconds per sample) and meant
for cross-checks on short horizons.
"""
from __future__ import annotations

import math
import time
from typing import Callable

import control
import numpy as np

from ..engine.contract import BREACH, NONFINITE, OK
from ..engine.rhs import funnel_ratio
from ..engine.driver import integrate, load_integrate
from ..engine.contract import METHODS as METHOD_CODES
from ..loop.closedloop import loop_params, output_labels, state_labels, wire
from ..blocks.controllers.held import (H_F0, H_T0, H_U, held_block, held_force, held_params,
                                       pack_held, unpack_held)
from ..params.model import ActuatorParams
from ..params.roads import RandomRoad
from ..params.scenario import Scenario
from ..blocks.signals import PLANT_STATES
from ..blocks.signals import REFERENCE_STATES
from ..loop.registry import ControllerSpec, get_controller, resolve_controller
from ..jit import load as _jit_load
from .options import DENSE_METHODS, SCIPY_METHODS, validate_options
from .result import SimulationResult, Stopwatch
from .grid import output_grid, packed_loop, stop_report, user_funnel_ratio

__all__ = ["sample_instants", "held_loop", "simulate_sampled"]

# an instant within this fraction of the horizon of another is the same instant
_TOL = 1e-11


def sample_instants(actuator: ActuatorParams, duration: float,
                    output_dt: float) -> np.ndarray:
    """The instants at which the controller computes a command, and the horizon.

    The controller acts at :math:`t = 0` and then every period from an offset
    :math:`\\tau = \\min(T, \\Delta t_{out})/2`: its clock runs half an output
    step (or half a period, when the period is the shorter) out of phase
    with the output grid, as an unsynchronised data logger's would. Output
    instants locked to the updates would see each hold interval at the same
    phase, right after its update: every metric is an integral over time
    (eq. 57), and the acceleration under a held force is a jump at the update
    followed by a fast transient, so such a record reads the RMS low (by how
    much: "How these runs are recorded" on the actuator page of the docs,
    docs/actuator.md, measured by ``ppfctl degrade``). With the offset every
    output stands at the midpoint of its share of a hold interval, which
    makes the record a midpoint rule, second order in the output step. With
    one output per hold, or fewer, it is a one-point rule at mid-hold, which
    misses what the state does within a hold: record several outputs per
    hold for RMS values of a fast loop (:data:`ppfctl.studies.degrade.OUTPUT_DT`
    records five).

    Parameters
    ----------
    actuator : ActuatorParams
        With ``period`` set.
    duration, output_dt : float
        Horizon and output step of the run [s].

    Returns
    -------
    ndarray
        ``[0, tau, tau + T, tau + 2T, ..., duration]``; the first interval is
        ``tau`` long, the last one shorter when the horizon ends inside a hold.

    Raises
    ------
    ValueError
        A period longer than the duration, or one that is neither an integer
        multiple nor an integer fraction of `output_dt` (then the outputs
        would fall at drifting phases of the hold and the held outputs would
        alias).

    Examples
    --------
    >>> from ppfctl.params.model import ActuatorParams
    >>> from ppfctl.simulation.sampled import sample_instants
    >>> sample_instants(ActuatorParams(period=2e-3), 0.005, 1e-3)
    array([0.    , 0.0005, 0.0025, 0.0045, 0.005 ])
    """
    period = actuator.period
    if period is None:
        raise ValueError("actuator.period = None is invalid for a sampled run: must be "
                         "a finite number > 0")
    if period > duration * (1 + 1e-12):
        raise ValueError(f"actuator.period = {period!r} is invalid: must be <= duration "
                         f"= {duration!r}")
    ratio = period / output_dt if period >= output_dt else output_dt / period
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ValueError(f"actuator.period = {period!r} is invalid: must be an integer "
                         f"multiple or an integer fraction of output_dt = {output_dt!r} "
                         f"(ratio {ratio:.6g})")
    tau = 0.5 * min(period, output_dt)
    n = int(math.ceil((duration - tau) / period - 1e-9))
    return np.concatenate(([0.0], tau + np.arange(n) * period, [duration]))


def held_loop(scenario: Scenario, name: str = "sampled_loop") -> control.InterconnectedSystem:
    """The closed loop of :func:`ppfctl.closed_loop` with the held-command block.

    Its controller block is :func:`~ppfctl.blocks.controllers.held.held_block`, a function
    of time whose parameters (``controller.t0``, ``controller.u_cmd``,
    ``controller.f0``, ``controller.lag_rate``) a sampled run sets per
    interval; its outputs and states are those of the passive loop.

    Examples
    --------
    >>> from ppfctl.params.scenario import paper_scenario
    >>> from ppfctl.simulation.sampled import held_loop
    >>> sys = held_loop(paper_scenario("random"))
    >>> sys.nstates, sys.output_labels[14]
    (7, 'u')
    """
    return wire(held_block(), get_controller("held"), scenario, name)


def _interval_slices(t_out: np.ndarray, ts: np.ndarray, T: float) -> np.ndarray:
    """Index ``j[k]`` of the first output instant at or after ``ts[k]``; the
    outputs of interval k are ``t_out[j[k]:j[k+1]]`` (the last one takes T)."""
    j = np.searchsorted(t_out, ts - _TOL * max(1.0, T))
    j[-1] = t_out.size
    return j


def _default_stepper(scn, params, method, rtol, atol, h, h_max, max_steps,
                     output_dt, ts):
    """Interval integrator of the default engine: ``step(k, X, pc_held)``.

    Returns the output instants and the stepper; ``step`` returns
    ``(T, Y, XS, X_end, status, t_event, counters)`` for the outputs of
    interval k, its end state and the integrator's status;
    ``step(k, X, pc_held, load=True)`` only loads the compiled code that
    call would run and returns the seconds it took.
    """
    t_out, stops, seg = output_grid(scn, output_dt, method in DENSE_METHODS, params,
                              extra_breaks=ts[1:-1])
    held = get_controller("held")
    kinds, pp, pr, _, pw, pd = packed_loop(held, scn, params | held.loop_params(scn))
    T_end = scn.duration
    si = np.searchsorted(stops, ts - _TOL * max(1.0, T_end))
    jo = _interval_slices(t_out, ts, T_end)
    nout = len(output_labels(held, scn))
    mcode = METHOD_CODES[method]
    hmax = math.inf if h_max is None else float(h_max)
    # a held loop is smooth on an interval: try it in one step first, unless
    # the lag's transient is shorter (an explicit step across it would miss it)
    rate = 2.0 * math.pi * scn.actuator.lag_hz if scn.actuator.lag_hz else 0.0
    h_first = min(float(ts[1] - ts[0]), hmax, 1.0 / rate if rate else math.inf)
    used = [0]

    def step(k, X, pc, load=False):
        s = stops[si[k]:si[k + 1] + 1]
        om = seg[si[k]:si[k + 1] + 1]
        to = t_out[jo[k]:jo[k + 1]]
        # the interval's end is recorded too, for its state (then dropped)
        t_rec = np.append(to, s[-1])
        h0 = h if h is not None else h_first
        args = (mcode, s, om, t_rec, X, float(rtol), float(atol), float(h0), hmax,
                int(max(1, max_steps - used[0])), False, kinds, pp, pr, pc, pw, pd, nout)
        if load:
            return load_integrate(*args)
        run = integrate(*args)
        T, Y, XS, counters = run.T, run.Y, run.X, run.counters
        used[0] += int(counters[0] + counters[1])
        if run.status == OK:
            return T[:-1], Y[:, :-1], XS[:, :-1], XS[:, -1].copy(), run.status, run.t_event, \
                counters
        return T, Y, XS, None, run.status, run.t_event, counters

    return t_out, step


def _control_stepper(scn, method, rtol, atol, h_max, output_dt, ts):
    """Interval integrator of python-control (see :func:`_default_stepper`; with
    ``load=True`` one evaluation of the loop loads its compiled blocks)."""
    sys = held_loop(scn)
    T_end = scn.duration
    n = int(math.floor(T_end / output_dt + 1e-9))
    t_out = np.arange(n + 1) * output_dt
    if T_end - t_out[-1] > 1e-12 * max(1.0, T_end):
        t_out = np.append(t_out, T_end)
    jo = _interval_slices(t_out, ts, T_end)
    kw = {"rtol": rtol, "atol": atol}
    if h_max is not None:
        kw["max_step"] = h_max
    elif isinstance(scn.road, RandomRoad):
        kw["max_step"] = scn.road.hold_time  # do not step over a whole held sample
    tol = _TOL * max(1.0, T_end)

    def step(k, X, pc, load=False):
        if load:
            t0 = time.perf_counter()
            sys.dynamics(float(ts[k]), X, np.zeros(sys.ninputs), params=unpack_held(pc))
            sys.output(float(ts[k]), X, np.zeros(sys.ninputs), params=unpack_held(pc))
            return time.perf_counter() - t0
        to = t_out[jo[k]:jo[k + 1]]
        t0, t1 = float(ts[k]), float(ts[k + 1])
        # the response starts at t_k and ends at t_{k+1}; output instants on
        # them are the same instants
        first = 1 if not to.size or to[0] > t0 + tol else 0
        last = 1 if not to.size or to[-1] < t1 - tol else 0
        tt = np.concatenate(([t0] * first, to, [t1] * last))
        tt[0], tt[-1] = t0, t1
        resp = control.input_output_response(
            sys, tt, 0.0, X, params=unpack_held(pc), solve_ivp_method=SCIPY_METHODS[method],
            solve_ivp_kwargs=kw, return_x=True)
        keep = slice(first, tt.size - last)
        Y = np.atleast_2d(resp.outputs)
        XS = np.atleast_2d(resp.states)
        if not resp.success or not np.all(np.isfinite(XS)):
            return (np.zeros(0), Y[:, :0], XS[:, :0], None, NONFINITE, t0,
                    np.zeros(3, dtype=np.int64))
        return (np.asarray(resp.time)[keep], Y[:, keep], XS[:, keep], XS[:, -1].copy(),
                OK, math.nan, np.zeros(3, dtype=np.int64))

    return t_out, step


def _controller_kernel(spec: ControllerSpec, scn: Scenario, pc: np.ndarray
                       ) -> tuple[int, Callable, Callable]:
    """The number of controller outputs, ``law(t, measured, w, dw)`` and ``load``.

    ``law`` returns the controller's outputs (``u`` first, in the order of its
    block's outputs) at one sample and, for a controller with states, writes
    their rate into ``dw``; ``load(t, measured, w, dw)`` loads the compiled
    code ``law`` runs and returns the seconds it took (:func:`ppfctl.jit.load`).
    ``measured`` is ``[x1, x2, x3, x4, y1, y2]``: a user's controller may
    measure only these in a sampled run.
    """
    if spec.sampled_law is not None:
        return spec.sampled_law(scn, pc)
    order = PLANT_STATES + REFERENCE_STATES
    bad = [m for m in spec.measurements if m not in order]
    if bad:
        raise ValueError(f"controller {spec.name!r}: measurement {bad[0]!r} is not "
                         "sampled; a sampled run measures " + ", ".join(order))
    idx = np.array([order.index(m) for m in spec.measurements], dtype=np.int64)
    p = spec.kernel_params(loop_params(spec, scn))
    update, output = spec.update, spec.output

    def law(t, m, w, dw):
        u = m[idx]
        if update is not None:
            dw[:] = update(t, w, u, p)
        return tuple(np.asarray(output(t, w, u, p), dtype=float))

    def load(t, m, w, dw):
        t0 = time.perf_counter()
        law(t, m, w, dw.copy())
        return time.perf_counter() - t0
    return len(spec.outputs), law, load


def simulate_sampled(scn: Scenario, controller="proposed", *,
                     engine: str = "default", method: str = "auto", rtol: float = 1e-6,
                     atol: float = 1e-9, output_dt: float = 1e-3, h: float | None = None,
                     h_max: float | None = None, max_steps: int = 50_000_000
                     ) -> SimulationResult:
    """Simulate a scenario whose controller is sampled (``scn.actuator.period`` set).

    :func:`ppfctl.simulate` calls it for such a scenario; the arguments are
    its own.

    Parameters
    ----------
    scn : Scenario
        With ``actuator.period`` set (:class:`~ppfctl.params.model.ActuatorParams`).
    controller : str or ControllerSpec
        The controller whose kernel is evaluated at each sample (as
        :func:`ppfctl.simulate` takes it).
    engine : {"default", "control"}
        Integrator of the sample intervals: the compiled
        :func:`~ppfctl.engine.driver.integrate`, or python-control's
        :func:`~control.input_output_response` of :func:`held_loop` (slow:
        short horizons, cross-checks).
    method : {"auto", "radau", "ros23", "dopri5", "rk4", "euler"}
        Method of the default engine; ``"auto"`` is ``"dopri5"``: between
        samples the loop is the car under a known force, not stiff.
    rtol, atol, output_dt, h, h_max, max_steps
        As :func:`ppfctl.simulate` (``h``: first step on each interval,
        default the period, or the lag's time constant if shorter;
        ``max_steps``: over the whole run).

    Returns
    -------
    SimulationResult
        With the continuous run's labels; ``u`` is the applied force.
        ``stats["samples"]`` counts the controller's samples.

    Raises
    ------
    ValueError
        Invalid arguments, or a period that does not fit the output grid
        (:func:`sample_instants`).

    Examples
    --------
    >>> import ppfctl
    >>> r = ppfctl.simulate("random", "passive", duration=0.1,
    ...                     overrides={"actuator.period": 1e-3})
    >>> r.completed, r.stats["samples"], float(r.outputs["u"].max())
    (True, 101, 0.0)
    """
    spec = resolve_controller(controller)
    validate_options(engine, method, rtol, atol, output_dt, h, h_max, max_steps)
    act = scn.actuator
    ts = sample_instants(act, scn.duration, output_dt)
    if method == "auto":
        method = "dopri5"
    params = loop_params(spec, scn)
    kinds_c, _, _, pc, _, _ = packed_loop(spec, scn, params)
    if engine == "control":
        t_out, step = _control_stepper(scn, method, rtol, atol, h_max, output_dt, ts)
    else:
        t_out, step = _default_stepper(scn, params, method, rtol, atol, h,
                                       h_max, max_steps, output_dt, ts)
    n_out, law, load_law = _controller_kernel(spec, scn, pc)
    nw = len(spec.state_names(scn))
    w = np.zeros(nw)  # no prior knowledge of the nonlinearity, as continuous
    dw = np.zeros(nw)
    n_samples = ts.size - 1
    std = np.array(act.noise_std)
    noise = np.zeros((n_samples, 4))
    if np.any(std > 0):
        # one row per sample, drawn in order: a longer run extends the sequence
        noise = np.random.default_rng(act.noise_seed).standard_normal((n_samples, 4)) * std
    random_road = isinstance(scn.road, RandomRoad)
    X = np.array(scn.x0 + scn.y0 + ((0.0,) if random_road else ()))
    clip = spec.clips and scn.controller.on_breach == "clip"
    user_funnels = spec.funnels if spec.kernel == "user" else None
    user_idx = [spec.outputs.index(f) for f in spec.funnels] if user_funnels else []
    held = pack_held(held_params(lag_hz=act.lag_hz))  # the actuator starts at rest
    measured = np.empty(6)
    parts_t, parts_y, parts_x = [], [], []
    # per sample: the controller's other outputs and weights, held, and how
    # many output instants they hold for (expanded once at the end)
    held_c = np.zeros((n_samples, n_out - 1))
    held_w = np.zeros((n_samples, nw))
    n_rec = np.zeros(n_samples, dtype=np.int64)
    worst, breach, status, t_event = 0.0, None, OK, math.nan
    step_index = 0
    counters = np.zeros(3, dtype=np.int64)
    X_last = None
    n_done = 0
    t = float(ts[0])
    compile_s = (load_law(t, measured, w, dw) + step(0, X, held, load=True)
                 + _jit_load(funnel_ratio, t, measured, kinds_c, pc)
                 + _jit_load(held_force, t, held))
    with Stopwatch(compile_s) as timing:
        for k in range(n_samples):
            t = float(ts[k])
            measured[:4] = X[:4] + noise[k]
            measured[4:] = X[4:6]
            r, idx = funnel_ratio(t, measured, kinds_c, pc)
            worst = max(worst, float(r))
            if r >= 1.0 and breach is None:
                breach = {"signal": f"xi{idx}", "time": t}
                if not clip:
                    status, t_event, step_index = BREACH, t, idx
                    break
            c = law(t, measured, w, dw)
            if user_funnels:  # a user's funnel outputs, as the controller computed them
                r, i = user_funnel_ratio([c[j] for j in user_idx])
                worst = max(worst, r)
                if r >= 1.0:
                    breach = {"signal": user_funnels[i], "time": t}
                    status, t_event, step_index = BREACH, t, i + 1
                    break
            if not math.isfinite(c[0]):
                status, t_event = NONFINITE, t
                break
            held[H_T0], held[H_F0] = t, held_force(t, held)  # F is continuous at t_k
            held[H_U] = c[0]
            n_done += 1
            T, Y, XS, X_end, status, t_event, cnt = step(k, X, held)
            counters += cnt
            if T.size:
                parts_t.append(T)
                parts_y.append(Y)
                parts_x.append(XS)
                held_c[k] = c[1:]
                held_w[k] = w
                n_rec[k] = T.size
                X_last = XS[:, -1]
            if status != OK:
                break
            w += float(ts[k + 1] - t) * dw
            X = X_end
    labels = output_labels(spec, scn)
    slabels = state_labels(spec, scn)
    if parts_t:
        # the held loop has the passive loop's signals: the controller's other
        # outputs follow its "u", its weights the reference states
        iu = output_labels(get_controller("held"), scn).index("u") + 1
        iw = len(PLANT_STATES) + len(REFERENCE_STATES)
        Th = np.concatenate(parts_t)
        Yh = np.hstack(parts_y)
        Xh = np.hstack(parts_x)
        Y = np.vstack((Yh[:iu], np.repeat(held_c, n_rec, axis=0).T, Yh[iu:]))
        XS = np.vstack((Xh[:iw], np.repeat(held_w, n_rec, axis=0).T, Xh[iw:]))
    else:  # nothing simulated: the first sample is already outside a funnel
        Th, Y, XS = np.zeros(0), np.zeros((len(labels), 0)), np.zeros((len(slabels), 0))
    if status == OK:
        completed, message = True, "reached the end of the horizon"
    else:
        completed, message, report = stop_report(status, t_event, step_index, worst, scn,
                                                  X_last, False, user_funnels)
        if status == BREACH:
            message += " (at a sample, on the measured states)"
            breach = report
        elif report is not None:
            breach = report
    if clip and breach is not None:
        message += (f"; {breach['signal']} breached its funnel at the sample t = "
                    f"{breach['time']:.6g} s and was clipped")
    stats = {"accepted_steps": int(counters[0]), "rejected_steps": int(counters[1]),
             "rhs_evaluations": int(counters[2]), "samples": n_done}
    return SimulationResult(Th, Y, XS, output_labels=labels, state_labels=slabels,
                            scenario=scn, controller=spec.name, controller_spec=spec,
                            engine=engine,
                            method=method, completed=completed, message=message,
                            funnel_breach=breach, clipped=bool(clip and breach),
                            worst_funnel_ratio=worst, timing=timing, stats=stats)
