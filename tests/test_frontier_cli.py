"""``ppfctl frontier``: every controller on the same seeds against the analytic frontier."""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ppfctl.analysis.frontier import Front
from ppfctl.cli import main
from ppfctl.loop.registry import gain_controller, register_controller
from ppfctl.studies.frontier import DEFAULT_CONTROLLERS
from ppfctl.studies.frontier import run as frontier_run
from ppfctl.studies.frontier.figures import plot_study
from ppfctl.studies.frontier.page import docs_page
from ppfctl.studies.frontier.plan import FrontierStudy
from ppfctl.studies.frontier.run import load_fronts, run_study
from ppfctl.studies.frontier.table import (TABLE_COLUMNS, format_table, frontier_distance,
                                           study_table)
from ppfctl.studies.sweep import read_results

ROOT = Path(__file__).resolve().parents[1]

#: A tiny study: at 100 km/h the printed proposed controller breaches xi3 before
#: 5 s on seed 0 (docs/reproducibility.md) and not on seed 1, so its marker is hollow.
TINY = ["--speeds", "100", "--seeds", "0:1", "--duration", "5", "--controllers",
        "passive,proposed", "--front-points", "4", "--workers", "1", "--no-progress"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    docs = out / "docs"
    docs.mkdir()
    rc = main(["frontier", *TINY, "--out", str(out / "study"), "--docs",
               str(docs / "frontier.md")])
    assert rc == 0
    return out


def test_cli_writes_log_table_figure_and_fronts(tiny):
    study = tiny / "study"
    rows = read_results(study)
    assert sorted((r["controller"], r["seed"]) for r in rows) == [
        ("passive", 0), ("passive", 1), ("proposed", 0), ("proposed", 1)]
    table = json.loads((study / "table.json").read_text())
    assert [r["controller"] for r in table] == ["passive", "proposed"]
    with open(study / "table.csv", newline="") as fh:
        assert tuple(next(csv.reader(fh))) == TABLE_COLUMNS
    for r in table:
        runs = [x for x in rows if x["controller"] == r["controller"]]
        assert r["runs"] == 2 and r["completed"] == sum(x["completed"] for x in runs)
        assert_allclose(r["rms_acc"], np.mean([x["rms_acc"] for x in runs]), rtol=1e-12)
        assert_allclose(r["peak_tyre_ratio"], max(x["max_tyre_load_ratio"] for x in runs))
    passive = table[0]["rms_acc"]
    assert_allclose(table[1]["reduction_pct"], 100 * (1 - table[1]["rms_acc"] / passive))
    assert (study / "frontier_100kmh.png").stat().st_size > 10_000
    fronts = load_fronts(study)
    assert list(fronts) == [100.0] and np.all(np.diff(fronts[100.0].rms_tyre) > 0)


def test_rms_tyre_load_ratio_is_the_runs_tyre_load_rms(tiny):
    import ppfctl
    from ppfctl.analysis.signals import rms

    row = [r for r in read_results(tiny / "study")
           if r["controller"] == "passive" and r["seed"] == 1][0]
    res = ppfctl.simulate("random", "passive", speed_kmh=100.0, seed=1, duration=5.0)
    assert_allclose(row["rms_tyre_load_ratio"], rms(res.outputs["tyre_load_ratio"], res.time),
                    rtol=1e-9)


def test_breached_runs_are_hollow_in_the_studys_figure(tiny):
    rows = read_results(tiny / "study")
    proposed = [r for r in rows if r["controller"] == "proposed"]
    assert [r["completed"] for r in sorted(proposed, key=lambda r: r["seed"])] == [
        False, True]   # the premise of TINY
    fig = plot_study(rows, 100.0, load_fronts(tiny / "study")[100.0])
    for ax in fig.axes:
        faces = {ln.get_label(): ln.get_markerfacecolor() for ln in ax.get_lines()}
        assert faces["proposed (stopped early)"] == "none"
        assert faces["passive"] != "none"


def test_docs_page_from_a_small_run(tiny):
    page = (tiny / "docs" / "frontier.md").read_text()
    assert page.startswith("# How good is it?\n")
    assert "ppfctl frontier --speeds 100 --seeds 0,1 --duration 5 --controllers " \
           "passive,proposed --front-points 4 --out frontier-study --docs docs/frontier.md`" in page
    assert "![RMS acceleration against the peak and the RMS tyre-load ratio at 100 km/h]" \
           "(frontier/frontier_100kmh.png)" in page
    assert (tiny / "docs" / "frontier" / "frontier_100kmh.png").is_file()
    stored = json.loads((tiny / "docs" / "frontier" / "table.json").read_text())
    table = json.loads((tiny / "study" / "table.json").read_text())
    assert stored["table"] == table
    assert format_table(table, 100.0) in page
    # the page is its own table's rendering
    figures = {float(k): v for k, v in stored["figures"].items()}
    assert docs_page(stored["table"], figures, stored["study"], "docs/frontier.md") == page


def test_committed_docs_page_is_the_generators_output():
    page = ROOT / "docs" / "frontier.md"
    stored = json.loads((ROOT / "docs" / "frontier" / "table.json").read_text())
    figures = {float(k): v for k, v in stored["figures"].items()}
    assert page.read_text() == docs_page(stored["table"], figures, stored["study"],
                                         "docs/frontier.md"), \
        "regenerate with the command quoted at the top of docs/frontier.md"
    for rel in figures.values():
        assert (page.parent / rel).is_file(), rel


def test_the_index_and_reproduce_link_the_page():
    assert "\n   frontier\n" in (ROOT / "docs" / "index.rst").read_text()
    assert "[How good is it?](frontier.md)" in (ROOT / "docs" / "reproducibility.md").read_text()


def test_reproduce_report_links_the_page(tmp_path):
    from ppfctl.studies.reproduce.report import write_report

    report = Path(write_report(tmp_path, {}, write_json=False)).read_text()
    assert "[How good is it?](docs/frontier.md)" in report
    docs = Path(write_report(tmp_path, {}, name="reproducibility.md", write_json=False,
                             frontier_link="frontier.md")).read_text()
    assert "[How good is it?](frontier.md)" in docs


@pytest.mark.parametrize("flags, message", [
    (["--controllers", "pid"], "--controllers: controller = 'pid' is invalid: must be one of "
                               "passive, "),
    (["--controllers", "proposed@best"], "--controllers: controller = 'proposed@best' is "
                                         "invalid: params = 'best' is invalid: must be "),
    (["--controllers", "proposed@"], "--controllers: controller = 'proposed@' is invalid: "
                                     "'@' must be followed by a parameter set"),
    (["--controllers", "fac,fac"], "--controllers: controller = 'fac' is invalid: it is "
                                   "listed twice"),
    (["--speeds", "-20"], "--speeds: speed = -20.0 is invalid: must be a finite number > 0"),
    (["--speeds", "100:20"], "--speeds = '100:20' is invalid: empty range (stop < start)"),
    (["--speeds", "fast"], "--speeds = 'fast' is invalid: must be start:stop[:step] or a "
                           "comma-separated list of numbers"),
    (["--seeds", "-1"], "--seeds: seed = -1 is invalid: must be an integer >= 0"),
    (["--seeds", "0:x"], "--seeds = '0:x' is invalid: must be start:stop[:step] or a "
                         "comma-separated list of integers"),
    (["--seeds", "1,1"], "--seeds: seeds = (1, 1) is invalid: a seed is listed twice"),
    (["--front-points", "1"], "--front-points = 1 is invalid: must be >= 2"),
    (["--workers", "0"], "--workers = 0 is invalid: must be >= 1"),
])
def test_bad_input_exits_2_naming_the_value_and_rule(tmp_path, capsys, flags, message):
    target = tmp_path / "bad"
    base = ["frontier", "--out", str(target), "--duration", "1", "--controllers", "proposed"]
    rc = main(base + flags)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith("ppfctl: error: " + message), err
    assert not target.exists()


def test_default_controllers_are_the_comparison():
    assert DEFAULT_CONTROLLERS[0] == "passive" and len(DEFAULT_CONTROLLERS) == 12
    assert {"skyhook", "groundhook", "hybrid", "lqr", "lqr-cancel", "fac", "fac-ppf", "proposed",
            "proposed@tuned", "proposed@tuned95", "ppf-h2@ppfh2"} == set(DEFAULT_CONTROLLERS[1:])


def test_a_users_controller_and_a_preset(tmp_path):
    register_controller(gain_controller([[2000.0]], ("x2",), name="sky-test"), replace=True)
    s = FrontierStudy(controllers=("sky-test", "proposed@tuned"), speeds_kmh=(60,),
                      seeds=(3,), duration=1.0, front={"n_points": 3})
    assert s.controllers == ("passive", "sky-test", "proposed@tuned")
    runs = {r["label"]: r for r in s.runs()}
    assert runs["proposed@tuned"]["controller"] == "proposed"
    assert runs["proposed@tuned"]["params"]["controller.k3"] > 0
    assert runs["sky-test"]["params"] == {}
    assert {r["seed"] for r in s.runs()} == {3} and {r["speed_kmh"] for r in s.runs()} == {60.0}
    res = run_study(s, tmp_path, workers=1, progress=False)
    assert [r["controller"] for r in res["table"]] == ["passive", "sky-test", "proposed@tuned"]
    # the skyhook-like damper changes the ride on the same road
    acc = {r["controller"]: r["rms_acc"] for r in res["table"]}
    assert acc["sky-test"] != acc["passive"]


def _front() -> Front:
    return Front(100.0, np.array([0.10, 0.20, 0.30]), np.array([0.20, 0.10, 0.08]),
                 np.zeros(3), np.zeros(3), ({},) * 3, {"rms_acc": 0.26}, "plant")


@pytest.mark.parametrize("tyre, acc, ref, ratio, where", [
    (0.15, 0.30, 0.15, 2.0, "within"),          # halfway between the first two points
    (0.25, 0.18, 0.09, 2.0, "within"),
    (0.10, 0.20, 0.20, 1.0, "within"),          # on the front's first point
    (0.40, 0.16, 0.08, 2.0, "above"),           # beyond: the front's last point
    (0.05, 0.30, None, None, "below"),
])
def test_distance_to_frontier_on_a_constructed_case(tyre, acc, ref, ratio, where):
    got = frontier_distance(_front(), acc, tyre)
    assert got[2] == where
    if ref is None:
        assert got[:2] == (None, None)
    else:
        assert_allclose(got[:2], (ref, ratio), rtol=1e-12)


def test_table_on_a_constructed_case():
    base = dict(speed_kmh=100.0, max_deflection=0.01, max_force=0.0)
    rows = [dict(base, controller="passive", seed=0, completed=True, rms_acc=0.24,
                 rms_tyre_load_ratio=0.04, max_tyre_load_ratio=0.2),
            dict(base, controller="passive", seed=1, completed=True, rms_acc=0.28,
                 rms_tyre_load_ratio=0.04, max_tyre_load_ratio=0.3),
            dict(base, controller="x", seed=0, completed=True, rms_acc=0.10,
                 rms_tyre_load_ratio=0.10, max_tyre_load_ratio=0.5, max_force=900.0),
            dict(base, controller="x", seed=1, completed=False, rms_acc=0.20,
                 rms_tyre_load_ratio=0.20, max_tyre_load_ratio=1.1, max_force=1200.0)]
    t = {r["controller"]: r for r in study_table(rows, {100.0: _front()})}
    x = t["x"]
    assert (x["runs"], x["completed"]) == (2, 1)
    assert_allclose([x["rms_acc"], x["rms_acc_min"], x["rms_acc_max"], x["rms_tyre_ratio"]],
                    [0.15, 0.10, 0.20, 0.15])
    assert_allclose(x["reduction_pct"], 100 * (1 - 0.15 / 0.26))
    assert_allclose([x["peak_tyre_ratio"], x["peak_force_n"]], [1.1, 1200.0])
    # the front at tyre 0.15 is 0.15 m/s^2: the controller is on it
    assert_allclose([x["frontier_rms_acc"], x["frontier_ratio"]], [0.15, 1.0])
    assert t["passive"]["frontier_position"] == "below"
    assert "| x | 1 / 2 | 0.15 | 42.3 % | 1.100 | 0.150 | 10.0 | 1200 | 0.15 | 1.00 |" \
        in format_table(list(t.values()), 100.0)


def test_rerun_reuses_the_stored_fronts(tmp_path, monkeypatch):
    s = FrontierStudy(controllers=("passive",), speeds_kmh=(40,), seeds=(0,),
                      duration=0.5, front={"n_points": 3})
    first = run_study(s, tmp_path, workers=1, progress=False)

    def refuse(*a, **k):
        raise AssertionError("the fronts were computed again")

    monkeypatch.setattr(frontier_run, "_fronts_in_background", refuse)
    again = run_study(s, tmp_path, workers=1, progress=False)
    assert_allclose(again["fronts"][40.0].rms_acc, first["fronts"][40.0].rms_acc)
    with pytest.raises(AssertionError, match="computed again"):  # other options: recomputed
        run_study(FrontierStudy(controllers=("passive",), speeds_kmh=(40,),
                                seeds=(0,), duration=0.5, front={"n_points": 4}),
                  tmp_path, workers=1, progress=False)


def test_different_study_refused_before_running(tmp_path):
    s = FrontierStudy(controllers=("passive",), speeds_kmh=(40,), seeds=(0,),
                      duration=0.5, front={"n_points": 3})
    run_study(s, tmp_path, workers=1, progress=False)
    before = (tmp_path / "results.csv").read_text()
    other = FrontierStudy(controllers=("passive",), speeds_kmh=(40,), seeds=(0, 1),
                          duration=0.5, front={"n_points": 3})
    with pytest.raises(ValueError, match="different grid.*seeds"):
        run_study(other, tmp_path, workers=1, progress=False)
    assert (tmp_path / "results.csv").read_text() == before


@pytest.mark.parametrize("workers", [1, 2])
def test_kill_minus_9_then_resume(tmp_path, workers, kill_after_rows, resume):
    """Killed mid-way (the sweep log's testing hook holds it after HELD rows),
    the same command resumes: no finished run repeated, none lost."""
    n_runs, held = 8, 3
    out = tmp_path / "k"
    cmd = [sys.executable, "-m", "ppfctl.cli", "frontier", "--speeds", "100", "--seeds",
           "0:3", "--duration", "0.5", "--controllers", "passive,proposed@tuned",
           "--front-points", "3", "--workers", str(workers), "--no-progress",
           "--out", str(out)]
    before = kill_after_rows(cmd, out, held, tmp_path / "stderr.txt")
    assert not (out / "table.json").exists()
    resume(cmd)
    res = out / "results.csv"
    after = res.read_text()
    assert after.startswith(before)
    ids = [r["run_id"] for r in read_results(out)]
    assert sorted(ids) == list(range(n_runs))
    table = json.loads((out / "table.json").read_text())
    assert [(r["controller"], r["runs"]) for r in table] == [("passive", 4),
                                                            ("proposed@tuned", 4)]
