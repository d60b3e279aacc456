"""Stationary RMS values and spectra of a linear design on the paper's random road.

:func:`covariance_metrics` gives the closed loop's stationary RMS body
acceleration, dynamic tyre-load ratio, deflection and force on the road of
eq. (56) driven by the *held* noise of :doc:`reading 2 </readings>` (exactly:
the loop is linear and the noise piecewise constant), or by its white-noise
approximation (:func:`control.lyap`); :func:`road_to_acceleration` and
:func:`output_psd` its frequency responses and spectra.
"""
from __future__ import annotations

import math

import control
import numpy as np
from scipy.linalg import expm
from scipy.special import roots_legendre

from ..params.scenario import Scenario
from ..blocks.controllers.lqr import (INPUT_COLUMN, OUTPUT_ROW, LQRDesign, linear_matrices,
                                      passive_design, road_filter_coefficients)

__all__ = ["covariance_metrics", "output_psd", "road_to_acceleration", "METRICS"]


#: Keys of :func:`covariance_metrics`: RMS body acceleration [m/s^2], RMS
#: dynamic tyre-load ratio [-], RMS deflection z1 [m], RMS actuator force [N].
METRICS = ("rms_acc", "rms_tyre_load_ratio", "rms_deflection", "rms_force")


def _closed_loop(scenario: Scenario, design: LQRDesign):
    """``(A, B, C, D)`` from the noise omega to (acc, tyre ratio, z1, u); states x1..x4, zr."""
    a, b, _, _ = road_filter_coefficients(scenario.road)
    A, B, C, D = (np.array(m) for m in linear_matrices(scenario.plant))
    K = np.zeros(5)
    K[:design.K.size] = design.K
    bu, du = B[:, INPUT_COLUMN["u"]], D[:, INPUT_COLUMN["u"]]
    road_b = B[:, INPUT_COLUMN["zr"]] - a * B[:, INPUT_COLUMN["zr_dot"]]
    road_d = D[:, INPUT_COLUMN["zr"]] - a * D[:, INPUT_COLUMN["zr_dot"]]
    Acl = np.block([[A, road_b[:, None]], [np.zeros((1, 4)), -a * np.ones((1, 1))]])
    Acl[:4] -= np.outer(bu, K)
    Bcl = np.concatenate([b * B[:, INPUT_COLUMN["zr_dot"]], [b]])[:, None]
    rows = [OUTPUT_ROW["zs_ddot"], OUTPUT_ROW["tyre_load_ratio"], OUTPUT_ROW["z1"]]
    Ccl = np.vstack([np.hstack([C[rows], road_d[rows, None]]) - np.outer(du[rows], K), -K])
    Dcl = np.concatenate([b * D[rows, INPUT_COLUMN["zr_dot"]], [0.0]])[:, None]
    return Acl, Bcl, Ccl, Dcl


def _held_covariance(A, B, C, D, hold: float, var: float, steps: int | None = None,
                     nodes: int = 8) -> np.ndarray:
    """Time-averaged output covariance of the loop driven by samples held `hold` s.

    Between hold instants the state is :math:`e^{A\\tau}x_k + \\Gamma(\\tau)\\omega_k`
    with :math:`\\Gamma(\\tau) = \\int_0^\\tau e^{As}ds\\,B`; the stationary
    covariance at the instants solves a discrete Lyapunov equation, and the
    average over the interval is integrated by composite Gauss-Legendre (the
    integrand is smooth; the panels keep :math:`|\\lambda|\\tau` small). With
    `steps`, the mean of the covariances of the first `steps` intervals from rest
    replaces the stationary one (the output covariance is linear in it).
    """
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * hold)
    Phi_T, Q_T = E[:n, :n], var * E[:n, n:] @ E[:n, n:].T
    if steps is None:
        P = control.dlyap(Phi_T, Q_T)
    else:
        P, Pk = np.zeros((n, n)), np.zeros((n, n))
        for _ in range(steps):
            P += Pk
            Pk = Phi_T @ Pk @ Phi_T.T + Q_T
        P /= steps
    panels = max(1, int(math.ceil(hold * np.max(np.abs(np.linalg.eigvals(A))) / 0.5)))
    x, w = roots_legendre(nodes)
    edges = np.linspace(0.0, hold, panels + 1)
    out = np.zeros((C.shape[0], C.shape[0]))
    for lo, hi in zip(edges[:-1], edges[1:]):
        for xi, wi in zip(x, w):
            tau = lo + 0.5 * (hi - lo) * (xi + 1.0)
            Et = expm(M * tau)
            Phi, G = C @ Et[:n, :n], C @ Et[:n, n:] + D
            out += 0.5 * (hi - lo) * wi * (Phi @ P @ Phi.T + var * G @ G.T)
    return out / hold


def covariance_metrics(scenario: Scenario, design: LQRDesign | None = None, *,
                       noise: str = "held", horizon: float | None = None) -> dict:
    """Stationary RMS values of the linearised closed loop on the road of eq. (56).

    Parameters
    ----------
    scenario : Scenario
        Plant and random road (speed, roughness, hold time, sample convention).
    design : LQRDesign, optional
        Default: the passive car (:func:`~ppfctl.blocks.controllers.lqr.passive_design`). A cancelling design
        gives the nominal nonlinear loop exactly; a non-cancelling one its
        linearisation.
    noise : {"held", "white"}
        ``"held"``: the road's samples held ``hold_time`` (the simulation's
        noise, whose time-averaged spectrum is :math:`\\sigma^2 T
        \\mathrm{sinc}^2(fT)`), exactly; ``"white"``: white noise of the same
        low-frequency intensity :math:`\\sigma^2 T`, from :func:`control.lyap`.
        The white tyre load leaves out the noise's direct path through
        :math:`c_t \\dot z_r`, whose variance would be infinite.
    horizon : float, optional
        Instead of the stationary values, the expected mean squares over
        ``[0, horizon]`` s from rest (car and road), which is what one simulated
        run from rest estimates; held noise only. The road's slow mode
        (:math:`1/a` = 57 s at 100 km/h) is far from stationary after 50 s,
        which matters for a design that feeds back absolute positions.

    Returns
    -------
    dict
        :data:`METRICS` (time averages of the cyclostationary loop).

    Examples
    --------
    >>> from ppfctl.analysis.covariance import covariance_metrics
    >>> from ppfctl.params.scenario import paper_scenario
    >>> m = covariance_metrics(paper_scenario("random"))
    >>> 0.2 < m["rms_acc"] < 0.3, m["rms_force"]
    (True, 0.0)
    """
    if noise not in ("held", "white"):
        raise ValueError(f"noise = {noise!r} is invalid: must be 'held' or 'white'")
    design = passive_design(scenario) if design is None else design
    A, B, C, D = _closed_loop(scenario, design)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        raise ValueError(f"design with gains {design.gains} is invalid: the linearised "
                         "closed loop is not stable")
    _, _, hold, var = road_filter_coefficients(scenario.road)
    steps = None
    if horizon is not None:
        if noise != "held":
            raise ValueError(f"horizon = {horizon!r} with noise = {noise!r} is invalid: "
                             "a finite horizon needs noise = 'held'")
        if not (math.isfinite(horizon) and horizon >= hold):
            raise ValueError(f"horizon = {horizon!r} is invalid: must be a finite number "
                             f">= hold_time = {hold}")
        steps = int(round(horizon / hold))
    if noise == "held":
        S = _held_covariance(A, B, C, D, hold, var, steps)
    else:
        P = control.lyap(A, var * hold * (B @ B.T))
        S = C @ P @ C.T
    return dict(zip(METRICS, (float(v) for v in np.sqrt(np.clip(np.diag(S), 0.0, None)))))


def _response(A, B, c, d, f: np.ndarray) -> np.ndarray:
    """:math:`c(j2\\pi f I - A)^{-1}B + d` of a single-input loop, batched over `f`."""
    H = np.empty(f.size, dtype=complex)
    for lo in range(0, f.size, 10_000):  # chunks bound the memory of the batched solve
        fc = f[lo:lo + 10_000]
        M = 2j * np.pi * fc[:, None, None] * np.eye(A.shape[0]) - A
        X = np.linalg.solve(M, np.broadcast_to(B, (fc.size,) + B.shape))
        H[lo:lo + fc.size] = X[:, :, 0] @ c + d
    return H


def road_to_acceleration(scenario: Scenario, design: LQRDesign | None,
                         f: np.ndarray) -> np.ndarray:
    """Frequency response from the road height to the body acceleration [1/s^2].

    The loop's input is the noise of eq. (56), which reaches :math:`z_r`
    through :math:`b/(s + a)`; dividing by it leaves :math:`\\ddot z_s/z_r`.

    Parameters
    ----------
    scenario, design
        As :func:`covariance_metrics`.
    f : array_like
        Frequencies [Hz].

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> import math
    >>> from ppfctl.analysis.covariance import road_to_acceleration
    >>> from ppfctl.params.scenario import paper_scenario
    >>> scn = paper_scenario("random")
    >>> h = road_to_acceleration(scn, None, [1e-3])
    >>> bool(abs(h[0]) < 1e-3)        # the car follows a slow road
    True
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    design = passive_design(scenario) if design is None else design
    a, b, _, _ = road_filter_coefficients(scenario.road)
    A, B, C, D = _closed_loop(scenario, design)
    return _response(A, B, C[0], D[0, 0], f) * (2j * np.pi * f + a) / b


def output_psd(scenario: Scenario, design: LQRDesign | None, f: np.ndarray, *,
               output: str = "rms_acc", noise: str = "held") -> np.ndarray:
    """One-sided PSD of one closed-loop output at frequencies `f` [Hz].

    :math:`S_y(f) = 2|H(j2\\pi f)|^2 S_\\omega(f)` with the held noise's
    :math:`S_\\omega = \\sigma^2 T\\,\\mathrm{sinc}^2(fT)` (or :math:`\\sigma^2 T`
    for ``noise="white"``); its integral is the square of
    :func:`covariance_metrics`' value.

    Parameters
    ----------
    scenario, design, noise
        As :func:`covariance_metrics`.
    f : array_like
        Frequencies [Hz], >= 0.
    output : str
        One of :data:`METRICS`.

    Returns
    -------
    ndarray
        PSD in the output's unit squared per Hz.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.analysis.covariance import output_psd
    >>> from ppfctl.params.scenario import paper_scenario
    >>> s = output_psd(paper_scenario("random"), None, np.array([1.2, 14.0]))
    >>> bool(s[0] > s[1])       # per Hz, the passive body mode outweighs the wheel hop
    True
    """
    if output not in METRICS:
        raise ValueError(f"output = {output!r} is invalid: must be one of {', '.join(METRICS)}")
    if noise not in ("held", "white"):
        raise ValueError(f"noise = {noise!r} is invalid: must be 'held' or 'white'")
    f = np.atleast_1d(np.asarray(f, dtype=float))
    design = passive_design(scenario) if design is None else design
    A, B, C, D = _closed_loop(scenario, design)
    _, _, hold, var = road_filter_coefficients(scenario.road)
    i = METRICS.index(output)
    H = _response(A, B, C[i], D[i, 0], f)
    spectrum = var * hold * (np.sinc(f * hold) ** 2 if noise == "held" else 1.0)
    return 2.0 * np.abs(np.ravel(H)) ** 2 * spectrum
