"""``ppfctl sweep``: a resumable grid of runs, one CSV row each.
"""
from __future__ import annotations

import argparse
import os
import sys

from .args import (UsageError, _batch_args, _check_scheduler, _controller_arg, _flagged,
                   _positive_float, controller_help)

__all__ = ["add_parser", "run"]


def _grid_from(args):
    from ..studies.sweep import SweepGrid, parse_range

    params = []
    for text in args.param:
        key, sep, rng = text.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--param = {text!r} is invalid: must be KEY=RANGE")
        params.append((key.strip(), parse_range(rng, f"--param {key.strip()}")))
    names = [c.strip() for c in args.controller.split(",") if c.strip()]
    try:  # a user's module:attr is loaded and registered; SweepGrid checks the names
        controllers = tuple(_controller_arg(c).name if ":" in c else c for c in names)
    except argparse.ArgumentTypeError as exc:
        raise UsageError(f"--controller: {exc}") from None
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    seeds = parse_range(args.seeds, "--seeds", integer=True)
    if args.scenario != "random" and args.seeds == "0":
        seeds = (0,)
    try:
        return SweepGrid(controllers=controllers,
                         speeds_kmh=parse_range(args.speeds, "--speeds"),
                         seeds=seeds, params=tuple(params), scenario=args.scenario,
                         duration=args.duration, disturbance=args.disturbance,
                         output_dt=args.output_dt)
    except ValueError as exc:
        raise _flagged(exc, (("--controller", "controller ="), ("--speeds", "speed ="),
                             ("--seeds", "seed"))) from None


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``sweep`` subcommand's parser, added to `sub`."""
    w = sub.add_parser("sweep", help="run a resumable grid of runs, one CSV row each")
    w.add_argument("--param", action="append", default=[], metavar="KEY=RANGE",
                   help="swept parameter, inclusive start:stop:step or a,b,c, e.g. "
                        "plant.m_s=210:270:10 (repeatable)")
    w.add_argument("--speeds", default="100", metavar="LIST",
                   help="speeds [km/h], e.g. 20,40,60,100 or 20:100:20")
    w.add_argument("--seeds", default="0", metavar="RANGE", help="seeds, e.g. 0:99")
    w.add_argument("--controller", default="passive", metavar="LIST",
                   help="comma-separated controllers, each " + controller_help())
    w.add_argument("--scenario", choices=("random", "bump", "sine"), default="random")
    w.add_argument("--duration", type=_positive_float("--duration"), default=50.0,
                   metavar="S")
    w.add_argument("--disturbance", action="store_true")
    w.add_argument("--output-dt", type=_positive_float("--output-dt"), default=1e-3,
                   metavar="S")
    _batch_args(w)
    return w


def run(args) -> int:
    from ..studies.sweep import sweep

    grid = _grid_from(args)
    _check_scheduler(args)
    n = len(grid.runs())
    try:
        rows = sweep(grid, args.out, workers=args.workers, scheduler=args.scheduler,
                     progress=not args.no_progress)
    except KeyboardInterrupt:
        print("ppfctl: interrupted; finished runs are in "
              f"{os.path.join(args.out, 'results.csv')}: run the same command to resume",
              file=sys.stderr)
        return 130
    done = sum(1 for r in rows if r["completed"])
    print(f"{len(rows)} of {n} runs in {os.path.join(args.out, 'results.csv')} "
          f"({done} completed, {len(rows) - done} stopped early)")
    return 0
