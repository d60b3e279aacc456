"""Verification of Theorem 1's conditions on trajectories with known violations."""
import numpy as np
import pytest

import ppfctl
from ppfctl.params.scenario import paper_scenario
from ppfctl.analysis.verify import initial_conditions, local_stability, verify


@pytest.fixture(scope="module")
def run():
    return ppfctl.simulate("random", "proposed", duration=1.0)


def _inject(result, label, k, value):
    result.outputs[result.output_labels.index(label), k] = value


def test_clean_run_passes_funnels(run):
    rep = verify(run, stability=False)
    for i in (1, 2, 3):
        assert rep.condition(f"funnel{i}").holds
    assert rep.condition("tyre_load").holds
    assert rep.condition("deflection").holds
    assert rep.condition("completed").holds


@pytest.mark.parametrize("label, value, cid", [
    ("xi1", 1.2, "funnel1"),
    ("xi2", -1.5, "funnel2"),
    ("xi3", 1.01, "funnel3"),
    ("tyre_load_ratio", -1.3, "tyre_load"),
    ("z1", 0.25, "deflection"),
])
def test_each_violation_caught_at_its_time(run, label, value, cid):
    """A value beyond its limit at sample 500 is found, with t = 0.5 s."""
    r = ppfctl.simulate("random", "proposed", duration=1.0)
    _inject(r, label, 500, value)
    c = verify(r, stability=False).condition(cid)
    assert not c.holds
    assert c.time == pytest.approx(0.5)
    assert c.margin < 0


def test_u_dominates_violation_time():
    r = ppfctl.simulate("random", "proposed", duration=1.0)
    _inject(r, "u", 300, 0.0)
    _inject(r, "u1", 300, 5.0)
    _inject(r, "u2", 300, 5.0)
    c = verify(r, stability=False).condition("u_dominates")
    assert not c.holds and c.time == pytest.approx(0.3) and c.worst == pytest.approx(-10.0)


@pytest.mark.parametrize("name, holds", [
    ("random", [True, True, True]),
    ("bump", [True, False, False]),
    ("sine", [True, False, False]),
])
def test_initial_conditions_of_the_paper(name, holds):
    """docs/readings.md, findings: the bump and sine sets fail Theorem 1 at step 2 (xi2(0) = 1.22)."""
    rows = initial_conditions(paper_scenario(name))
    assert [r["holds"] for r in rows] == holds
    if name != "random":
        assert rows[1]["rhs"] == pytest.approx(3 * np.log(1.0008 * 1.2 / (0.7992 * 1.0)),
                                               rel=1e-3)


def test_local_stability_finds_unstable_wheel_hop():
    """The printed random-road set: a 13.8 Hz mode with positive real part."""
    c = local_stability("proposed", paper_scenario("random"))
    assert not c.holds
    assert 0.5 < c.worst < 1.5
    assert "13.8 Hz" in c.detail
    assert local_stability("passive", paper_scenario("random")).holds


def test_cli_verify_refuses_failing_initial_condition(capsys):
    from ppfctl.cli.app import main
    assert main(["verify", "--scenario", "bump"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "step 2" in err[0] and "--force" in err[0]
