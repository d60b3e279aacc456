"""Batches on the machine's cores: 1000 passive and 100 proposed 50 s runs.

    python benchmarks/bench_batch.py [--passive N] [--proposed N] [--workers N]

The proposed batch runs twice: with the paper's printed set (every run ends
at its ξ3 breach after a few seconds) and with the ``tuned`` preset, whose
runs complete the 50 s -- the fair measure of 100 proposed 50 s runs.

Reports wall time, runs per second and the peak resident memory of the
parent and of its worker processes. Only metrics are kept per run (no time
series), which is what keeps a large sweep small.
"""
import argparse
import resource
import tempfile
import time

import ppfctl
from ppfctl.params.presets import preset
from ppfctl.studies.sweep import SweepGrid, run_batch


def peak_mb():
    self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    child_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return self_kb / 1024, child_kb / 1024


def batch(controller, n, workers, params=None):
    grid = SweepGrid(controllers=(controller,), speeds_kmh=(100.0,), seeds=tuple(range(n)),
                     duration=50.0)
    ppfctl.simulate("random", controller, duration=0.05)  # load numba's cache first
    t0 = time.perf_counter()
    if params is None:
        rows = ppfctl.sweep(grid, tempfile.mkdtemp(), workers=workers, progress=False)
    else:  # a preset is not a swept parameter: the same runs through run_batch
        specs = [dict(spec, params=preset(params)) for spec in grid.runs()]
        rows = run_batch(specs, workers=workers)
    wall = time.perf_counter() - t0
    done = sum(r["completed"] for r in rows)
    p, c = peak_mb()
    label = f"{controller}{' (' + params + ')' if params else ''}"
    print(f"| {n} x {label} 50 s | {workers} | {wall:.1f} | {n / wall:.1f} | "
          f"{done} completed, {n - done} breached | {p:.0f} | {c:.0f} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--passive", type=int, default=1000)
    ap.add_argument("--proposed", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print("| batch | workers | wall [s] | runs/s | outcome | peak RSS parent [MB] | "
          "peak RSS largest worker [MB] |")
    print("|---|---:|---:|---:|---|---:|---:|")
    batch("passive", args.passive, args.workers)
    batch("proposed", args.proposed, args.workers)
    batch("proposed", args.proposed, args.workers, params="tuned")


if __name__ == "__main__":
    main()
