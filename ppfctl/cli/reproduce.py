"""``ppfctl reproduce``: Sec. 4 regenerated side by side with the paper.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from ..studies.reproduce import TARGETS
from .args import UsageError, _out_dir, _params, _params_arg, _positive_float

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``reproduce`` subcommand's parser, added to `sub`."""
    r = sub.add_parser("reproduce", help="regenerate Sec. 4 side by side with the paper")
    r.add_argument("targets", nargs="*", default=["all"], metavar="TARGET",
                   help="any of " + ", ".join(TARGETS) + " or all")
    r.add_argument("--out", default="ppfctl-reproduction", metavar="DIR")
    r.add_argument("--json", action="store_true", help="print the tables as JSON")
    r.add_argument("--seeds", type=int, default=10, metavar="N",
                   help="seeds for the seed-to-seed spread (default 10; 1 to skip)")
    r.add_argument("--duration", type=_positive_float("--duration"), metavar="S",
                   help="horizon of every run (default: the paper's)")
    r.add_argument("--docs", metavar="DIR",
                   help="also write DIR/reproducibility.md and its figures (the docs page)")
    r.add_argument("--workers", type=int, metavar="N",
                   help="processes the runs are simulated on (default: all cores; 1: "
                        "one after another in this process; the same numbers either way)")
    _params_arg(r)
    return r


def run(args) -> int:
    from tqdm import tqdm

    from ..studies.reproduce.report import plan, reproduce

    targets = list(args.targets)
    unknown = [t for t in targets if t not in TARGETS + ("all",)]
    if unknown:
        raise UsageError(f"target {unknown[0]!r} is invalid: must be one of "
                         + ", ".join(TARGETS + ("all",)))
    if "all" in targets or not targets:
        targets = list(TARGETS)
    if args.seeds < 1:
        raise UsageError(f"--seeds = {args.seeds} is invalid: must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    params = _params(args)
    out = _out_dir(args.out)
    docs = _out_dir(args.docs) if args.docs else None
    bar = tqdm(total=plan(targets, args.seeds, bool(params)), desc="reproduce", unit="step",
               file=sys.stderr, disable=args.json and not sys.stderr.isatty())
    results = reproduce(targets, out, seeds=args.seeds, duration=args.duration,
                        progress=lambda: bar.update(1), docs_dir=docs, params=params,
                        workers=args.workers)
    bar.close()
    path = os.path.join(out, "report.md")
    if args.json:
        print(json.dumps(results, default=float))
    else:
        with open(path) as fh:
            print(fh.read())
        print(f"written: {path}")
    return 0
