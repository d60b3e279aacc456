"""What continuous and sampled runs share: the output grid and the stops of
the integration, the packed loop the engine takes, and the report of why a run
stopped.
"""
from __future__ import annotations

import math

import numpy as np

from ..blocks.plant import pack_plant
from ..blocks.reference import pack_reference
from ..engine.contract import BREACH, MAX_STEPS, OK, STEP_UNDERFLOW
from ..blocks.roads import pack_disturbance, pack_road
from ..blocks.signals import ROAD_KINDS
from ..loop.layout import KERNELS
from ..loop.registry import ControllerSpec
from ..params.roads import BumpRoad, FileRoad, RandomRoad
from ..params.scenario import Scenario

__all__ = ["output_grid", "packed_loop", "stop_report", "breach_message",
           "user_funnel_ratio"]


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
        omega = params["noise.omega"]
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
    road and controller kernel codes (:data:`ppfctl.blocks.signals.ROAD_KINDS`,
    :data:`~ppfctl.loop.layout.KERNELS`) and the packed vectors of the plant,
    reference, controller (:meth:`~ppfctl.loop.registry.ControllerSpec.packed`),
    road and disturbance, each packed from its block's keys as the block packs them.
    """
    pp = pack_plant(params)
    pr = pack_reference(params)
    pc = spec.packed(scn, params)
    pw = pack_road(params, scn.road.kind)
    pd = pack_disturbance(params)
    kinds = np.array([ROAD_KINDS[scn.road.kind], KERNELS[spec.kernel]],
                     dtype=np.int64)
    return kinds, pp, pr, pc, pw, pd


def stop_report(status: int, t_event: float, step_index: int, worst: float, scn: Scenario,
                X_last: np.ndarray | None, clip: bool,
                user_funnels: tuple[str, ...] | None = None) -> tuple:
    """Turn the integrator's status into ``(completed, message, funnel_breach)``.

    `X_last` is the last recorded state (None: nothing recorded), `clip`
    whether the controller clips a breach, `user_funnels` a user's funnel
    signals (``step_index`` is then the 1-based place of the breaching one;
    None: the built-ins' :math:`\\xi_i`).
    """
    if status == OK:
        return True, "reached the end of the horizon", None
    if status == MAX_STEPS:
        return False, f"stopped at t = {t_event:.6g} s: max_steps reached", None
    builtin = user_funnels is None
    # a failing step with a built-in's funnel at (or within 0.1 % of) its wall is a breach
    if status == BREACH or (builtin and step_index > 0 and worst >= 0.999 and not clip):
        sig = f"xi{step_index}" if builtin else user_funnels[step_index - 1]
        breach = {"signal": sig, "time": float(t_event)}
        if X_last is None:
            return False, (f"initial condition violates Theorem 1: {sig}(0) is outside "
                           "(-delta_L, delta_U), nothing simulated" if builtin else
                           f"initial condition: {sig}(0) is at or beyond its wall, "
                           "nothing simulated"), breach
        return False, breach_message(sig, t_event, user=not builtin), breach
    lo, hi = scn.reference.y1_domain
    y1 = float(X_last[4]) if X_last is not None else math.nan
    if not lo < y1 < hi or min(y1 - lo, hi - y1) < 1e-3 * (hi - lo):
        return False, (f"reference left the domain of eq. (7): y1 = {y1:.6g} at "
                       f"t = {t_event:.6g} s, domain ({lo:.4g}, {hi:.4g})"), \
            {"signal": "y1", "time": float(t_event)}
    what = "step size underflow" if status == STEP_UNDERFLOW else "non-finite state"
    extra = ""
    if step_index:  # (a user's controller without funnels has none)
        sig = f"xi{step_index}" if builtin else user_funnels[step_index - 1]
        extra = f"; {sig} at {worst:.4f} of its bound"
    return False, f"integration failed at t = {t_event:.6g} s: {what}{extra}", None


def breach_message(signal: str, t: float, user: bool) -> str:
    """The message of a funnel breach of `signal` at `t`: a built-in's
    :math:`\\xi_i` leaves :math:`(-\\delta_L, \\delta_U)`, a user's normalised
    funnel output reaches its wall (``|value| = 1``)."""
    crossed = "reached its wall" if user else "left (-delta_L, delta_U)"
    return f"funnel breach: {signal} {crossed} at t = {t:.6g} s"


def user_funnel_ratio(values) -> tuple[float, int]:
    """``(r, i)`` of a user's funnel outputs `values`: the largest ``|value|``
    (NaN counts as inf; a breach is ``r >= 1``) and its index."""
    v = np.abs(np.asarray(values, dtype=float))
    v = np.where(np.isfinite(v), v, np.inf)
    i = int(np.argmax(v))
    return float(v[i]), i

