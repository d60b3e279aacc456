"""The LQR baselines and the analytic frontier (ppfctl.analysis.frontier)."""
import math

import control
import numpy as np
import pytest
import scipy.signal
from numpy.testing import assert_allclose

import ppfctl
from ppfctl.analysis.covariance import covariance_metrics, output_psd
from ppfctl.analysis.frontier import frontier, frontier_at, knee
from ppfctl.blocks.controllers.lqr import (LQRDesign, RiccatiError, linearised_plant, lqr_design, lqr_force,
                                lqr_response, passive_design)
from ppfctl.params.roads import BumpRoad
from ppfctl.params.scenario import paper_scenario
from ppfctl.blocks.roads import road_noise

SCN = paper_scenario("random")
WEIGHTS = {"q_acc": 1.0, "q_tyre": 0.0316, "q_defl": 0.1, "r_force": 1e-3}


@pytest.fixture(scope="module")
def design():
    return lqr_design(SCN, **WEIGHTS)


def test_linearised_plant_is_eq_2_at_rest():
    p = SCN.plant
    lin = linearised_plant(p)
    assert_allclose(lin.A[1], [-p.k_s1 / p.m_s, -p.c_s1 / p.m_s, p.k_s1 / p.m_s,
                               p.c_s1 / p.m_s], rtol=1e-6)
    assert_allclose(lin.A[3, 2], -(p.k_s1 + p.k_t) / p.m_u, rtol=1e-6)
    assert lin.D[6, 0] == pytest.approx(1.0 / p.m_s, rel=1e-9)


def test_cost_has_the_acceleration_cross_term(design):
    """R and N of control.lqr rebuilt by hand give the design's gain."""
    p = SCN.plant
    A, B = design.A, design.B
    f0 = p.m_s * p.g
    c_acc = A[1]
    c_tyre = np.array([0.0, 0.0, p.k_t, p.c_t]) / p.weight
    c_defl = np.array([1.0, 0.0, -1.0, 0.0]) / p.z_max
    w = WEIGHTS
    Q = (w["q_acc"] * np.outer(c_acc, c_acc) + w["q_tyre"] * np.outer(c_tyre, c_tyre)
         + w["q_defl"] * np.outer(c_defl, c_defl))
    R = w["q_acc"] / p.m_s ** 2 + w["r_force"] / f0 ** 2
    N = w["q_acc"] * c_acc / p.m_s
    K, _, _ = control.lqr(A, B[:, None], Q, R, N[:, None])
    assert_allclose(design.K, np.ravel(K), rtol=1e-5)


def _linear_loop(design):
    """The linear loop assembled with control.interconnect, independently of the module."""
    a, b = 2 * math.pi * SCN.road.n_z * SCN.road.speed, \
        2 * math.pi * SCN.road.n0 * math.sqrt(SCN.road.G_z_n0 * SCN.road.speed)
    car = linearised_plant(SCN.plant)
    car.name = "plant"
    road = control.ss([[-a]], [[b]], [[1.0], [-a]], [[0.0], [b]], inputs=["omega"],
                      outputs=["zr", "zr_dot"], states=["zr"], name="road")
    gain = control.ss([], [], [], -design.K[None, :], inputs=list(design.states),
                      outputs=["u"], name="gain")
    return control.interconnect(
        [car, road, gain], inplist=["road.omega", "plant.w"], inputs=["omega", "w"],
        outlist=["plant.zs_ddot", "plant.tyre_load_ratio", "plant.z1", "gain.u"],
        outputs=["acc", "tyre", "z1", "u"], check_unused=False)


@pytest.mark.parametrize("which", ["passive", "lqr"])
def test_covariance_matches_monte_carlo_of_the_linear_loop(which, design):
    """Held samples through the linear loop (scipy's ZOH lsim): RMS within a few %."""
    d = passive_design(SCN) if which == "passive" else design
    loop = _linear_loop(d)
    hold, sub, duration = SCN.road.hold_time, 4, 600.0
    omega = road_noise(SCN.road, duration)[:int(duration / hold)]
    u = np.repeat(omega, sub)
    t = np.arange(u.size) * hold / sub
    U = np.column_stack([u, np.zeros_like(u)])
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), U, t, interp=False)
    keep = t > 20.0  # the wheel and body modes' start-up, not the road's slow mode
    sim = np.sqrt(np.mean(y[keep] ** 2, axis=0))
    ana = covariance_metrics(SCN, d)
    assert_allclose(sim[:2], [ana["rms_acc"], ana["rms_tyre_load_ratio"]], rtol=0.04)
    if which == "passive":
        assert_allclose(sim[2], ana["rms_deflection"], rtol=0.04)


def test_held_spectrum_integrates_to_the_exact_covariance(design):
    """The time-domain formula is the sinc^2 spectrum's integral; white is larger."""
    f = np.concatenate([np.linspace(0, 200, 200_001), np.linspace(200, 5000, 200_001)[1:]])
    for d in (None, design):
        psd = output_psd(SCN, d, f)
        held = covariance_metrics(SCN, d)
        white = covariance_metrics(SCN, d, noise="white")
        assert math.sqrt(np.trapezoid(psd, f)) == pytest.approx(held["rms_acc"], rel=2e-3)
        white_psd = output_psd(SCN, d, f[f <= 200], noise="white")
        assert np.all(white_psd >= output_psd(SCN, d, f[f <= 200]))
        for k in ("rms_acc", "rms_tyre_load_ratio", "rms_deflection"):
            assert held[k] < white[k]
        assert held["rms_acc"] / white["rms_acc"] > 0.9


def test_finite_horizon_from_rest(design):
    """From rest the road's slow mode (1/a = 57 s) is far from stationary after 50 s:
    little change for the accelerations, a large one for the deflection of a design
    that feeds back absolute positions; a long horizon tends to the stationary value."""
    stat = covariance_metrics(SCN, design)
    short = covariance_metrics(SCN, design, horizon=50.0)
    long = covariance_metrics(SCN, design, horizon=5000.0)
    assert short["rms_acc"] == pytest.approx(stat["rms_acc"], rel=0.01)
    assert short["rms_deflection"] < 0.9 * stat["rms_deflection"]
    assert short["rms_deflection"] < long["rms_deflection"] < stat["rms_deflection"]
    assert long["rms_deflection"] == pytest.approx(stat["rms_deflection"], rel=0.02)


def test_passive_analytic_against_the_simulated_nonlinear_car():
    """The linearised passive car's RMS acceleration is within 3 % of the nonlinear
    simulation's mean over three 50 s roads."""
    ana = covariance_metrics(SCN)
    sim = np.mean([ppfctl.simulate("random", "passive", seed=s).metrics["rms_acc"]
                   for s in (0, 1, 2)])
    assert sim == pytest.approx(ana["rms_acc"], rel=0.03)


def test_zero_force_weight_is_the_limit_of_small_weights():
    """r_force = 0 is allowed (the acceleration's weight keeps R > 0) and is the
    limit r_force -> 0; a large r_force with q_acc = 0 gives back the passive car."""
    k0 = lqr_design(SCN, **{**WEIGHTS, "r_force": 0.0}).K
    k_small = lqr_design(SCN, **{**WEIGHTS, "r_force": 1e-9}).K
    assert_allclose(k_small, k0, rtol=1e-5)
    heavy = lqr_design(SCN, q_acc=0.0, q_tyre=1.0, q_defl=1.0, r_force=1e9)
    assert np.max(np.abs(heavy.K)) < 1.0
    assert_allclose(list(covariance_metrics(SCN, heavy).values())[:3],
                    list(covariance_metrics(SCN).values())[:3], rtol=1e-3)


def test_full_information_bound_beats_the_plant_state_design():
    """For white noise the full-information LQR is H2-optimal: its cost is lower."""
    p = SCN.plant

    def cost(d):
        m = covariance_metrics(SCN, d, noise="white")
        return (WEIGHTS["q_acc"] * m["rms_acc"] ** 2
                + WEIGHTS["q_tyre"] * m["rms_tyre_load_ratio"] ** 2
                + WEIGHTS["q_defl"] * (m["rms_deflection"] / p.z_max) ** 2
                + WEIGHTS["r_force"] * (m["rms_force"] / (p.m_s * p.g)) ** 2)

    plant = lqr_design(SCN, **WEIGHTS)
    full = lqr_design(SCN, **WEIGHTS, measured="full")
    assert full.states[-1] == "zr"
    assert cost(full) < cost(plant)


@pytest.fixture(scope="module")
def front():
    return frontier(SCN, speeds=(100.0,), n_points=8)[100.0]


def test_frontier_is_pareto_and_within_limits(front):
    assert np.all(np.diff(front.rms_tyre) > 0)
    assert np.all(np.diff(front.rms_acc) < 0)
    assert np.all(front.rms_deflection <= SCN.plant.z_max / 3)
    assert np.all(front.rms_force <= SCN.plant.m_s * SCN.plant.g / 4)
    assert front.passive == covariance_metrics(SCN)
    # no point of the front is dominated by a design of the sweep
    for w, acc, tyre in zip(front.weights, front.rms_acc, front.rms_tyre):
        m = covariance_metrics(SCN, lqr_design(SCN, **w))
        assert_allclose([m["rms_acc"], m["rms_tyre_load_ratio"]], [acc, tyre], rtol=1e-9)
    k = knee(front)
    assert 0 < k < len(front.rms_acc) - 1


def test_frontier_at_interpolates_and_checks_its_range(front):
    mid = 0.5 * (front.rms_tyre[0] + front.rms_tyre[1])
    assert frontier_at(front, front.rms_tyre[1]) == pytest.approx(front.rms_acc[1])
    assert front.rms_acc[1] < frontier_at(front, mid) < front.rms_acc[0]
    with pytest.raises(ValueError, match="rms_tyre = 10.0 is invalid: must be within"):
        frontier_at(front, 10.0)


def test_tighter_limits_give_a_front_no_better():
    loose = frontier(SCN, speeds=(100.0,), n_points=6)[100.0]
    tight = frontier(SCN, speeds=(100.0,), n_points=6, deflection_limit=0.01)[100.0]
    x = np.linspace(max(loose.rms_tyre[0], tight.rms_tyre[0]),
                    min(loose.rms_tyre[-1], tight.rms_tyre[-1]), 5)
    assert all(frontier_at(tight, v) >= frontier_at(loose, v) - 1e-12 for v in x)
    assert np.all(tight.rms_deflection <= 0.01)


@pytest.mark.parametrize("kwargs, message", [
    ({"q_acc": -1.0}, "q_acc = -1.0 is invalid: must be a finite number >= 0"),
    ({"q_tyre": float("nan")}, "q_tyre = nan is invalid"),
    ({"q_defl": float("inf")}, "q_defl = inf is invalid"),
    ({"q_acc": 0.0, "r_force": 0.0}, "the force must carry a weight"),
    ({"measured": "road"}, "measured = 'road' is invalid: must be 'plant' or 'full'"),
    ({"force_scale": 0.0}, "force_scale = 0.0 is invalid"),
])
def test_invalid_design_raises(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        lqr_design(SCN, **kwargs)


def test_unsolvable_riccati_is_a_clear_error():
    """Full information without a deflection weight: the road's translation mode
    is left free, and control.lqr's failure names the weights."""
    with pytest.raises(RiccatiError, match="q_defl = 0.0.*the Riccati equation cannot"):
        lqr_design(SCN, q_tyre=1.0, q_defl=0.0, measured="full")


@pytest.mark.parametrize("call, message", [
    (lambda: covariance_metrics(SCN, noise="pink"), "noise = 'pink' is invalid"),
    (lambda: output_psd(SCN, None, [1.0], output="vdv"), "output = 'vdv' is invalid"),
    (lambda: covariance_metrics(SCN, horizon=0.001), "horizon = 0.001 is invalid"),
    (lambda: covariance_metrics(SCN, noise="white", horizon=50.0),
     "a finite horizon needs noise = 'held'"),
    (lambda: covariance_metrics(paper_scenario("random", road=BumpRoad())),
     "must be a RandomRoad"),
    (lambda: frontier(SCN, n_points=1), "n_points = 1 is invalid"),
    (lambda: frontier(SCN, deflection_limit=-1.0), "deflection_limit = -1.0 is invalid"),
    (lambda: frontier(SCN, q_tyre_range=(1.0, 0.1)), "q_tyre_range"),
    (lambda: frontier(SCN, q_defl_values=(-1.0,)), "q_defl_values = -1.0 is invalid"),
    (lambda: frontier(SCN, speeds=(100.0,), n_points=2, force_limit=1e-6),
     "no design at 100.0 km/h"),
])
def test_invalid_analysis_raises(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_unstable_design_is_rejected(design):
    bad = LQRDesign(K=-10 * np.abs(design.K), states=design.states, weights={},
                       A=design.A, B=design.B)
    with pytest.raises(ValueError, match="not stable"):
        covariance_metrics(SCN, bad)


def test_lqr_force_cancels_the_nonlinear_terms(design):
    p = SCN.plant
    x = np.array([0.03, 0.2, -0.01, -0.5])
    z1, z2 = x[0] - x[2], x[1] - x[3]
    lin = -design.K @ x
    nonlinear = p.k_s2 * z1 ** 2 + p.k_s3 * z1 ** 3 + p.c_s2 * z2 ** 2
    assert lqr_force(design, x, p) == pytest.approx(lin + nonlinear)
    plain = lqr_design(SCN, **WEIGHTS, cancel=False)
    assert lqr_force(plain, x, p) == pytest.approx(lin)
    sym = SCN.with_overrides({"plant.damper": "symmetric"}).plant
    assert lqr_force(design, -x, sym) == pytest.approx(
        lin * -1 + p.k_s2 * z1 ** 2 - p.k_s3 * z1 ** 3 - p.c_s2 * z2 ** 2)


@pytest.mark.slow
def test_cancelling_law_makes_the_nonlinear_car_linear(design):
    """Same road: the cancelling law on the nonlinear car follows the linear loop's
    path; without cancellation it does not."""
    plain = lqr_design(SCN, **WEIGHTS, cancel=False)
    lin = lqr_response(SCN, plain, duration=1.0, linear=True)
    canc = lqr_response(SCN, design, duration=1.0)
    nocanc = lqr_response(SCN, plain, duration=1.0)
    # the forces differ by the cancelled terms; the car's motion must not
    y_lin, y_canc, y_no = (np.asarray(r.outputs)[:3] for r in (lin, canc, nocanc))
    scale = np.max(np.abs(y_lin), axis=1)[:, None]
    assert np.max(np.abs(y_canc - y_lin) / scale) < 1e-4
    assert np.max(np.abs(y_no - y_lin) / scale) > 1e-2
    with pytest.raises(ValueError, match="linear = True with design.cancel = True"):
        lqr_response(SCN, design, duration=0.1, linear=True)
