"""The controller registry and a user's controllers: specs, both engines, errors, the CLI."""
import json

import control
import numpy as np
import pytest

import ppfctl
from ppfctl.loop.builtins import BASELINES
from ppfctl.cli.app import main
from ppfctl.loop.registry import (ControllerSpec, controller_names, gain_controller,
                                  get_controller, register_controller, resolve_controller,
                                  statespace_controller)


def _rates(t, x, u, p):
    return (p[2] * (u[0] - x[0]),)


def _filtered_sky(t, x, u, p):
    return (-p[0] * x[0] - p[1] * (u[0] - u[1]), x[0])


#: A user's dynamic controller: a skyhook on a first-order filtered body
#: velocity plus a groundhook term, with a named output besides ``u``.
FILTERED = ControllerSpec("filtered-sky", ("u", "v_f"), ("x2", "x4"), states=("v_f",),
                          update=_rates, output=_filtered_sky,
                          parameters={"c_sky": 1500.0, "c_ground": 200.0, "rate": 50.0})
#: A linear dynamic controller on two measurements.
LINEAR = control.ss([[-10.0]], [[1.0, 0.0]], [[-100.0]], [[-1500.0, 0.0]],
                    inputs=["x2", "x4"], outputs=["u"])


def _max_rel(a, b):
    """Largest difference of each output over its largest magnitude (0/0 is 0)."""
    ya, yb = np.asarray(a.outputs), np.asarray(b.outputs)
    scale = np.max(np.abs(yb), axis=1)
    diff = np.max(np.abs(ya - yb), axis=1)
    return np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), diff)


@pytest.mark.slow
@pytest.mark.parametrize("controller", [FILTERED, LINEAR, *BASELINES],
                         ids=["kernel", "statespace", *BASELINES])
def test_engines_agree_on_a_users_controller(controller):
    """The compiled callbacks and python-control's blocks run the same kernels
    (a user's, and the baselines registered as a user's are): every output
    agrees to 1e-6 of its largest value."""
    kw = dict(duration=0.5, rtol=1e-10, atol=1e-13)
    a = ppfctl.simulate("random", controller, **kw)
    b = ppfctl.simulate("random", controller, engine="control", **kw)
    assert a.completed and b.completed
    assert a.output_labels == b.output_labels
    assert np.asarray(a.outputs).shape == np.asarray(b.outputs).shape
    rel = _max_rel(a, b)
    assert np.all(rel <= 1e-6), dict(zip(a.output_labels, rel))
    # the controller acts: its force is not zero
    assert np.max(np.abs(a.outputs["u"])) > 1.0


def test_spec_outputs_and_states_in_the_loop():
    r = ppfctl.simulate("bump", FILTERED, duration=0.2)
    assert r.controller == "filtered-sky"
    assert r.state_labels[6] == "v_f"
    assert r.output_labels[14:16] == ["u", "v_f"]
    # the output kernel's second output is its state
    np.testing.assert_allclose(r.outputs["v_f"], r.states["v_f"], rtol=0, atol=0)
    sys = ppfctl.closed_loop(FILTERED, "bump")
    assert sys.params["controller.c_sky"] == 1500.0
    assert list(sys.state_labels) == list(r.state_labels)


def test_parameters_take_overrides():
    """``controller.<name>`` overrides reach the kernel: a stronger skyhook
    lowers the sprung acceleration on the bump."""
    kw = dict(duration=1.0, rtol=1e-10, atol=1e-13)
    base = ppfctl.simulate("bump", FILTERED, **kw)
    soft = ppfctl.simulate("bump", FILTERED,
                           overrides={"controller.c_sky": 0.0, "controller.c_ground": 0.0},
                           **kw)
    assert base.metrics["rms_acc"] < soft.metrics["rms_acc"]
    passive = ppfctl.simulate("bump", "passive", **kw)
    # no force at all: the passive car (to the tolerances: the filter's state
    # takes part in the step-size control)
    a = passive.outputs["zs_ddot"]
    np.testing.assert_allclose(soft.outputs["zs_ddot"], a, rtol=0,
                               atol=1e-6 * np.max(np.abs(a)))


def test_gain_equals_statespace_with_d_only():
    K = [[1500.0, -200.0]]
    a = ppfctl.simulate("bump", (K, ("x2", "x4")), duration=0.5)
    b = ppfctl.simulate("bump", control.ss([], [], [], -np.array(K), inputs=["x2", "x4"],
                                           outputs=["u"]), duration=0.5)
    np.testing.assert_allclose(a.outputs["u"], b.outputs["u"], rtol=0, atol=0)
    np.testing.assert_allclose(a.outputs["u"], -1500.0 * a.outputs["x2"]
                               + 200.0 * a.outputs["x4"], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("controller", [([[2000.0, -300.0]], ("x2", "x4")), LINEAR],
                         ids=["gain", "statespace"])
@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "sampled"])
def test_gain_and_statespace_respect_the_force_limit(controller, sampled):
    """``controller.u_max`` limits the force of a gain or StateSpace as it
    does every built-in's; unlimited, the same law exceeds it."""
    kw = dict(duration=0.5, overrides={"actuator.period": 1e-3} if sampled else {})
    free = ppfctl.simulate("random", controller, **kw)
    kw["overrides"] = {**kw["overrides"], "controller.u_max": 10.0}
    held = ppfctl.simulate("random", controller, **kw)
    assert free.completed and held.completed
    assert np.max(np.abs(free.outputs["u"])) > 20.0
    assert np.max(np.abs(held.outputs["u"])) == pytest.approx(10.0, abs=1e-9)
    scn = ppfctl.paper_scenario("random").with_overrides({"controller.u_max": 10.0})
    assert ppfctl.closed_loop(controller, scn).params["controller.u_max"] == 10.0


def test_a_failing_users_run_without_funnels_is_reported():
    """A destabilising gain (no funnel signals) ends with the integrator's
    report, not an error from looking up a funnel it does not have."""
    r = ppfctl.simulate("bump", ([[-1e9, 0.0]], ("x1", "x2")), duration=1.0)
    assert not r.completed and r.funnel_breach is None
    assert r.message.startswith("integration failed at t = ")


def test_users_controller_in_a_sampled_run():
    r = ppfctl.simulate("bump", FILTERED, duration=0.2, overrides={"actuator.period": 1e-3})
    assert r.completed and r.stats["samples"] == 201
    assert np.max(np.abs(r.outputs["u"])) > 0.0


def test_user_funnel_signal_stops_the_run():
    def out(t, x, u, p):
        return (0.0, u[0] / p[0])
    spec = ControllerSpec("watch", ("u", "r"), ("zr",), output=out, funnels=("r",),
                          parameters={"bound": 1e-3})
    r = ppfctl.simulate("bump", spec, duration=1.0)
    assert not r.completed
    assert r.funnel_breach["signal"] == "r"
    assert r.funnel_breach["time"] > 0.0
    assert "r reached its wall" in r.message
    assert np.all(np.abs(r.outputs["r"]) < 1.0)
    # as the built-ins': the largest ratio over the run, the breaching one
    assert r.worst_funnel_ratio >= 1.0
    # the road is 1 mm high at the breach (the step's end: within a step)
    assert abs(r.outputs["zr"][-1]) < 1e-3


def test_user_funnel_at_the_start_simulates_nothing():
    spec = ControllerSpec("watch", ("u", "r"), ("x1",),
                          output=lambda t, x, u, p: (0.0, u[0] / p[0]), funnels=("r",),
                          parameters={"bound": 1e-3})
    r = ppfctl.simulate("bump", spec, duration=1.0)
    assert not r.completed and r.time.size == 0
    assert r.funnel_breach == {"signal": "r", "time": 0.0}
    assert "r(0) is at or beyond its wall" in r.message


def _clock(t, x, u, p):
    return (0.0, 0.5 * t / p[0], -t / p[0])


@pytest.mark.parametrize("engine", ["default", "control"])
def test_user_funnel_breach_between_output_instants(engine):
    """A wall crossed between two output instants (t = 0.3 s, samples every
    0.25 s) is found where it is crossed, not at the next sample: the
    compiled engine tests the funnels after every step, python-control's
    path with a terminal event. The second of two funnels breaches first."""
    spec = ControllerSpec("clock", ("u", "slow", "fast"), ("x1",), output=_clock,
                          funnels=("slow", "fast"), parameters={"t_wall": 0.3})
    r = ppfctl.simulate("bump", spec, duration=1.0, output_dt=0.25, engine=engine)
    assert not r.completed
    assert r.funnel_breach["signal"] == "fast"
    t_b = r.funnel_breach["time"]
    if engine == "default":  # at the end of the step that crossed it
        assert 0.3 <= t_b < 0.32
    else:  # at the event's root
        assert abs(t_b - 0.3) < 1e-6
    assert r.time[-1] <= 0.25 + 1e-12
    assert "fast reached its wall" in r.message


def test_user_funnel_breach_in_a_sampled_run():
    """A sampled run tests a user's funnel outputs at each sample, as the
    controller computed them, and stops before applying the command."""
    spec = ControllerSpec("clock", ("u", "slow", "fast"), ("x1",), output=_clock,
                          funnels=("slow", "fast"), parameters={"t_wall": 0.3})
    r = ppfctl.simulate("bump", spec, duration=1.0, overrides={"actuator.period": 0.01})
    assert not r.completed
    assert r.funnel_breach["signal"] == "fast"
    assert 0.3 - 1e-9 <= r.funnel_breach["time"] <= 0.31 + 1e-9
    assert r.stats["samples"] in (30, 31)
    assert r.worst_funnel_ratio >= 1.0


def test_builtins_are_registered_specs():
    # a subset: other tests of the session register a user's controllers too
    assert {"passive", "proposed", "fac", "fac-ppf", "skyhook", "groundhook", "hybrid", "lqr",
            "lqr-cancel", "ppf-h2"} <= set(controller_names())
    assert "held" not in controller_names() and "held" in controller_names(include_internal=True)
    assert get_controller("proposed").stiff and not get_controller("passive").stiff
    assert get_controller("fac-ppf").funnels == ("xi1",)
    assert resolve_controller("fac") is get_controller("fac")


def test_register_round_trip():
    spec = ControllerSpec("test-zero", ("u",), output=lambda t, x, u, p: (0.0,))
    register_controller(spec, replace=True)
    assert get_controller("test-zero") is spec
    assert "test-zero" in controller_names()
    with pytest.raises(ValueError, match="already registered"):
        register_controller(spec)
    r = ppfctl.simulate("bump", "test-zero", duration=0.1)
    assert r.controller == "test-zero" and float(np.max(np.abs(r.outputs["u"]))) == 0.0


@pytest.mark.parametrize("kwargs, message", [
    (dict(outputs=("force",), output=lambda t, x, u, p: (0.0,)),
     "the first output must be 'u'"),
    (dict(measurements=("x9",), output=lambda t, x, u, p: (0.0,)),
     "measurement 'x9' is not a loop signal"),
    (dict(output=lambda t, x: (0.0,)), "the output kernel takes 2 arguments"),
    (dict(output=lambda t, x, u, p: (0.0, 1.0)), "returns 2 values; must return 1"),
    (dict(states=("s",), output=lambda t, x, u, p: (0.0,)), "no update kernel"),
    (dict(states=("s",), update=lambda t, x, u, p: (0.0, 0.0),
          output=lambda t, x, u, p: (0.0,)), "the update kernel returns 2 values"),
    (dict(output=lambda t, x, u, p: (0.0,), parameters={"k1": 1.0}),
     "parameter name 'k1' is invalid"),
    (dict(output=None), "needs an output kernel"),
    (dict(output=lambda t, x, u, p: (0.0,), designed=("g",)),
     "designed and design go together"),
    (dict(output=lambda t, x, u, p: (0.0,), parameters={"g": 1.0}, designed=("g",),
          design=lambda s, prm: (1.0,)), "designed parameter name 'g' is invalid"),
    (dict(output=lambda t, x, u, p: (0.0,), funnels=("xi",)), "funnel signal 'xi'"),
])
def test_malformed_spec_is_one_line_error(kwargs, message):
    kw = {"outputs": ("u",)} | kwargs
    with pytest.raises(ValueError, match="controller 'bad': .*" + message.replace("(", r"\(")):
        ControllerSpec("bad", **kw)


def _rule(prm):
    if prm["zeta"] < 0:
        raise ValueError(f"controller.zeta = {prm['zeta']} is invalid: must be >= 0")


#: A skyhook whose damping is designed from the scenario's car: a damping
#: ratio zeta of the body mode, c = 2 zeta sqrt(k_s1 m_s).
DESIGNED = ControllerSpec(
    "designed-sky", ("u",), ("x2",), output=lambda t, x, u, p: (-p[1] * u[0],),
    parameters={"zeta": 0.5}, check=_rule, designed=("c",),
    design=lambda s, prm: (2 * prm["zeta"] * np.sqrt(s.plant.k_s1 * s.plant.m_s),))


def test_design_and_check_hooks():
    """Designed kernel parameters follow the scenario and the named parameters;
    a rule is checked whenever the spec is made, overrides included."""
    scn = ppfctl.paper_scenario("bump").with_overrides({"duration": 0.2})
    r = ppfctl.simulate(scn, DESIGNED, overrides={"controller.zeta": 0.25,
                                                  "plant.m_s": 300.0})
    c = 0.5 * np.sqrt(scn.plant.k_s1 * 300.0)
    np.testing.assert_allclose(r.outputs["u"], -c * r.outputs["x2"], rtol=1e-12, atol=1e-12)
    assert ppfctl.closed_loop(DESIGNED, scn).params["controller.c"] == pytest.approx(
        np.sqrt(scn.plant.k_s1 * scn.plant.m_s))
    with pytest.raises(ValueError, match="controller.zeta = -1.0 is invalid: must be >= 0"):
        DESIGNED.with_parameters({"controller.zeta": -1.0})
    with pytest.raises(ValueError, match="scenario = None is invalid"):
        DESIGNED.loop_params(None)
    bad = ControllerSpec("two", ("u",), output=lambda t, x, u, p: (0.0,), designed=("c",),
                         design=lambda s, prm: (1.0, 2.0))
    with pytest.raises(ValueError, match=r"design returned 2 values; must return 1"):
        ppfctl.simulate(scn, bad)


def test_statespace_inputs_must_match_measurements():
    with pytest.raises(ValueError, match="has 2 inputs but 1 measurement names"):
        statespace_controller(LINEAR, ("x2",))
    with pytest.raises(ValueError, match="measurement 'u\\[0\\]' is not a loop signal"):
        statespace_controller(control.ss([], [], [], [[1.0]]))
    with pytest.raises(ValueError, match="must be \\(1, 2\\)"):
        gain_controller([[1.0, 2.0, 3.0]], ("x2", "x4"))


def test_unknown_controller_lists_the_registered():
    with pytest.raises(ValueError, match="controller = 'nope' is invalid: must be one of "
                                         "'passive', 'proposed'"):
        ppfctl.simulate("bump", "nope", duration=0.1)


def test_cli_loads_a_users_spec(tmp_path, monkeypatch, capsys):
    (tmp_path / "my_ctrl.py").write_text(
        "from ppfctl.loop.registry import ControllerSpec\n"
        "def out(t, x, u, p):\n"
        "    return (-p[0] * u[0],)\n"
        "SKY = ControllerSpec('cli-sky', ('u',), ('x2',), output=out,\n"
        "                     parameters={'c_sky': 1000.0})\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    code = main(["simulate", "--controller", "my_ctrl:SKY", "--road", "bump",
                 "--duration", "0.2", "--set", "controller.c_sky=0", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["completed"] and summary["max_force"] == 0.0
    assert main(["simulate", "--controller", "my_ctrl:MISSING"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot load it" in err[0] and "MISSING" in err[0]


def test_registry_examples_run():
    import doctest

    import ppfctl.loop.registry

    result = doctest.testmod(ppfctl.loop.registry)
    assert result.attempted >= 5 and result.failed == 0
