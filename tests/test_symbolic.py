"""Each claim's status is pinned: a claim that flips is a regression."""
import numpy as np
import pytest

from ppfctl.symbolic import check_claims, lemma1_bound, tyre_load_bound

EXPECTED = {
    "eq19": "proved", "eq20": "proved", "eq21": "proved",
    "eq12": "refuted", "eq24": "proved", "remark1": "proved",
    "eq25": "proved", "eq28": "refuted", "eq31": "refuted",
    "eq37": "proved", "eq41": "refuted", "eq48": "refuted", "eq51": "refuted",
    "eq53": "refuted", "eq36": "refuted", "A1": "refuted", "eq16": "refuted",
    "eq33_35": "numeric", "lemma1": "numeric",
}


@pytest.fixture(scope="module")
def claims():
    return {c.id: c for c in check_claims()}


def test_every_claim_decided_and_pinned(claims):
    assert {k: c.status for k, c in claims.items()} == EXPECTED
    for c in claims.values():
        assert c.statement and c.evidence


def test_eq37_numeric_witness(claims):
    """The dense second witness of eq. (37) finds no violation."""
    assert claims["eq37"].data["min_gap"] >= -1e-12


def test_fac_sign_fix(claims):
    """Eq. (39) as printed leaves a cross term; the corrected sign cancels it."""
    assert "w_tilde" in claims["eq41"].data["printed"]
    assert "w_tilde" not in claims["eq41"].data["corrected"]


def test_tyre_bound_lyapunov_solution():
    """A^T P + P A = -Q solved two ways; the bound exceeds the weight by far."""
    b = tyre_load_bound(w_bar=1.0)
    A, P = b["A"], b["P"]
    np.testing.assert_allclose(A.T @ P + P @ A, -np.eye(2), atol=1e-8)
    assert b["P_symbolic_matches"] and b["hurwitz"] and b["P_positive"]
    assert b["ell"] > 0


def test_tyre_guarantee_fails_for_the_paper(claims):
    d = claims["eq33_35"].data
    assert d["force_bound"] > d["weight"] > d["peak_tyre_force"]
    assert not d["holds"]


def test_lemma1_constants():
    """Table 2: vartheta = (L1+L2)/(2 L1 L2) = 7.5, zeta = mu1 kv / M^2."""
    lb = lemma1_bound()
    assert lb["vartheta"] == pytest.approx(7.5)
    assert lb["zeta"] == pytest.approx(1.0 * 250 / 240 ** 2)
    assert lb["delta"] < 1e-3


def test_errata_page_lists_every_claim(claims):
    from ppfctl.symbolic import errata_markdown
    page = errata_markdown(list(claims.values()))
    for cid, status in EXPECTED.items():
        assert f"## {cid} ({status})" in page
    table = [line for line in page.splitlines() if line.startswith("| eq37 ")][0]
    assert table.count(" | ") == 2  # the statement's |...| bars are escaped
