"""The passive columns of Tables 3 and 5 are reproduced (NOTES 1-3)."""
import pytest

from ppfctl.experiments import compare, paper_values, passive_table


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
    are sqrt(2), sqrt(3), sqrt(5) (NOTES 2); so are ours, to 1 %."""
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
    from ppfctl.experiments import READINGS, readings_table
    rows = readings_table(READINGS[:2], duration=0.3)
    assert len(rows) == 8
    for r in rows:
        assert r["status"] in ("match", "explained", "unexplained")
        assert r["max_real_eig"] == r["max_real_eig"]
    base = [r for r in rows if r["reading"] == "baseline"]
    assert all(r["max_real_eig"] > 0 for r in base)  # the unstable wheel-hop mode
