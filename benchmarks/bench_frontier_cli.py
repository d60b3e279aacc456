"""Wall and CPU time of ``ppfctl frontier`` on the full comparison of its default controllers.

    python benchmarks/bench_frontier_cli.py                  # 10 controllers x 4 speeds x 5 seeds x 50 s
    python benchmarks/bench_frontier_cli.py --available      # leave out controllers not registered
    python benchmarks/bench_frontier_cli.py --docs docs/frontier.md   # and write the docs page

Runs the command in a fresh process on an empty results folder (numba's
cache warm: run once first after a change of the engine), and prints its
wall time, the CPU time of the process and its workers, the simulation CPU
time per controller (the runs' ``engine_cpu_time_s``) and the machine's load
before and after. The target is 5 minutes of wall time on 2 cores.
"""
import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

from ppfctl.studies.frontier import DEFAULT_CONTROLLERS
from ppfctl.studies.frontier.plan import parse_controller
from ppfctl.studies.sweep import read_results

TARGET_S = 300.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS))
    ap.add_argument("--available", action="store_true",
                    help="leave out the controllers that are not registered")
    ap.add_argument("--speeds", default="20,40,60,100")
    ap.add_argument("--seeds", default="0:4")
    ap.add_argument("--duration", default="50")
    ap.add_argument("--workers", default=None)
    ap.add_argument("--docs", default=None, help="also write the docs page there")
    ap.add_argument("--out", default=None, help="results folder (default: a new temporary one)")
    args = ap.parse_args()
    names = [c for c in args.controllers.split(",") if c]
    if args.available:
        kept = []
        for c in names:
            try:
                parse_controller(c)
                kept.append(c)
            except ValueError:
                print(f"left out (not registered): {c}")
        names = kept
    out = args.out or tempfile.mkdtemp(prefix="bench-frontier-")
    cmd = [sys.executable, "-m", "ppfctl.cli", "frontier", "--speeds", args.speeds,
           "--seeds", args.seeds, "--duration", args.duration, "--controllers",
           ",".join(names), "--no-progress", "--out", out]
    if args.workers:
        cmd += ["--workers", args.workers]
    if args.docs:
        cmd += ["--docs", args.docs]
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    load1 = os.getloadavg()
    rows = read_results(out)
    print(" ".join(cmd[1:]).replace(out, "OUT"))
    print(f"{len(rows)} runs, {', '.join(names)}")
    print(f"wall {wall:.1f} s (target {TARGET_S:.0f} s: {'met' if wall <= TARGET_S else 'NOT met'}),"
          f" CPU user+sys {ru.ru_utime + ru.ru_stime:.1f} s, peak RSS of a process "
          f"{ru.ru_maxrss / 1024:.0f} MB, load {load0[0]:.2f} -> {load1[0]:.2f}")
    print("| controller | runs | completed | simulation CPU [s] | per run [s] |")
    print("|---|---:|---:|---:|---:|")
    for c in dict.fromkeys(r["controller"] for r in rows):
        rs = [r for r in rows if r["controller"] == c]
        cpu = sum(r["engine_cpu_time_s"] for r in rs)
        print(f"| {c} | {len(rs)} | {sum(bool(r['completed']) for r in rs)} | {cpu:.1f} "
              f"| {cpu / len(rs):.3f} |")


if __name__ == "__main__":
    main()
