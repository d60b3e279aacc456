"""``ppfctl prove`` end to end: --json structure, --errata FILE and the exit status.

Exit status contract: 0 when every claim is decided (proved, refuted or
numeric), 4 (``ppfctl.cli.prove.PROVE_UNDECIDED``) when any claim is undecided,
2 for invalid arguments.
"""
import json

from ppfctl.cli.app import main
from ppfctl.cli.prove import PROVE_UNDECIDED
from ppfctl.analysis.symbolic import CLAIMS, STATUSES
from ppfctl.analysis.symbolic.core import Spec, Verdict


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_json_structure_and_errata_file(tmp_path, capsys):
    page = tmp_path / "errata.md"
    rc, out, err = _run(capsys, ["prove", "--json", "--errata", str(page)])
    assert rc == 0, err
    doc = json.loads(out)
    assert set(doc) == {"claims", "counts", "undecided"}
    assert [c["id"] for c in doc["claims"]] == list(CLAIMS)
    for c in doc["claims"]:
        assert set(c) == {"id", "equation", "statement", "status", "evidence", "action"}
        assert c["status"] in STATUSES
    assert doc["undecided"] == []
    assert sum(doc["counts"].values()) == len(CLAIMS)
    text = page.read_text()
    assert text.startswith("# Errata")
    for c in doc["claims"]:
        assert f"## {c['id']}: {c['status']}" in text


def test_undecided_claim_gives_exit_4(monkeypatch, capsys):
    """A claim whose check cannot decide makes prove exit with PROVE_UNDECIDED."""
    from ppfctl.analysis import symbolic

    def undecided(_):
        return Verdict("undecided", "forced for the test")

    spec = CLAIMS["eq24"]
    only = {"eq24": Spec(spec.id, spec.equation, spec.text, spec.action, spec.statement,
                         undecided, spec.mutate),
            "eq37": CLAIMS["eq37"]}
    monkeypatch.setattr(symbolic, "CLAIMS", only)
    rc, out, err = _run(capsys, ["prove", "--json"])
    assert rc == PROVE_UNDECIDED == 4
    doc = json.loads(out)
    assert doc["undecided"] == ["eq24"]
    assert doc["counts"]["undecided"] == 1
    assert "undecided claims: eq24" in err


def test_all_decided_gives_exit_0_in_text_mode(monkeypatch, capsys):
    from ppfctl.analysis import symbolic

    monkeypatch.setattr(symbolic, "CLAIMS", {"eq37": CLAIMS["eq37"]})
    rc, out, err = _run(capsys, ["prove"])
    assert rc == 0 and err == ""
    assert out.splitlines()[0].startswith("eq37")
    assert "1 proved" in out.splitlines()[-1]


def test_errata_folder_must_exist(tmp_path, capsys):
    rc, out, err = _run(capsys, ["prove", "--errata", str(tmp_path / "missing" / "e.md")])
    assert rc == 2
    assert "--errata" in err and out == ""
