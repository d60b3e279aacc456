"""``ppfctl prove``: the paper's claims checked with SymPy, and the docs' errata page.

Exits with 0 when every claim is decided and with :data:`PROVE_UNDECIDED`
(4) when a claim's check could not decide it.
"""
from __future__ import annotations

import argparse
import json
import sys

from .args import _check_file_folder

__all__ = ["add_parser", "run", "PROVE_UNDECIDED"]


#: Exit status of ``ppfctl prove`` when some claim's check could not decide it.
PROVE_UNDECIDED = 4


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``prove`` subcommand's parser, added to `sub`."""
    pr = sub.add_parser("prove", help="check the paper's claims with SymPy (exit 0: every "
                        "claim decided, 4: some claim undecided)")
    pr.add_argument("--json", action="store_true",
                    help="print {claims: [{id, equation, statement, status, evidence, "
                    "action}], counts: {status: n}, undecided: [id]}")
    pr.add_argument("--errata", metavar="FILE",
                    help="also write the docs' errata page (Markdown) to FILE")
    return pr


def run(args) -> int:
    from ..analysis.symbolic import check_claims, errata_markdown, summary_counts

    if args.errata:
        _check_file_folder("--errata", args.errata)
    claims = check_claims()
    undecided = [c.id for c in claims if c.status == "undecided"]
    if args.errata:
        with open(args.errata, "w") as fh:
            fh.write(errata_markdown(claims))
    if args.json:
        print(json.dumps({"claims": [c.as_dict() for c in claims],
                          "counts": summary_counts(claims), "undecided": undecided}))
    else:
        for c in claims:
            print(f"{c.id:18s} {c.status:9s} {c.equation}: {c.statement}")
            print(f"{'':29s}{c.evidence}")
        print(", ".join(f"{n} {st}" for st, n in summary_counts(claims).items()))
    if undecided:
        print(f"ppfctl: undecided claims: {', '.join(undecided)}", file=sys.stderr)
        return PROVE_UNDECIDED
    return 0
