"""Prescribed performance functions and error transformations (Sec. 3.1).

Property-based checks (hypothesis) of the scalar, compiled functions of
:mod:`ppfctl.blocks.ppf`, and consistency of the vectorised
:class:`~ppfctl.blocks.ppf.PrescribedPerformance` view with them.
"""
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ppfctl.params.model import PPF
from ppfctl.blocks.ppf import (S, PrescribedPerformance, normalized_error,
                               normalized_error_dot, performance, performance_dot, transform,
                               transform_derivative)

# numba compiles on the first call; no per-example deadline
SETTINGS = settings(deadline=None, max_examples=60)

delta = st.floats(0.1, 5.0)
frac = st.floats(0.001, 0.999)         # position inside (-delta_L, delta_U)
exact = st.booleans()


def _inside(dl, du, f):
    """The point a fraction f of the way from -delta_L to delta_U."""
    return -dl + f * (dl + du)


# --------------------------------------------------------------------------
# transform, S, transform_derivative
# --------------------------------------------------------------------------
@SETTINGS
@given(dl=delta, du=delta, fa=st.floats(0.001, 0.998), g=st.floats(1e-4, 1.0), ex=exact)
def test_transform_finite_and_increasing_inside(dl, du, fa, g, ex):
    """Inside the funnel eps(xi) is finite and strictly increasing, so the
    sign of the error survives the transformation."""
    fb = fa + g * (0.999 - fa)
    xa, xb = _inside(dl, du, fa), _inside(dl, du, fb)
    ea, eb = transform(xa, dl, du, ex), transform(xb, dl, du, ex)
    assert math.isfinite(ea) and math.isfinite(eb)
    assert ea < eb


@SETTINGS
@given(dl=delta, du=delta, f=frac, ex=exact)
def test_transform_matches_formula(dl, du, f, ex):
    """eps = ln((dL + xi)/(dU - xi)) as printed in eq. (12); half of it with
    exact=True."""
    xi = _inside(dl, du, f)
    ref = math.log((dl + xi) / (du - xi))
    np.testing.assert_allclose(transform(xi, dl, du, ex),
                               0.5 * ref if ex else ref, rtol=1e-13, atol=1e-14)


@SETTINGS
@given(dl=delta, du=delta, over=st.floats(0.0, 10.0), ex=exact,
       side=st.sampled_from([-1, 1]))
def test_transform_nan_outside(dl, du, over, ex, side):
    """On or outside the bounds -delta_L, delta_U eps (and its derivative) is
    NaN: the breach is reported, never hidden by a finite number."""
    xi = du + over if side > 0 else -dl - over
    assert math.isnan(transform(xi, dl, du, ex))
    assert math.isnan(transform_derivative(xi, dl, du, ex))


@pytest.mark.parametrize("ex", [False, True])
def test_transform_zero_at_centre(ex):
    """For a symmetric funnel eps(0) = 0 (zero error, zero control); for an
    asymmetric one eps vanishes at xi = (dU - dL)/2."""
    assert transform(0.0, 1.0, 1.0, ex) == 0.0
    np.testing.assert_allclose(transform(0.5 * (3.0 - 0.5), 0.5, 3.0, ex), 0.0,
                               atol=1e-15)


@SETTINGS
@given(dl=delta, du=delta, f=frac)
def test_S_inverts_exact_transform(dl, du, f):
    """With exact=True, S(eps(xi)) = xi: the exact inverse of eq. (11)."""
    xi = _inside(dl, du, f)
    np.testing.assert_allclose(S(transform(xi, dl, du, True), dl, du), xi,
                               rtol=1e-9, atol=1e-12)


@SETTINGS
@given(dl=delta, du=delta, f=frac)
def test_S_of_half_printed_transform(dl, du, f):
    """The printed eq. (12) is twice the inverse of eq. (11):
    S(eps_eq12(xi) / 2) = xi (docs/readings.md, reading 7)."""
    xi = _inside(dl, du, f)
    np.testing.assert_allclose(S(transform(xi, dl, du, False) / 2, dl, du), xi,
                               rtol=1e-9, atol=1e-12)


@SETTINGS
@given(dl=delta, du=delta, f=st.floats(0.05, 0.95))
def test_S_printed_transform_is_not_inverse(dl, du, f):
    """... and S(eps_eq12(xi)) is not xi away from the centre of the funnel
    (the printed transformation is genuinely not the inverse)."""
    xi = _inside(dl, du, f)
    centre = 0.5 * (du - dl)
    assume(abs(xi - centre) > 0.05 * (dl + du))
    assert abs(S(transform(xi, dl, du, False), dl, du) - xi) > 1e-3


@SETTINGS
@given(dl=delta, du=delta, eps=st.floats(-700.0, 700.0))
def test_S_range(dl, du, eps):
    """S maps the whole real line into [-delta_L, delta_U] (eq. 11), without
    overflow for large |eps|."""
    s = S(eps, dl, du)
    assert math.isfinite(s)
    assert -dl - 1e-12 <= s <= du + 1e-12


@SETTINGS
@given(dl=delta, du=delta, f=st.floats(0.01, 0.99), ex=exact)
def test_transform_derivative_finite_difference(dl, du, f, ex):
    """d eps / d xi of eq. (24) agrees with a central finite difference."""
    xi = _inside(dl, du, f)
    h = 1e-6 * (dl + du)
    fd = (transform(xi + h, dl, du, ex) - transform(xi - h, dl, du, ex)) / (2 * h)
    np.testing.assert_allclose(transform_derivative(xi, dl, du, ex), fd, rtol=1e-5)


# --------------------------------------------------------------------------
# performance functions
# --------------------------------------------------------------------------
rho_inf_s = st.floats(1e-4, 1.0)
ratio_s = st.floats(1.01, 100.0)
rate_s = st.floats(0.1, 20.0)


@SETTINGS
@given(rho_inf=rho_inf_s, ratio=ratio_s, l=rate_s, a=st.floats(0.0, 1.0),
       b=st.floats(1e-3, 1.0))
def test_performance_decreasing(rho_inf, ratio, l, a, b):
    """rho(t) starts at rho0, decreases strictly, and stays above rho_inf.
    Times are drawn as ta = 10 a / l < tb = ta + 10 b / l, so that l t <= 20
    (beyond that exp(-l t) is lost to round-off against rho_inf)."""
    rho0 = ratio * rho_inf
    ta = 10.0 * a / l
    tb = ta + 10.0 * b / l
    np.testing.assert_allclose(performance(0.0, rho0, rho_inf, l), rho0, rtol=1e-15)
    ra, rb = performance(ta, rho0, rho_inf, l), performance(tb, rho0, rho_inf, l)
    assert ra > rb >= rho_inf
    assert ra <= rho0 * (1 + 1e-15)      # (rho0 - rho_inf) + rho_inf may round up
    np.testing.assert_allclose(performance(math.inf, rho0, rho_inf, l), rho_inf,
                               rtol=1e-15)


@SETTINGS
@given(rho_inf=rho_inf_s, ratio=ratio_s, l=rate_s, t=st.floats(0.0, 3.0))
def test_performance_dot_finite_difference(rho_inf, ratio, l, t):
    """rho_dot matches a central finite difference of rho, and is <= 0."""
    rho0 = ratio * rho_inf
    h = 1e-5 / l
    fd = (performance(t + h, rho0, rho_inf, l)
          - performance(t - h, rho0, rho_inf, l)) / (2 * h)
    d = performance_dot(t, rho0, rho_inf, l)
    assert d < 0
    # round-off of the difference quotient is about 2e-16 rho0 / h
    np.testing.assert_allclose(d, fd, rtol=1e-5, atol=1e-9 * rho0 * l)


def test_performance_constant():
    """rho0 = rho_inf (or l = 0) gives a constant function with zero rate, as
    the bump case's rho_L1 = 0.0001 requires."""
    for t in (0.0, 0.3, 10.0):
        assert performance(t, 1e-4, 1e-4, 0.0) == 1e-4
        assert performance_dot(t, 1e-4, 1e-4, 0.0) == 0.0
        assert performance(t, 0.5, 0.1, 0.0) == 0.5


# --------------------------------------------------------------------------
# normalised error (Sec. 3.1 and Remark 1)
# --------------------------------------------------------------------------
@SETTINGS
@given(e=st.floats(-10.0, 10.0), rho=st.floats(1e-4, 10.0))
def test_normalized_error_symmetric(e, rho):
    """With rho_U = rho_L = rho the normalised error is xi = e / rho."""
    np.testing.assert_allclose(normalized_error(e, rho, rho), e / rho, rtol=1e-14)


@SETTINGS
@given(ru=st.floats(1e-4, 10.0), rl=st.floats(1e-4, 10.0))
def test_normalized_error_remark1_bounds(ru, rl):
    """Remark 1: e = -rho_L maps to xi = -1, e = rho_U to +1, the midpoint
    (rho_U - rho_L)/2 to 0."""
    np.testing.assert_allclose(normalized_error(-rl, ru, rl), -1.0, rtol=1e-12)
    np.testing.assert_allclose(normalized_error(ru, ru, rl), 1.0, rtol=1e-12)
    np.testing.assert_allclose(normalized_error(0.5 * (ru - rl), ru, rl), 0.0,
                               atol=1e-12)


def test_normalized_error_bump_funnel():
    """The bump case at t = 0 (rho_U1 = 0.1, rho_L1 = 0.0001): e = 0.05 is
    inside, e = -0.0002 outside, e = -0.00005 inside."""
    ru, rl = 0.1, 0.0001
    assert -1 < normalized_error(0.05, ru, rl) < 1
    assert normalized_error(-0.0002, ru, rl) < -1
    assert -1 < normalized_error(-0.00005, ru, rl) < 1


@SETTINGS
@given(e0=st.floats(-1.0, 1.0), e1=st.floats(-5.0, 5.0),
       u=st.tuples(rho_inf_s, ratio_s, rate_s), lo=st.tuples(rho_inf_s, ratio_s, rate_s),
       t=st.floats(0.0, 2.0))
def test_normalized_error_dot_finite_difference(e0, e1, u, lo, t):
    """d xi / dt (used by eq. 19-21) matches a central finite difference of
    xi(e(t), rho_U(t), rho_L(t)) along e(t) = e0 + e1 t."""
    up = (u[1] * u[0], u[0], u[2])
    low = (lo[1] * lo[0], lo[0], lo[2])

    def xi(s):
        return normalized_error(e0 + e1 * s, performance(s, *up), performance(s, *low))

    h = 1e-6 / max(up[2], low[2])
    fd = (xi(t + h) - xi(t - h)) / (2 * h)
    d = normalized_error_dot(e0 + e1 * t, e1, performance(t, *up), performance(t, *low),
                             performance_dot(t, *up), performance_dot(t, *low))
    scale = (abs(e0) + abs(e1) + up[0] + low[0]) / min(up[1], low[1]) ** 2
    np.testing.assert_allclose(d, fd, rtol=1e-4, atol=1e-8 * scale)


# --------------------------------------------------------------------------
# PrescribedPerformance
# --------------------------------------------------------------------------
FUNNELS = [
    PPF(0.55, 0.1, 15.0),
    PPF(12.5, 0.5, 1.0, delta_L=0.5, delta_U=2.0),
    PPF(0.1, 0.0001, 8.0, lower_rho0=0.0001, lower_rho_inf=0.0001, lower_l=0.0),
    PPF(0.3, 0.01, 4.0, delta_L=2.0, delta_U=0.7,
        lower_rho0=0.2, lower_rho_inf=0.02, lower_l=2.0),
]
T = np.array([0.0, 0.01, 0.1, 0.5, 1.0, 3.0, 20.0])


@pytest.mark.parametrize("ppf", FUNNELS)
def test_prescribed_rho_matches_scalar(ppf):
    """rho, rho_lower and rho_dot agree with performance/performance_dot."""
    f = PrescribedPerformance(ppf)
    np.testing.assert_allclose(f.rho(T), [performance(t, *ppf.upper()) for t in T],
                               rtol=1e-14)
    np.testing.assert_allclose(f.rho_lower(T), [performance(t, *ppf.lower()) for t in T],
                               rtol=1e-14)
    np.testing.assert_allclose(f.rho_dot(T), [performance_dot(t, *ppf.upper()) for t in T],
                               rtol=1e-14, atol=1e-300)


@pytest.mark.parametrize("ppf", FUNNELS)
def test_prescribed_bounds(ppf):
    """bounds(t) are the errors where xi = -delta_L and xi = +delta_U; for a
    symmetric funnel they are -delta_L rho and delta_U rho (eq. 10), for
    Remark 1's with unit deltas -rho_L and rho_U."""
    f = PrescribedPerformance(ppf)
    lo, hi = f.bounds(T)
    np.testing.assert_allclose(f.xi(T, lo), -ppf.delta_L, rtol=1e-9)
    np.testing.assert_allclose(f.xi(T, hi), ppf.delta_U, rtol=1e-9)
    assert np.all(lo < hi)
    if not ppf.asymmetric:
        np.testing.assert_allclose(lo, -ppf.delta_L * f.rho(T), rtol=1e-14)
        np.testing.assert_allclose(hi, ppf.delta_U * f.rho(T), rtol=1e-14)
    if ppf.delta_L == ppf.delta_U == 1.0:
        np.testing.assert_allclose(lo, -f.rho_lower(T), rtol=1e-12)
        np.testing.assert_allclose(hi, f.rho(T), rtol=1e-12)


@pytest.mark.parametrize("ppf", FUNNELS)
def test_prescribed_xi_matches_scalar(ppf):
    """xi(t, e) is normalized_error(e, rho_U(t), rho_L(t)) elementwise."""
    f = PrescribedPerformance(ppf)
    e = np.linspace(-0.2, 0.3, T.size)
    ref = [normalized_error(ei, performance(t, *ppf.upper()),
                            performance(t, *ppf.lower())) for t, ei in zip(T, e)]
    np.testing.assert_allclose(f.xi(T, e), ref, rtol=1e-12)


@pytest.mark.parametrize("ex", [False, True])
@pytest.mark.parametrize("ppf", FUNNELS)
def test_prescribed_epsilon_matches_transform(ppf, ex):
    """epsilon(xi) is transform(xi) with the same option, NaN outside
    (-delta_L, delta_U) and at the bounds themselves."""
    f = PrescribedPerformance(ppf, exact=ex)
    dl, du = ppf.delta_L, ppf.delta_U
    xi = np.concatenate([np.linspace(-dl, du, 41), [-dl - 1.0, du + 1.0]])
    ref = np.array([transform(x, dl, du, ex) for x in xi])
    got = f.epsilon(xi)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(ref))
    assert np.isnan(got[0]) and np.isnan(got[40]) and np.isnan(got[-1])
    np.testing.assert_allclose(got[~np.isnan(got)], ref[~np.isnan(ref)], rtol=1e-13,
                               atol=1e-15)


@pytest.mark.parametrize("ppf", FUNNELS)
def test_prescribed_margin(ppf):
    """margin is 1 at the centre of a symmetric funnel and 0 on either bound."""
    f = PrescribedPerformance(ppf)
    dl, du = ppf.delta_L, ppf.delta_U
    np.testing.assert_allclose(f.margin([-dl, du]), [0.0, 0.0], atol=1e-15)
    if dl == du:
        np.testing.assert_allclose(f.margin(0.0), 1.0)
