"""The analytic comfort/road-holding frontier of the paper's random road.

The paper compares its controllers with the passive car only. The frontier
says how far any controller is from the best a force between the masses can
do: :func:`frontier` is the Pareto front of RMS acceleration against RMS
dynamic tyre load over a sweep of LQR weights (:mod:`ppfctl.blocks.controllers.lqr`),
each design's stationary RMS values computed exactly
(:mod:`ppfctl.analysis.covariance`), deflection and force held within limits;
:func:`frontier_at` and :func:`knee` read it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params.scenario import Scenario
from .covariance import METRICS, covariance_metrics
from ..blocks.controllers.lqr import RiccatiError, check_weight, lqr_design

__all__ = ["Front", "frontier", "frontier_at", "knee"]


# --------------------------------------------------------------------------
# The frontier
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Front:
    """The Pareto front of one speed, sorted by increasing RMS tyre-load ratio.

    Attributes
    ----------
    speed_kmh : float
        Road speed.
    rms_tyre, rms_acc, rms_deflection, rms_force : ndarray
        The front's points (:data:`~ppfctl.analysis.covariance.METRICS`); ``rms_acc`` decreases along it.
    weights : tuple of dict
        The LQR weights of each point (:func:`~ppfctl.blocks.controllers.lqr.lqr_design`).
    passive : dict
        The linearised passive car's :func:`~ppfctl.analysis.covariance.covariance_metrics`.
    measured : str
        The designs' fed-back states.
    """

    speed_kmh: float
    rms_tyre: np.ndarray
    rms_acc: np.ndarray
    rms_deflection: np.ndarray
    rms_force: np.ndarray
    weights: tuple
    passive: dict
    measured: str

    def reduction(self, rms_acc: float) -> float:
        """Reduction of `rms_acc` against the passive car's, as a fraction."""
        return 1.0 - rms_acc / self.passive["rms_acc"]


def _pareto(tyre: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated points (both minimised), by increasing tyre load."""
    order = np.lexsort((acc, tyre))
    keep, best = [], math.inf
    for i in order:
        if acc[i] < best:
            keep.append(i)
            best = acc[i]
    return np.array(keep, dtype=int)


def frontier(scenario: Scenario, *, speeds=(20.0, 40.0, 60.0, 100.0), n_points: int = 25,
             deflection_limit: float | None = None, force_limit: float | None = None,
             q_tyre_range: tuple[float, float] = (1e-3, 1e3),
             q_defl_values=(1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0),
             r_force_values=(0.0, 1e-3, 1e-2, 1e-1, 1.0),
             measured: str = "plant", noise: str = "held") -> dict[float, Front]:
    """The Pareto front of RMS acceleration against RMS dynamic tyre load, per speed.

    Sweeps the LQR weights of :func:`~ppfctl.blocks.controllers.lqr.lqr_design` (``q_acc = 1``; `n_points`
    log-spaced ``q_tyre`` times every ``q_defl`` and ``r_force`` value), keeps
    the designs whose RMS deflection and force are within the limits, and
    returns the non-dominated ones. Weightings whose Riccati equation cannot be
    solved (:class:`~ppfctl.blocks.controllers.lqr.RiccatiError`) are left out.

    Parameters
    ----------
    scenario : Scenario
        Plant and random road; the road's speed is replaced by each of `speeds`.
    speeds : sequence of float
        Road speeds [km/h].
    n_points : int
        Number of ``q_tyre`` values (>= 2).
    deflection_limit : float, optional
        Largest RMS deflection [m]; default :math:`z_{max}/3` (three standard
        deviations within the stroke).
    force_limit : float, optional
        Largest RMS force [N]; default :math:`m_s g/4` (three standard
        deviations within 3/4 of the sprung weight).
    q_tyre_range : (float, float)
        Range of ``q_tyre``.
    q_defl_values, r_force_values : sequence of float
        The other weights swept.
    measured, noise
        As :func:`~ppfctl.blocks.controllers.lqr.lqr_design` and :func:`~ppfctl.analysis.covariance.covariance_metrics`.

    Returns
    -------
    dict
        ``{speed_kmh: Front}``.

    Raises
    ------
    ValueError
        Bad `n_points`, limits or ranges, or no design within the limits.

    Examples
    --------
    >>> from ppfctl.analysis.frontier import frontier
    >>> from ppfctl.params.scenario import paper_scenario
    >>> front = frontier(paper_scenario("random"), speeds=(100.0,), n_points=4,
    ...                  q_defl_values=(1.0,), r_force_values=(0.0,))[100.0]
    >>> bool(all(front.rms_acc[1:] < front.rms_acc[:-1]))
    True
    """
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) \
            or n_points < 2:
        raise ValueError(f"n_points = {n_points!r} is invalid: must be an integer >= 2")
    p = scenario.plant
    limits = {"deflection_limit": p.z_max / 3 if deflection_limit is None else deflection_limit,
              "force_limit": p.m_s * p.g / 4 if force_limit is None else force_limit}
    for name, v in limits.items():
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
    lo, hi = q_tyre_range
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"q_tyre_range = {q_tyre_range!r} is invalid: must be "
                         "(low, high) with 0 < low < high")
    for name, values in (("q_defl_values", q_defl_values), ("r_force_values", r_force_values)):
        for x in values:
            check_weight(name, x)
    out = {}
    for v in speeds:
        scn = scenario.with_overrides({"road.speed_kmh": float(v)})
        rows, weights = [], []
        for qt in np.geomspace(lo, hi, n_points):
            for qd in q_defl_values:
                for rf in r_force_values:
                    try:
                        d = lqr_design(scn, q_acc=1.0, q_tyre=float(qt), q_defl=float(qd),
                                       r_force=float(rf), measured=measured)
                    except RiccatiError:
                        continue  # not a point of the sweep; the others cover the front
                    m = covariance_metrics(scn, d, noise=noise)
                    if (m["rms_deflection"] <= limits["deflection_limit"]
                            and m["rms_force"] <= limits["force_limit"]):
                        rows.append([m[k] for k in METRICS])
                        weights.append({k: d.weights[k] for k in
                                        ("q_acc", "q_tyre", "q_defl", "r_force")})
        if not rows:
            raise ValueError(f"no design at {v} km/h is within deflection_limit = "
                             f"{limits['deflection_limit']} m and force_limit = "
                             f"{limits['force_limit']} N: must widen the limits or the sweep")
        M = np.array(rows)
        keep = _pareto(M[:, 1], M[:, 0])
        out[float(v)] = Front(float(v), M[keep, 1], M[keep, 0], M[keep, 2], M[keep, 3],
                              tuple(weights[i] for i in keep),
                              covariance_metrics(scn, noise=noise), measured)
    return out


def frontier_at(front: Front, rms_tyre: float) -> float:
    """The front's RMS acceleration at an RMS tyre-load ratio (linear interpolation).

    A controller's distance to the frontier is its RMS acceleration minus
    this value at its own RMS tyre load.

    Parameters
    ----------
    front : Front
        One speed of :func:`frontier`.
    rms_tyre : float
        Within the front's range of RMS tyre-load ratios.

    Returns
    -------
    float
        RMS acceleration [m/s^2].

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import Front, frontier_at
    >>> f = Front(100.0, np.array([0.1, 0.2]), np.array([0.2, 0.1]), np.zeros(2),
    ...           np.zeros(2), ({}, {}), {"rms_acc": 0.26}, "plant")
    >>> round(frontier_at(f, 0.15), 6)
    0.15
    """
    lo, hi = float(front.rms_tyre[0]), float(front.rms_tyre[-1])
    if not (lo <= rms_tyre <= hi):
        raise ValueError(f"rms_tyre = {rms_tyre!r} is invalid: must be within the "
                         f"front's range [{lo:.4g}, {hi:.4g}]")
    return float(np.interp(rms_tyre, front.rms_tyre, front.rms_acc))


def knee(front: Front) -> int:
    """Index of the front's knee: the point farthest below the chord of its ends.

    Both axes are normalised by the passive car's values, so that the knee
    does not depend on units.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.frontier import Front, knee
    >>> f = Front(100.0, np.array([0.1, 0.11, 0.3]), np.array([0.2, 0.05, 0.04]),
    ...           np.zeros(3), np.zeros(3), ({},) * 3,
    ...           {"rms_acc": 0.26, "rms_tyre_load_ratio": 0.04}, "plant")
    >>> knee(f)
    1
    """
    x = front.rms_tyre / front.passive["rms_tyre_load_ratio"]
    y = front.rms_acc / front.passive["rms_acc"]
    dx, dy = x[-1] - x[0], y[-1] - y[0]
    # signed distance below the chord (positive towards the origin)
    dist = (dx * (y[0] - y) - dy * (x[0] - x)) / math.hypot(dx, dy)
    return int(np.argmax(dist))
