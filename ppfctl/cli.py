"""Command-line interface: ``ppfctl simulate``, ``sweep``, ``prove``, ``verify``,
``reproduce``, ``degrade`` and ``tune``.

Every invalid value is reported on one line naming the flag or parameter and
the rule, with exit status 2, before anything is simulated or written.
``ppfctl prove`` exits with 0 when every claim is decided and with
``PROVE_UNDECIDED`` (4) when a claim's check could not decide it.
"""
from __future__ import annotations

import argparse
import dataclasses
import csv
import json
import math
import os
import sys
from typing import Sequence

from .experiments import TARGETS as REPRODUCE_TARGETS

__all__ = ["main", "build_parser"]

ROADS = ("random", "bump", "sine", "file")


class UsageError(ValueError):
    """A command-line value that breaks a rule."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _positive_float(flag):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is invalid: must be a number")
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is invalid: must be a finite number > 0")
        return v
    return conv


def _seed(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seed = {text!r} is invalid: must be an integer >= 0")
    if v < 0:
        raise argparse.ArgumentTypeError(f"--seed = {text!r} is invalid: must be an integer >= 0")
    return v


def _x0(text):
    parts = text.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(
            f"--x0 = {text!r} is invalid: must be four finite numbers x1,x2,x3,x4")
    return vals


def _keyvalue(text):
    key, sep, value = text.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"--set = {text!r} is invalid: must be KEY=VALUE")
    return key.strip(), value.strip()


def _batch_args(parser) -> None:
    """Where the runs of ``sweep`` and ``tune`` go, and their results folder."""
    parser.add_argument("--workers", type=int, metavar="N",
                        help="local worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="Dask scheduler, e.g. tcp://10.0.0.5:8786 (needs ppfctl[dask])")
    parser.add_argument("--out", required=True, metavar="DIR")
    parser.add_argument("--no-progress", action="store_true")


def _check_scheduler(args) -> None:
    """``--scheduler`` needs Dask: say so before any run."""
    if args.scheduler:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError("--scheduler needs Dask: python -m pip install 'ppfctl[dask]'")


def _params_arg(parser) -> None:
    parser.add_argument("--params", default="paper", metavar="FILE",
                        help="controller parameters of the proposed controller: 'paper' "
                             "(the printed sets, default), 'tuned' (the shipped random-road "
                             "preset) or a params.json of ppfctl tune; --set overrides it")


def _params(args) -> dict:
    """The overrides of ``--params`` (checked: a bad file is a one-line error)."""
    from .params import load_params

    try:
        return load_params(args.params)
    except ValueError as exc:
        raise UsageError(f"--params: {exc}") from None


def _controller_arg(text: str):
    """``--controller``: a registered name or ``module:attr`` (registered, so
    that a sweep's runs find it by name)."""
    from .registry import controller_names, load_controller, register_controller

    try:
        spec = load_controller(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if spec.name not in controller_names():
        register_controller(spec)
    return spec


def _out_dir(path: str) -> str:
    """Create `path` if needed and check it is a writable folder, before any run."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise UsageError(f"--out = {path!r} is invalid: it exists and is not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out = {path!r} is invalid: cannot create it ({exc.strerror})")
    if not os.access(path, os.W_OK):
        raise UsageError(f"--out = {path!r} is invalid: the folder is not writable")
    return path


def build_parser() -> argparse.ArgumentParser:
    """The ``ppfctl`` argument parser (also used to document the CLI)."""
    from .closedloop import CONTROLLERS
    from .simulate import ENGINES, METHODS

    ctrl_help = ("a registered controller (" + ", ".join(CONTROLLERS) + ") or a user's, "
                 "module:attr naming a ControllerSpec, a control.StateSpace or (K, "
                 "measurements); its parameters take --set controller.NAME=VALUE")

    p = _Parser(prog="ppfctl", description="Approximation-free control of nonlinear "
                "active suspensions with a bioinspired reference (Hu et al.).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("simulate", help="simulate one closed-loop run")
    s.add_argument("--controller", type=_controller_arg, default="proposed",
                   metavar="NAME", help=ctrl_help)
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

    w = sub.add_parser("sweep", help="run a resumable grid of runs, one CSV row each")
    w.add_argument("--param", action="append", default=[], metavar="KEY=RANGE",
                   help="swept parameter, inclusive start:stop:step or a,b,c, e.g. "
                        "plant.m_s=210:270:10 (repeatable)")
    w.add_argument("--speeds", default="100", metavar="LIST",
                   help="speeds [km/h], e.g. 20,40,60,100 or 20:100:20")
    w.add_argument("--seeds", default="0", metavar="RANGE", help="seeds, e.g. 0:99")
    w.add_argument("--controller", default="passive", metavar="LIST",
                   help="comma-separated controllers, each " + ctrl_help)
    w.add_argument("--scenario", choices=("random", "bump", "sine"), default="random")
    w.add_argument("--duration", type=_positive_float("--duration"), default=50.0,
                   metavar="S")
    w.add_argument("--disturbance", action="store_true")
    w.add_argument("--output-dt", type=_positive_float("--output-dt"), default=1e-3,
                   metavar="S")
    _batch_args(w)

    pr = sub.add_parser("prove", help="check the paper's claims with SymPy (exit 0: every "
                        "claim decided, 4: some claim undecided)")
    pr.add_argument("--json", action="store_true",
                    help="print {claims: [{id, equation, statement, status, evidence, "
                    "action}], counts: {status: n}, undecided: [id]}")
    pr.add_argument("--errata", metavar="FILE",
                    help="also write the docs' errata page (Markdown) to FILE")

    v = sub.add_parser("verify", help="check Theorem 1, ride safety and Lemma 1 on a run")
    v.add_argument("--scenario", choices=("random", "bump", "sine"), default="random")
    v.add_argument("--controller", type=_controller_arg, default="proposed",
                   metavar="NAME", help=ctrl_help)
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

    r = sub.add_parser("reproduce", help="regenerate Sec. 4 side by side with the paper")
    r.add_argument("targets", nargs="*", default=["all"], metavar="TARGET",
                   help="any of " + ", ".join(REPRODUCE_TARGETS) + " or all")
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

    d = sub.add_parser("degrade", help="how the controllers degrade when sampled, with "
                       "actuator lag, saturation, sensor noise and plant mismatch")
    d.add_argument("--duration", type=_positive_float("--duration"), default=50.0,
                   metavar="S", help="horizon of every run (default 50 s, Sec. 4.1)")
    d.add_argument("--speed", type=_positive_float("--speed"), default=100.0, metavar="KMH")
    d.add_argument("--seed", type=_seed, default=0, metavar="N", help="random-road seed")
    d.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: all cores)")
    d.add_argument("--figure", metavar="PNG", help="also draw the sampling-rate figure")
    d.add_argument("--json", action="store_true", help="print the rows as JSON")

    t = sub.add_parser("tune", help="search the proposed controller's gains and funnels")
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
                   "r, l) at a value (repeatable)")
    t.add_argument("--bound", type=_keyvalue, action="append", default=[],
                   metavar="NAME=LO:HI", help="other bounds of a searched quantity")
    t.add_argument("--verify-top", type=int, default=3, metavar="N",
                   help="best feasible candidates tried over the full horizon (default 3)")
    _batch_args(t)
    return p


def _scenario_for(args):
    from .params import paper_scenario
    from .roads import read_road_csv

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


def _cmd_simulate(args) -> int:
    """``ppfctl simulate``: one run; its summary adds ``startup_time_s``.

    ``startup_time_s`` is the time from the process's start to the run's
    (interpreter, imports, checks; 10 ms resolution), apart from the run's
    own ``compile_time_s`` and ``engine_time_s``
    (the ``metrics`` of :class:`~ppfctl.simulate.SimulationResult`).
    """
    from .plotting import plot_run
    from .simulate import resolve_scenario, simulate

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


def _grid_from(args):
    from .sweep import SweepGrid, parse_range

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
        msg = str(exc)
        for flag, word in (("--controller", "controller ="), ("--speeds", "speed ="),
                           ("--seeds", "seed")):
            if msg.startswith(word):
                msg = f"{flag}: {msg}"
        raise UsageError(msg) from None


def _cmd_sweep(args) -> int:
    from .sweep import sweep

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


#: Exit status of ``ppfctl prove`` when some claim's check could not decide it.
PROVE_UNDECIDED = 4


def _cmd_prove(args) -> int:
    from .symbolic import check_claims, errata_markdown, summary_counts

    if args.errata:
        folder = os.path.dirname(os.path.abspath(args.errata))
        if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
            raise UsageError(f"--errata = {args.errata!r} is invalid: its folder is not a "
                             "writable folder")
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


def _cmd_verify(args) -> int:
    from .simulate import resolve_scenario, simulate
    from .verify import initial_conditions, verify

    if args.seed is not None and args.scenario != "random":
        raise UsageError(f"--seed is only used with --scenario random, not {args.scenario}")
    spec, overrides = args.controller.split_overrides(_params(args) | dict(args.set))
    scn = resolve_scenario(args.scenario, speed_kmh=args.speed, duration=args.duration,
                           seed=args.seed, x0=args.x0, overrides=overrides)
    ic = initial_conditions(scn) if "theorem1" in spec.verifications else []
    if "ppfh2" in spec.verifications:
        from .ppfh2 import initial_conditions as ppfh2_initial

        ic = ppfh2_initial(spec, scn)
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


def _cmd_reproduce(args) -> int:
    from tqdm import tqdm

    from .experiments import plan, reproduce

    targets = list(args.targets)
    unknown = [t for t in targets if t not in REPRODUCE_TARGETS + ("all",)]
    if unknown:
        raise UsageError(f"target {unknown[0]!r} is invalid: must be one of "
                         + ", ".join(REPRODUCE_TARGETS + ("all",)))
    if "all" in targets or not targets:
        targets = list(REPRODUCE_TARGETS)
    if args.seeds < 1:
        raise UsageError(f"--seeds = {args.seeds} is invalid: must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    params = _params(args)
    out = _out_dir(args.out)
    docs = _out_dir(args.docs) if args.docs else None
    bar = tqdm(total=plan(targets, args.seeds), desc="reproduce", unit="step",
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


def _cmd_degrade(args) -> int:
    from tqdm import tqdm

    from .degrade import CONDITIONS, degradation, format_degradation, plot_degradation, systems

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    if args.figure:
        folder = os.path.dirname(os.path.abspath(args.figure))
        if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
            raise UsageError(f"--figure = {args.figure!r} is invalid: its folder is not a "
                             "writable folder")
    bar = tqdm(total=len(systems()) * len(CONDITIONS), desc="degrade", unit="run",
               file=sys.stderr, disable=args.json and not sys.stderr.isatty())
    rows = degradation(duration=args.duration, speed_kmh=args.speed, seed=args.seed,
                       workers=args.workers, on_result=lambda row: bar.update(1))
    bar.close()
    if args.figure:
        plot_degradation(rows, args.figure)
    print(json.dumps(rows) if args.json else format_degradation(rows))
    return 0


def _problem_from(args):
    """The :class:`~ppfctl.tune.TuneProblem` of ``ppfctl tune``'s flags (checked)."""
    from .sweep import parse_range
    from .tune import Limits, SearchSpace, TuneProblem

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
    bounds = {}
    for key, value in args.bound:
        lo, sep, hi = value.partition(":")
        try:
            bounds[key] = (float(lo), float(hi))
        except ValueError:
            raise UsageError(f"--bound {key} = {value!r} is invalid: must be LO:HI") from None
    for flag, v in (("--budget", args.budget), ("--popsize", args.popsize),
                    ("--verify-top", args.verify_top)):
        if v < 1:
            raise UsageError(f"{flag} = {v} is invalid: must be an integer >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers = {args.workers} is invalid: must be >= 1")
    try:
        limits = Limits(tyre_load=args.tyre_limit, deflection=args.deflection_limit,
                        funnel=args.funnel_limit, force=force_limit)
        return TuneProblem(scenarios=roads, speeds_kmh=speeds, seeds=seeds,
                           duration=args.duration, metric=args.metric, limits=limits,
                           space=SearchSpace(fixed=fixed, bounds=bounds))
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


def _cmd_tune(args) -> int:
    import shlex

    from .sweep import parse_range
    from .tune import check_tune_args, tune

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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ppfctl`` console script."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = None if argv is None else list(argv)
        return {"simulate": _cmd_simulate, "sweep": _cmd_sweep, "prove": _cmd_prove,
                "verify": _cmd_verify, "reproduce": _cmd_reproduce,
                "degrade": _cmd_degrade, "tune": _cmd_tune}[args.command](args)
    except ValueError as exc:  # UsageError included
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"ppfctl: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
