"""The fuzzy adaptive comparator: FLS basis and the sign of the adaptive law."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from ppfctl.loop.closedloop import closed_loop
from ppfctl.blocks.controllers.fac import (fac_basis, fac_law, fac_params, fac_update_into,
                                           pack_fac)
from ppfctl.params.model import FACParams


def _p(**kw):
    return pack_fac(fac_params(FACParams(**kw), 1 / 240.0))


@settings(max_examples=60, deadline=None)
@given(st.floats(-1, 1), st.floats(-5, 5), st.integers(2, 7))
def test_basis_is_a_partition_of_unity(xs1, xs2, n):
    """Centre-average defuzzification: phi >= 0, sum(phi) = 1, n^2 rules."""
    p = _p(n_sets=n)
    phi = np.empty(n * n)
    fac_basis(xs1, xs2, p, phi)
    assert np.all(phi >= 0)
    np.testing.assert_allclose(phi.sum(), 1.0, rtol=1e-12)


def test_block_shapes():
    sys = closed_loop("fac", "random")
    n = FACParams().n_sets ** 2
    assert sys.nstates == 4 + 2 + n + 1
    assert sys.state_labels[6] == "w0" and sys.state_labels[-1] == "zr"
    assert "fls" in sys.output_labels


@pytest.mark.parametrize("sign, monotone", [(+1.0, True), (-1.0, False)])
def test_adaptive_law_sign_on_a_toy_plant(sign, monotone):
    """Toy plant x1' = x2, x2' = theta u + w*.phi(x) (the FLS is exact). With
    the corrected law V = e1^2/2 + e2^2/2 + |w* - w_hat|^2/(2 gamma) never
    increases (V' = -lambda1 e1^2 - lambda2 e2^2); with eq. (39)'s printed
    sign it does."""
    fp = FACParams(lambda1=2.0, lambda2=2.0, gamma=5.0, range_z1=1.0, range_z2=1.0)
    p = _p(**{f: getattr(fp, f) for f in ("lambda1", "lambda2", "gamma", "range_z1",
                                           "range_z2")})
    n = fp.n_sets ** 2
    w_star = np.random.default_rng(1).normal(0, 3, n)
    theta = 1 / 240.0

    def meas(x):
        return np.array([x[0], x[1], 0.0, 0.0, 0.0, 0.0])

    def f(t, z):
        x, w = z[:2], z[2:]
        phi = np.empty(n)
        force = fac_law(t, meas(x), w, p, phi)[0]
        dw = np.empty(n)
        fac_update_into(dw, t, w, meas(x), p, phi)
        return np.concatenate(([x[1], theta * force + w_star @ phi], sign * dw))

    sol = solve_ivp(f, (0, 10), np.concatenate(([0.3, -0.2], np.zeros(n))),
                    rtol=1e-10, atol=1e-12, max_step=0.01)
    x1, x2, W = sol.y[0], sol.y[1], sol.y[2:]
    e1, e2 = x1, x2 + fp.lambda1 * x1
    V = 0.5 * e1 ** 2 + 0.5 * e2 ** 2 + 0.5 * np.sum((w_star[:, None] - W) ** 2, 0) / fp.gamma
    rises = np.max(np.diff(V))
    if monotone:
        assert rises < 1e-8
        # the weights need not converge (no persistent excitation), the errors do
        assert e1[-1] ** 2 + e2[-1] ** 2 < 1e-2 * (e1[0] ** 2 + e2[0] ** 2)
    else:
        assert rises > 1e-3


def _ppf_pack(ppf, gains=(10.0, 10.0)):
    fp = FACParams(lambda1=gains[0], lambda2=gains[1])
    return pack_fac(fac_params(fp, 1 / 240.0, ppf=ppf)), fp


@pytest.mark.parametrize("lower", [None, 0.002])
def test_fac_ppf_coordinates_follow_eq_42_43(lower):
    """s1 = ln((a+xi)/(b-xi)) (eq. 42); eps_s2 is the time derivative of s1
    along a trajectory (eq. 43); r is the factor of x_s2' in eps_s2' (eq. 44)."""
    from ppfctl.blocks.controllers.fac import fac_funnel
    from ppfctl.params.model import PPF

    ppf = PPF(0.05, 0.005, 3.0, delta_L=0.8, delta_U=1.2,
              **({} if lower is None else dict(lower_rho0=lower, lower_rho_inf=lower,
                                                lower_l=0.0)))
    p, _ = _ppf_pack(ppf)
    traj = lambda t: (0.01 * np.sin(3 * t), 0.03 * np.cos(3 * t))  # noqa: E731
    t, dt = 0.4, 1e-6
    xi, s1, eps2, r = fac_funnel(t, *traj(t), p)
    ru = 0.045 * np.exp(-3 * t) + 0.005
    rl = ru if lower is None else lower
    np.testing.assert_allclose(xi, (traj(t)[0] - (ru - rl) / 2) / ((ru + rl) / 2))
    np.testing.assert_allclose(s1, np.log((0.8 + xi) / (1.2 - xi)))
    ds1 = (fac_funnel(t + dt, *traj(t + dt), p)[1] - fac_funnel(t - dt, *traj(t - dt), p)[1])
    np.testing.assert_allclose(eps2, ds1 / (2 * dt), rtol=1e-6)
    x1, x2 = traj(t)
    dx2 = 1e-7
    r_num = (fac_funnel(t, x1, x2 + dx2, p)[2] - fac_funnel(t, x1, x2 - dx2, p)[2]) / (2 * dx2)
    np.testing.assert_allclose(r, r_num, rtol=1e-6)


def test_fac_ppf_law_is_eq_45():
    """u r theta = -gamma2 s2 - s1 - w.phi + alpha2' with alpha2' = -gamma1 eps_s2."""
    from ppfctl.blocks.controllers.fac import fac_funnel
    from ppfctl.params.model import PPF

    p, fp = _ppf_pack(PPF(0.05, 0.005, 3.0), gains=(4.0, 7.0))
    meas = np.array([0.012, 0.1, 0.004, 0.05, 0.001, 0.02])
    w = np.random.default_rng(0).normal(size=25)
    phi = np.empty(25)
    force, s1, s2, wphi, xi = fac_law(0.3, meas, w, p, phi)
    _, _, eps2, r = fac_funnel(0.3, 0.012 - 0.004 - 0.001, 0.1 - 0.05 - 0.02, p)
    np.testing.assert_allclose(s2, eps2 + 4.0 * s1)
    np.testing.assert_allclose(wphi, w @ phi)
    np.testing.assert_allclose(force * r / 240.0, -7.0 * s2 - s1 - wphi - 4.0 * eps2)


def test_fac_ppf_block_and_breach():
    """The closed loop with the FAC with PPF carries xi1; leaving the funnel is a
    reported breach of xi1, not NaN."""
    import ppfctl

    sys = closed_loop("fac-ppf", "random")
    assert "xi1" in sys.output_labels and "s2" in sys.output_labels
    low_gains = {"fac.lambda1": 10.0, "fac.lambda2": 10.0, "fac.gamma": 1.0}
    r = ppfctl.simulate("random", "fac-ppf", duration=0.5, overrides=low_gains)
    assert not r.completed and r.funnel_breach["signal"] == "xi1"
    assert np.all(np.isfinite(r.outputs))
    assert np.max(np.abs(r.outputs["xi1"])) < 1.0
