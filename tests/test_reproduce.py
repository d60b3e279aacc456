"""The passive columns of Tables 3 and 5 are reproduced (docs/readings.md, readings 1-3)."""
import math

import numpy as np
import pytest

from ppfctl.studies.reproduce.tables import compare, paper_values, passive_table


@pytest.mark.parametrize("table", ["table3", "table5"])
def test_passive_columns_match(table):
    """Every passive row is within 2 % of the paper with the default seed, and
    the paper's value lies within 3 standard deviations of our seed spread."""
    rows = passive_table(table, seeds=range(1, 4))
    assert [r["speed_kmh"] for r in rows] == paper_values()[table]["speeds_kmh"]
    for r in rows:
        assert r["status"] == "match", r
        assert abs(r["delta_pct"]) < 2.0
        assert abs(r["seed_mean"] - r["paper"]) < 3 * r["seed_std"] + 0.02 * r["paper"]


def test_table3_scales_with_sqrt_speed():
    """The paper used one noise sequence at every speed: its passive RMS ratios
    are sqrt(2), sqrt(3), sqrt(5) (docs/readings.md, reading 2); so are ours, to 1 %."""
    rows = passive_table("table3", seeds=())
    base = rows[0]["ours"]
    for r, k in zip(rows[1:], (2, 3, 5)):
        assert r["ours"] / base == pytest.approx(k ** 0.5, rel=0.01)


@pytest.mark.parametrize("paper, ours, reason, status", [
    (1.0, 1.019, "", "match"),
    (1.0, 0.981, "", "match"),
    (1.0, 1.03, "", "unexplained"),
    (1.0, 1.03, "see errata", "explained"),
    (1.0, None, "", "unexplained"),
])
def test_compare_status(paper, ours, reason, status):
    assert compare(paper, ours, reason)["status"] == status


def test_readings_grid_smoke():
    """Every reading runs (short horizon) and reports its outcome per speed."""
    from ppfctl.studies.reproduce.readings import READINGS, readings_table
    rows = readings_table(READINGS[:2], duration=0.3)
    assert [r["reading"] for r in rows] == [READINGS[0][0]] * 4 + [READINGS[1][0]] * 4
    for r in rows:
        assert r["status"] in ("match", "explained", "unexplained")
        # the linearised loop's eigenvalues were computed: a finite number, not NaN
        assert math.isfinite(r["max_real_eig"]) and math.isfinite(r["mode_hz"]), r
    base = [r for r in rows if r["reading"] == "baseline"]
    assert len(base) == 4
    assert all(r["max_real_eig"] > 0 for r in base)  # the unstable wheel-hop mode


def test_every_reproduce_target_smoke(tmp_path):
    """``reproduce all`` on a short horizon: every table, figure and study is
    produced with the right shape, statuses and files; the progress plan is exact."""
    import json

    from ppfctl.studies.reproduce.readings import FAC_GRID, GAIN_SCALES, READINGS
    from ppfctl.studies.reproduce.figures import FIG6_MASSES
    from ppfctl.studies.reproduce import TARGETS
    from ppfctl.studies.reproduce.report import plan, reproduce

    steps = []
    docs = tmp_path / "docs"
    res = reproduce(["all"], tmp_path / "out", seeds=1, duration=0.3,
                    progress=lambda: steps.append(1), docs_dir=docs)
    assert len(steps) == plan(TARGETS, 1)
    for t in ("table3", "table5"):
        rows = res[t]
        assert [r["controller"] for r in rows] == ["passive"] * 4 + ["fac"] * 4 + ["proposed"] * 4
        for r in rows:
            assert r["status"] in ("match", "explained", "unexplained")
            if r["controller"] != "passive":  # 0.3 s of passive is not Table 3's 50 s
                assert r["status"] == "match" or r["reason"], r
    for t in ("table4", "table6"):
        rows = res[t]
        assert [r["controller"] for r in rows] == ["fac", "proposed", "fac/proposed"] * 4
        # measured times: a ratio may land within 2 % of the paper's by chance
        assert all(r["status"] in ("match", "explained") and r["ours"] > 0 for r in rows), rows
        assert all(r["status"] == "explained" for r in rows if r["controller"] != "fac/proposed")
    ratio = [r for r in res["table4"] if r["controller"] == "fac/proposed"][0]
    t4 = paper_values()["table4"]
    assert ratio["paper"] == pytest.approx(t4["fac"][0] / t4["proposed"][0])
    assert len(res["fig6"]) == len(FIG6_MASSES)
    assert [r["case"] for r in res["fig7"]][:2] == ["passive", "FAC"]
    assert len(res["readings"]) == 4 * len(READINGS)
    assert len(res["gain_sweep"]) == 3 * len(GAIN_SCALES)
    n = int(np.prod([len(v) for v in FAC_GRID.values()]))
    assert len(res["fac_tuning"]) == n
    feasible = [r["feasible"] for r in res["fac_tuning"]]
    assert feasible == sorted(feasible, reverse=True)   # feasible candidates first
    assert res["conclusion"]
    out = tmp_path / "out"
    for f in ("fig4", "fig5", "fig6", "fig7", "fig8"):
        png = out / f"{f}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (docs / "reproduction" / f"{f}.png").is_file()
    report = (out / "report.md").read_text()
    for heading in ("## Conclusion", "### table3", "### table4", "### table5", "### table6",
                    "![fig4](fig4.png)", "## Readings", "## FAC"):
        assert heading in report, heading
    assert "![fig4](reproduction/fig4.png)" in (docs / "reproducibility.md").read_text()
    assert set(json.loads((out / "results.json").read_text())) >= set(TARGETS) - {"fac"}


def test_reproduce_rejects_bad_targets(tmp_path):
    from ppfctl.studies.reproduce.report import reproduce

    with pytest.raises(ValueError, match="target 'fig9' is invalid"):
        reproduce(["fig9"], tmp_path / "x")
    with pytest.raises(ValueError, match="seeds = 0 is invalid"):
        reproduce(["table3"], tmp_path / "x", seeds=0)
    assert not (tmp_path / "x").exists()


def _without_times(obj):
    """`obj` without the measured times (a run's timing differs from run to run)."""
    if isinstance(obj, dict):
        return {k: _without_times(v) for k, v in obj.items() if not k.endswith("time_s")}
    if isinstance(obj, list):
        return [_without_times(v) for v in obj]
    return obj


def test_reproduce_parallel_equals_serial(tmp_path):
    """The runs simulated on two worker processes give results.json identical, number
    for number, to the runs one after another in-process (but for the times, and
    Table 4's values, which are times)."""
    import json

    from ppfctl.studies.reproduce.report import reproduce

    targets = ["table3", "table4", "fig6", "fig7"]
    out = {}
    for workers in (1, 2):
        reproduce(targets, tmp_path / str(workers), seeds=2, duration=0.2, workers=workers)
        out[workers] = json.loads((tmp_path / str(workers) / "results.json").read_text())
    for res in out.values():
        for r in res["table4"]:
            for k in ("ours", "delta_pct", "status", "s_per_simulated_s",
                      "per_evaluation_ratio"):
                r.pop(k, None)
    assert _without_times(out[1]) == _without_times(out[2])
    assert out[1]["fig6"] and out[1]["table3"][0]["ours"] > 0


def test_reproduce_reports_compile_time_and_engine_time(tmp_path):
    """Table 4's rows carry the engine's wall time beside its CPU time (``ours``); the
    compile/load of each controller's engine is reported apart, and a worker starts warm."""
    from ppfctl.studies.reproduce.report import reproduce

    res = reproduce(["table4"], tmp_path, seeds=1, duration=0.2, workers=1)
    assert set(res["compile_time_s"]) == {"passive", "proposed", "fac"}
    assert all(v >= 0.0 for v in res["compile_time_s"].values())
    runs = [r for r in res["table4"] if r["controller"] != "fac/proposed"]
    assert all(r["engine_time_s"] >= 0.0 and r["ours"] >= 0.0 for r in runs)
    assert "compile" in (tmp_path / "report.md").read_text()


def test_run_record_keeps_only_the_signals_asked_for():
    """A cached run holds its outcome and the named signals, not the whole response."""
    from ppfctl.studies.reproduce.runs import RunCache

    runs = RunCache(duration=0.1)
    rec = runs.get("random", "passive", signals=("zs_ddot",))
    assert rec.time.size == rec.outputs["zs_ddot"].size == rec.n_samples == 101
    with pytest.raises(KeyError, match="'z1' was not kept; kept: zs_ddot"):
        rec.outputs["z1"]
    assert runs.get("random", "passive", signals=("z1",)).outputs["z1"].size == 101
    assert runs.get("random", "passive").metrics["rms_acc"] == rec.metrics["rms_acc"]


@pytest.mark.parametrize("params", [None, "tuned"])
def test_road_figures_draw_every_case(tmp_path, params):
    """Figs. 7-8 draw one curve per entry of ROAD_FIGURE_CASES (and the --params
    set when given): the printed set stops at t = 0 (Theorem 1's initial
    condition), the shipped bump/sine preset and ppf-h2's shipped set complete
    the horizon; the progress plan counts every curve."""
    from ppfctl.params.presets import preset
    from ppfctl.studies.reproduce.figures import ROAD_FIGURE_CASES
    from ppfctl.studies.reproduce.report import plan, reproduce

    steps = []
    res = reproduce(["fig7", "fig8"], tmp_path, seeds=1, duration=0.3, workers=1,
                    params=preset(params) if params else None,
                    progress=lambda: steps.append(1))
    assert len(steps) == plan(["fig7", "fig8"], 1, params=bool(params))
    labels = [lab for lab, _, _ in ROAD_FIGURE_CASES] + \
        (["proposed (--params)"] if params else [])
    for fig in ("fig7", "fig8"):
        rows = {r["case"]: r for r in res[fig]}
        assert list(rows) == labels
        printed = rows["proposed (printed set)"]
        assert not printed["completed"] and printed["breach_time"] == 0.0
        tuned = rows["proposed, tuned-bumpsine"]
        assert tuned["completed"] and tuned["breach_signal"] is None
        assert tuned["t_end"] == pytest.approx(0.3)
        h2 = rows["ppf-h2 (shipped set)"]
        assert h2["controller"] == "ppf-h2"
        assert h2["completed"] and h2["t_end"] == pytest.approx(0.3)
        assert h2["rms_acc"] < rows["passive"]["rms_acc"]
        assert (tmp_path / f"{fig}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    road = [c for c in res["conclusion"] if c.startswith("Bump road:")]
    assert len(road) == 1 and "proposed, tuned-bumpsine completes" in road[0]


@pytest.mark.parametrize("controller, name, key, value", [
    ("ppf-h2", "ppfh2", "reference.mu1", 300.0),
    ("proposed", "tuned-bumpsine", "controller.ppf1.rho0", 0.12),
])
def test_road_figure_case_preset_names_either_kind(controller, name, key, value):
    """A case's preset may name a proposed-controller set or a registered
    controller's shipped set (with its scenario overrides)."""
    from ppfctl.studies.reproduce.figures import _case_overrides

    assert _case_overrides(controller, name)[key] == pytest.approx(value, rel=1e-3)


def test_road_figure_case_rejects_another_controllers_set():
    """A controller's shipped set cannot be drawn as another controller's."""
    from ppfctl.studies.reproduce.figures import _case_overrides

    with pytest.raises(ValueError, match="'ppfh2' is invalid for controller 'fac'.*'ppf-h2'"):
        _case_overrides("fac", "ppfh2")
