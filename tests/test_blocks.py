"""The python-control blocks: plant, reference, controller and closed loop.

Linearisations are compared with matrices and transfer functions derived by
hand from the paper's equations, the controller's signals with eq. (13)-(18)
recomputed independently, and the closed loop's wiring with a manual
composition of the block functions.
"""
import math

import control as ct
import numpy as np
import pytest

import ppfctl
from ppfctl.loop.closedloop import loop_params
from ppfctl.blocks.signals import PROPOSED_OUTPUTS
from ppfctl.blocks.controllers.proposed import (pack_proposed, proposed_block, proposed_output,
                                                proposed_params)
from ppfctl.params.model import BioinspiredParams, ControllerParams, SuspensionParams
from ppfctl.params.roads import Disturbance
from ppfctl.params.scenario import paper_scenario
from ppfctl.blocks.signals import PLANT_OUTPUTS
from ppfctl.blocks.plant import (pack_plant, plant_block, plant_output, plant_params,
                                 plant_update)
from ppfctl.blocks.reference import (pack_reference, reference_block, reference_forces,
                                     reference_params, reference_update)
from ppfctl.blocks.roads import (disturbance_output, pack_disturbance, pack_road,
                                 random_road_update)

OUT = {name: i for i, name in enumerate(PROPOSED_OUTPUTS)}


# --------------------------------------------------------------------------
# Reference model (eq. 6-8, Table 2)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("L1, L2, theta1", [
    (0.1, 0.2, math.pi / 6),          # Table 2
    (0.1, 0.3, math.pi / 4),
    (0.05, 0.2, 1.2),
])
def test_h1_zero_at_rest_with_derived_theta2(L1, L2, theta1):
    """With theta2 from L1 sin(theta1) = L2 sin(theta2) the horizontal spring
    is unstressed at y1 = 0: h1(0) = 0 (docs/readings.md, reading 4), so y = 0 is an equilibrium."""
    ref = BioinspiredParams(L1=L1, L2=L2, theta1=theta1)
    p = pack_reference(reference_params(ref))
    f, g, h1, h2 = reference_forces(0.0, 0.0, p)
    np.testing.assert_allclose([f, g, h1], 0.0, atol=1e-12)
    np.testing.assert_allclose(reference_update(0.0, np.zeros(2), np.zeros(1), p),
                               0.0, atol=1e-12)


def _eq7_by_hand(y1, y2, ref):
    """f, g, h1, h2 of eq. (7)-(8) with theta2 = asin(L1 sin(theta1) / L2)."""
    th2 = math.asin(ref.L1 * math.sin(ref.theta1) / ref.L2)
    v = ref.L1 * math.sin(ref.theta1) + y1 / 2
    s1 = math.sqrt(ref.L1 ** 2 - v ** 2)
    s2 = math.sqrt(ref.L2 ** 2 - v ** 2)
    h1 = ref.k_h / 2 * (ref.L1 * math.cos(ref.theta1) + ref.L2 * math.cos(th2)
                        - s1 - s2) * (v / s1 + v / s2)
    h2 = 1 / (2 * s1) + 1 / (2 * s2)
    return h1 + ref.k_v * y1, ref.mu1 * y2 + ref.mu2 * ref.n_x * h2 * y2, h1, h2


@pytest.mark.parametrize("ref", [BioinspiredParams(),
                                 BioinspiredParams(L1=0.1, L2=0.3, theta1=0.8,
                                                   n_x=2.0, k_h=900.0)])
@pytest.mark.parametrize("y1, y2", [(-0.15, 0.3), (-0.05, -1.0), (0.03, 0.1),
                                    (0.05, 0.0)])
def test_reference_forces_match_eq7(ref, y1, y2):
    """Away from rest the forces follow eq. (7) evaluated by hand (with the
    derived theta2); h1 is clearly non-zero there, so the h1(0) = 0 check
    above is not trivially satisfied."""
    p = pack_reference(reference_params(ref))
    got = reference_forces(y1, y2, p)
    np.testing.assert_allclose(got, _eq7_by_hand(y1, y2, ref), rtol=1e-12, atol=1e-12)
    assert abs(got[2]) > 1e-3


@pytest.mark.parametrize("ref", [BioinspiredParams(), BioinspiredParams(theta1=0.7)])
def test_reference_block_dynamics(ref):
    """The python-control block integrates eq. (8): y = 0 is an equilibrium
    without base motion, and at another point dy2 = -(f + g)/M - a_base."""
    blk = reference_block(ref)
    np.testing.assert_allclose(blk.dynamics(0.0, [0.0, 0.0], [0.0]), 0.0, atol=1e-12)
    f, g, _, _ = _eq7_by_hand(0.04, -0.2, ref)
    np.testing.assert_allclose(blk.dynamics(0.0, [0.04, -0.2], [1.5]),
                               [-0.2, -(f + g) / ref.M - 1.5], rtol=1e-12)


@pytest.mark.parametrize("y1", [0.1, 0.2, -0.3, -0.5])
def test_reference_nan_outside_domain(y1):
    """Eq. (7) is real only for |v| < L1, i.e. y1 in (-0.3, 0.1): outside it
    the forces are NaN (the engines then report the breach)."""
    p = pack_reference(reference_params(BioinspiredParams()))
    assert all(math.isnan(v) for v in reference_forces(y1, 0.0, p))


def _reference_linear_hand(ref):
    """A of eq. (8) linearised by hand: h1'(0) = k_h/4 (v0/s1 + v0/s2)^2
    (the first factor of h1 vanishes at 0), h2(0) = 1/(2 s1) + 1/(2 s2)."""
    v0 = ref.L1 * math.sin(ref.theta1)
    s1 = math.sqrt(ref.L1 ** 2 - v0 ** 2)
    s2 = math.sqrt(ref.L2 ** 2 - v0 ** 2)
    dh1 = ref.k_h / 4 * (v0 / s1 + v0 / s2) ** 2
    h2 = 0.5 / s1 + 0.5 / s2
    stiff = (dh1 + ref.k_v) / ref.M
    damp = (ref.mu1 + ref.mu2 * ref.n_x * h2) / ref.M
    return np.array([[0.0, 1.0], [-stiff, -damp]])


def test_reference_linearisation():
    """The linearised reference block matches the hand-derived A, B, and is a
    0.19 Hz isolator with damping ratio 0.0086 (docs/readings.md, reading 4: 'ζ ≈ 0.009')."""
    ref = BioinspiredParams()
    lin = ct.linearize(reference_block(), [0, 0], [0])
    A = _reference_linear_hand(ref)
    np.testing.assert_allclose(lin.A, A, rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(lin.B, [[0.0], [-1.0]], atol=1e-9)
    wn = math.sqrt(-lin.A[1, 0])
    fn = wn / (2 * math.pi)
    zeta = -lin.A[1, 1] / (2 * wn)
    assert float(f"{fn:.2g}") == 0.19
    assert float(f"{zeta:.2g}") == 0.0086
    assert float(f"{zeta:.1g}") == 0.009
    # the same numbers from python-control's own damping analysis
    wn_ct, zeta_ct, _ = ct.damp(lin, doprint=False)
    np.testing.assert_allclose(wn_ct, wn, rtol=1e-6)
    np.testing.assert_allclose(zeta_ct, zeta, rtol=1e-6)


# --------------------------------------------------------------------------
# Plant (eq. 1-2, 55)
# --------------------------------------------------------------------------
def _plant_linear_hand(p):
    """A and B of eq. (2) with F_s ~ k_s1 z1 and F_d ~ c_s1 z2 at rest
    (k_s2 z1^2, k_s3 z1^3 and c_s2 z2^2 or c_s2 z2|z2| have zero slope at 0).
    Inputs: u, zr, zr_dot, w (w is a sprung-mass acceleration)."""
    ms, mu, k, c, kt, ct_ = p.m_s, p.m_u, p.k_s1, p.c_s1, p.k_t, p.c_t
    A = np.array([
        [0, 1, 0, 0],
        [-k / ms, -c / ms, k / ms, c / ms],
        [0, 0, 0, 1],
        [k / mu, c / mu, -(k + kt) / mu, -(c + ct_) / mu],
    ])
    B = np.array([
        [0, 0, 0, 0],
        [1 / ms, 0, 0, 1],
        [0, 0, 0, 0],
        [-1 / mu, kt / mu, ct_ / mu, 0],
    ])
    return A, B


@pytest.mark.parametrize("damper", ["printed", "symmetric"])
@pytest.mark.parametrize("eps, rtol", [
    # python-control's forward difference picks up k_s2 * eps from the
    # quadratic spring term: ~1e-5 relative at the default eps = 1e-6
    (None, 5e-5), (1e-9, 1e-7)])
def test_plant_linearisation(damper, eps, rtol):
    """control.linearize(plant_block(), 0, 0) gives the hand-derived A, B."""
    p = SuspensionParams(damper=damper)
    kw = {} if eps is None else {"eps": eps}
    lin = ct.linearize(plant_block(p), 0, 0, **kw)
    A, B = _plant_linear_hand(p)
    scale = np.abs(A).max()
    np.testing.assert_allclose(lin.A, A, rtol=rtol, atol=rtol * 1e-3 * scale)
    np.testing.assert_allclose(lin.B, B, rtol=rtol, atol=1e-12)


def test_plant_linearisation_printed_table1_unstable():
    """The literal Table 1 (negative k_s1) linearises to an unstable car,
    whereas the corrected reading is stable."""
    good = ct.linearize(plant_block(SuspensionParams()), 0, 0)
    bad = ct.linearize(plant_block(SuspensionParams.printed_table1()), 0, 0)
    assert np.all(np.linalg.eigvals(good.A).real < 0)
    assert np.any(np.linalg.eigvals(bad.A).real > 0)


def _quarter_car_tf(p, s):
    """Textbook zr -> zs_ddot of the linear 2-DOF car, by hand:
    m_s s^2 Zs = -(c s + k)(Zs - Zu),
    m_u s^2 Zu = (c s + k)(Zs - Zu) - (c_t s + k_t)(Zu - Zr)."""
    P = p.c_s1 * s + p.k_s1
    T = p.c_t * s + p.k_t
    return s ** 2 * P * T / ((p.m_u * s ** 2 + P + T) * (p.m_s * s ** 2 + P) - P ** 2)


FREQS_HZ = [0.1, 0.5, 1.0, 1.3, 2.0, 5.0, 10.0, 14.0, 19.0, 30.0, 50.0]


@pytest.mark.parametrize("params", [SuspensionParams(),
                                    SuspensionParams(m_s=270.0, c_t=0.0)])
def test_plant_frequency_response(params):
    """Road displacement to sprung acceleration of the linearised block (zr
    and zr_dot = s zr combined) equals the textbook quarter-car transfer
    function at 0.1-50 Hz to rtol 1e-6. A small eps keeps python-control's
    forward difference from biasing the slopes (see test_plant_linearisation)."""
    lin = ct.linearize(plant_block(params), 0, 0, eps=1e-9, copy_names=True)
    assert lin.output_labels == list(PLANT_OUTPUTS)
    s = ct.tf("s")
    H = ct.ss2tf(lin["zs_ddot", "zr"]) + s * ct.ss2tf(lin["zs_ddot", "zr_dot"])
    w = 2 * np.pi * np.array(FREQS_HZ)
    resp = ct.frequency_response(H, w)
    expected = _quarter_car_tf(params, 1j * w)
    np.testing.assert_allclose(np.asarray(resp.complex), expected, rtol=1e-6)
    # the state-space model evaluated directly agrees too
    direct = np.array([ct.evalfr(lin["zs_ddot", "zr"], 1j * wi)
                       + 1j * wi * ct.evalfr(lin["zs_ddot", "zr_dot"], 1j * wi)
                       for wi in w])
    np.testing.assert_allclose(direct, expected, rtol=1e-6)


def test_plant_dc_gain_and_body_mode():
    """Sanity of the hand model the test uses: zero acceleration at DC, and
    a body resonance near 1.2 Hz with a wheel-hop mode near 14-15 Hz."""
    lin = ct.linearize(plant_block(), 0, 0, eps=1e-9)
    wn, zeta, _ = ct.damp(lin, doprint=False)
    fn = np.sort(np.unique(np.round(wn / (2 * np.pi), 6)))
    assert fn.size == 2
    assert 1.0 < fn[0] < 1.5 and 12.0 < fn[1] < 16.0
    assert abs(_quarter_car_tf(SuspensionParams(), 1e-9j)) < 1e-12


@pytest.mark.parametrize("damper", ["printed", "symmetric"])
def test_plant_nonlinear_forces(damper):
    """Outputs at an off-equilibrium point follow eq. (55) and eq. (1)-(4):
    F_s cubic in z1, F_d = c_s1 z2 + c_s2 z2^2 (printed, one-sided) or
    c_s2 z2|z2| (symmetric), tyre force and load ratio."""
    p = SuspensionParams(damper=damper)
    x = np.array([0.02, -0.3, -0.01, 0.4])
    u = np.array([50.0, 0.005, -0.2, 0.7])
    z1, z2 = x[0] - x[2], x[1] - x[3]
    fs = p.k_s1 * z1 + p.k_s2 * z1 ** 2 + p.k_s3 * z1 ** 3
    quad = z2 ** 2 if damper == "printed" else z2 * abs(z2)
    fd = p.c_s1 * z2 + p.c_s2 * quad
    ft = p.k_t * (x[2] - u[1])
    fb = p.c_t * (x[3] - u[2])
    acc_s = (-fd - fs + u[0]) / p.m_s + u[3]
    acc_u = (fd + fs - ft - fb - u[0]) / p.m_u
    y = plant_output(0.0, x, u, pack_plant(plant_params(p)))
    expected = [*x, z1, z2, acc_s, acc_u, fs, fd, ft + fb,
                (ft + fb) / ((p.m_s + p.m_u) * p.g)]
    np.testing.assert_allclose(y, expected, rtol=1e-13)
    np.testing.assert_allclose(plant_update(0.0, x, u, pack_plant(plant_params(p))),
                               [x[1], acc_s, x[3], acc_u], rtol=1e-13)


# --------------------------------------------------------------------------
# Approximation-free controller (eq. 13-18)
# --------------------------------------------------------------------------
def _rho(t, r0, ri, l):
    return (r0 - ri) * np.exp(-l * t) + ri


def _centre_scale(t, ppf):
    """Remark 1: xi = (e - c) / s with c = (rho_U - rho_L)/2, s = (rho_U + rho_L)/2."""
    ru, rl = _rho(t, *ppf.upper()), _rho(t, *ppf.lower())
    return 0.5 * (ru - rl), 0.5 * (ru + rl)


def _eps(xi, ppf, exact):
    e = np.log((ppf.delta_L + xi) / (ppf.delta_U - xi))
    return 0.5 * e if exact else e


def _inputs_for(t, xi, cp, theta, rng):
    """Controller inputs [x1..x4, y1, y2] that put the three steps at xi."""
    exact = cp.transform == "exact"
    y1, y2, x3 = rng.uniform(-0.02, 0.02, 3)
    c, s = _centre_scale(t, cp.ppf1)
    e1 = c + xi[0] * s
    x1 = x3 + y1 + e1
    u1 = -cp.k1 * _eps(xi[0], cp.ppf1, exact)
    c, s = _centre_scale(t, cp.ppf2)
    z2 = c + xi[1] * s + y2 + u1
    u2 = -cp.k2 * _eps(xi[1], cp.ppf2, exact)
    if cp.u2_form == "eq16":
        u2 /= theta
    c, s = _centre_scale(t, cp.ppf3)
    x2 = u2 + c + xi[2] * s
    return np.array([x1, x2, x3, x2 - z2, y1, y2])


@pytest.mark.parametrize("scenario", ["random", "bump"])
def test_proposed_zero_error_zero_force(scenario):
    """At zero error the symmetric controller (random road) gives zero force
    and zero intermediate signals. With the bump's asymmetric rho_1 the
    centre of the funnel is not e1 = 0 while rho_U1 > rho_L1, so zero error
    is not zero u1 (it becomes ~0 once rho_U1 has decayed to rho_L1)."""
    scn = paper_scenario(scenario)
    blk = proposed_block(scn.controller, scn.theta_nominal)
    for t in (0.0, 0.37, 1.0):
        y = blk.output(t, [], np.zeros(6))
        if scenario == "random":
            np.testing.assert_array_equal(y, 0.0)
        else:
            assert abs(y[OUT["u1"]]) > 0.5
    if scenario == "bump":
        np.testing.assert_allclose(blk.output(5.0, [], np.zeros(6))[OUT["u1"]], 0.0,
                                   atol=1e-6)


@pytest.mark.parametrize("transform", ["eq12", "exact"])
@pytest.mark.parametrize("u2_form", ["eq16", "remark4"])
@pytest.mark.parametrize("scenario, m_nominal", [
    ("random", None), ("bump", None), ("random", 250.0)])
def test_proposed_signals_obey_eq13_18(scenario, m_nominal, u2_form, transform):
    """At random inside-funnel points the block's outputs satisfy
    e1 = z1 - y1, u1 = -k1 eps1 (13-14), e2 = z2 - y2 - u1, u2 = -k2 eps2/theta
    or -k2 eps2 (15-16 / Remark 4), e3 = x2 - u2, u = -k3 eps3/theta (17-18),
    with xi from Remark 1 and eps = ln((dL+xi)/(dU-xi)) (or half of it);
    theta is the controller's nominal 1/m_s."""
    base = paper_scenario(scenario)
    cp = ControllerParams(**{**{f: getattr(base.controller, f) for f in
                                ("k1", "k2", "k3", "ppf1", "ppf2", "ppf3")},
                             "u2_form": u2_form, "transform": transform,
                             "m_s_nominal": m_nominal})
    scn = paper_scenario(scenario, controller=cp)
    theta = scn.theta_nominal
    np.testing.assert_allclose(theta, 1 / (m_nominal or 240.0))
    blk = proposed_block(cp, theta)
    exact = transform == "exact"
    rng = np.random.default_rng(1)
    for _ in range(5):
        t = rng.uniform(0.0, 2.0)
        xi_target = rng.uniform(-0.9, 0.9, 3)
        x = _inputs_for(t, xi_target, cp, theta, rng)
        y = dict(zip(PROPOSED_OUTPUTS, blk.output(t, [], x)))
        np.testing.assert_allclose([y["xi1"], y["xi2"], y["xi3"]], xi_target,
                                   rtol=1e-6, atol=1e-7)
        z1, z2 = x[0] - x[2], x[1] - x[3]
        np.testing.assert_allclose(y["e1"], z1 - x[4], rtol=1e-12, atol=1e-15)
        for i, ppf in enumerate(cp.ppfs(), start=1):
            c, s = _centre_scale(t, ppf)
            np.testing.assert_allclose(y[f"xi{i}"], (y[f"e{i}"] - c) / s, rtol=1e-9,
                                       atol=1e-12)
            np.testing.assert_allclose(y[f"eps{i}"], _eps(y[f"xi{i}"], ppf, exact),
                                       rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(y["u1"], -cp.k1 * y["eps1"], rtol=1e-12)
        np.testing.assert_allclose(y["e2"], z2 - x[5] - y["u1"], rtol=1e-9, atol=1e-12)
        u2 = -cp.k2 * y["eps2"] / (theta if u2_form == "eq16" else 1.0)
        np.testing.assert_allclose(y["u2"], u2, rtol=1e-12)
        np.testing.assert_allclose(y["e3"], x[1] - y["u2"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(y["u"], -cp.k3 * y["eps3"] / theta, rtol=1e-12)


def test_proposed_u2_forms_differ_by_theta():
    """The two u2 readings differ exactly by the factor 1/theta = m_s."""
    cp = ControllerParams()
    x = np.array([2e-4, 0.01, 0.0, 0.0, 0.0, 0.0])
    u2 = {}
    for form in ("eq16", "remark4"):
        p = pack_proposed(proposed_params(ControllerParams(u2_form=form), 1 / 240.0))
        u2[form] = proposed_output(0.01, np.zeros(0), x, p)[OUT["u2"]]
    assert cp.u2_form == "eq16"
    np.testing.assert_allclose(u2["eq16"], 240.0 * u2["remark4"], rtol=1e-12)


def _breach_inputs(t, cp):
    """e1 = 2 rho_1(t): xi1 = 2 is outside the symmetric funnel."""
    e1 = 2.0 * _rho(t, *cp.ppf1.upper())
    return np.array([e1, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_proposed_breach_stop_gives_nan():
    """With on_breach='stop' a xi1 outside its funnel yields NaN in eps1, u1
    and the force; xi1 itself is reported unclipped."""
    cp = ControllerParams(on_breach="stop")
    blk = proposed_block(cp, 1 / 240.0)
    y = dict(zip(PROPOSED_OUTPUTS, blk.output(0.1, [], _breach_inputs(0.1, cp))))
    np.testing.assert_allclose(y["xi1"], 2.0, rtol=1e-12)
    assert math.isnan(y["eps1"]) and math.isnan(y["u1"]) and math.isnan(y["u"])


def test_proposed_breach_clip_is_finite():
    """With on_breach='clip' xi1 is held within (1 - margin) of the bound and
    every output stays finite."""
    cp = ControllerParams(on_breach="clip", clip_margin=1e-3)
    blk = proposed_block(cp, 1 / 240.0)
    y = blk.output(0.1, [], _breach_inputs(0.1, cp))
    assert np.all(np.isfinite(y))
    np.testing.assert_allclose(y[OUT["xi1"]], 1.0 - 1e-3, rtol=1e-12)
    np.testing.assert_allclose(y[OUT["eps1"]], math.log((2 - 1e-3) / 1e-3), rtol=1e-12)


def test_proposed_breach_in_step3_only():
    """A breach of xi3 alone leaves u1, u2 finite and makes only u NaN."""
    cp = ControllerParams()
    x = _inputs_for(0.2, [0.1, -0.2, 0.5], cp, 1 / 240.0, np.random.default_rng(0))
    x[1] += 5.0 * _rho(0.2, *cp.ppf3.upper())      # push e3 far outside
    x[3] += 5.0 * _rho(0.2, *cp.ppf3.upper())      # keep z2 (step 2) unchanged
    y = dict(zip(PROPOSED_OUTPUTS, proposed_block(cp).output(0.2, [], x)))
    assert math.isfinite(y["u1"]) and math.isfinite(y["u2"])
    assert y["xi3"] > 1.0 and math.isnan(y["u"])


# --------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def proposed_random():
    return ppfctl.closed_loop("proposed", "random")


def test_closed_loop_signature(proposed_random):
    """States x1..x4, y1, y2 and the road filter's zr; no external inputs."""
    sys = proposed_random
    assert sys.state_labels == ["x1", "x2", "x3", "x4", "y1", "y2", "zr"]
    assert sys.ninputs == 0
    assert sys.noutputs == len(ppfctl.loop.closedloop.output_labels(
        "proposed", paper_scenario("random")))


@pytest.mark.parametrize("controller, scenario, states", [
    ("passive", "random", ["x1", "x2", "x3", "x4", "y1", "y2", "zr"]),
    ("passive", "bump", ["x1", "x2", "x3", "x4", "y1", "y2"]),
    ("proposed", "sine", ["x1", "x2", "x3", "x4", "y1", "y2"]),
])
def test_closed_loop_states_other_cases(controller, scenario, states):
    """Static roads add no state."""
    sys = ppfctl.closed_loop(controller, scenario)
    assert sys.state_labels == states and sys.ninputs == 0


def _assert_params_equal(a, b):
    assert set(a) == set(b)
    for k in a:
        if isinstance(a[k], str) or isinstance(b[k], str):
            assert a[k] == b[k], k
        else:
            np.testing.assert_array_equal(np.asarray(a[k], dtype=float),
                                          np.asarray(b[k], dtype=float), err_msg=k)


def test_closed_loop_params_equal_loop_params(proposed_random):
    """The interconnection's params are loop_params('proposed', scenario):
    what the default engine packs is what the blocks carry."""
    _assert_params_equal(dict(proposed_random.params),
                         loop_params("proposed", paper_scenario("random")))


def test_closed_loop_block_params_unique(proposed_random):
    """Every block's keys carry its own prefix and no key is shared, so
    python-control's merge of the blocks' dicts loses nothing."""
    prefixes = {"plant", "reference", "controller", "road", "noise", "disturbance"}
    seen = {}
    for blk in proposed_random.syslist:
        assert blk.name in prefixes
        for key in blk.params:
            assert key.startswith(blk.name + "."), key
            assert key not in seen, (key, seen.get(key), blk.name)
            seen[key] = blk.name
    assert set(seen.values()) == prefixes
    assert set(seen) == set(proposed_random.params)


def test_closed_loop_wiring():
    """sys.dynamics equals the manual composition of the block functions
    (noise -> road -> plant -> reference, plant and reference -> controller ->
    plant, disturbance -> plant) at an inside-funnel state."""
    scn = paper_scenario("random", disturbance=Disturbance(enabled=True))
    sys = ppfctl.closed_loop("proposed", scn)
    prm = loop_params("proposed", scn)
    t = 0.123
    cp = scn.controller
    xc = _inputs_for(t, [0.3, -0.2, 0.4], cp, scn.theta_nominal, np.random.default_rng(2))
    x = np.concatenate([xc[:4], xc[4:6], [0.002]])
    a, b = prm["road.cutoff"], prm["road.gain"]
    hold, omega = prm["noise.hold_time"], prm["noise.omega"]
    om = omega[int(t // hold)]
    zr, zr_dot = x[6], -a * x[6] + b * om
    w = disturbance_output(t, np.zeros(0), np.zeros(0), pack_disturbance(prm))[0]
    u = proposed_output(t, np.zeros(0), xc, pack_proposed(prm))[0]
    assert math.isfinite(u) and u != 0.0
    dx = plant_update(t, x[:4], np.array([u, zr, zr_dot, w]), pack_plant(prm))
    dy = reference_update(t, x[4:6], np.array([dx[3]]), pack_reference(prm))
    dz = random_road_update(t, x[6:], np.array([om]), pack_road(prm, "random"))
    np.testing.assert_allclose(sys.dynamics(t, x, []), np.concatenate([dx, dy, dz]),
                               rtol=1e-12, atol=1e-12)
    # and the outputs carry the same signals
    out = dict(zip(sys.output_labels, sys.output(t, x, [])))
    np.testing.assert_allclose([out["u"], out["w"], out["omega"], out["zr_dot"]],
                               [u, w, om, zr_dot], rtol=1e-12)


# --------------------------------------------------------------------------
# Every block's packed vector is described by its layout's label tuple
# --------------------------------------------------------------------------
def _layout_cases():
    from ppfctl.blocks.controllers.fac import FAC, fac_block, pack_fac
    from ppfctl.blocks.controllers.held import HELD, held_block, pack_held
    from ppfctl.blocks.controllers.proposed import PROPOSED
    from ppfctl.blocks.plant import PLANT
    from ppfctl.blocks.reference import REFERENCE
    from ppfctl.blocks import roads
    from ppfctl.params.model import PPF
    from ppfctl.params.roads import BumpRoad, FileRoad, RandomRoad, SineRoad

    file_road = FileRoad(t=np.array([0.0, 1.0, 2.0]), zr=np.array([0.0, 0.01, 0.0]))
    cases = [("plant", plant_block(), PLANT, pack_plant),
             ("reference", reference_block(), REFERENCE, pack_reference),
             ("proposed", proposed_block(), PROPOSED, pack_proposed),
             ("fac", fac_block(), FAC, lambda prm: pack_fac(prm, "fac")),
             ("fac-ppf", fac_block(ppf=PPF(0.1, 0.01, 5.0)), FAC,
              lambda prm: pack_fac(prm, "fac")),
             ("held", held_block(), HELD, pack_held),
             ("disturbance", roads.disturbance_block(), roads.DISTURBANCE,
              roads.pack_disturbance)]
    for road in (RandomRoad(), BumpRoad(), SineRoad(), file_road):
        blocks = roads.road_blocks(road, 0.05)
        cases.append((f"road-{road.kind}", blocks[0], roads.ROAD_LAYOUTS[road.kind],
                      lambda prm, kind=road.kind: roads.pack_road(prm, kind)))
        if road.kind == "random":
            cases.append(("noise", blocks[1], roads.NOISE, roads.pack_noise))
        if road.kind != "file":
            cases.append((f"road_acc-{road.kind}",
                          roads.road_acceleration_block(road, 0.05),
                          roads.ROAD_ACCELERATION, roads.pack_road_acceleration))
    return cases


_LAYOUT_CASES = _layout_cases()


@pytest.mark.parametrize("label, block, layout, pack", _LAYOUT_CASES,
                         ids=[c[0] for c in _LAYOUT_CASES])
def test_block_keys_are_its_layout(label, block, layout, pack):
    """The python-control block's own keys are its layout's key tuple (an
    optional key may be absent), and the packed vector has the layout's length."""
    prefix = "fac" if label.startswith("fac") else block.name
    own = tuple(k.split(".", 1)[1] for k in block.params if k.split(".", 1)[0] == prefix)
    assert own == tuple(k for k in layout.keys
                        if k in own or k not in layout.optional)
    p = pack(block.params)
    if layout.size is not None:
        extra = (len(pack_road_for_acc(block.params)) if label.startswith("road_acc")
                 else 0)
        assert p.size == layout.size + extra


def pack_road_for_acc(params):
    """The road's own vector that a road-acceleration block appends."""
    from ppfctl.blocks.roads import pack_road
    return pack_road(params, params["road_acc.kind"])


_FIXED = [c for c in _LAYOUT_CASES if c[2].size is not None and not c[0].startswith("road_acc")]


@pytest.mark.parametrize("label, block, layout, pack", _FIXED, ids=[c[0] for c in _FIXED])
def test_each_key_lands_at_its_offset(label, block, layout, pack):
    """Changing one numeric key of the block's params changes the packed
    vector at that key's offset and nowhere else among the keys' numbers
    (derived numbers may follow it)."""
    prefix = "fac" if label.startswith("fac") else block.name
    base = pack(block.params)
    n_keys = layout.offset(layout.derived[0]) if layout.derived else layout.size
    checked = 0
    for key in layout.keys:
        name = f"{prefix}.{key}"
        value = block.params.get(name)
        if isinstance(value, (bool, str)) or value is None:
            continue
        v = np.asarray(value, dtype=float)
        changed = pack(block.params | {name: (v * 1.5 + 0.25).tolist() if v.ndim
                                       else float(v) * 1.5 + 0.25})
        diff = np.flatnonzero(changed[:n_keys] != base[:n_keys])
        at = layout.offset(key)
        assert set(diff) <= set(range(at, at + layout.widths[key])) and diff.size
        checked += 1
    assert checked >= 1


def test_layout_rejects_a_wrong_width():
    """A funnel key with the wrong number of numbers names the key and the rule."""
    prm = proposed_block().params | {"controller.ppf2": (0.1, 0.2)}
    with pytest.raises(ValueError, match=r"controller.ppf2 has 2 numbers: must have 8"):
        pack_proposed(prm)


def test_funnels_in_a_row():
    """The proposed controller's kernels find funnel i at C_PPF + 8 i."""
    from ppfctl.blocks.controllers.common import FUNNEL
    from ppfctl.blocks.controllers.proposed import C_PPF, PROPOSED
    assert [PROPOSED.offset(f"ppf{i}") for i in (1, 2, 3)] == \
        [C_PPF + FUNNEL.size * i for i in range(3)]
