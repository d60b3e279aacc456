"""``ppfctl simulate``: one closed-loop run, its summary, and its time series and figure.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os

from .args import (ROADS, UsageError, _controller_arg, _keyvalue, _out_dir, _params,
                   _params_arg, _positive_float, _seed, _x0, controller_help)

__all__ = ["add_parser", "run"]


def _scenario_for(args):
    from ..params.scenario import paper_scenario
    from ..blocks.roads import read_road_csv

    if args.road == "file":
        if not args.road_file:
            raise UsageError("--road file needs --road-file CSV")
        road = read_road_csv(args.road_file, speed_kmh=args.speed)
        # a file road uses the Sec. 4.1 parameter set; its horizon is the file's
        duration = args.duration or float(road.t[-1])
        return dataclasses.replace(paper_scenario("random"), name="file", road=road,
                                   duration=duration)
    if args.road_file:
        raise UsageError(f"--road-file is only used with --road file, not --road {args.road}")
    if args.seed is not None and args.road != "random":
        raise UsageError(f"--seed is only used with --road random, not --road {args.road}")
    return paper_scenario(args.road, speed_kmh=args.speed)


def _write_timeseries(result, path):
    names = ["t"] + list(result.output_labels)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for k in range(result.time.size):
            w.writerow([f"{result.time[k]:.6g}"] + [f"{v:.9g}" for v in result.outputs[:, k]])


def _process_age() -> float:
    """Seconds since this process started (Linux's ``/proc``; NaN elsewhere)."""
    try:
        with open("/proc/self/stat") as fh:
            start_ticks = int(fh.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as fh:
            uptime = float(fh.read().split()[0])
    except (OSError, ValueError, IndexError):
        return math.nan
    return max(0.0, uptime - start_ticks / os.sysconf("SC_CLK_TCK"))


def add_parser(sub) -> argparse.ArgumentParser:
    """The ``simulate`` subcommand's parser, added to `sub`."""
    from ..simulation.options import ENGINES, METHODS

    s = sub.add_parser("simulate", help="simulate one closed-loop run")
    s.add_argument("--controller", type=_controller_arg, default="proposed",
                   metavar="NAME", help=controller_help())
    s.add_argument("--road", choices=ROADS, default="random",
                   help="road; each brings the paper's parameter set and initial "
                        "state of its section (file: Sec. 4.1's)")
    s.add_argument("--speed", type=_positive_float("--speed"), metavar="KMH",
                   help="vehicle speed [km/h] (random and bump roads)")
    s.add_argument("--duration", type=_positive_float("--duration"), metavar="S")
    s.add_argument("--seed", type=_seed, metavar="N", help="random-road noise seed")
    s.add_argument("--road-file", metavar="CSV",
                   help="measured road: columns t,zr[,zr_dot] or x,zr (needs --speed)")
    s.add_argument("--disturbance", action="store_true",
                   help="add Table 5's sprung-mass disturbance")
    s.add_argument("--set", type=_keyvalue, action="append", default=[],
                   metavar="KEY=VALUE", help="override a parameter by dotted key, "
                   "e.g. plant.m_s=250, controller.k1=0.02, road.n_z=1e-3 (repeatable)")
    s.add_argument("--x0", type=_x0, metavar="x1,x2,x3,x4", help="plant initial state")
    _params_arg(s)
    s.add_argument("--engine", choices=ENGINES, default="default")
    s.add_argument("--method", choices=METHODS, default="auto")
    s.add_argument("--rtol", type=_positive_float("--rtol"), default=1e-6)
    s.add_argument("--atol", type=_positive_float("--atol"), default=1e-9)
    s.add_argument("--output-dt", type=_positive_float("--output-dt"), default=1e-3,
                   metavar="S", help="output sampling period (default 1 ms)")
    s.add_argument("--step", type=_positive_float("--step"), metavar="S",
                   help="step of the fixed-step methods rk4/euler (first step otherwise)")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--out", metavar="DIR", help="write timeseries.csv and run.png")
    return s


def run(args) -> int:
    """``ppfctl simulate``: one run; its summary adds ``startup_time_s``.

    ``startup_time_s`` is the time from the process's start to the run's
    (interpreter, imports, checks; 10 ms resolution), apart from the run's
    own ``compile_time_s`` and ``engine_time_s``
    (the ``metrics`` of :class:`~ppfctl.simulation.result.SimulationResult`).
    """
    from ..plotting.runs import plot_run
    from ..simulation.simulate import resolve_scenario, simulate

    # every value is checked before the output folder is made or a run starts
    if args.method in ("rk4", "euler") and args.step is None:
        raise UsageError(f"--method {args.method} needs --step S (a fixed step size)")
    spec, overrides = args.controller.split_overrides(_params(args) | dict(args.set))
    scn = resolve_scenario(_scenario_for(args), duration=args.duration, seed=args.seed,
                           x0=args.x0, disturbance=True if args.disturbance else None,
                           overrides=overrides)
    if args.out:
        _out_dir(args.out)
    startup = _process_age()
    result = simulate(scn, spec, engine=args.engine, method=args.method,
                      rtol=args.rtol, atol=args.atol, output_dt=args.output_dt,
                      h=args.step)
    summary = result.summary() | {"startup_time_s": startup}
    if args.out:
        _write_timeseries(result, os.path.join(args.out, "timeseries.csv"))
        if result.time.size:
            plot_run(result, os.path.join(args.out, "run.png"))
        with open(os.path.join(args.out, "summary.json"), "w") as fh:
            json.dump(summary, fh, indent=2)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{result.controller} on {result.scenario.name} road: {result.message}")
        for k, v in summary.items():
            if k not in ("message",):
                print(f"  {k:22s} {v}")
    return 0
