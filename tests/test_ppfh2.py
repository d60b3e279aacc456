"""The ppf-h2 design: its barrier, law, parameters, preset, verification and aims."""
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import ppfctl
from ppfctl.analysis.verify import ppfh2_initial_conditions, ppfh2_step_bounds, verify
from ppfctl.blocks.controllers.lqr import lqr_design, lqr_force
from ppfctl.blocks.controllers.ppfh2 import NAME, barrier, ppfh2_law, ppfh2_parameters
from ppfctl.loop.builtins import ppfh2_spec
from ppfctl.loop.registry import get_controller
from ppfctl.params.scenario import paper_scenario
from ppfctl.studies.ppfh2 import LIMITS, holdout, load_preset, preset_spec


@pytest.mark.parametrize("xi", [-0.9, -0.3, 0.0, 0.05, 0.5, 0.99])
def test_barrier_is_eq12_less_its_slope(xi):
    assert_allclose(barrier(xi), math.log((1 + xi) / (1 - xi)) - 2 * xi, atol=1e-15)


def test_barrier_is_idle_near_zero_and_infinite_beyond_the_walls():
    assert_allclose(barrier(1e-2), 2e-6 / 3, rtol=1e-3)  # 2 xi^3 / 3
    assert barrier(0.999999) > 10
    assert math.isnan(barrier(1.0)) and math.isnan(barrier(-1.2))


def test_registered_with_its_funnels_and_verification():
    spec = get_controller(NAME)
    assert spec.funnels == ("xi1", "xi2")
    assert spec.verifications == ("ppfh2",)
    assert spec.measurements == ("x1", "x2", "x3", "x4", "y1", "y2")


def test_nominal_part_is_the_cancelling_lqr_force():
    scn = paper_scenario("random")
    spec = ppfh2_spec()
    d = lqr_design(scn, q_acc=1.0, q_tyre=0.0316, q_defl=0.1, r_force=0.01)
    x = np.array([0.01, -0.02, -0.005, 0.03])  # inside both funnels
    p = spec.kernel_params(spec.loop_params(scn))
    out = ppfh2_law(0.0, np.concatenate([x, [0.0, 0.0]]), p)
    assert_allclose(out[1], lqr_force(d, x, scn.plant), rtol=1e-12)
    assert out[2] != 0.0
    assert_allclose(out[0], out[1] + out[2], rtol=1e-15)


@pytest.mark.parametrize("values, match", [
    ({"rho1_0": 0.0}, "rho1_0"), ({"kb2": -1.0}, "kb2"), ({"k1": 1.0}, "k1"),
    ({"damper_symmetric": 0.5}, "damper_symmetric"), ({"rate2": -1.0}, "rate2")])
def test_bad_parameters_are_refused(values, match):
    with pytest.raises(ValueError, match=match):
        ppfh2_spec(values)


def test_bad_design_argument_is_refused():
    with pytest.raises(ValueError, match="rho2"):
        ppfh2_parameters(rho2=0.0)


def test_preset_names_its_controller_scenario_and_command():
    rec = load_preset()
    assert (rec["controller"], rec["scenario"]) == (NAME, "random")
    assert rec["command"].startswith("python benchmarks/ppfh2_holdout.py")
    assert "/" not in rec["command"].split("ppfh2_holdout.py", 1)[1]  # no machine paths
    spec, overrides = preset_spec()
    assert spec.parameters == ppfh2_spec(rec["parameters"]).parameters
    assert overrides == {"reference.mu1": 300.0}


@pytest.mark.parametrize("x0, holds", [((0.0, 0.0, 0.0, 0.0), True),
                                       ((0.09, 0.0, 0.0, 0.0), False)])
def test_theorem1_initial_condition(x0, holds):
    scn = paper_scenario("random").with_overrides({"x0": x0}) if any(x0) else \
        paper_scenario("random")
    rows = ppfh2_initial_conditions(ppfh2_spec(), scn)
    assert rows[0]["holds"] is holds
    assert_allclose(rows[0]["rhs"], x0[0])


@pytest.fixture(scope="module")
def short_run():
    spec, overrides = preset_spec()
    return ppfctl.simulate("random", spec, speed_kmh=100, seed=100, duration=5.0,
                           overrides=overrides)


def test_verify_checks_the_new_steps(short_run):
    rep = verify(short_run, stability=False)
    ids = {c.id: c for c in rep.conditions}
    for cid in ("funnel1", "funnel2", "step1_bound", "step2_bound", "reference_base",
                "reference_domain", "deflection_by_funnel", "barrier_share"):
        assert ids[cid].holds, ids[cid].detail
    assert all(r["holds"] for r in rep.initial_conditions)


def test_step_bound_fails_when_the_gain_it_assumes_is_larger(short_run):
    """The step-2 bound is tight: the run reaches more than half of it."""
    b = ppfh2_step_bounds(short_run)
    assert b["max_eps2"] <= b["bound2"]
    assert b["max_eps2"] > b["bound2"] / 2


@pytest.mark.slow
def test_held_out_aims_on_a_subset():
    """>= 85 % below passive with every limit held, within 10 % of the frontier
    (held-out seed 100, 50 s, the extreme speeds)."""
    rows = holdout(speeds=(20.0, 100.0), seeds=(100,))
    for r in rows:
        assert r["completed"] and r["xi0"] < 1
        assert r["reduction"] >= 0.85
        for k, lim in LIMITS.items():
            assert r[k] <= lim, (k, r[k])
        assert r["to_frontier"] <= 0.10
    json.dumps(rows)  # plain numbers
