"""The two engines, convergence of the default engine, and funnel breaches."""
import re

import numpy as np
import pytest

import ppfctl
from ppfctl.analysis.metrics import METRIC_NAMES
from ppfctl.blocks.roads import road_profile

# k3 = 0.1 makes the random-road loop breach xi3 after about 0.6 s: a fast,
# real breach (not a synthetic one) for the detection tests
BREACHING = {"controller.k3": 0.1}


@pytest.mark.slow
@pytest.mark.parametrize("controller, duration", [("passive", 2.0), ("proposed", 1.0)])
def test_engines_agree(controller, duration):
    """python-control's input_output_response and the default engine run the
    same block functions: RMS acceleration agrees to 1e-4 relative."""
    kw = dict(duration=duration, rtol=1e-8, atol=1e-11)
    a = ppfctl.simulate("random", controller, **kw)
    b = ppfctl.simulate("random", controller, engine="control", **kw)
    assert a.completed and b.completed
    assert a.output_labels == b.output_labels
    np.testing.assert_allclose(a.metrics["rms_acc"], b.metrics["rms_acc"], rtol=1e-4)
    # the whole trajectory, not just one number (python-control's solve_ivp
    # steps across the noise jumps, which costs it ~1e-5 of accuracy)
    for k, label in enumerate(b.output_labels):
        # every output: the fast engine assembles them from the same kernels
        scale = np.max(np.abs(b.outputs[k])) + 1e-12
        np.testing.assert_allclose(a.outputs[k], b.outputs[k], rtol=0, atol=1e-3 * scale,
                                   err_msg=label)


def _halving(controller, **kw):
    a = ppfctl.simulate("random", controller, rtol=1e-6, atol=1e-9, **kw)
    b = ppfctl.simulate("random", controller, rtol=5e-7, atol=5e-10, **kw)
    return a, b


def test_passive_converged():
    """Halving both tolerances changes no metric of a 50 s passive run by >= 0.5 %."""
    a, b = _halving("passive", speed_kmh=100)
    assert a.completed and b.completed
    for k in ("rms_acc", "max_deflection", "max_tyre_load_ratio"):
        assert abs(a.metrics[k] / b.metrics[k] - 1) < 5e-3, k


def test_proposed_converged_before_breach():
    """The stiff proposed loop (first 4 s at 100 km/h, before its xi3 breach):
    halving the tolerances changes every metric by < 0.5 %."""
    a, b = _halving("proposed", speed_kmh=100, duration=4.0)
    assert a.completed and b.completed
    for k in METRIC_NAMES:
        assert abs(a.metrics[k] / b.metrics[k] - 1) < 5e-3, k


def test_proposed_breach_time_converged():
    """The full 50 s proposed run breaches; the breach time and signal are
    converged (halved tolerances move the time by < 0.5 %)."""
    a, b = _halving("proposed", speed_kmh=100)
    assert a.funnel_breach and b.funnel_breach
    assert a.funnel_breach["signal"] == b.funnel_breach["signal"]
    assert abs(a.funnel_breach["time"] / b.funnel_breach["time"] - 1) < 5e-3


def test_road_state_is_exact():
    """The engine holds each noise sample exactly: its zr equals the exact
    solution of the linear filter of eq. (56)."""
    r = ppfctl.simulate("random", "passive", duration=3.0, rtol=1e-9, atol=1e-12)
    exact = road_profile(r.scenario.road, r.time, r.scenario.duration)
    np.testing.assert_allclose(r.outputs["zr"], exact[0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(r.outputs["zr_dot"], exact[1], rtol=0, atol=1e-8)


@pytest.mark.parametrize("method, h", [("rk4", 1e-4), ("ros23", None), ("radau", None)])
def test_other_methods_agree_with_dopri5(method, h):
    """Every method of the default engine solves the same loop (passive, 2 s)."""
    ref = ppfctl.simulate("random", "passive", duration=2.0, rtol=1e-9, atol=1e-12)
    r = ppfctl.simulate("random", "passive", duration=2.0, method=method, h=h)
    np.testing.assert_allclose(r.metrics["rms_acc"], ref.metrics["rms_acc"], rtol=1e-4)


def test_breach_stops_and_names_signal():
    """A funnel breach stops the run, names signal and time, and leaves no NaN."""
    r = ppfctl.simulate("random", "proposed", duration=3.0, overrides=BREACHING)
    assert not r.completed
    assert r.funnel_breach["signal"] == "xi3"
    assert 0.3 < r.funnel_breach["time"] < 1.0
    assert r.t_end <= r.funnel_breach["time"]
    assert np.all(np.isfinite(r.outputs))
    assert "xi3" in r.message and "breach" in r.message
    # a stop is a breach only with a funnel at (or within 0.1 % of) its wall,
    # and no recorded sample is nearer its wall than the reported worst
    f3 = r.scenario.controller.ppf3
    xi3 = r.outputs["xi3"]
    recorded = np.max(np.where(xi3 >= 0, xi3 / f3.delta_U, -xi3 / f3.delta_L))
    assert np.isfinite(r.worst_funnel_ratio)
    assert r.worst_funnel_ratio >= 0.999
    assert recorded <= r.worst_funnel_ratio


def test_breach_clip_continues_and_flags():
    """With on_breach='clip' the run goes on past the breach and is flagged."""
    ov = dict(BREACHING, **{"controller.on_breach": "clip"})
    stop = ppfctl.simulate("random", "proposed", duration=3.0, overrides=BREACHING)
    r = ppfctl.simulate("random", "proposed", duration=3.0, overrides=ov)
    assert r.clipped
    assert r.funnel_breach["signal"] == "xi3"
    assert r.t_end > stop.t_end
    assert np.all(np.isfinite(r.outputs))
    xi3 = r.outputs["xi3"]
    assert np.all(np.abs(xi3) < 1.0)


def test_initial_condition_breach_reported():
    """The paper's bump set violates Theorem 1 at t = 0 (docs/readings.md, findings): xi2(0) > 1."""
    r = ppfctl.simulate("bump", "proposed")
    assert not r.completed
    assert r.funnel_breach == {"signal": "xi2", "time": 0.0}
    assert r.time.size == 0
    assert all(r.metrics[k] is None for k in METRIC_NAMES)


def test_same_seed_same_numbers():
    """Reproducible: a seed fixes the road and hence every number."""
    a = ppfctl.simulate("random", "passive", duration=2.0, seed=7)
    b = ppfctl.simulate("random", "passive", duration=2.0, seed=7)
    c = ppfctl.simulate("random", "passive", duration=2.0, seed=8)
    np.testing.assert_array_equal(a.outputs, b.outputs)
    assert a.metrics["rms_acc"] != c.metrics["rms_acc"]


@pytest.mark.parametrize("kwargs, message", [
    (dict(controller="xyz"), "controller = 'xyz' is invalid: must be one of 'passive'"),
    (dict(engine="xyz"), "engine = 'xyz' is invalid: must be one of 'default', 'control'"),
    (dict(method="xyz"), "method = 'xyz' is invalid: must be one of 'auto'"),
    (dict(rtol=0.0), "rtol = 0.0 is invalid: must be a finite number > 0"),
    (dict(atol=float("nan")), "atol = nan is invalid: must be a finite number > 0"),
    (dict(output_dt=-1.0), "output_dt = -1.0 is invalid: must be a finite number > 0"),
    (dict(method="rk4"),
     "h = None is invalid for method = 'rk4': a fixed-step method needs a step size"),
    (dict(h_max=0.0), "h_max = 0.0 is invalid: must be a finite number > 0"),
    (dict(max_steps=0), "max_steps = 0 is invalid: must be an integer > 0"),
    (dict(duration=-1.0), "duration = -1.0 is invalid: must be a finite number > 0"),
    (dict(x0=(1, 2)), "x0 = (1, 2) is invalid: must be 4 numbers"),
    (dict(overrides={"plant.nope": 1}), "unknown parameter 'plant.nope'; valid keys: "),
])
def test_simulate_rejects_bad_input(kwargs, message):
    """simulate() validates at the boundary with a message naming the value
    and the rule."""
    kwargs = dict(kwargs)
    controller = kwargs.pop("controller", "passive")
    with pytest.raises(ValueError, match=re.escape(message)):
        ppfctl.simulate("random", controller, **kwargs)


def test_seed_on_deterministic_road_rejected():
    with pytest.raises(ValueError, match=re.escape(
            "seed = 3 is invalid: only a random road takes a seed (road is 'bump')")):
        ppfctl.simulate("bump", "passive", seed=3)


def _file_scenario():
    from ppfctl.params.roads import FileRoad
    from ppfctl.params.scenario import paper_scenario
    import dataclasses
    t = np.linspace(0.0, 0.5, 501)
    road = FileRoad(t=t, zr=0.01 * np.sin(2 * np.pi * 3 * t))
    return dataclasses.replace(paper_scenario("random"), name="file", road=road)


# the paper's bump/sine sets violate Theorem 1 at t = 0; a wider rho_2 admits them
_VALID_IC = {"controller.ppf2.rho0": 2.0}


@pytest.mark.slow
@pytest.mark.parametrize("road", ["random", "bump", "sine", "file"])
@pytest.mark.parametrize("controller", ["passive", "proposed", "fac", "fac-ppf"])
def test_engines_agree_on_every_block_combination(road, controller):
    """Both engines on every road block x controller block (0.2 s each).

    With rho_2 widened the bump and sine runs still breach xi3 after 46 ms:
    both engines must then agree on the signal and the time, and on the
    trajectory up to it."""
    scn = _file_scenario() if road == "file" else road
    ov = _VALID_IC if (controller == "proposed" and road in ("bump", "sine")) else None
    kw = dict(duration=0.2, rtol=1e-8, atol=1e-11, overrides=ov)
    a = ppfctl.simulate(scn, controller, **kw)
    b = ppfctl.simulate(scn, controller, engine="control", **kw)
    assert a.completed == b.completed, (a.message, b.message)
    if not a.completed:
        assert a.funnel_breach["signal"] == b.funnel_breach["signal"]
        assert a.funnel_breach["time"] == pytest.approx(b.funnel_breach["time"], rel=1e-2)
    assert a.output_labels == b.output_labels
    m = min(a.time.size, b.time.size)
    assert m > 10
    np.testing.assert_allclose(a.time[:m], b.time[:m])
    for k, label in enumerate(b.output_labels):
        scale = np.max(np.abs(b.outputs[k, :m])) + 1e-12
        np.testing.assert_allclose(a.outputs[k, :m], b.outputs[k, :m], rtol=0,
                                   atol=2e-3 * scale, err_msg=label)


@pytest.mark.slow
@pytest.mark.parametrize("road", ["random", "bump", "sine"])
@pytest.mark.parametrize("controller", ["passive", "proposed"])
def test_engines_agree_with_the_road_driving_the_reference(road, controller):
    """The reading reference.base = "road" (z_r'' drives eq. 8) in both engines."""
    ov = {"reference.base": "road"}
    if controller == "proposed" and road != "random":
        ov |= _VALID_IC
    kw = dict(duration=0.3, rtol=1e-8, atol=1e-11, overrides=ov)
    a = ppfctl.simulate(road, controller, **kw)
    b = ppfctl.simulate(road, controller, engine="control", **kw)
    assert a.completed == b.completed, (a.message, b.message)
    m = min(a.time.size, b.time.size)
    assert m > 10
    for label in ("y1", "y2", "u", "zs_ddot"):
        scale = np.max(np.abs(b.outputs[label][:m])) + 1e-12
        np.testing.assert_allclose(a.outputs[label][:m], b.outputs[label][:m], rtol=0, atol=2e-3 * scale,
                                   err_msg=label)
    # the road, not the unsprung mass, drives the reference
    c = ppfctl.simulate(road, controller, duration=0.3, overrides=ov.copy() | {
        "reference.base": "unsprung"})
    m = min(a.time.size, c.time.size)
    assert np.max(np.abs(a.outputs["y2"][:m] - c.outputs["y2"][:m])) > 1e-3 * np.max(np.abs(c.outputs["y2"][:m]))


def test_road_driven_reference_rejects_a_file_road():
    import dataclasses
    scn = _file_scenario()
    with pytest.raises(ValueError, match=re.escape(
            "reference.base = 'road' is invalid: must be 'unsprung' with a file road")):
        dataclasses.replace(scn, reference=dataclasses.replace(scn.reference, base="road"))


@pytest.mark.parametrize("controller, overrides", [
    ("passive", {}), ("fac", {}), ("proposed", {}),
    ("passive", {"actuator.period": 1e-3}),   # the sampled path
])
def test_timing_fields_split_compile_from_engine(controller, overrides):
    """Each run reports its engine time and its compile/load apart; a second run of the
    same path in the process loads nothing (numba's code is already in memory)."""
    from ppfctl.simulation.result import TIMING_FIELDS

    kw = dict(duration=0.05, overrides=overrides)
    first = ppfctl.simulate("random", controller, **kw)
    again = ppfctl.simulate("random", controller, **kw)
    for r in (first, again):
        assert set(TIMING_FIELDS) <= set(r.metrics)
        assert all(r.metrics[k] >= 0.0 for k in TIMING_FIELDS)
        assert set(TIMING_FIELDS) <= set(r.summary())
    assert again.metrics["compile_time_s"] == 0.0
    assert again.metrics["rms_acc"] == first.metrics["rms_acc"]


def test_timing_fields_documented():
    """Every timing field is explained where the metrics are documented."""
    from ppfctl.cli.simulate import run
    from ppfctl.simulation.result import TIMING_FIELDS, SimulationResult

    for k in TIMING_FIELDS:
        assert f"``{k}``" in SimulationResult.__doc__, k
    assert "``startup_time_s``" in run.__doc__


def test_jit_load_is_free_when_loaded():
    """ppfctl.jit.load compiles a signature once; the same types again cost nothing."""
    from ppfctl.jit import load
    from ppfctl.engine.rhs import funnel_ratio

    args = (0.0, np.zeros(12), np.array([0, 1], dtype=np.int64), np.zeros(40))
    load(funnel_ratio, *args)
    assert load(funnel_ratio, *args) == 0.0


# --------------------------------------------------------------------------
# The result follows python-control's TimeResponseData
# --------------------------------------------------------------------------
@pytest.mark.parametrize("controller, method", [("passive", "dopri5"), ("proposed", "radau")])
def test_method_has_one_vocabulary_for_both_engines(controller, method):
    kw = dict(duration=0.05, output_dt=1e-3)
    a = ppfctl.simulate("random", controller, **kw)
    b = ppfctl.simulate("random", controller, engine="control", **kw)
    assert a.method == b.method == method
    assert b.stats["solve_ivp_method"] == {"dopri5": "RK45", "radau": "Radau"}[method]


def test_control_engine_rejects_a_method_solve_ivp_lacks():
    with pytest.raises(ValueError, match=r"method = 'ros23' is invalid for engine = "
                                         r"'control': must be one of 'auto', 'radau', 'dopri5'"):
        ppfctl.simulate("random", "passive", duration=0.01, engine="control", method="ros23")


def test_result_indexes_as_time_response_data():
    r = ppfctl.simulate("random", "passive", duration=0.1)
    t, y, x = r
    assert t is r.time and r[0] is r.time
    np.testing.assert_array_equal(y, r.outputs)
    np.testing.assert_array_equal(x, r.states)
    # a signal by name goes through python-control's NamedSignal
    k = r.output_labels.index("zs_ddot")
    np.testing.assert_array_equal(r.outputs["zs_ddot"], r.outputs[k])
    np.testing.assert_array_equal(r.states["zr"], r.states[r.state_labels.index("zr")])
    with pytest.raises(IndexError):
        r["zs_ddot"]
