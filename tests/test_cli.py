"""Tests of the command-line interface, ``ppfctl simulate`` and ``ppfctl reproduce``.

Most tests call :func:`ppfctl.cli.app.main` in-process and read its output with
``capsys``; one test runs the installed ``ppfctl`` console script.
"""
import json
import math
import os
import shutil
import subprocess

import pytest

from ppfctl.cli.app import main

SUMMARY_KEYS = ("rms_acc", "max_deflection", "max_tyre_load_ratio", "rms_force",
                "max_force", "rms_acc_wk", "vdv", "completed", "t_end", "funnel_breach",
                "engine_time_s", "engine_cpu_time_s", "compile_time_s", "startup_time_s")
ROW_KEYS = ("speed_kmh", "controller", "paper", "ours", "delta_pct", "status",
            "reason")

# road files with one defect each, written into tmp_path by _bad_road_files
BAD_ROAD_FILES = {
    "unsorted": "t,zr\n0.0,0.0\n0.2,0.0\n0.1,0.0\n",
    "nan": "t,zr\n0.0,0.0\n0.1,nan\n0.2,0.0\n",
    "onerow": "t,zr\n0.0,0.0\n",
}


def _bad_road_files(tmp_path):
    """Write the defective road files; return {name: path} for str.format."""
    paths = {}
    for name, text in BAD_ROAD_FILES.items():
        path = tmp_path / f"{name}.csv"
        path.write_text(text)
        paths[name] = str(path)
    paths["missing"] = str(tmp_path / "missing.csv")
    return paths


def _listing(root):
    """Every path below `root`, relative to it."""
    return sorted(os.path.relpath(os.path.join(d, f), root)
                  for d, dirs, files in os.walk(root) for f in dirs + files)


def _assert_one_line_error(err, names):
    """`err` is exactly one error line (no traceback, no usage) naming all `names`."""
    lines = err.rstrip("\n").split("\n")
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}: {err!r}"
    line = lines[0]
    assert line.startswith("ppfctl: error: "), line
    assert "Traceback" not in line
    assert "usage:" not in line
    for name in names:
        assert name in line, f"{name!r} not named in {line!r}"


def _run(capsys, argv):
    """main(argv) -> (exit code, stdout, stderr)."""
    rc = main(argv)
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def _run_json(capsys, argv):
    """main(argv + ['--json']), checked to succeed quietly; the parsed object."""
    rc, out, err = _run(capsys, argv + ["--json"])
    assert rc == 0, err
    assert err == ""
    lines = out.strip().splitlines()
    assert len(lines) == 1, out
    return json.loads(lines[0])


# --------------------------------------------------------------------------
# Bad input: exit 2, one stderr line naming the culprit and the rule, nothing written
# --------------------------------------------------------------------------
POSITIVE = "is invalid: must be a finite number > 0"
BAD_SIMULATE = [
    # (extra argv, the value as the error line names it, the rule it states,
    #  pre-existing --out)
    pytest.param(["--speed", "abc"], ["--speed = 'abc'"], "is invalid: must be a number",
                 None, id="speed-abc"),
    pytest.param(["--speed", "-5"], ["--speed = '-5'"], POSITIVE, None, id="speed-negative"),
    pytest.param(["--speed", "nan"], ["--speed = 'nan'"], POSITIVE, None, id="speed-nan"),
    pytest.param(["--speed", "inf"], ["--speed = 'inf'"], POSITIVE, None, id="speed-inf"),
    pytest.param(["--duration", "0"], ["--duration = '0'"], POSITIVE, None, id="duration-0"),
    pytest.param(["--duration", "-1"], ["--duration = '-1'"], POSITIVE, None,
                 id="duration-negative"),
    pytest.param(["--seed", "-1"], ["--seed = '-1'"], "is invalid: must be an integer >= 0",
                 None, id="seed-negative"),
    pytest.param(["--seed", "1.5"], ["--seed = '1.5'"], "is invalid: must be an integer >= 0",
                 None, id="seed-float"),
    pytest.param(["--x0", "1,2"], ["--x0 = '1,2'"],
                 "is invalid: must be four finite numbers x1,x2,x3,x4", None, id="x0-short"),
    pytest.param(["--x0", "a,b,c,d"], ["--x0 = 'a,b,c,d'"],
                 "is invalid: must be four finite numbers x1,x2,x3,x4", None, id="x0-text"),
    pytest.param(["--x0", "nan,0,0,0"], ["--x0 = 'nan,0,0,0'"],
                 "is invalid: must be four finite numbers x1,x2,x3,x4", None, id="x0-nan"),
    pytest.param(["--set", "foo"], ["--set = 'foo'"], "is invalid: must be KEY=VALUE", None,
                 id="set-no-equals"),
    pytest.param(["--set", "plant.foo=1"], ["'plant.foo'"],
                 "unknown parameter 'plant.foo'; valid keys: plant.m_s, ", None,
                 id="set-unknown-key"),
    pytest.param(["--set", "plant.m_s=-1"], ["plant.m_s = -1.0"], "is invalid: must be > 0",
                 None, id="set-m_s-negative"),
    pytest.param(["--set", "plant.m_s=abc"], ["plant.m_s = 'abc'"],
                 "is invalid: must be of type float", None, id="set-m_s-text"),
    pytest.param(["--set", "controller.u2_form=xyz"], ["controller.u2_form = 'xyz'"],
                 "is invalid: must be one of 'eq16', 'remark4'", None, id="set-u2_form-choice"),
    pytest.param(["--set", "controller.ppf1.rho0=0.00001"], ["controller.ppf1.rho0 = 1e-05"],
                 "is invalid: must be >= rho_inf = 0.0001", None, id="set-rho0-below-rho_inf"),
    pytest.param(["--set", "road.n_z=-1"], ["road.n_z = -1.0"], "is invalid: must be >= 0",
                 None, id="set-n_z-negative"),
    pytest.param(["--controller", "xyz"], ["--controller"],
                 "controller = 'xyz' is invalid: must be one of 'passive', ", None,
                 id="controller-choice"),
    pytest.param(["--road", "xyz"], ["--road"], "invalid choice: 'xyz' (choose from 'random', ",
                 None, id="road-choice"),
    pytest.param(["--engine", "xyz"], ["--engine"],
                 "invalid choice: 'xyz' (choose from 'default', ", None, id="engine-choice"),
    pytest.param(["--method", "xyz"], ["--method"],
                 "invalid choice: 'xyz' (choose from 'auto', ", None, id="method-choice"),
    pytest.param(["--rtol", "0"], ["--rtol = '0'"], POSITIVE, None, id="rtol-0"),
    pytest.param(["--atol", "-1"], ["--atol = '-1'"], POSITIVE, None, id="atol-negative"),
    pytest.param(["--output-dt", "0"], ["--output-dt = '0'"], POSITIVE, None,
                 id="output-dt-0"),
    pytest.param(["--road", "file"], ["--road file"], "needs --road-file CSV", None,
                 id="road-file-missing-flag"),
    pytest.param(["--road", "file", "--road-file", "{missing}"], ["'{missing}'"],
                 "cannot be read: No such file or directory", None, id="road-file-not-found"),
    pytest.param(["--road", "file", "--road-file", "{unsorted}"],
                 ["'{unsorted}'", "road.t = 't[2] = 0.1 after 0.2'"],
                 "is invalid: must be strictly increasing", None, id="road-file-unsorted"),
    pytest.param(["--road", "file", "--road-file", "{nan}"],
                 ["'{nan}'", "road.zr = 'nan at row 1'"], "is invalid: must be finite", None,
                 id="road-file-nan"),
    pytest.param(["--road", "file", "--road-file", "{onerow}"],
                 ["'{onerow}'", "road.t = '1 rows'"], "is invalid: must be >= 2 rows", None,
                 id="road-file-one-row"),
    pytest.param(["--road-file", "x.csv", "--road", "random"], ["--road-file"],
                 "is only used with --road file, not --road random", None,
                 id="road-file-with-random"),
    pytest.param(["--seed", "3", "--road", "bump"], ["--seed"],
                 "is only used with --road random, not --road bump", None, id="seed-with-bump"),
    pytest.param(["--duration", "0.1"], ["--out = '{tmp}"],
                 "is invalid: it exists and is not a folder", "file", id="out-is-a-file"),
    pytest.param(["--method", "rk4", "--duration", "0.1"], ["--method rk4"],
                 "needs --step S (a fixed step size)", None, id="method-rk4-no-step"),
    pytest.param(["--step", "0"], ["--step = '0'"], POSITIVE, None, id="step-0"),
]


@pytest.mark.parametrize("extra, names, rule, out_pre", BAD_SIMULATE)
def test_simulate_bad_input(capsys, tmp_path, monkeypatch, extra, names, rule, out_pre):
    """An invalid simulate value: exit 2, one error line naming the value and
    the rule, no output."""
    monkeypatch.chdir(tmp_path)
    files = _bad_road_files(tmp_path)
    out = tmp_path / "out"
    if out_pre == "file":
        out.write_text("keep me\n")
    before = _listing(tmp_path)
    argv = ["simulate"] + [a.format(**files) for a in extra] + ["--out", str(out)]
    rc, stdout, stderr = _run(capsys, argv)
    assert rc == 2
    _assert_one_line_error(stderr, [n.format(tmp=tmp_path, **files) for n in names] + [rule])
    assert stdout == ""
    if out_pre == "file":
        assert out.is_file()
        assert out.read_text() == "keep me\n"
    else:
        assert not out.exists()
    assert _listing(tmp_path) == before


@pytest.mark.parametrize("extra, names, rule", [
    pytest.param(["table9"], ["target 'table9'"], "is invalid: must be one of table3, ",
                 id="unknown-target"),
    pytest.param(["table3", "--seeds", "0"], ["--seeds = 0"], "is invalid: must be >= 1",
                 id="seeds-0"),
    pytest.param(["table3", "--duration", "-1"], ["--duration = '-1'"], POSITIVE,
                 id="duration-negative"),
])
def test_reproduce_bad_input(capsys, tmp_path, monkeypatch, extra, names, rule):
    """An invalid reproduce value: exit 2, one error line naming the value and
    the rule, no output."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, ["reproduce"] + extra + ["--out", str(out)])
    assert rc == 2
    _assert_one_line_error(stderr, names + [rule])
    assert stdout == ""
    assert not out.exists()
    assert _listing(tmp_path) == []


# --------------------------------------------------------------------------
# Good paths
# --------------------------------------------------------------------------
def test_simulate_passive_json(capsys):
    """Passive --json: one object with the summary keys, complete, no force."""
    s = _run_json(capsys, ["simulate", "--controller", "passive", "--duration", "0.5"])
    for key in SUMMARY_KEYS:
        assert key in s, key
    assert s["completed"] is True
    assert s["t_end"] == pytest.approx(0.5, abs=1e-12)
    assert s["funnel_breach"] is None
    assert s["rms_force"] == 0
    assert s["max_force"] == 0
    assert math.isfinite(s["rms_acc"]) and s["rms_acc"] > 0
    for key in ("engine_time_s", "engine_cpu_time_s", "compile_time_s", "startup_time_s"):
        assert s[key] >= 0, key


def test_simulate_proposed_bump_breach(capsys):
    """Proposed on the bump: Theorem 1's xi2(0) fails; a result, exit 0."""
    s = _run_json(capsys, ["simulate", "--controller", "proposed", "--road", "bump",
                           "--duration", "0.5"])
    assert s["completed"] is False
    assert s["funnel_breach"] == {"signal": "xi2", "time": 0.0}


def test_simulate_out_files(capsys, tmp_path):
    """--out DIR writes timeseries.csv, run.png and summary.json."""
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, ["simulate", "--controller", "passive",
                                       "--duration", "1", "--out", str(out)])
    assert rc == 0, stderr
    assert stdout != ""          # the human-readable summary
    lines = (out / "timeseries.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[0] == "t"
    assert "zs_ddot" in header
    assert len(lines) - 1 == 1001
    assert all(len(r.split(",")) == len(header) for r in lines[1:])
    png = (out / "run.png").read_bytes()
    assert len(png) > 100
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is True
    assert summary["t_end"] == pytest.approx(1.0, abs=1e-12)


def test_simulate_set_changes_result(capsys):
    """--set plant.m_s=250 changes rms_acc from the default 240 kg."""
    argv = ["simulate", "--controller", "passive", "--duration", "0.5"]
    default = _run_json(capsys, argv)
    heavier = _run_json(capsys, argv + ["--set", "plant.m_s=250"])
    assert heavier["rms_acc"] != pytest.approx(default["rms_acc"], rel=1e-6)


def test_simulate_seed(capsys):
    """Different seeds give different roads; the same seed is reproducible."""
    argv = ["simulate", "--controller", "passive", "--duration", "0.5", "--seed"]
    s1 = _run_json(capsys, argv + ["1"])
    s2 = _run_json(capsys, argv + ["2"])
    s1_again = _run_json(capsys, argv + ["1"])
    assert s1["rms_acc"] != pytest.approx(s2["rms_acc"], rel=1e-6)
    strip = lambda s: {k: v for k, v in s.items() if not k.endswith("time_s")}  # noqa: E731
    assert strip(s1) == strip(s1_again)
    assert strip(s1) != strip(s2)


def test_simulate_road_file(capsys, tmp_path):
    """--road file with a t,zr CSV runs over the file's span."""
    path = tmp_path / "sine.csv"
    rows = ["t,zr"] + [f"{k / 1000:.3f},{0.01 * math.sin(2 * math.pi * k / 1000):.9g}"
                       for k in range(2001)]
    path.write_text("\n".join(rows) + "\n")
    s = _run_json(capsys, ["simulate", "--controller", "passive", "--road", "file",
                           "--road-file", str(path)])
    assert s["completed"] is True
    assert s["t_end"] == pytest.approx(2.0, abs=1e-9)
    assert s["rms_acc"] > 0


def test_simulate_disturbance(capsys):
    """--disturbance raises the passive rms_acc > 3x (Table 5 vs Table 3).

    2 s rather than 1 s: the ratio is 3.3 at 1 s and 4.3 at 2 s (seed 0).
    """
    argv = ["simulate", "--controller", "passive", "--duration", "2"]
    plain = _run_json(capsys, argv)
    disturbed = _run_json(capsys, argv + ["--disturbance"])
    assert disturbed["rms_acc"] > 3 * plain["rms_acc"]


def test_reproduce_table3_json(capsys, tmp_path):
    """reproduce table3 --json: 12 side-by-side rows (passive, FAC, proposed at
    four speeds) and report.md."""
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, ["reproduce", "table3", "--seeds", "1",
                                       "--duration", "2", "--out", str(out), "--json"])
    assert rc == 0, stderr
    tables = json.loads(stdout)
    assert list(tables) == ["table3", "compile_time_s", "conclusion"]
    rows = tables["table3"]
    assert [r["controller"] for r in rows] == ["passive"] * 4 + ["fac"] * 4 + ["proposed"] * 4
    for row in rows:
        for key in ROW_KEYS:
            assert key in row, key
        assert row["ours"] > 0
        assert row["status"] in ("match", "explained", "unexplained")
        if row["status"] == "explained":
            assert row["reason"], row
    assert len({row["speed_kmh"] for row in rows}) == 4
    report = out / "report.md"
    assert report.is_file()
    assert "table3" in report.read_text()


def test_console_script_json(tmp_path):
    """The installed ``ppfctl`` script prints one JSON object."""
    exe = shutil.which("ppfctl")
    assert exe is not None, "console script 'ppfctl' is not on PATH"
    proc = subprocess.run([exe, "simulate", "--controller", "passive",
                           "--duration", "0.5", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)
    for key in SUMMARY_KEYS:
        assert key in s, key
    assert s["completed"] is True
    assert s["t_end"] == pytest.approx(0.5, abs=1e-12)
    assert list(tmp_path.iterdir()) == []


def test_installed_package_reproduces(tmp_path):
    """``ppfctl reproduce`` from the installed package (run outside the source
    tree, so the package data must have been installed with it)."""
    exe = shutil.which("ppfctl")
    assert exe is not None, "console script 'ppfctl' is not on PATH"
    out = tmp_path / "rep"
    proc = subprocess.run([exe, "reproduce", "table3", "--seeds", "1", "--duration",
                           "0.5", "--out", str(out), "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)["table3"]
    assert [r["paper"] for r in rows[:4]] == [0.116, 0.164, 0.2009, 0.2593]
    assert (out / "report.md").is_file()
