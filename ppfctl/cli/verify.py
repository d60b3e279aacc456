"""``ppfctl verify``: Theorem 1, ride safety and Lemma 1 checked on a run.
"""
from __future__ import annotations

import argparse
import json
import sys

from .args import (UsageError, _controller_arg, _keyvalue, _params, _params_arg,
                   _positive_float, _seed, _x0, controller_help)

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``verify`` subcommand's parser, added to `sub`."""
    v = sub.add_parser("verify", help="check Theorem 1, ride safety and Lemma 1 on a run")
    v.add_argument("--scenario", choices=("random", "bump", "sine"), default="random")
    v.add_argument("--controller", type=_controller_arg, default="proposed",
                   metavar="NAME", help=controller_help())
    v.add_argument("--speed", type=_positive_float("--speed"), metavar="KMH")
    v.add_argument("--duration", type=_positive_float("--duration"), metavar="S")
    v.add_argument("--seed", type=_seed, metavar="N")
    v.add_argument("--set", type=_keyvalue, action="append", default=[],
                   metavar="KEY=VALUE")
    v.add_argument("--x0", type=_x0, metavar="x1,x2,x3,x4")
    _params_arg(v)
    v.add_argument("--force", action="store_true",
                   help="simulate even when Theorem 1's initial condition fails")
    v.add_argument("--json", action="store_true")
    return v


def run(args) -> int:
    from ..simulation.simulate import resolve_scenario, simulate
    from ..analysis.verify import initial_conditions, ppfh2_initial_conditions, verify

    if args.seed is not None and args.scenario != "random":
        raise UsageError(f"--seed is only used with --scenario random, not {args.scenario}")
    spec, overrides = args.controller.split_overrides(_params(args) | dict(args.set))
    scn = resolve_scenario(args.scenario, speed_kmh=args.speed, duration=args.duration,
                           seed=args.seed, x0=args.x0, overrides=overrides)
    ic = initial_conditions(scn) if "theorem1" in spec.verifications else []
    if "ppfh2" in spec.verifications:
        ic = ppfh2_initial_conditions(spec, scn)
    failed = [r for r in ic if not r["holds"]]
    if failed and not args.force:
        first = failed[0]
        rhs = "undefined (previous step outside its funnel)" if first["rhs"] is None \
            else f"{first['rhs']:.6g}"
        if args.json:
            print(json.dumps({"initial_conditions": ic, "conditions": []}))
        print(f"ppfctl: error: Theorem 1's initial condition fails at step {first['step']}: "
              f"min(delta_L, delta_U) rho_{first['step']}0 = {first['lhs']:.6g} vs "
              f"|e_{first['step']}(0)| = {rhs}; not simulating (use --force)",
              file=sys.stderr)
        return 3
    result = simulate(scn, spec)
    report = verify(result)
    if args.json:
        print(json.dumps(report.as_dict()))
    else:
        for r in ic:
            print(f"initial condition step {r['step']}: {'holds' if r['holds'] else 'FAILS'}"
                  f" (lhs {r['lhs']:.4g}, |e(0)| {r['rhs']})")
        for c in report.conditions:
            print(f"{c.id:16s} {'holds' if c.holds else 'FAILS':6s} {c.detail}")
    return 0
