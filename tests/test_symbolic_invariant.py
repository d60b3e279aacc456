"""The invariant-point claim: proved for c_t = 0, broken by its mutations, and the
numbers it states checked against the linearised loop."""
import math

import numpy as np
import pytest
import sympy as sp

from ppfctl.analysis.covariance import output_psd, road_to_acceleration
from ppfctl.blocks.controllers.lqr import lqr_design, passive_design
from ppfctl.params.scenario import paper_scenario
from ppfctl.analysis.symbolic import CLAIMS, check_claim
from ppfctl.analysis.symbolic.invariant import (Ks, Ku, body_transfer, kt, ms, mu, s,
                                                wheel_hop_share)


@pytest.fixture(scope="module")
def claim():
    return check_claim("invariant_point")


def test_invariant_point_is_proved(claim):
    assert claim.status == "proved", claim.evidence
    assert claim.data["value"] == "k_t/m_s"
    assert claim.data["dependence"] == ["0", "0"]
    assert "invariant_point" in CLAIMS


@pytest.mark.parametrize("change", [
    {"c_t": sp.Symbol("c_t", positive=True)},   # tyre damping
    {"omega2": 2 * kt / mu},                    # another frequency
    {"omega2": kt / (mu + ms)},                 # the rigid car on the tyre
    {"value": kt / mu},                         # a wrong invariant value
])
def test_mutations_refute(change):
    spec = CLAIMS["invariant_point"]
    mutated = spec.run({**spec.statement(), **change})
    assert mutated.status == "refuted", mutated.evidence


def test_transfer_function_is_the_passive_car_for_spring_and_damper():
    """K_s = k + c s, K_u = -(k + c s) gives the textbook passive transmissibility."""
    k, c = sp.symbols("k c", positive=True)
    Hp = body_transfer(0).subs({Ks: k + c * s, Ku: -(k + c * s)})
    kp = k + c * s
    expected = s ** 2 * kt * kp / ((mu * s ** 2 + kp + kt) * (ms * s ** 2 + kp) - kp ** 2)
    assert sp.simplify(Hp - expected) == 0


@pytest.mark.parametrize("weights", [None, {"q_tyre": 0.0316, "q_defl": 0.1, "r_force": 1e-3},
                                     {"q_tyre": 3.0, "q_defl": 1.0, "r_force": 0.1}])
def test_numeric_invariance_without_tyre_damping(weights):
    """On the linearised car with c_t = 0, |zs_ddot/zr| at sqrt(k_t/m_u) is k_t/m_s
    for the passive car and for LQR designs; away from it, it is not."""
    scn = paper_scenario("random").with_overrides({"plant.c_t": 0.0})
    p = scn.plant
    d = passive_design(scn) if weights is None else lqr_design(scn, **weights)
    f0 = math.sqrt(p.k_t / p.m_u) / (2 * math.pi)

    def gain(design, f):
        return abs(road_to_acceleration(scn, design, f)[0])

    assert gain(d, f0) == pytest.approx(p.k_t / p.m_s, rel=1e-6)
    if weights is not None:
        passive = passive_design(scn)
        assert gain(d, 1.2 * f0) != pytest.approx(gain(passive, 1.2 * f0), rel=1e-2)


def test_band_share_is_the_psd_integral(claim):
    w = wheel_hop_share()
    scn = paper_scenario("random")
    f = np.linspace(0.0, 1000.0, 200_001)
    psd = output_psd(scn, None, f)
    band = np.abs(f - w["f_hz"]) <= 1.0
    assert w["share"] == pytest.approx(np.trapezoid(psd[band], f[band])
                                       / np.trapezoid(psd, f), rel=5e-3)
    assert w["f_hz"] == pytest.approx(math.sqrt(scn.plant.k_t / scn.plant.m_u) / (2 * math.pi))
    assert f"{w['f_hz']:.2f} Hz" in claim.evidence
    assert 0 < w["share"] < wheel_hop_share(3.0)["share"] < 1
