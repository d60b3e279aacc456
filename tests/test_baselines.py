"""The baseline controllers: their laws, the LQR's designs, errors, the CLI,
sweeps, sampled runs and the analytic frontier's check (the two engines'
agreement on them is tests/test_registry.py's, with a user's controllers)."""
import json

import numpy as np
import pytest

import ppfctl
from ppfctl.analysis.covariance import covariance_metrics
from ppfctl.analysis.signals import rms
from ppfctl.blocks.controllers.baselines import LQR_WEIGHTS, lqr_gains
from ppfctl.blocks.controllers.lqr import lqr_design, lqr_response
from ppfctl.cli.app import main
from ppfctl.loop.builtins import BASELINES
from ppfctl.loop.registry import controller_names, get_controller
from ppfctl.params.scenario import paper_scenario
from ppfctl.studies.degrade import CONDITIONS, degradation
from ppfctl.studies.sweep import read_results

NAMES = ("skyhook", "groundhook", "hybrid", "lqr", "lqr-cancel")
SCN = paper_scenario("random")


def test_registered_by_the_package_import():
    assert set(NAMES) <= set(controller_names())
    for name in NAMES:
        assert get_controller(name) is BASELINES[name]
        assert get_controller(name).verifications == ()


@pytest.mark.parametrize("name, overrides, law", [
    ("skyhook", {"controller.c_sky": 2500.0}, lambda x2, x4: -2500.0 * x2),
    ("groundhook", {"controller.c_gnd": 800.0}, lambda x2, x4: 800.0 * x4),
    ("hybrid", {"controller.c_sky": 2500.0, "controller.c_gnd": 800.0,
                "controller.alpha": 0.3},
     lambda x2, x4: -(0.3 * 2500.0 * x2 - 0.7 * 800.0 * x4)),
])
def test_force_is_the_law_on_the_runs_outputs(name, overrides, law):
    r = ppfctl.simulate("random", name, duration=2.0, overrides=overrides)
    assert r.completed
    expected = law(r.outputs["x2"], r.outputs["x4"])
    assert np.max(np.abs(expected)) > 1.0
    np.testing.assert_allclose(r.outputs["u"], expected, rtol=1e-12, atol=1e-9)


def test_force_limit_applies():
    free = ppfctl.simulate("random", "lqr-cancel", duration=2.0)
    assert np.max(np.abs(free.outputs["u"])) > 200.0
    r = ppfctl.simulate("random", "lqr-cancel", duration=2.0,
                        overrides={"controller.u_max": 200.0})
    assert np.max(np.abs(r.outputs["u"])) == pytest.approx(200.0, rel=1e-12)


def test_lqr_gain_is_the_frontier_design():
    """The registered LQR's gain is lqr_design's on the nominal car; the plain
    LQR cancels nothing; the weights take overrides."""
    weights = LQR_WEIGHTS | {"q_tyre": 3.0}
    spec = get_controller("lqr-cancel").with_parameters({"controller.q_tyre": 3.0})
    p = spec.loop_params(SCN)
    K = [p[f"controller.K_{s}"] for s in ("x1", "x2", "x3", "x4")]
    np.testing.assert_allclose(K, lqr_design(SCN, **weights).K, rtol=0, atol=0)
    assert (p["controller.k_s2"], p["controller.k_s3"], p["controller.c_s2"]) == (
        SCN.plant.k_s2, SCN.plant.k_s3, SCN.plant.c_s2)
    plain = get_controller("lqr").loop_params(SCN)
    assert [plain[f"controller.{k}"] for k in ("k_s2", "k_s3", "c_s2")] == [0.0] * 3
    # a heavier car than the controller believes: the design keeps the nominal mass
    heavy = SCN.with_overrides({"plant.m_s": 288.0, "controller.m_s_nominal": 240.0})
    np.testing.assert_allclose(lqr_gains(heavy, LQR_WEIGHTS, cancel=True)[:4],
                               lqr_design(SCN, **LQR_WEIGHTS).K, rtol=1e-12)


def test_cancelling_lqr_makes_the_nominal_car_linear():
    """lqr-cancel on the nonlinear car (compiled engine) is the plain gain on the
    linearised car (python-control, frontier.lqr_response): the same motion, and
    its force is the linear one plus the cancelled terms of eq. (55)."""
    scn = SCN.with_overrides({"duration": 1.0})
    design = lqr_design(scn, cancel=False, **LQR_WEIGHTS)
    lin = lqr_response(scn, design, linear=True, rtol=1e-10, atol=1e-13)
    r = ppfctl.simulate(scn, "lqr-cancel", rtol=1e-10, atol=1e-13)
    nonlinear = ppfctl.simulate(scn, "lqr", rtol=1e-10, atol=1e-13)
    z1, z2, p = r.outputs["z1"], r.outputs["z2"], scn.plant
    cancelled = p.k_s2 * z1 ** 2 + p.k_s3 * z1 ** 3 + p.c_s2 * z2 ** 2
    gaps = {}
    for name, sim in (("zs_ddot", r.outputs["zs_ddot"]),
                      ("tyre_load_ratio", r.outputs["tyre_load_ratio"]),
                      ("z1", z1), ("u", r.outputs["u"] - cancelled)):
        ref = lin.outputs[name]
        scale = np.max(np.abs(ref))
        np.testing.assert_allclose(sim, ref, rtol=0, atol=1e-6 * scale, err_msg=name)
        gaps[name] = np.max(np.abs(nonlinear.outputs[name] - ref)) / scale
    # without the cancellation the nonlinear terms show in the motion
    assert gaps["zs_ddot"] > 1e-3, gaps


@pytest.mark.parametrize("name, overrides, message", [
    ("skyhook", {"controller.c_sky": -1.0},
     "controller.c_sky = -1.0 is invalid: must be a finite number >= 0"),
    ("groundhook", {"controller.c_gnd": float("nan")},
     "controller.c_gnd = nan is invalid: must be a finite number >= 0"),
    ("hybrid", {"controller.alpha": 1.5}, "controller.alpha = 1.5 is invalid: must be within "
     r"\[0, 1\]"),
    ("hybrid", {"controller.c_gnd": -5.0}, "controller.c_gnd = -5.0 is invalid"),
    ("lqr", {"controller.q_tyre": -1.0},
     "controller.q_tyre = -1.0 is invalid: must be a finite number >= 0"),
    ("lqr-cancel", {"controller.q_acc": 0.0, "controller.r_force": 0.0},
     "controller.q_acc = 0 and controller.r_force = 0 is invalid: the force must carry"),
])
def test_bad_parameters_are_refused_before_running(name, overrides, message):
    with pytest.raises(ValueError, match=message):
        ppfctl.simulate("random", name, duration=0.1, overrides=overrides)
    with pytest.raises(ValueError, match=message):
        ppfctl.SweepGrid(controllers=(name,),
                         params=tuple((k, (v,)) for k, v in overrides.items()))


def test_cli_simulate_and_bad_value(capsys):
    runs = {}
    for c_sky in ("0", "2000"):
        assert main(["simulate", "--controller", "skyhook", "--set",
                     f"controller.c_sky={c_sky}", "--duration", "1", "--json"]) == 0
        runs[c_sky] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert runs["0"]["max_force"] == 0.0 and runs["2000"]["max_force"] > 1.0
    assert runs["2000"]["rms_acc"] < runs["0"]["rms_acc"]
    assert main(["simulate", "--controller", "hybrid", "--set", "controller.alpha=2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ppfctl: error: controller.alpha = 2.0 is invalid: must be within [0, 1]"]


def test_cli_verify_applies_ride_safety_only(capsys):
    assert main(["verify", "--controller", "lqr-cancel", "--duration", "1", "--json"]) == 0
    ids = [c["id"] for c in json.loads(capsys.readouterr().out)["conditions"]]
    assert "tyre_load" in ids and "deflection" in ids
    assert not any(i.startswith("funnel") for i in ids)


def test_sweep_runs_the_baselines(tmp_path):
    grid = ppfctl.SweepGrid(controllers=("passive",) + NAMES, speeds_kmh=(100.0,),
                            seeds=(0,), duration=1.0)
    rows = ppfctl.sweep(grid, tmp_path / "all", workers=1, progress=False)
    assert [r["controller"] for r in rows] == ["passive", *NAMES]
    assert all(r["completed"] for r in rows)
    for r in rows:
        assert r["rms_tyre_load_ratio"] > 0
    # a swept parameter of one baseline
    sky = ppfctl.SweepGrid(controllers=("skyhook",), params=(("controller.c_sky",
                                                               (0.0, 4000.0)),),
                           duration=1.0)
    rows = ppfctl.sweep(sky, tmp_path / "sky", workers=1, progress=False)
    assert [r["controller.c_sky"] for r in rows] == [0.0, 4000.0]
    assert rows[1]["rms_acc"] < rows[0]["rms_acc"]
    assert len(read_results(tmp_path / "sky")) == 2


def test_rms_tyre_load_ratio_is_a_run_metric():
    r = ppfctl.simulate("random", "skyhook", duration=2.0)
    assert r.metrics["rms_tyre_load_ratio"] == rms(r.outputs["tyre_load_ratio"], r.time)
    assert 0 < r.metrics["rms_tyre_load_ratio"] < r.metrics["max_tyre_load_ratio"]
    assert r.summary()["rms_tyre_load_ratio"] == r.metrics["rms_tyre_load_ratio"]


@pytest.mark.parametrize("name", NAMES)
def test_sampled_and_with_actuator_lag(name):
    """A 10 kHz hold is the continuous law to 2 %; a 1 kHz actuator lag on top
    stays within 10 % (the LQR designs cancel most of the suspension spring with
    their force, so a slower actuator costs them far more: the docs' tables)."""
    kw = dict(duration=1.0)
    cont = ppfctl.simulate("random", name, **kw)
    zoh = ppfctl.simulate("random", name, overrides={"actuator.period": 1e-4}, **kw)
    lag = ppfctl.simulate("random", name, overrides={"actuator.period": 1e-4,
                                                     "actuator.lag_hz": 1000.0}, **kw)
    assert zoh.completed and lag.completed and zoh.stats["samples"] == 10001
    for key in ("rms_acc", "rms_force"):
        assert zoh.metrics[key] == pytest.approx(cont.metrics[key], rel=0.02), key
        assert lag.metrics[key] == pytest.approx(cont.metrics[key], rel=0.10), key
    assert lag.metrics["rms_force"] != zoh.metrics["rms_force"]


def test_degradation_takes_the_baselines(capsys):
    rows = degradation(duration=0.05, conditions=CONDITIONS[:2], workers=1,
                       controllers=("skyhook", "lqr-cancel"))
    assert [(r["system"], r["condition"]) for r in rows] == [
        (c, cond[0]) for c in ("skyhook", "lqr-cancel") for cond in CONDITIONS[:2]]
    assert all(r["completed"] and r["min_funnel_margin"] is None for r in rows)
    assert main(["degrade", "--controller", "skyhook,nope", "--duration", "0.05"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--controller: controller = 'nope' is invalid" in err[0]


def test_cancelling_lqr_matches_the_analytic_rms():
    """The check of the frontier: lqr-cancel on the nonlinear car, 50 s runs from
    rest at 100 km/h, against covariance_metrics over the same horizon.

    The RMS acceleration and RMS tyre load (the front's axes) agree within 3 %;
    their per-seed spread is about 5 %, so the mean is over 10 seeds, and it is
    the quadratic mean (the analysis gives the expected mean square). The
    deflection and force, which carry the road's slow mode (1/a = 57 s), spread
    by 30 % from seed to seed: their mean squares agree within three standard
    errors."""
    seeds = range(10)
    analytic = covariance_metrics(SCN, lqr_design(SCN, **LQR_WEIGHTS), horizon=50.0)
    runs = [ppfctl.simulate(SCN, "lqr-cancel", seed=s) for s in seeds]
    assert all(r.completed for r in runs)
    sims = np.array([[r.metrics["rms_acc"], r.metrics["rms_tyre_load_ratio"],
                      rms(r.outputs["z1"], r.time), r.metrics["rms_force"]] for r in runs])
    ms = sims ** 2
    expected = np.array([analytic[k] for k in ("rms_acc", "rms_tyre_load_ratio",
                                               "rms_deflection", "rms_force")])
    np.testing.assert_allclose(np.sqrt(ms[:, :2].mean(axis=0)), expected[:2], rtol=0.03)
    se = ms[:, 2:].std(axis=0, ddof=1) / np.sqrt(len(seeds))
    assert np.all(np.abs(ms[:, 2:].mean(axis=0) - expected[2:] ** 2) <= 3 * se), (
        ms[:, 2:].mean(axis=0), expected[2:] ** 2, se)
