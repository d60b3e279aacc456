"""Tests of :mod:`ppfctl.studies.tune.search`, the ``--params`` presets and ``ppfctl tune``.

The searches here are tiny (one road, sub-second horizons, a handful of
candidates); nothing asserts a timing.
"""
import json
import math
import os
import re
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ppfctl.cli.app import main
from ppfctl.params.presets import load_params, preset
from ppfctl.params.scenario import paper_scenario
from ppfctl.studies.sweep import run_one
from ppfctl.studies.tune.objective import (CONSTRAINTS, Limits, RunLog, TuneProblem, assess,
                                           prescreen)
from ppfctl.studies.tune.space import SPACE, XI0, SearchSpace, decode, encode
from ppfctl.studies.tune.search import tune
from ppfctl.analysis.verify import initial_conditions

VALUES = dict(K1=10.0, K2=1e3, K3=1e4, w1=0.05, w2=10.0, w3=100.0, r=2.0, l=1.5)

# a search of two quantities on one road for one second: cheap, and it finds
# feasible and infeasible candidates alike
TINY = dict(speeds_kmh=(100.0,), seeds=(0,), duration=0.4,
            space=SearchSpace(fixed={"K1": 10.0, "K2": 1e3, "w1": 0.05, "w2": 10.0,
                                     "r": 1.0, "l": 1.0}))
TINY_RUN = dict(budget=6, popsize=3, holdout=(7,), verify_duration=0.4, workers=1,
                progress=False)


def _row(**kw):
    """A run row of ppfctl.studies.sweep.run_one that keeps every default limit."""
    row = dict(scenario="random", speed_kmh=100.0, seed=0, completed=True, t_end=10.0,
               breach_signal="", breach_time="", max_tyre_load_ratio=0.5,
               max_deflection=0.04, worst_funnel_ratio=0.5, max_force=1000.0)
    row.update(kw)
    return row


def _listing(root):
    return sorted(os.path.relpath(os.path.join(d, f), root)
                  for d, dirs, files in os.walk(root) for f in dirs + files)


# --------------------------------------------------------------------------
# encoding and decoding
# --------------------------------------------------------------------------
@pytest.mark.parametrize("reading", [{}, {"controller.transform": "exact"},
                                     {"controller.u2_form": "remark4"}])
def test_decode_encode_round_trip(reading):
    scn = paper_scenario("random").with_overrides(reading)
    tuned = scn.with_overrides(decode(VALUES, [scn]))
    back = encode(tuned.controller, scn.theta_nominal)
    assert set(back) == {d.name for d in SPACE}
    for k, v in VALUES.items():
        assert math.isclose(back[k], v, rel_tol=1e-12), k


def test_decoded_gains_are_the_linear_gains():
    """eps ~ 2 xi near zero, so u1 = -k1 eps1 ~ -K1 e1 for a small error."""
    from ppfctl.loop.closedloop import loop_params
    from ppfctl.blocks.controllers.proposed import pack_proposed, proposed_law

    scn = paper_scenario("random")
    tuned = scn.with_overrides(decode(VALUES, [scn]))
    pc = pack_proposed(loop_params("proposed", tuned))
    e1 = 1e-7
    out = proposed_law(100.0, np.array([e1, 0, 0, 0, 0, 0.0]), pc)
    assert math.isclose(out[1], -VALUES["K1"] * e1, rel_tol=1e-6)


def test_search_space_round_trip_and_fixing():
    space = SearchSpace(fixed={"r": 1.0})
    assert "r" not in space.names and len(space.names) == len(SPACE) - 1
    x = space.x_of(VALUES)
    values = space.values(x)
    assert values["r"] == 1.0
    assert all(math.isclose(values[k], VALUES[k], rel_tol=1e-12) for k in space.names)
    lo, hi = space.log_bounds()[space.names.index("K3")]
    assert (lo, hi) == (2.0, 6.0)
    with pytest.raises(ValueError, match=re.escape(
            "fix = 'Q' is invalid: must be one of K1, K2, K3, w1, w2, w3, r, l")):
        SearchSpace(fixed={"Q": 1.0})
    with pytest.raises(ValueError, match=r"fix = \[.*\] is invalid: .*leaving at least one"):
        SearchSpace(fixed={d.name: 1.0 for d in SPACE})
    with pytest.raises(ValueError, match=re.escape(
            "bound K1 = (3.0, 1.0) is invalid: must be finite with 0 < low < high")):
        SearchSpace(bounds={"K1": (3.0, 1.0)})


@pytest.mark.parametrize("road", ["bump", "sine"])
def test_decode_meets_theorem1_initial_condition_by_construction(road):
    """From x(0) = [0.06, 0, 0, 0] every step starts at |xi_i(0)| <= XI0."""
    scn = paper_scenario(road)
    ov = decode(VALUES, [scn])
    assert ov["controller.ppf1.rho0"] == pytest.approx(0.06 / XI0)
    rows = initial_conditions(scn.with_overrides(ov))
    assert [r["step"] for r in rows] == [1, 2, 3]
    assert all(r["holds"] for r in rows)
    assert all(abs(r["xi0"]) <= XI0 + 1e-12 for r in rows)


def test_encode_rejects_what_it_cannot_represent():
    with pytest.raises(ValueError, match="controller.ppf1 .* symmetric"):
        encode(paper_scenario("bump").controller, 1 / 240)
    # the printed random set has symmetric funnels with three different rates
    with pytest.raises(ValueError, match="one rate shared"):
        encode(paper_scenario("random").controller, 1 / 240)


# --------------------------------------------------------------------------
# constraints
# --------------------------------------------------------------------------
def test_printed_random_set_is_infeasible_and_why():
    """Unstable at rest (the 13.8 Hz wheel-hop mode), and xi3 leaves its funnel."""
    why = prescreen({}, [paper_scenario("random")])
    assert why.startswith("unstable at rest: eigenvalue +0.87")
    assert "13.8 Hz" in why
    row = run_one({"run_id": 0, "controller": "proposed", "scenario": "random",
                                "speed_kmh": 100.0, "seed": 0, "params": {},
                                "duration": 6.0, "disturbance": False, "output_dt": 1e-3,
                                "attributes": ("worst_funnel_ratio",)})
    a = assess([row], Limits(), 6.0)
    assert not a["feasible"] and not a["completed"]
    assert a["reason"].startswith("xi3 breached its funnel at t = 4.6")
    assert a["worst"]["funnel"] >= 0.999 and a["margin"]["funnel"] < 0


def test_printed_bump_and_sine_sets_fail_theorem1():
    for road in ("bump", "sine"):
        assert prescreen({}, [paper_scenario(road)]) == \
            f"Theorem 1's initial condition fails at step 2 ({road} road)"


def test_assess_known_cases():
    ok = assess([_row(), _row(speed_kmh=20.0)], Limits(), 10.0)
    assert ok["feasible"] and ok["violation"] == 0 and ok["reason"] == ""
    assert ok["margin"]["tyre_load"] == pytest.approx(1 - 0.5 / 0.95)
    assert set(ok["worst"]) == set(CONSTRAINTS)
    for kw, name in (({"max_tyre_load_ratio": 0.96}, "tyre_load"),
                     ({"max_deflection": 0.09}, "deflection"),
                     ({"worst_funnel_ratio": 0.97}, "funnel"),
                     ({"max_force": 3100.0}, "force")):
        a = assess([_row(), _row(**kw)], Limits(), 10.0)
        assert not a["feasible"] and a["reason"].startswith(name)
        assert a["margin"][name] < 0 < a["violation"]
    # no force limit: a large force is allowed
    assert assess([_row(max_force=1e5)], Limits(force=None), 10.0)["feasible"]
    # nothing simulated (the initial state outside a funnel)
    a = assess([_row(completed=False, t_end=0.0, breach_signal="xi2", breach_time=0.0,
                     max_tyre_load_ratio=None)], Limits(), 10.0)
    assert not a["feasible"] and a["worst"]["tyre_load"] == math.inf


@pytest.mark.parametrize("kw, message", [
    ({"tyre_load": 0.0}, "limits.tyre_load = 0.0 is invalid: must be a finite number > 0"),
    ({"force": -1.0}, "limits.force = -1.0 is invalid: must be a finite number > 0"),
    ({"funnel": 1.2}, "limits.funnel = 1.2 is invalid: must be <= 1"),
    ({"deflection": math.nan}, "limits.deflection = nan is invalid: must be a finite number > 0")])
def test_limits_validation(kw, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        Limits(**kw)


@pytest.mark.parametrize("kw, message", [
    ({"scenarios": ("random", "random")},
     "scenario = 'random,random' is invalid: must be one or more distinct roads"),
    ({"scenarios": ("gravel",)}, "scenario = 'gravel' is invalid: must be one of random, "),
    ({"speeds_kmh": (0.0,)}, "speeds = (0.0,) is invalid: must be finite numbers > 0"),
    ({"seeds": (-1,)}, "seeds = (-1,) is invalid: must be integers >= 0"),
    ({"scenarios": ("bump",), "seeds": (1,)},
     "seeds = (1,) is invalid: must be (0,): only a random road takes seeds"),
    ({"duration": 0.0}, "duration = 0.0 is invalid: must be a finite number > 0"),
    ({"metric": "vdv"}, "metric = 'vdv' is invalid: must be one of rms_acc, rms_acc_wk")])
def test_problem_validation(kw, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        TuneProblem(**kw)


def test_problem_cases_of_a_road_set():
    p = TuneProblem(scenarios=("random", "bump", "sine"), speeds_kmh=(20, 100), seeds=(0, 1))
    assert p.cases() == [("random", 20.0, 0), ("random", 20.0, 1), ("random", 100.0, 0),
                         ("random", 100.0, 1), ("bump", 20.0, 0), ("bump", 100.0, 0),
                         ("sine", 40.0, 0)]
    assert p.cases((9,))[0] == ("random", 20.0, 9)


# --------------------------------------------------------------------------
# the resumable log and the search
# --------------------------------------------------------------------------
def test_run_log_survives_a_partial_line(tmp_path):
    path = tmp_path / "runs.jsonl"
    log = RunLog(path)
    spec = {"controller": "passive", "scenario": "random", "speed_kmh": 20.0, "seed": 0,
            "duration": 1.0, "params": {"controller.k1": 0.1}, "output_dt": 1e-3,
            "disturbance": False}
    row = log.add(spec, {"rms_acc": np.float64(1) / 3, "completed": np.bool_(True)})
    assert row == {"rms_acc": 1 / 3, "completed": True}
    with open(path, "a") as fh:
        fh.write('{"key": "half a line')
    again = RunLog(path)
    assert len(again) == 1 and again.get(spec) == row
    assert again.get(dict(spec, seed=1)) is None


def test_second_tune_simulates_nothing(tmp_path, monkeypatch):
    """Same arguments, same folder: every run comes from the log."""
    problem = TuneProblem(**TINY)
    first = tune(problem, tmp_path, **TINY_RUN)
    assert first.n_simulated > 0
    n_lines = sum(1 for _ in open(first.files["runs.jsonl"]))
    calls = []
    # run_batch calls its module's run_one
    monkeypatch.setattr(sys.modules["ppfctl.studies.sweep"], "run_one",
                        lambda spec: calls.append(spec) or run_one(spec))
    second = tune(problem, tmp_path, **TINY_RUN)
    assert calls == [] and second.n_simulated == 0
    assert second.n_reused == first.n_simulated + first.n_reused
    assert sum(1 for _ in open(first.files["runs.jsonl"])) == n_lines
    assert [c.objective for c in second.candidates] == [c.objective for c in first.candidates]
    assert second.best.overrides == first.best.overrides
    # a larger budget retraces the first generation from the log, then goes on
    third = tune(problem, tmp_path, **(TINY_RUN | {"budget": 12}))
    assert [c.overrides for c in third.candidates[:6]] == \
        [c.overrides for c in first.candidates[:6]]
    assert len(third.candidates) == 12 and third.n_simulated > 0


def test_a_folder_of_another_problem_is_refused(tmp_path):
    tune(TuneProblem(**TINY), tmp_path, **TINY_RUN)
    before = {p: os.path.getmtime(tmp_path / p) for p in _listing(tmp_path)}
    with pytest.raises(ValueError, match="another problem .*differs in duration"):
        tune(TuneProblem(**(TINY | {"duration": 0.5})), tmp_path, **TINY_RUN)
    assert {p: os.path.getmtime(tmp_path / p) for p in _listing(tmp_path)} == before


@pytest.mark.parametrize("kw, message", [
    ({"budget": 0}, "budget = 0 is invalid: must be an integer >= 1"),
    ({"holdout": (0,)}, "holdout = (0,) is invalid: must be disjoint from the tuning seeds"),
    ({"verify_duration": -1.0}, "verify_duration = -1.0 is invalid: must be a finite number > 0"),
    ({"aim": 1.5}, "aim = 1.5 is invalid: must be a fraction in (0, 1)")])
def test_tune_bad_arguments_write_nothing(tmp_path, kw, message):
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=re.escape(message)):
        tune(TuneProblem(**TINY), out, **(TINY_RUN | kw))
    assert not out.exists()


# --------------------------------------------------------------------------
# presets and --params
# --------------------------------------------------------------------------
def test_presets():
    assert preset("paper") == {}
    tuned = preset("tuned")
    scn = paper_scenario("random").with_overrides(tuned)
    assert scn.controller != paper_scenario("random").controller
    assert all(k.startswith("controller.") for k in tuned)
    with pytest.raises(ValueError, match="preset = 'best' is invalid"):
        preset("best")


#: The shipped presets of ``ppfctl tune`` and the roads each was tuned on.
SHIPPED = [("tuned", "tuned_random.json", ("random",)),
           ("tuned95", "tuned95_random.json", ("random",)),
           ("tuned-bumpsine", "tuned_bumpsine.json", ("bump", "sine"))]


@pytest.mark.parametrize("name, filename, roads", SHIPPED)
def test_shipped_preset_record(name, filename, roads):
    """A shipped preset is its file's overrides, names its roads and records a
    command without a machine path."""
    from importlib import resources
    record = json.loads(resources.files("ppfctl").joinpath("data", filename).read_text())
    assert record["name"] == name
    assert tuple(record["scenario"].split(",")) == roads
    assert record["overrides"] == preset(name)
    assert record["command"].startswith("ppfctl tune --scenario " + ",".join(roads) + " ")
    assert not re.search(r"(^|\s)(/|~|[A-Za-z]:\\)", record["command"]), record["command"]


@pytest.mark.parametrize("name, road", [(n, r) for n, _, roads in SHIPPED for r in roads])
def test_shipped_preset_keeps_theorem1_initial_condition(name, road):
    """Theorem 1's initial condition, by ppfctl's own check, on every road the
    preset was tuned on (the printed bump and sine sets fail it at step 2)."""
    scn = paper_scenario(road).with_overrides(preset(name))
    rows = initial_conditions(scn)
    assert [r["holds"] for r in rows] == [True] * 3, rows
    assert all(abs(r["xi0"]) <= XI0 + 1e-12 for r in rows), rows
    assert prescreen(preset(name), [paper_scenario(road)]) == ""


@pytest.mark.parametrize("road", ["bump", "sine"])
def test_bumpsine_preset_completes_where_the_printed_set_cannot_start(road):
    """From the bump/sine start x(0) = [0.06, 0, 0, 0] the preset runs (short
    horizon) within its funnels; the printed set stops at t = 0."""
    from ppfctl import simulate

    tuned = simulate(road, "proposed", duration=1.0, overrides=preset("tuned-bumpsine"))
    assert tuned.completed and tuned.funnel_breach is None
    assert tuned.t_end == pytest.approx(1.0)
    assert tuned.worst_funnel_ratio < 1.0
    printed = simulate(road, "proposed", duration=1.0)
    assert not printed.completed and printed.funnel_breach["time"] == 0.0


def test_load_params_errors(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        load_params(str(bad))
    bad.write_text('{"controller.k1": 1}')
    with pytest.raises(ValueError, match="'overrides' object"):
        load_params(str(bad))
    bad.write_text('{"overrides": {"controller.k9": 1}}')
    with pytest.raises(ValueError, match="unknown parameter 'controller.k9'"):
        load_params(str(bad))
    with pytest.raises(ValueError, match="an existing file"):
        load_params(str(tmp_path / "missing.json"))


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("command", ["simulate", "verify"])
def test_params_tuned_and_file_accepted(tmp_path, capsys, command):
    path = tmp_path / "params.json"
    path.write_text(json.dumps({"overrides": preset("tuned")}))
    road = ["--road", "random"] if command == "simulate" else ["--scenario", "random"]
    outs = {}
    for spec in ("tuned", str(path), "paper"):
        code, out, err = _run(capsys, [command, *road, "--speed", "100", "--duration", "0.3",
                                       "--params", spec, "--json"])
        assert code == 0, err
        outs[spec] = json.loads(out.strip().splitlines()[-1])
    for v in outs.values():  # simulate's summary carries its timing
        for k in ("engine_time_s", "engine_cpu_time_s", "compile_time_s", "startup_time_s"):
            v.pop(k, None)
    assert outs["tuned"] == outs[str(path)]
    assert outs["tuned"] != outs["paper"]
    if command == "verify":  # Theorem 1's lhs is min(delta) rho_10 of the tuned set
        lhs = outs["tuned"]["initial_conditions"][0]["lhs"]
        assert lhs == pytest.approx(preset("tuned")["controller.ppf1.rho0"])


def test_params_set_wins_over_params(capsys):
    code, out, err = _run(capsys, ["verify", "--scenario", "random", "--duration", "0.2",
                                   "--params", "tuned", "--set", "controller.ppf1.rho0=0.07",
                                   "--json"])
    assert code == 0, err
    assert json.loads(out)["initial_conditions"][0]["lhs"] == pytest.approx(0.07)


def test_run_cache_applies_params_to_the_proposed_runs_only():
    from ppfctl.studies.reproduce.runs import RunCache

    runs = RunCache(duration=0.1, params=preset("tuned"))
    assert runs.get("random", "proposed").scenario.controller.k3 == \
        preset("tuned")["controller.k3"]
    assert runs.get("random", "proposed", overrides={"controller.k3": 1.0}) \
        .scenario.controller.k3 == 1.0
    # the FAC with PPF reads funnel 1 from the same parameters, under its own keys
    printed = paper_scenario("random").controller
    for other in ("fac-ppf", "skyhook"):
        assert runs.get("random", other).scenario.controller == printed, other


@pytest.mark.parametrize("params, readers", [
    (preset("tuned"), {"proposed"}),
    ({"controller.c_sky": 3000.0}, {"skyhook", "hybrid"}),
    ({"controller.q_tyre": 1.0, "controller.r_force": 0.5}, {"lqr", "lqr-cancel"}),
])
def test_run_cache_params_reach_the_controllers_that_read_them(params, readers):
    from ppfctl.studies.reproduce.runs import _reads

    assert {c for c in ("passive", "proposed", "fac", "fac-ppf", "skyhook", "groundhook",
                        "hybrid", "lqr", "lqr-cancel") if _reads(c, params)} == readers


# --------------------------------------------------------------------------
# the command line
# --------------------------------------------------------------------------
@pytest.mark.parametrize("argv, value, rule", [
    (["--budget", "0"], "--budget = 0", "is invalid: must be an integer >= 1"),
    (["--scenario", "gravel"], "--scenario = 'gravel'", "is invalid: must be one of random, "),
    (["--scenario", "bump", "--seeds", "0:2"], "--seeds",
     "is only used with a random road, not --scenario bump"),
    (["--speeds", "-3"], "--speeds = (-3.0,)", "is invalid: must be finite numbers > 0"),
    (["--seeds", "a:b"], "--seeds = 'a:b'", "is invalid: must be start:stop[:step] or "),
    (["--metric", "vdv"], "--metric = 'vdv'", "is invalid: must be one of rms_acc, "),
    (["--fix", "Q=1"], "--fix = 'Q'", "is invalid: must be one of K1, "),
    (["--fix", "K1=abc"], "--fix K1 = 'abc'", "is invalid: must be a number"),
    (["--bound", "K1=3:1"], "--bound K1 = (3.0, 1.0)",
     "is invalid: must be finite with 0 < low < high"),
    (["--tyre-limit", "0"], "--tyre-limit = '0'", "is invalid: must be a finite number > 0"),
    (["--funnel-limit", "1.5"], "--funnel-limit = 1.5", "is invalid: must be <= 1"),
    (["--force-limit", "abc"], "--force-limit = 'abc'",
     "is invalid: must be a number of newtons or none"),
    (["--seeds", "0:3", "--holdout", "2:5"], "--holdout = (2, 3, 4, 5)",
     "is invalid: must be disjoint from the tuning seeds"),
    (["--duration", "nan"], "--duration = 'nan'", "is invalid: must be a finite number > 0"),
    (["--workers", "0"], "--workers = 0", "is invalid: must be >= 1"),
])
def test_tune_bad_input(tmp_path, capsys, argv, value, rule):
    """Exit 2 and one error line naming the value and the rule; nothing written."""
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, ["tune", *argv, "--out", str(out)])
    assert code == 2
    lines = err.rstrip("\n").split("\n")
    assert len(lines) == 1 and lines[0].startswith("ppfctl: error: "), err
    assert f"{value} {rule}" in lines[0], lines[0]
    assert not out.exists()


@pytest.mark.parametrize("command", [
    ["simulate", "--duration", "0.1"], ["verify", "--duration", "0.1"],
    ["reproduce", "table3", "--duration", "0.1"]])
def test_bad_params_is_one_line(tmp_path, capsys, command):
    out = tmp_path / "out"
    extra = ["--out", str(out)] if command[0] == "reproduce" else []
    code, _, err = _run(capsys, [*command, *extra, "--params", str(tmp_path / "nope.json")])
    assert code == 2
    assert err.startswith(f"ppfctl: error: --params: params = {str(tmp_path / 'nope.json')!r} "
                          "is invalid: must be 'paper', 'tuned', 'tuned95', "
                          "'tuned-bumpsine' or an existing file"), err
    assert err.count("\n") == 1
    assert not out.exists()


def test_tiny_tune_end_to_end(tmp_path, capsys):
    out = tmp_path / "tuned"
    argv = ["tune", "--speeds", "20,100", "--seeds", "0", "--holdout", "5", "--duration", "0.5",
            "--verify-duration", "0.5", "--budget", "10", "--seed", "3", "--workers", "1",
            "--fix", "r=1", "--fix", "l=1", "--no-progress", "--out", str(out)]
    code, stdout, err = _run(capsys, argv)
    assert code == 0, err
    assert "| random | 100 |" in stdout and "candidates" in stdout
    for name in ("params.json", "verification.md", "verification.json", "comparison.md",
                 "comparison.json", "candidates.csv", "tradeoff.png", "runs.jsonl",
                 "tune.json"):
        assert (out / name).stat().st_size > 0, name
    record = json.loads((out / "params.json").read_text())
    assert record["command"] == "ppfctl " + " ".join(argv)
    assert record["values"]["r"] == 1.0 and record["values"]["l"] == 1.0
    overrides = load_params(str(out / "params.json"))
    assert overrides == record["overrides"]
    cmp = json.loads((out / "comparison.json").read_text())
    assert [r["speed_kmh"] for r in cmp["rows"]] == [20.0, 100.0]
    assert cmp["rows"][0]["seeds"] == [5]
    assert {"passive", "paper", "tuned", "fac", "tuned_reduction"} <= set(cmp["rows"][0])
    reports = json.loads((out / "verification.json").read_text())
    assert [r["speed_kmh"] for r in reports] == [20.0, 100.0]
    n_candidates = sum(1 for _ in open(out / "candidates.csv")) - 1
    assert 5 <= n_candidates <= 10
    # the written set runs as --params FILE
    code, stdout, err = _run(capsys, ["simulate", "--duration", "0.2", "--params",
                                      str(out / "params.json"), "--json"])
    assert code == 0, err


@pytest.mark.parametrize("module, names", [
    ("space", {"SearchSpace", "decode", "encode"}),
    ("objective", {"assess", "prescreen"}),
    ("search", {"tune"}),
])
def test_docstring_examples(module, names):
    """The numpydoc examples of ppfctl.studies.tune run as written, and there are some."""
    import doctest
    import importlib

    mod = importlib.import_module(f"ppfctl.studies.tune.{module}")
    with_examples = {t.name.rsplit(".", 1)[-1]
                     for t in doctest.DocTestFinder().find(mod) if t.examples}
    assert names <= with_examples
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


# --------------------------------------------------------------------------
# another controller's parameters
# --------------------------------------------------------------------------
TUNE_FILES = ("params.json", "verification.md", "verification.json", "comparison.md",
              "comparison.json", "candidates.csv", "tradeoff.png", "runs.jsonl", "tune.json")


def _sky_output(t, x, u, p):
    """A user's skyhook, u = -c x2 (module level: numba compiles it)."""
    return (-p[0] * u[0],)


def test_tune_skyhook_c_sky_on_the_command_line(tmp_path, capsys):
    """Skyhook's c_sky over a tiny budget: a feasible point, and every file proposed's gets."""
    out = tmp_path / "sky"
    argv = ["tune", "--controller", "skyhook", "--bound", "controller.c_sky=500:5000:log",
            "--speeds", "100", "--seeds", "0", "--holdout", "5", "--duration", "0.4",
            "--verify-duration", "0.4", "--budget", "6", "--popsize", "3", "--workers", "1",
            "--no-progress", "--out", str(out)]
    code, stdout, err = _run(capsys, argv)
    assert code == 0, err
    assert sorted(os.listdir(out)) == sorted(TUNE_FILES)
    for name in TUNE_FILES:
        assert (out / name).stat().st_size > 0, name
    record = json.loads((out / "params.json").read_text())
    assert record["verified"] and record["controller"] == "skyhook"
    assert record["problem"]["space"]["bounds"] == {"controller.c_sky": [500.0, 5000.0, "log"]}
    c_sky = record["overrides"]["controller.c_sky"]
    assert set(record["overrides"]) == {"controller.c_sky"} and 500.0 <= c_sky <= 5000.0
    header = (out / "candidates.csv").read_text().split("\n")[0].split(",")
    assert header[:2] == ["index", "controller.c_sky"]
    cmp = json.loads((out / "comparison.json").read_text())
    assert cmp["controller"] == "skyhook" and cmp["untuned"][0] == "default"
    assert "| passive | default | tuned | FAC |" in stdout
    # the comparison's tuned row is skyhook with the best c_sky on the held-out road
    row = run_one({"run_id": 0, "controller": "skyhook", "scenario": "random",
                   "speed_kmh": 100.0, "seed": 5, "params": {"controller.c_sky": c_sky},
                   "duration": 0.4, "disturbance": False, "output_dt": 1e-3})
    assert_allclose(cmp["rows"][0]["tuned"], row["rms_acc"], rtol=1e-9)


def test_tune_a_users_spec_in_python(tmp_path):
    """A ControllerSpec passed in Python, over a mapping of bounds on a linear scale."""
    from ppfctl.loop.registry import ControllerSpec, controller_names

    spec = ControllerSpec("test-tune-sky", ("u",), ("x2",), output=_sky_output,
                          parameters={"c": 1000.0})
    problem = TuneProblem(speeds_kmh=(100.0,), seeds=(0,), duration=0.4, controller=spec,
                          space={"c": (200.0, 3000.0)})
    res = tune(problem, tmp_path, **(TINY_RUN | {"budget": 5}))
    assert "test-tune-sky" in controller_names()
    feasible = [c for c in res.candidates if c.feasible]
    assert res.verified and feasible
    assert res.best.objective == min(c.objective for c in feasible)
    assert all(200.0 <= c.values["controller.c"] <= 3000.0 for c in res.candidates)
    assert res.best.overrides == res.best.values


@pytest.mark.parametrize("kw, message", [
    ({"controller": "skyhook"}, "controller = 'skyhook' is invalid: must be a controller of "
     "Theorem 1's gains and funnels to search K1..K3, w1..w3, r, l; give a ParameterSpace of "
     "its parameters (controller.c_sky)"),
    ({"controller": "hybrid", "space": {"c_sky": (0, 1), "beta": (0, 1)}},
     "bound = 'controller.beta' is invalid: must be a parameter of controller 'hybrid': "
     "controller.c_sky, controller.c_gnd, controller.alpha"),
    ({"controller": "hybrid", "space": {"alpha": (0.0, 2.0)}},
     "controller.alpha = 2.0 is invalid: must be within [0, 1]"),
    ({"controller": "lqr", "space": {"q_tyre": (0.0, 1.0, "log")}},
     "bound controller.q_tyre = (0.0, 1.0) is invalid: must be > 0 on a log scale"),
    ({"controller": "lqr", "space": {"q_tyre": (1.0, 0.1)}},
     "bound controller.q_tyre = (1.0, 0.1) is invalid: must be finite with low < high"),
    ({"controller": "lqr", "space": {"q_tyre": (0.1, 1.0, "cubic")}},
     "bound controller.q_tyre scale = 'cubic' is invalid: must be one of linear, log"),
    ({"controller": "fac", "space": {"x": (0.1, 1.0)}},
     "bound = 'controller.x' is invalid: must be a parameter of controller 'fac': it has none"),
    ({"space": {"c_sky": (1, 2)}}, "bound = 'controller.c_sky' is invalid: must be a "
     "parameter of controller 'proposed': it has none"),
    ({"controller": "sky", "space": {"c": (1, 2)}}, "controller = 'sky' is invalid: must be "
     "one of 'passive', 'proposed'"),
])
def test_parameter_space_errors(kw, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        TuneProblem(**kw)


def test_parameter_space_round_trip():
    from ppfctl.studies.tune.space import ParameterSpace

    s = ParameterSpace({"controller.q_tyre": (1e-3, 10.0, "log"), "q_defl": (0.0, 1.0)},
                       fixed={"r_force": 0.2})
    assert s.names == ("controller.q_tyre", "controller.q_defl")
    assert_allclose(s.box(), [(-3.0, 1.0), (0.0, 1.0)])
    v = s.values([-1.0, 0.25])
    assert v == {"controller.r_force": 0.2, "controller.q_tyre": pytest.approx(0.1),
                 "controller.q_defl": 0.25}
    assert_allclose(s.x_of(v), [-1.0, 0.25])


@pytest.mark.parametrize("argv, message", [
    (["--bound", "controller.c_gnd=1:2"], "--bound = 'controller.c_gnd' is invalid: must be "
     "a parameter of controller 'skyhook': controller.c_sky"),
    (["--bound", "controller.c_sky=5000:500"], "--bound controller.c_sky = (5000.0, 500.0) "
     "is invalid: must be finite with low < high"),
    (["--bound", "controller.c_sky=0:5000:log"], "--bound controller.c_sky = (0.0, 5000.0) "
     "is invalid: must be > 0 on a log scale"),
    (["--bound", "controller.c_sky=1:2:cubic"], "--bound controller.c_sky = '1:2:cubic' is "
     "invalid: must be LO:HI or LO:HI:SCALE, SCALE one of linear, log"),
    (["--bound", "controller.c_sky=-10:10"], "controller.c_sky = -10.0 is invalid: must be "
     "a finite number >= 0"),
    ([], "--controller skyhook needs --bound controller.NAME=LO:HI[:log] for one or more of "
     "its parameters: controller.c_sky"),
    (["--fix", "controller.c_gnd=3", "--bound", "controller.c_sky=1:2"],
     "--fix = 'controller.c_gnd' is invalid: must be a parameter of controller 'skyhook'"),
])
def test_tune_another_controller_bad_input(tmp_path, capsys, argv, message):
    """Exit 2 and one line naming the bad name or bound (and the valid names); nothing written."""
    out = tmp_path / "out"
    code, _, err = _run(capsys, ["tune", "--controller", "skyhook", *argv, "--out", str(out)])
    assert code == 2
    lines = err.rstrip("\n").split("\n")
    assert len(lines) == 1 and lines[0].startswith("ppfctl: error: "), err
    assert message in lines[0], lines[0]
    assert not out.exists()


def test_a_spec_under_a_name_registered_for_another_is_refused(tmp_path):
    from ppfctl.loop.registry import ControllerSpec

    other = ControllerSpec("skyhook", ("u",), ("x2",), output=_sky_output,
                           parameters={"c_sky": 1000.0})
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=re.escape(
            "controller = 'skyhook' is invalid: must be a name not registered for another "
            "controller")):
        tune(TuneProblem(**(TINY | {"controller": other, "space": {"c_sky": (1.0, 2.0)}})),
             out, **TINY_RUN)
    assert not out.exists()


def test_a_folder_of_the_proposed_controller_before_it_was_recorded(tmp_path):
    """A tune.json without "controller" is the default controller's; another's is refused."""
    from ppfctl.studies.tune.search import check_tune_args

    problem = TuneProblem(**TINY)
    old = problem.to_dict()
    assert old.pop("controller") == "proposed"
    (tmp_path / "tune.json").write_text(json.dumps(old))
    check_tune_args(problem, tmp_path, holdout=(7,), verify_duration=0.4)
    (tmp_path / "tune.json").write_text(json.dumps(old | {"controller": "skyhook"}))
    with pytest.raises(ValueError, match="another problem .*differs in controller"):
        check_tune_args(problem, tmp_path, holdout=(7,), verify_duration=0.4)
