"""The fuzzy adaptive comparator: FLS basis and the sign of the adaptive law."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from ppfctl.closedloop import closed_loop
from ppfctl.controllers import fac_basis, fac_law, fac_params, fac_update_into, pack_fac
from ppfctl.params import FACParams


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
