"""Sweeps: ranges, grid validation, resume after interruption, Dask."""
import csv
import re
import sys

import pytest

import ppfctl
from ppfctl.cli.app import main
from ppfctl.studies.sweep import (HOLD_AFTER_ENV, SweepGrid, parse_range, read_results,
                                  run_batch)

SMALL = dict(controllers=("passive",), speeds_kmh=(20.0, 100.0), seeds=(0, 1),
             params=(("plant.m_s", (220.0, 260.0)),), duration=0.5)


@pytest.mark.parametrize("text, integer, expected", [
    ("210:270:10", False, (210.0, 220.0, 230.0, 240.0, 250.0, 260.0, 270.0)),
    ("0:3", True, (0, 1, 2, 3)),
    ("20,40,60,100", False, (20.0, 40.0, 60.0, 100.0)),
    ("0.1:0.3:0.1", False, (0.1, 0.2, 0.3)),
    ("5", True, (5,)),
])
def test_parse_range(text, integer, expected):
    """Ranges are inclusive; lists and single values work."""
    assert parse_range(text, "x", integer=integer) == expected


@pytest.mark.parametrize("text, integer, rule", [
    ("3:1", False, "empty range (stop < start)"),
    ("1:2:0", False, "the step must be > 0"),
    ("a:b", False, "must be start:stop[:step] or a comma-separated list of numbers"),
    ("1:2:3:4", False, "must be start:stop[:step] or a comma-separated list of numbers"),
    ("", False, "no values"),
    ("1.5", True, "must be start:stop[:step] or a comma-separated list of integers"),
    ("nan", False, "values must be finite"),
])
def test_parse_range_rejects(text, integer, rule):
    with pytest.raises(ValueError, match=re.escape(f"--seeds = {text!r} is invalid: {rule}")):
        parse_range(text, "--seeds", integer=integer)


@pytest.mark.parametrize("kwargs, message", [
    (dict(controllers=()), "controllers is empty: the grid has no runs"),
    (dict(speeds_kmh=()), "speeds_kmh is empty: the grid has no runs"),
    (dict(controllers=("pid",)), "controller = 'pid' is invalid: must be one of passive, "),
    (dict(speeds_kmh=(-5.0,)), "speed = -5.0 is invalid: must be > 0"),
    (dict(seeds=(-1,)), "seed = -1 is invalid: must be an integer >= 0"),
    (dict(params=(("plant.nope", (1.0,)),)), "unknown parameter 'plant.nope'; valid keys: "),
    (dict(params=(("plant.m_s", (240.0, -1.0)),)), "plant.m_s = -1.0 is invalid: must be > 0"),
    (dict(params=(("plant.m_s", ()),)), "--param plant.m_s has no values: the grid has no runs"),
    (dict(params=(("road.seed", (1.0,)),)),
     "--param road.seed is invalid: sweep it with --speeds, --seeds or --duration"),
    (dict(params=(("plant.m_s", (1.0,)), ("plant.m_s", (2.0,)))),
     "params = ['plant.m_s', 'plant.m_s'] is invalid: a key is swept twice"),
    (dict(scenario="bump", seeds=(0, 1)),
     "seeds = (0, 1) is invalid: the 'bump' road is deterministic"),
    (dict(duration=0.0), "duration = 0.0 is invalid: must be > 0"),
])
def test_grid_rejects_bad_input(kwargs, message):
    """Bad grids fail at construction, before any run, naming the value and the rule."""
    with pytest.raises(ValueError, match=re.escape(message)):
        SweepGrid(**kwargs)


def test_grid_runs_and_columns():
    g = SweepGrid(**SMALL)
    runs = g.runs()
    assert len(runs) == 1 * 2 * 2 * 2
    assert [r["run_id"] for r in runs] == list(range(8))
    assert g.columns()[:6] == ["run_id", "controller", "scenario", "speed_kmh", "seed",
                              "plant.m_s"]
    assert SweepGrid.from_dict(g.to_dict()) == g


def test_sweep_writes_one_row_per_run(tmp_path):
    rows = ppfctl.sweep(SweepGrid(**SMALL), tmp_path, workers=1, progress=False)
    assert [r["run_id"] for r in rows] == list(range(8))
    with open(tmp_path / "results.csv") as fh:
        lines = fh.read().splitlines()
    assert len(lines) == 9
    assert all(r["completed"] for r in rows)
    # the swept mass acts: heavier car, lower RMS acceleration (Fig. 6's trend)
    by = {(r["speed_kmh"], r["seed"], r["plant.m_s"]): r["rms_acc"] for r in rows}
    assert by[(100.0, 0, 260.0)] < by[(100.0, 0, 220.0)]


def test_parallel_and_serial_agree():
    specs = SweepGrid(**SMALL).runs()
    a = sorted(run_batch(specs, workers=1), key=lambda r: r["run_id"])
    b = sorted(run_batch(specs, workers=2), key=lambda r: r["run_id"])
    assert [r["rms_acc"] for r in a] == [r["rms_acc"] for r in b]


def test_resume_repairs_partial_line_and_skips_done(tmp_path):
    """Truncate the file mid-line as a killed writer would; the rerun completes
    it with no duplicate and no lost run, and equal numbers."""
    g = SweepGrid(**SMALL)
    full = ppfctl.sweep(g, tmp_path, workers=1, progress=False)
    path = tmp_path / "results.csv"
    text = path.read_text().splitlines(keepends=True)
    path.write_text("".join(text[:4]) + text[4][:10])  # 3 rows and a partial one
    again = ppfctl.sweep(g, tmp_path, workers=1, progress=False)
    assert [r["run_id"] for r in again] == list(range(8))
    assert [r["rms_acc"] for r in again] == [r["rms_acc"] for r in full]


def test_different_grid_refused_before_running(tmp_path):
    g = SweepGrid(**SMALL)
    ppfctl.sweep(g, tmp_path, workers=1, progress=False)
    before = (tmp_path / "results.csv").read_text()
    other = SweepGrid(**dict(SMALL, seeds=(0, 1, 2)))
    with pytest.raises(ValueError, match="different grid.*seeds"):
        ppfctl.sweep(other, tmp_path, workers=1, progress=False)
    assert (tmp_path / "results.csv").read_text() == before


def test_unwritable_output_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        ppfctl.sweep(SweepGrid(**SMALL), f, workers=1, progress=False)


def test_cli_sweep_and_bad_input(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["sweep", "--param", "plant.m_s=220:260:40", "--speeds", "20,100",
            "--seeds", "0:1", "--duration", "0.5", "--workers", "1", "--no-progress",
            "--out", str(out)]
    assert main(argv) == 0
    assert "8 of 8 runs" in capsys.readouterr().out
    for bad, message in [
            (["--param", "plant.m_s"], "--param = 'plant.m_s' is invalid: must be KEY=RANGE"),
            (["--param", "plant.x=1:2"], "unknown parameter 'plant.x'; valid keys: "),
            (["--param", "plant.m_s=-1,2"], "plant.m_s = -1.0 is invalid: must be > 0"),
            (["--speeds", "1:0"], "--speeds = '1:0' is invalid: empty range (stop < start)"),
            (["--seeds", "0:a"], "--seeds = '0:a' is invalid: must be start:stop[:step] or "),
            (["--scenario", "bump", "--seeds", "0:1"],
             "--seeds: seeds = (0, 1) is invalid: the 'bump' road is deterministic"),
            (["--controller", "pid"],
             "--controller: controller = 'pid' is invalid: must be one of passive, "),
            (["--workers", "0"], "--workers = 0 is invalid: must be >= 1")]:
        target = tmp_path / "bad"
        rc = main(["sweep", "--out", str(target), "--duration", "0.5"] + bad)
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1, err
        assert err[0].startswith("ppfctl: error: " + message), err
        assert not target.exists()


@pytest.mark.parametrize("workers", [1, 2])
def test_kill_minus_9_then_resume(tmp_path, workers, kill_after_rows, resume):
    """A sweep killed with SIGKILL mid-way and started again with the same
    command loses no run and duplicates none.

    The sweep's testing hook holds the first process after HELD rows, so the
    kill lands mid-way however fast the machine is."""
    n_runs, held = 12, 5
    out = tmp_path / "k"
    cmd = [sys.executable, "-m", "ppfctl.cli", "sweep", "--seeds", f"0:{n_runs - 1}",
           "--speeds", "100", "--duration", "0.5", "--workers", str(workers),
           "--no-progress", "--out", str(out)]
    before = kill_after_rows(cmd, out, held, tmp_path / "stderr.txt")
    ids = [r["run_id"] for r in read_results(out)]
    assert len(set(ids)) == len(ids) == held
    resume(cmd)
    res = out / "results.csv"
    after = res.read_text()
    assert after.startswith(before)          # the finished rows are kept as they were
    assert sorted(r["run_id"] for r in read_results(out)) == list(range(n_runs))
    with open(res) as fh:
        assert sum(1 for _ in csv.reader(fh)) == 1 + n_runs


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_hold_hook_rejects_bad_values(tmp_path, monkeypatch, value):
    monkeypatch.setenv(HOLD_AFTER_ENV, value)
    with pytest.raises(ValueError, match=re.escape(
            f"{HOLD_AFTER_ENV} = {value!r} is invalid: must be an integer >= 1")):
        ppfctl.sweep(SweepGrid(**SMALL), tmp_path / "x", workers=1, progress=False)
    assert not (tmp_path / "x").exists()


def test_dask_local_cluster(tmp_path):
    """The same sweep on a distributed.LocalCluster gives the same rows."""
    distributed = pytest.importorskip("distributed")
    g = SweepGrid(**SMALL)
    local = ppfctl.sweep(g, tmp_path / "local", workers=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = ppfctl.sweep(g, tmp_path / "dask", scheduler=cluster.scheduler_address,
                              progress=False)
    assert [r["rms_acc"] for r in remote] == [r["rms_acc"] for r in local]
