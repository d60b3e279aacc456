"""Sampled-data controllers: zero-order hold, actuator lag, saturation, sensor noise."""
import math
import re

import numpy as np
import pytest

import ppfctl
import ppfctl.simulation.sampled
from ppfctl.cli.app import main
from ppfctl.loop.closedloop import loop_params
from ppfctl.blocks.controllers.held import held_block, held_force, held_params, pack_held
from ppfctl.params.model import ActuatorParams
from ppfctl.params.scenario import paper_scenario, plant_mismatch
from ppfctl.params.presets import preset
from ppfctl.simulation.sampled import sample_instants

# a FAC slow enough to sample at 1 kHz (the default lambda2 = 1e4 puts the
# sampled loop's pole at 1 - lambda2 T: unstable beyond T = 0.2 ms)
SOFT_FAC = {"fac.lambda2": 10.0, "fac.gamma": 10.0}
NOISE = (1e-4, 1e-3, 1e-4, 1e-3)

# the continuous engine before Scenario.actuator existed (main at 7e716c8):
# (duration, RMS acceleration, sum of zs_ddot, sum of u over the output samples)
BEFORE_ACTUATOR = {
    ("random", "passive"): (1.0, 0.2638005245294973, -1.4738839652584805, 0.0),
    ("random", "proposed"): (0.5, 0.04076589620144273, -0.2277859633928723,
                             4771.369032945082),
    ("random", "fac"): (0.5, 0.004194284621552002, -0.43023950562377355, 3909.5028888010947),
    ("random", "fac-ppf"): (0.5, 0.004155092190883602, -0.4411364822903048,
                            3916.8103410139056),
    ("sine", "fac"): (0.5, 57.100809964411354, -1655.6057988936248, -7986.57020078399),
}


def _sampled(controller, duration, scenario="random", **actuator):
    over = {f"actuator.{k}": v for k, v in actuator.items()}
    extra = over.pop("actuator.extra", {})
    return ppfctl.simulate(scenario, controller, duration=duration, overrides=over | extra)


@pytest.mark.parametrize("scenario, controller", sorted(BEFORE_ACTUATOR))
def test_defaults_leave_results_unchanged(scenario, controller, monkeypatch):
    """The ideal actuator never enters the sampled loop, and the continuous
    engine gives the numbers it gave before the field existed."""
    def refuse(*args, **kw):
        raise AssertionError("the default actuator took the sampled path")
    monkeypatch.setattr(ppfctl.simulation.sampled, "simulate_sampled", refuse)
    duration, rms, acc_sum, u_sum = BEFORE_ACTUATOR[scenario, controller]
    # recorded when method="auto" still meant dopri5 for the FAC
    method = "dopri5" if controller == "fac" else "auto"
    r = ppfctl.simulate(scenario, controller, duration=duration, method=method)
    assert r.scenario.actuator == ActuatorParams()
    assert r.metrics["rms_acc"] == pytest.approx(rms, rel=1e-12)
    assert r.outputs["zs_ddot"].sum() == pytest.approx(acc_sum, rel=1e-12)
    assert r.outputs["u"].sum() == pytest.approx(u_sum, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("controller, extra", [("passive", {}), ("fac", SOFT_FAC),
                                               ("fac-ppf", SOFT_FAC)])
def test_labels_are_those_of_the_continuous_run(controller, extra):
    a = ppfctl.simulate("random", controller, duration=0.02, overrides=extra)
    b = _sampled(controller, 0.02, period=1e-3, extra=extra)
    assert b.output_labels == a.output_labels
    assert b.state_labels == a.state_labels
    # updates at 0 and every 1 ms from the half-step offset 0.5 ms: 21 in 20 ms
    assert b.outputs.shape == a.outputs.shape and b.stats["samples"] == 21
    assert np.all(np.isfinite(b.outputs)) and np.all(np.isfinite(b.states))


@pytest.mark.parametrize("controller, extra", [("passive", {}), ("fac", SOFT_FAC)])
def test_zoh_converges_to_the_continuous_run(controller, extra):
    """At 0.1 ms the sampled loop is the continuous one within 1e-3 relative:
    RMS acceleration and every output trajectory."""
    kw = dict(duration=0.5, rtol=1e-8, atol=1e-11)
    a = ppfctl.simulate("random", controller, overrides=extra, **kw)
    b = ppfctl.simulate("random", controller, overrides=extra | {"actuator.period": 1e-4},
                        **kw)
    assert a.completed and b.completed
    assert b.metrics["rms_acc"] == pytest.approx(a.metrics["rms_acc"], rel=1e-3)
    for k, label in enumerate(a.output_labels):
        scale = np.max(np.abs(a.outputs[k])) + 1e-12
        # (the last output is the left limit at the horizon; every output
        # stands mid-hold, where the held command is half a period old)
        np.testing.assert_allclose(b.outputs[k, :-1], a.outputs[k, :-1], rtol=0,
                                   atol=2e-3 * scale, err_msg=label)


def test_fac_weights_are_discrete_states():
    """The FAC's weights change at the samples only."""
    r = _sampled("fac", 0.02, period=2e-3, extra=SOFT_FAC)
    ts = sample_instants(r.scenario.actuator, 0.02, 1e-3)
    hold = np.searchsorted(ts, r.time, side="right")  # the hold each output is in
    changed = np.diff(r.states["w12"]) != 0
    assert changed.sum() >= 8  # (at rest the first sample does not adapt)
    assert np.all(np.diff(hold)[changed] > 0)  # a change only across an update


def test_held_force_is_the_lag_response():
    """F = u_k + (F_k - u_k) exp(-2 pi f_a (t - t_k)); no lag: F = u_k."""
    p = pack_held(held_params(t0=1.0, u=100.0, f0=-50.0, lag_hz=5.0))
    for t in (1.0, 1.01, 1.2):
        expect = 100.0 - 150.0 * math.exp(-2 * math.pi * 5.0 * (t - 1.0))
        assert held_force(t, p) == pytest.approx(expect, rel=1e-14)
    assert held_force(1.3, pack_held(held_params(t0=1.0, u=7.0, f0=3.0))) == 7.0
    assert float(held_block(u=2.0).output(0.5, [], [])[0]) == 2.0


def test_lag_is_continuous_and_converges_to_no_lag():
    """A 10 MHz actuator is no lag: the same states, and the same force once
    its 16 ns transient after each sample is over (outputs halfway between
    samples)."""
    def run(lag_hz):
        return ppfctl.simulate("random", "fac", duration=0.3, output_dt=5e-4,
                               overrides=SOFT_FAC | {"actuator.period": 1e-3,
                                                     "actuator.lag_hz": lag_hz})
    none, fast, slow = run(None), run(1e7), run(10.0)
    for k, label in enumerate(none.state_labels):
        scale = np.max(np.abs(none.states[k])) + 1e-12
        np.testing.assert_allclose(fast.states[k], none.states[k], rtol=0,
                                   atol=1e-6 * scale, err_msg=label)
    # (updates at 0.25 ms + k T: every output is T/4 or more past one)
    np.testing.assert_allclose(fast.outputs["u"], none.outputs["u"], rtol=0,
                               atol=1e-5 * np.max(np.abs(none.outputs["u"])))
    # a 10 Hz lag: each hold's outputs at T/4 and 3T/4 past its update give
    # its command u_k; the exact response then ends the hold where the next
    # one starts: F is continuous through the updates
    r = math.exp(-2 * math.pi * 10.0 * 0.25e-3)
    F = slow.outputs["u"]
    fa, fb = F[1:-1:2], F[2::2]
    u = (fb - r * r * fa) / (1 - r * r)
    end = u + (fb - u) * r
    start = u + (fa - u) / r
    np.testing.assert_allclose(end[:-1], start[1:], rtol=0, atol=1e-9 * np.max(np.abs(F)))
    assert np.max(np.abs(np.diff(F))) < np.max(np.abs(np.diff(none.outputs["u"])))
    assert F[0] == 0.0  # the actuator starts at rest


@pytest.mark.parametrize("controller, extra, actuator", [
    ("fac", SOFT_FAC, {"period": 1e-3}),
    ("fac", SOFT_FAC, {"period": 1e-3, "lag_hz": 30.0}),
    ("fac", {}, {"period": 1e-3}),           # diverging without the limit
    ("proposed", {}, {"period": 1e-4, "lag_hz": 100.0}),
])
def test_saturation_is_respected_exactly(controller, extra, actuator):
    u_max = 20.0 if extra else 100.0
    r = _sampled(controller, 0.3, extra=extra | {"controller.u_max": u_max}, **actuator)
    assert r.time.size > 10
    assert np.max(np.abs(r.outputs["u"])) <= u_max
    assert np.max(np.abs(r.outputs["u"])) > 0.9 * u_max


def test_continuous_fac_saturates_too():
    r = ppfctl.simulate("random", "fac", duration=0.2, overrides={"controller.u_max": 50.0})
    assert np.max(np.abs(r.outputs["u"])) == pytest.approx(50.0, rel=0, abs=0)


def test_noise_is_seeded_and_taken_at_the_samples():
    kw = dict(period=1e-3, noise_std=NOISE, extra=SOFT_FAC)
    a = _sampled("fac", 0.2, noise_seed=3, **kw)
    b = _sampled("fac", 0.2, noise_seed=3, **kw)
    c = _sampled("fac", 0.2, noise_seed=4, **kw)
    clean = _sampled("fac", 0.2, period=1e-3, extra=SOFT_FAC)
    np.testing.assert_array_equal(a.outputs, b.outputs)
    assert not np.allclose(a.outputs["u"], c.outputs["u"])
    assert not np.allclose(a.outputs["u"], clean.outputs["u"])
    # the FAC's e1 = measured z1 - y1 at the samples (outputs every sample)
    n = a.outputs["e1"] - (a.outputs["z1"] - a.outputs["y1"])
    assert np.std(n) == pytest.approx(math.hypot(NOISE[0], NOISE[2]), rel=0.15)
    # a longer run extends the sequence: the same samples (the last output
    # of the shorter run is the left limit at its horizon, where it takes no sample)
    longer = _sampled("fac", 0.3, noise_seed=3, **kw)
    np.testing.assert_array_equal(longer.outputs[:, :a.time.size - 1], a.outputs[:, :-1])


@pytest.mark.parametrize("overrides, words", [
    ({"actuator.period": -1e-3}, ("actuator.period", "> 0")),
    ({"actuator.period": 0.0}, ("actuator.period", "> 0")),
    ({"actuator.period": math.nan}, ("actuator.period", "finite")),
    ({"actuator.lag_hz": 30.0}, ("actuator.lag_hz", "actuator.period is set")),
    ({"actuator.period": 1e-3, "actuator.lag_hz": -5.0}, ("actuator.lag_hz", "> 0")),
    ({"actuator.period": 1e-3, "actuator.noise_std": (1e-4, math.nan, 0, 0)},
     ("actuator.noise_std", "finite")),
    ({"actuator.period": 1e-3, "actuator.noise_std": (1e-4, 1e-3)},
     ("actuator.noise_std", "4 numbers")),
    ({"actuator.period": 1e-3, "actuator.noise_std": (1e-4, -1.0, 0, 0)},
     ("actuator.noise_std", ">= 0")),
    ({"actuator.noise_std": NOISE}, ("actuator.noise_std", "actuator.period is set")),
    ({"actuator.period": 1e-3, "actuator.noise_seed": -2}, ("actuator.noise_seed", ">= 0")),
])
def test_invalid_actuator_is_refused(overrides, words):
    with pytest.raises(ValueError) as exc:
        paper_scenario("random").with_overrides(overrides)
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize("period, output_dt, rule", [
    (1.5e-3, 1e-3, "integer multiple or an integer fraction of output_dt"),
    (3e-4, 1e-3, "integer multiple or an integer fraction of output_dt"),
    (2.0, 1e-3, "<= duration"),
])
def test_period_must_fit_the_output_grid(period, output_dt, rule):
    with pytest.raises(ValueError, match="actuator.period") as exc:
        ppfctl.simulate("random", "passive", duration=1.0, output_dt=output_dt,
                        overrides={"actuator.period": period})
    assert rule in str(exc.value) and repr(period) in str(exc.value)


def test_period_may_be_a_multiple_or_a_fraction_of_the_output_step():
    for period in (2.5e-4, 5e-3):
        r = ppfctl.simulate("random", "passive", duration=0.1,
                            overrides={"actuator.period": period})
        assert r.completed and r.time.size == 101


def test_breach_is_reported_at_a_sample_without_nan():
    """The paper's random-road controller sampled at 1 kHz leaves its xi3
    funnel within a second: reported like the continuous engine's breach."""
    r = _sampled("proposed", 2.0, period=1e-3)
    assert not r.completed
    assert r.funnel_breach["signal"] == "xi3"
    t = r.funnel_breach["time"]
    k = (t - 0.5e-3) / 1e-3  # updates at 0.5 ms + k T
    assert 0 < t < 2.0 and k == pytest.approx(round(k), abs=1e-6)
    assert r.t_end < t and "funnel breach: xi3" in r.message
    assert np.all(np.isfinite(r.outputs)) and np.all(np.isfinite(r.states))
    assert r.worst_funnel_ratio >= 1.0
    clipped = _sampled("proposed", 1.0, period=1e-3,
                       extra={"controller.on_breach": "clip"})
    assert clipped.completed and clipped.clipped
    assert clipped.funnel_breach == r.funnel_breach
    assert np.all(np.isfinite(clipped.outputs))


def test_breach_at_the_first_sample_simulates_nothing():
    """Theorem 1's initial condition fails for the bump set (docs/readings.md, findings)."""
    r = _sampled("proposed", 1.0, scenario="bump", period=1e-3)
    assert r.time.size == 0 and not r.completed
    assert r.funnel_breach["time"] == 0.0 and "nothing simulated" in r.message


def test_python_control_cross_check():
    """The same sampled loop through python-control's input_output_response of
    the held-command loop, interval by interval: lag, saturation and noise."""
    over = SOFT_FAC | {"actuator.period": 1e-3, "actuator.lag_hz": 30.0,
                       "actuator.noise_std": NOISE, "controller.u_max": 40.0}
    kw = dict(duration=0.05, overrides=over, rtol=1e-8, atol=1e-11)
    a = ppfctl.simulate("random", "fac", **kw)
    b = ppfctl.simulate("random", "fac", engine="control", **kw)
    assert a.completed and b.completed and b.engine == "control"
    assert a.output_labels == b.output_labels
    for k, label in enumerate(a.output_labels):
        scale = np.max(np.abs(a.outputs[k])) + 1e-12
        np.testing.assert_allclose(a.outputs[k], b.outputs[k], rtol=0, atol=1e-5 * scale,
                                   err_msg=label)


def test_plant_mismatch_keeps_the_controller_nominal():
    scn = paper_scenario("random")
    over = plant_mismatch(scn, m_s=0.2, c_s2=0.5)
    assert over == {"plant.m_s": 288.0, "plant.c_s2": 524.28 * 1.5,
                    "controller.m_s_nominal": 240.0}
    true = scn.with_overrides(over)
    assert loop_params("proposed", true)["controller.theta"] == 1 / 240.0
    assert loop_params("proposed", true)["plant.m_s"] == 288.0
    with pytest.raises(ValueError, match=re.escape(
            "mismatch key 'damper' is invalid: must be one of m_s, ")):
        plant_mismatch(scn, damper=1.0)
    with pytest.raises(ValueError, match=re.escape("plant.m_s = 0.0 is invalid: must be > 0")):
        plant_mismatch(scn, m_s=-1.0)


def test_cli_simulate_sampled(capsys):
    assert main(["simulate", "--controller", "passive", "--duration", "0.05", "--set",
                 "actuator.period=1e-3", "--set", "actuator.lag_hz=30", "--json"]) == 0
    assert '"completed": true' in capsys.readouterr().out
    assert main(["simulate", "--duration", "0.05", "--set", "actuator.period=-1"]) == 2
    err = capsys.readouterr().err
    assert "actuator.period = -1.0 is invalid: must be a finite number > 0" in err


def test_degradation_rows_and_cli(tmp_path, capsys):
    """The experiment of docs/actuator.md on a short horizon: one row per
    design and condition, a table per design, the figure."""
    from ppfctl.studies.degrade import (CONDITIONS, format_degradation, plot_degradation,
                                        systems)

    png = tmp_path / "degrade.png"
    assert main(["degrade", "--duration", "0.05", "--workers", "1", "--json",
                 "--figure", str(png)]) == 0
    import json
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == len(systems()) * len(CONDITIONS)
    assert png.stat().st_size > 10_000
    fac = {r["condition"]: r for r in rows if r["system"] == "FAC"}
    assert fac["continuous (ideal)"]["completed"] and fac["ZOH 10 kHz"]["completed"]
    # the FAC's loop is lost at 2 kHz (lambda2 T = 5): within 50 ms
    assert not fac["ZOH 2 kHz"]["completed"] and fac["ZOH 2 kHz"]["min_funnel_margin"] is None
    assert fac["continuous, saturation 1.5 kN"]["max_force"] <= 1500.0
    prop = [r for r in rows if r["system"] == "proposed (Sec. 4.1)"]
    assert len(prop) == len(CONDITIONS)
    assert all(r["min_funnel_margin"] is not None for r in prop)
    text = format_degradation(rows)
    assert text.count("| continuous (ideal) |") == len(systems())
    assert main(["degrade", "--workers", "0"]) == 2
    assert capsys.readouterr().err == "ppfctl: error: --workers = 0 is invalid: must be >= 1\n"
    assert len(plot_degradation(rows, tmp_path / "again.png").axes) == 3
    assert (tmp_path / "again.png").stat().st_size > 10_000


def test_outputs_out_of_phase_with_the_updates_give_an_unbiased_rms():
    """The acceleration jumps at each update; outputs locked to the updates
    read the RMS 8 % low for the tuned set at 10 kHz (82 % at 1 kHz). With
    the half-step offset of the controller's clock, 1 kHz outputs of a
    10 kHz hold agree with a record of ten outputs per hold."""
    over = preset("tuned") | {"actuator.period": 1e-4}
    coarse, fine = (ppfctl.simulate("random", "proposed", duration=2.0, output_dt=dt,
                                    overrides=over) for dt in (1e-3, 1e-5))
    assert coarse.completed and fine.completed
    assert coarse.metrics["rms_acc"] == pytest.approx(fine.metrics["rms_acc"], rel=5e-3)
