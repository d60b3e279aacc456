"""Wall time of single 50 s runs with the default engine (after warm-up).

    python benchmarks/bench_engine.py [--quick]

Prints one Markdown table row per case; figures go into benchmarks/README.md.
Never used by the tests (no timing assertions there).
"""
import argparse
import platform
import time

import ppfctl


def case(controller, speed, duration, **kw):
    ppfctl.simulate("random", controller, duration=0.05, speed_kmh=speed, **kw)  # compile/load
    t0 = time.perf_counter()
    r = ppfctl.simulate("random", controller, duration=duration, speed_kmh=speed, **kw)
    wall = time.perf_counter() - t0
    return r, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="5 s horizons")
    args = ap.parse_args()
    T = 5.0 if args.quick else 50.0
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}, ppfctl {ppfctl.__version__}")
    print("| case | horizon [s] | wall [s] | x real time | outcome | steps |")
    print("|---|---:|---:|---:|---|---:|")
    for controller, speed in [("passive", 100), ("proposed", 100), ("proposed", 20)]:
        r, wall = case(controller, speed, T)
        print(f"| {controller} {speed} km/h | {r.t_end:g} | {wall:.3f} | "
              f"{r.t_end / wall:.1f} | {r.message} | {r.stats['accepted_steps']} |",
              flush=True)


if __name__ == "__main__":
    main()
