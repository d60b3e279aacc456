"""``ppfctl frontier``: every controller on the same random roads against the
analytic frontier (:mod:`ppfctl.studies.frontier`): figures, table and the docs
page *How good is it?*, resumable.
"""
from __future__ import annotations

import argparse
import os
import sys

from ..studies.frontier import DEFAULT_CONTROLLERS, DEFAULT_SEEDS, DEFAULT_SPEEDS, FRONT_FLAGS
from .args import (UsageError, _batch_args, _check_file_folder, _check_scheduler, _flagged,
                   _positive_float)

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``frontier`` subcommand's parser, added to `sub`."""
    f = sub.add_parser("frontier", help="every controller on the same random roads against "
                       "the analytic frontier: figures, table, docs page (resumable)")
    f.add_argument("--speeds", default=",".join(f"{v:g}" for v in DEFAULT_SPEEDS),
                   metavar="LIST", help="speeds [km/h] (default %(default)s)")
    f.add_argument("--seeds", default=f"{DEFAULT_SEEDS[0]}:{DEFAULT_SEEDS[-1]}",
                   metavar="RANGE", help="random-road seeds, the same for every controller "
                   "(default %(default)s)")
    f.add_argument("--duration", type=_positive_float("--duration"), default=50.0,
                   metavar="S", help="horizon of every run (default 50 s)")
    f.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS), metavar="LIST",
                   help="comma-separated NAME[@PRESET]: a registered controller or "
                   "module:attr, @PRESET a parameter set as --params takes it (paper, tuned "
                   "or a params.json) or a shipped set of that controller (ppf-h2@ppfh2), "
                   "e.g. proposed@tuned; passive is always run "
                   "(default %(default)s)")
    f.add_argument("--front-points", type=int, metavar="N",
                   help="LQR tyre-load weights of the frontier's sweep (default 25)")
    f.add_argument("--front-deflection-limit", type=_positive_float("--front-deflection-limit"),
                   metavar="M", help="largest RMS deflection of a frontier design "
                   "(default z_max/3)")
    f.add_argument("--front-force-limit", type=_positive_float("--front-force-limit"),
                   metavar="N", help="largest RMS force of a frontier design (default m_s g/4)")
    f.add_argument("--front-measured", choices=("plant", "full"),
                   help="states the frontier's LQR feeds back: plant (x1..x4, default) or "
                   "full (also the road height: a bound, not realisable)")
    f.add_argument("--front-noise", choices=("held", "white"),
                   help="road noise of the frontier's covariance: held (the simulation's, "
                   "default) or white")
    f.add_argument("--docs", metavar="PAGE", help="also write the docs page 'How good is "
                   "it?' there (e.g. docs/frontier.md) and its figures beside it")
    _batch_args(f)
    return f


def run(args) -> int:
    from ..studies.frontier.plan import FrontierStudy
    from ..studies.frontier.run import run_study
    from ..studies.sweep import parse_range

    speeds = parse_range(args.speeds, "--speeds")
    seeds = parse_range(args.seeds, "--seeds", integer=True)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    if args.front_points is not None and args.front_points < 2:
        raise UsageError(f"--front-points = {args.front_points} is invalid: must be >= 2")
    if args.docs:
        _check_file_folder("--docs", args.docs)
    front = {k: getattr(args, "front_" + flag[len("--front-"):].replace("-", "_"))
             for k, flag in FRONT_FLAGS.items()}
    try:
        study = FrontierStudy(
            controllers=tuple(c for c in args.controllers.split(",") if c.strip()),
            speeds_kmh=speeds, seeds=seeds, duration=args.duration,
            front={k: v for k, v in front.items() if v is not None})
    except ValueError as exc:
        raise _flagged(exc, (("--controllers", "controller"), ("--speeds", "speed"),
                             ("--seeds", "seed"))) from None
    _check_scheduler(args)
    try:
        res = run_study(study, args.out, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, docs=args.docs)
    except KeyboardInterrupt:
        print("ppfctl: interrupted; finished runs are in "
              f"{os.path.join(args.out, 'results.csv')}: run the same command to resume",
              file=sys.stderr)
        return 130
    with open(res["files"]["table.md"]) as fh:
        print(fh.read())
    print("written: " + ", ".join(res["files"].values()))
    return 0
