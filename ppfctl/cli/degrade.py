"""``ppfctl degrade``: how the controllers degrade when realised digitally.
"""
from __future__ import annotations

import argparse
import json
import sys

from .args import UsageError, _check_file_folder, _positive_float, _seed

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``degrade`` subcommand's parser, added to `sub`."""
    d = sub.add_parser("degrade", help="how the controllers degrade when sampled, with "
                       "actuator lag, saturation, sensor noise and plant mismatch")
    d.add_argument("--duration", type=_positive_float("--duration"), default=50.0,
                   metavar="S", help="horizon of every run (default 50 s, Sec. 4.1)")
    d.add_argument("--speed", type=_positive_float("--speed"), default=100.0, metavar="KMH")
    d.add_argument("--seed", type=_seed, default=0, metavar="N", help="random-road seed")
    d.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: all cores)")
    d.add_argument("--controller", metavar="LIST",
                   help="comma-separated registered controllers compared instead of the "
                        "paper's designs (the proposed controller, its tuned preset, the "
                        "FAC), e.g. skyhook,lqr-cancel")
    d.add_argument("--figure", metavar="PNG", help="also draw the sampling-rate figure")
    d.add_argument("--json", action="store_true", help="print the rows as JSON")
    return d


def run(args) -> int:
    from tqdm import tqdm

    from ..studies.degrade import (CONDITIONS, degradation, format_degradation,
                                   plot_degradation, systems)

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    if args.figure:
        _check_file_folder("--figure", args.figure)
    controllers = None
    if args.controller is not None:
        controllers = [c.strip() for c in args.controller.split(",") if c.strip()]
        try:
            designs = systems(controllers)
        except ValueError as exc:
            raise UsageError(f"--controller: {exc}") from None
        if not designs:
            raise UsageError(f"--controller = {args.controller!r} is invalid: no controllers")
    else:
        designs = systems()
    bar = tqdm(total=len(designs) * len(CONDITIONS), desc="degrade", unit="run",
               file=sys.stderr, disable=args.json and not sys.stderr.isatty())
    rows = degradation(duration=args.duration, speed_kmh=args.speed, seed=args.seed,
                       workers=args.workers, on_result=lambda row: bar.update(1),
                       controllers=controllers)
    bar.close()
    if args.figure:
        plot_degradation(rows, args.figure)
    print(json.dumps(rows) if args.json else format_degradation(rows))
    return 0
