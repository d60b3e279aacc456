"""The product cites only what users get: no private notes, issue numbers or machine paths.

Every reading and its evidence stands on the docs' readings and errata pages
(``docs/readings.md``, ``docs/errata.md``); code, docs, shipped data, examples
and tests refer to those pages.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: What users never get: the notes the project started from, tracker issues,
#: and folders of the machine a command ran on.
FORBIDDEN = {
    "private notes": re.compile(r"\bNOTES(\.md| \d)"),
    "issue": re.compile(r"\b[Ii]ssues? \d|\w issue's\b|\b(docs|reproduction|speed) issue\b"),
    "machine path": re.compile(r"(?<![\w.])/(tmp|work|home|root|Users)/|\.\./shared/"),
}


def product_files() -> list[Path]:
    out = []
    for pattern in ("ppfctl/**/*.py", "ppfctl/data/*.json", "docs/**/*.md", "docs/**/*.rst",
                    "docs/conf.py", "docs/_ext/*.py", "examples/*.py", "tests/*.py",
                    "benchmarks/*.py", "benchmarks/*.md",
                    "README.md", "setup.cfg"):
        out += [p for p in ROOT.glob(pattern)
                if not {"_build", "auto_examples", "api"} & set(p.relative_to(ROOT).parts[:2])]
    return sorted(set(out) - {Path(__file__).resolve()})


def test_product_files_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in product_files()}
    assert {"ppfctl/params/model.py", "docs/readings.md", "ppfctl/data/tuned_random.json",
            "README.md"} <= names


@pytest.mark.parametrize("what", sorted(FORBIDDEN))
def test_no_citation_of_what_users_do_not_have(what):
    hits = [f"{p.relative_to(ROOT)}:{n}: {line.strip()[:100]}"
            for p in product_files()
            for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if FORBIDDEN[what].search(line)]
    assert not hits, f"{what}:\n" + "\n".join(hits)
