"""``ppfctl tune``: the search of the proposed controller's gains and funnels, or
of another controller's named parameters (``--controller NAME --bound
controller.c_sky=500:5000:log``).
"""
from __future__ import annotations

import argparse
import math
import os
import sys

from .args import (UsageError, _batch_args, _check_scheduler, _controller_arg, _keyvalue,
                   _positive_float, _seed, controller_help)

__all__ = ["add_parser", "run"]


def _problem_from(args):
    """The :class:`~ppfctl.studies.tune.objective.TuneProblem` of ``ppfctl tune``'s flags (checked)."""
    from ..studies.sweep import parse_range
    from ..studies.tune.objective import Limits, TuneProblem
    from ..studies.tune.space import SCALES, ParameterSpace, SearchSpace

    roads = tuple(r.strip() for r in args.scenario.split(",") if r.strip())
    speeds = parse_range(args.speeds, "--speeds") if args.speeds else None
    if args.seeds is not None and "random" not in roads:
        raise UsageError(f"--seeds is only used with a random road, not --scenario "
                         f"{args.scenario}")
    seeds = parse_range(args.seeds, "--seeds", integer=True) if args.seeds else \
        ((0, 1, 2, 3) if "random" in roads else (0,))
    force = args.force_limit.strip()
    try:
        force_limit = None if force.lower() == "none" else float(force)
    except ValueError:
        raise UsageError(f"--force-limit = {force!r} is invalid: must be a number of newtons "
                         "or none") from None
    fixed = {}
    for key, value in args.fix:
        try:
            fixed[key] = float(value)
        except ValueError:
            raise UsageError(f"--fix {key} = {value!r} is invalid: must be a number") from None
    spec = args.controller
    # the proposed controller's gains and funnels have their own quantities, all on log10
    own = SearchSpace.fits(spec)
    bounds = {}
    for key, value in args.bound:
        parts = value.split(":")
        try:
            scale = parts[2:]
            if len(parts) not in ((2,) if own else (2, 3)) or not set(scale) <= set(SCALES):
                raise ValueError
            bounds[key] = (float(parts[0]), float(parts[1]), *scale)
        except ValueError:
            rule = "LO:HI" if own else "LO:HI or LO:HI:SCALE, SCALE one of " + ", ".join(SCALES)
            raise UsageError(f"--bound {key} = {value!r} is invalid: must be {rule}") from None
    if not own and not bounds:
        raise UsageError(f"--controller {spec.name} needs --bound controller.NAME=LO:HI[:log] "
                         "for one or more of its parameters: "
                         + (", ".join(f"controller.{k}" for k in spec.parameters)
                            or "it has none"))
    for flag, v in (("--budget", args.budget), ("--popsize", args.popsize),
                    ("--verify-top", args.verify_top)):
        if v < 1:
            raise UsageError(f"{flag} = {v} is invalid: must be an integer >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    try:
        limits = Limits(tyre_load=args.tyre_limit, deflection=args.deflection_limit,
                        funnel=args.funnel_limit, force=force_limit)
        space = SearchSpace(fixed=fixed, bounds=bounds) if own else \
            ParameterSpace(bounds=bounds, fixed=fixed)
        return TuneProblem(scenarios=roads, speeds_kmh=speeds, seeds=seeds,
                           duration=args.duration, metric=args.metric, limits=limits,
                           space=space, controller=spec)
    except ValueError as exc:
        raise UsageError(_tune_flag(str(exc))) from None


_TUNE_FLAGS = (("limits.tyre_load", "--tyre-limit"), ("limits.deflection", "--deflection-limit"),
               ("limits.funnel", "--funnel-limit"), ("limits.force", "--force-limit"),
               ("scenario", "--scenario"), ("speeds", "--speeds"), ("seeds", "--seeds"),
               ("duration", "--duration"), ("metric", "--metric"), ("fix", "--fix"),
               ("bound", "--bound"), ("holdout", "--holdout"), ("out", "--out"),
               ("verify_duration", "--verify-duration"))


def _tune_flag(msg: str) -> str:
    """`msg` naming the flag of ``ppfctl tune`` instead of the field behind it."""
    for name, flag in _TUNE_FLAGS:
        if msg.startswith(name + " "):
            return flag + msg[len(name):]
    return msg


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``tune`` subcommand's parser, added to `sub`."""
    t = sub.add_parser("tune", help="search the proposed controller's gains and funnels, or "
                       "another controller's parameters")
    t.add_argument("--controller", type=_controller_arg, default="proposed",
                   metavar="NAME", help=controller_help() + "; tuned over its gains and "
                   "funnels (the proposed controller) or over --bound on its parameters")
    t.add_argument("--scenario", default="random", metavar="ROADS",
                   help="road(s) tuned on together, comma-separated: random, bump, sine")
    t.add_argument("--speeds", metavar="LIST",
                   help="speeds [km/h] (default 20,40,60,100 with a random road, else 40)")
    t.add_argument("--seeds", metavar="RANGE", help="random-road seeds tuned on "
                   "(default 0:3)")
    t.add_argument("--holdout", default="100:104", metavar="RANGE",
                   help="held-out random-road seeds of the comparison (default 100:104)")
    t.add_argument("--compare-speeds", metavar="LIST",
                   help="speeds of the verification and comparison (default: --speeds)")
    t.add_argument("--duration", type=_positive_float("--duration"), default=10.0,
                   metavar="S", help="horizon of each search run (default 10 s)")
    t.add_argument("--verify-duration", type=_positive_float("--verify-duration"),
                   metavar="S", help="horizon of the verification and comparison "
                   "(default: the paper's, 50 s random, 10 s bump/sine)")
    t.add_argument("--budget", type=int, default=200, metavar="N",
                   help="candidates to evaluate (default 200)")
    t.add_argument("--seed", type=_seed, default=0, metavar="SEED",
                   help="seed of the search (default 0)")
    t.add_argument("--popsize", type=int, default=5, metavar="N",
                   help="population per searched quantity (default 5)")
    t.add_argument("--metric", default="rms_acc", metavar="NAME",
                   help="minimised: rms_acc (RMS acceleration) or rms_acc_wk (ISO 2631 a_w)")
    t.add_argument("--tyre-limit", type=_positive_float("--tyre-limit"), default=0.95)
    t.add_argument("--deflection-limit", type=_positive_float("--deflection-limit"),
                   default=0.08, metavar="M")
    t.add_argument("--funnel-limit", type=_positive_float("--funnel-limit"), default=0.95)
    t.add_argument("--force-limit", default="3000", metavar="N",
                   help="actuator force limit [N], or none (default 3000)")
    t.add_argument("--fix", type=_keyvalue, action="append", default=[],
                   metavar="NAME=VALUE", help="hold a searched quantity (K1..K3, w1..w3, "
                   "r, l; another controller's controller.NAME) at a value (repeatable)")
    t.add_argument("--bound", type=_keyvalue, action="append", default=[],
                   metavar="NAME=LO:HI[:SCALE]", help="other bounds of a searched quantity "
                   "of the proposed controller, or a searched parameter controller.NAME of "
                   "another, SCALE linear (default) or log (repeatable)")
    t.add_argument("--verify-top", type=int, default=3, metavar="N",
                   help="best feasible candidates tried over the full horizon (default 3)")
    _batch_args(t)
    return t


def run(args) -> int:
    import shlex

    from ..studies.sweep import parse_range
    from ..studies.tune.search import check_tune_args, tune

    problem = _problem_from(args)
    holdout = parse_range(args.holdout, "--holdout", integer=True)
    compare = parse_range(args.compare_speeds, "--compare-speeds") \
        if args.compare_speeds else None
    if compare and not all(math.isfinite(v) and v > 0 for v in compare):
        raise UsageError(f"--compare-speeds = {args.compare_speeds!r} is invalid: must be "
                         "speeds > 0")
    _check_scheduler(args)
    command = "ppfctl " + shlex.join(sys.argv[1:] if args.argv is None else args.argv)
    try:
        check_tune_args(problem, args.out, holdout=holdout,
                        verify_duration=args.verify_duration)
    except ValueError as exc:
        raise UsageError(_tune_flag(str(exc))) from None
    try:
        res = tune(problem, args.out, budget=args.budget, seed=args.seed,
                   popsize=args.popsize, holdout=holdout,
                   verify_duration=args.verify_duration, verify_top=args.verify_top,
                   compare_speeds=compare,
                   workers=args.workers, scheduler=args.scheduler,
                   progress=not args.no_progress, command=command)
    except KeyboardInterrupt:
        print("ppfctl: interrupted; finished runs are in "
              f"{os.path.join(args.out, 'runs.jsonl')}: run the same command to resume",
              file=sys.stderr)
        return 130
    with open(res.files["comparison.md"]) as fh:
        print(fh.read())
    feasible = sum(c.feasible for c in res.candidates)
    print(f"{len(res.candidates)} candidates ({feasible} feasible), {res.n_simulated} runs "
          f"simulated, {res.n_reused} taken from the log, {res.wall_time_s:.0f} s; best set: "
          f"{res.files['params.json']}"
          + ("" if res.verified else " (NOT feasible over the full horizon)"))
    return 0
