"""A user's controller at the compiled engine's speed: 50 s random-road runs of
a user's kernels against the built-in passive loop (integration time only,
``engine_time_s``).

    python benchmarks/bench_user_controller.py [--reps 15]

The user's "zero" law is the passive loop written as a user's controller
(same steps, so the ratio is the callback mechanism's cost); the skyhook is
an equally simple law that acts (its steps differ). The cases are run in
turn, ``reps`` rounds after a warm-up that compiles or loads, so that each
round's ratio to the passive run compares runs made within the same fraction
of a second (this VM's speed drifts by 2x over seconds). Prints a Markdown
table for benchmarks/README.md: the best time of each and the median and
range of the per-round ratio. Timing lives here only, never in the tests.
"""
import argparse

import control
import numpy as np

import ppfctl
from ppfctl.loop.registry import ControllerSpec


def zero(t, x, u, p):
    return (0.0,)


def sky(t, x, u, p):
    return (-p[0] * u[0] + p[1] * u[1],)


def zero_watched(t, x, u, p):
    return (0.0, u[0] / p[0])


CASES = [
    ("passive (built-in)", "passive"),
    ("u = 0 (user kernel)", ControllerSpec("zero", ("u",), output=zero)),
    ("u = 0 with a funnel signal (tested after every step)",
     ControllerSpec("zero-watched", ("u", "r"), ("x2",), output=zero_watched, funnels=("r",),
                    parameters={"bound": 100.0})),
    ("skyhook + groundhook (user kernel)",
     ControllerSpec("skyhook", ("u",), ("x2", "x4"), output=sky,
                    parameters={"c_sky": 2000.0, "c_ground": 300.0})),
    ("skyhook + groundhook (gain)", ([[2000.0, -300.0]], ("x2", "x4"))),
    ("skyhook, first-order filter (StateSpace)",
     control.ss([[-50.0]], [[50.0, 0.0]], [[-2000.0]], [[0.0, 300.0]],
                inputs=["x2", "x4"], outputs=["u"])),
]


def main(reps: int = 15):
    for _, c in CASES:
        ppfctl.simulate("random", c, duration=0.05)   # compile or load
    times = np.empty((reps, len(CASES)))
    steps = [0] * len(CASES)
    for k in range(reps):
        for j, (_, c) in enumerate(CASES):
            r = ppfctl.simulate("random", c, duration=50.0)
            times[k, j] = r.metrics["engine_time_s"]
            steps[j] = r.stats["accepted_steps"]
    ratio = times / times[:, :1]
    print(f"| controller (50 s random road, 100 km/h, seed 0, dopri5; {reps} rounds) | "
          "steps | best [s] | vs passive (median of rounds) | range |")
    print("|---|---:|---:|---:|---|")
    for j, (name, _) in enumerate(CASES):
        print(f"| {name} | {steps[j]} | {times[:, j].min():.4f} | "
              f"{np.median(ratio[:, j]):.2f}x | {ratio[:, j].min():.2f}-{ratio[:, j].max():.2f}x |")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=15)
    main(parser.parse_args().reps)
