"""Every claim's status is pinned, and every check can fail.

``test_mutation_flips_verdict`` feeds each claim's check a mutated statement (a
sign flipped, a term dropped, a factor changed) and expects the opposite
verdict: a check that cannot fail would pass it unchanged.
"""
import numpy as np
import pytest
import sympy as sp

from ppfctl.analysis.bounds import lemma1_bound
from ppfctl.analysis.symbolic import (CLAIMS, STATUSES, check_claim, check_claims,
                                      errata_markdown, summary_counts, tyre_load_bound)
from ppfctl.analysis.symbolic.units import DimensionMismatch, dimension, kg, m, s

EXPECTED = {
    "eq11": "proved", "eq12": "refuted", "eq12_barrier": "proved", "eq24": "proved",
    "remark1": "proved", "invariant_point": "proved", "eq32": "proved", "eq37": "proved",
    "eq3": "proved", "eq19": "proved", "eq20": "proved", "eq21": "proved", "eq25": "proved",
    "eq27": "proved", "eq28_step": "refuted", "eq28_algebra": "proved", "eq16": "refuted",
    "remark4": "refuted", "eq28_Q2": "refuted", "eq30": "proved", "eq31": "refuted",
    "eq33": "refuted", "eq34_young": "proved", "eq34_last": "refuted",
    "eq34_scale": "refuted", "eq35": "proved", "eq35_state": "proved", "eq36": "refuted",
    "eq36_road": "refuted",
    "eq33_35": "numeric",
    "eq41": "refuted", "eq41_result": "refuted", "eq48": "refuted", "eq43": "proved",
    "eq44": "proved", "eq49": "refuted", "eq50": "refuted", "eq51": "refuted",
    "eq51_cond3": "refuted", "eq51_feasible": "refuted", "eq52": "proved",
    "eq53": "refuted", "eq53_k3": "proved", "eq54": "refuted",
    "A2_A4": "refuted", "eq7_h1": "proved", "A1": "refuted", "lemma1_vartheta": "proved",
    "lemma1": "numeric", "theorem1_ic_random": "proved", "theorem1_ic_bump": "refuted",
    "theorem1_ic_sine": "refuted",
    "units_eq16": "proved", "units_eq28": "refuted", "units_u_dominates": "refuted",
    "units_eq31": "proved", "units_eq36": "refuted", "units_lemma1": "refuted",
    "units_eq6": "refuted", "units_A1": "refuted", "units_eq53": "refuted",
    "units_eq38": "refuted", "units_eq54": "refuted", "units_eq34": "refuted",
    "units_eq50": "refuted",
    "ppfh2_barrier": "proved", "ppfh2_cancel": "proved", "ppfh2_step1": "proved",
    "ppfh2_step2": "proved", "ppfh2_bound": "proved",
}


@pytest.fixture(scope="module")
def claims():
    return {c.id: c for c in check_claims()}


def test_every_claim_decided_and_pinned(claims):
    assert {k: c.status for k, c in claims.items()} == EXPECTED
    for c in claims.values():
        assert c.statement and c.evidence and c.action and c.equation


@pytest.mark.parametrize("cid", list(CLAIMS))
def test_mutation_flips_verdict(cid, claims):
    spec = CLAIMS[cid]
    mutated = spec.run(spec.mutate(spec.statement()))
    assert mutated.status != "undecided", mutated.evidence
    assert mutated.verdict != claims[cid].verdict, mutated.evidence


def test_numeric_claims_fail_for_the_paper(claims):
    assert not claims["eq33_35"].data["holds"]
    assert not claims["lemma1"].data["holds"]


@pytest.mark.parametrize("cid, key", [("eq33_35", "w_bar"), ("lemma1", "max_zu_ddot")])
def test_numeric_claim_with_a_failed_run_is_undecided(cid, key):
    spec = CLAIMS[cid]
    assert spec.run({**spec.statement(), key: float("nan")}).status == "undecided"


def test_a_raising_check_is_undecided():
    spec = CLAIMS["eq24"]
    assert spec.run(object()).status == "undecided"


def test_identity_undecided_is_possible(monkeypatch):
    """When simplify fails and every probe is 0, the status is 'undecided', not 'proved'."""
    from ppfctl.analysis.symbolic import core
    monkeypatch.setattr(core.sp, "simplify", lambda e: sp.Symbol("opaque_zero"))
    monkeypatch.setattr(core, "probe", lambda e: [({}, 0.0)])
    assert core.identity(sp.Symbol("x"), sp.Symbol("x")).status == "undecided"


def test_eq37_numeric_witness(claims):
    assert claims["eq37"].data["min_gap"] >= -1e-9


def test_fac_sign_fix(claims):
    """Eq. (39) as printed leaves a cross term; the corrected sign cancels it."""
    assert "w_tilde" in claims["eq41"].data["printed"]
    assert "w_tilde" not in claims["eq41"].data["corrected"]


def test_tyre_bound_lyapunov_solution():
    """A^T P + P A = -Q solved two ways; the valid step is invariant to the scale of Q."""
    b = tyre_load_bound(w_bar=1.0)
    A, P = b["A"], b["P"]
    np.testing.assert_allclose(A.T @ P + P @ A, -np.eye(2), atol=1e-8)
    assert b["P_symbolic_matches"] and b["hurwitz"] and b["P_positive"] and b["ell"] > 0
    b10 = tyre_load_bound(w_bar=1.0, Q=10 * np.eye(2))
    np.testing.assert_allclose(b10["x_bound"], b["x_bound"], rtol=1e-6)
    p1 = tyre_load_bound(w_bar=1.0, step="printed")
    p10 = tyre_load_bound(w_bar=1.0, Q=10 * np.eye(2), step="printed")
    assert p10["x_bound"] < p1["x_bound"]


def test_tyre_bound_rejects_unknown_step():
    with pytest.raises(ValueError, match="step"):
        tyre_load_bound(step="paper")


def test_tyre_guarantee_fails_for_the_paper(claims):
    d = claims["eq33_35"].data
    assert d["force_bound"] > d["weight"] > d["peak_tyre_force"]
    assert d["road_term"] > d["weight"]


def test_lemma1_constants():
    """Table 2: vartheta = (L1+L2)/(2 L1 L2) = 7.5, zeta = mu1 kv / M^2."""
    lb = lemma1_bound()
    assert lb["vartheta"] == pytest.approx(7.5)
    assert lb["zeta"] == pytest.approx(1.0 * 250 / 240 ** 2)
    assert lb["delta"] < 1e-3


def test_dimension_walker():
    x, v, F = sp.symbols("x v F")
    units = {x: m, v: m / s, F: kg * m / s ** 2}
    assert dimension(x * v, units) == m ** 2 / s
    with pytest.raises(DimensionMismatch, match="combined"):
        dimension(x + v, units)
    issues = []
    dimension(x + v + F, units, issues)
    assert len(issues) == 2


def test_check_claim_unknown_id():
    with pytest.raises(ValueError, match="no_such"):
        check_claim("no_such")


def test_errata_page_lists_every_claim(claims):
    page = errata_markdown(list(claims.values()))
    counts = summary_counts(list(claims.values()))
    assert set(counts) == set(STATUSES)
    assert f"{len(claims)} claims: " in page
    for cid, status in EXPECTED.items():
        assert f"## {cid}: {status}" in page
        assert f"| {cid} |" in page
    row = [line for line in page.splitlines() if line.startswith("| eq37 |")][0]
    assert row.count(" | ") == 4  # the statement's |...| bars are escaped


def test_committed_errata_page_and_readme_agree_with_the_output(claims):
    """docs/errata.md is the generator's output; the README states the same counts."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    page = (root / "docs" / "errata.md").read_text()
    assert page == errata_markdown(list(claims.values())), \
        "regenerate with: ppfctl prove --errata docs/errata.md"
    counts = summary_counts(list(claims.values()))
    readme = " ".join((root / "README.md").read_text().split())
    assert f"checks {len(claims)} claims" in readme
    assert (f"{counts['proved']} proved, {counts['refuted']} refuted, {counts['numeric']} "
            f"numeric, {counts['undecided']} undecided") in readme
