"""A user's controller at the compiled engine's speed: 50 s random-road runs of
a user's kernels against the built-in passive loop (integration time only,
``engine_time_s``, best of 5 after a warm-up that compiles or loads).

    python benchmarks/bench_user_controller.py

The user's "zero" law is the passive loop written as a user's controller
(same steps, so the ratio is the callback mechanism's cost); the skyhook is
an equally simple law that acts (its steps differ). Prints a Markdown table
for benchmarks/README.md. Timing lives here only, never in the tests.
"""
import control

import ppfctl
from ppfctl.loop.registry import ControllerSpec


def zero(t, x, u, p):
    return (0.0,)


def sky(t, x, u, p):
    return (-p[0] * u[0] + p[1] * u[1],)


CASES = [
    ("passive (built-in)", "passive"),
    ("u = 0 (user kernel)", ControllerSpec("zero", ("u",), output=zero)),
    ("skyhook + groundhook (user kernel)",
     ControllerSpec("skyhook", ("u",), ("x2", "x4"), output=sky,
                    parameters={"c_sky": 2000.0, "c_ground": 300.0})),
    ("skyhook + groundhook (gain)", ([[2000.0, -300.0]], ("x2", "x4"))),
    ("skyhook, first-order filter (StateSpace)",
     control.ss([[-50.0]], [[50.0, 0.0]], [[-2000.0]], [[0.0, 300.0]],
                inputs=["x2", "x4"], outputs=["u"])),
]


def main():
    print("| controller (50 s random road, 100 km/h, seed 0, dopri5) | steps | "
          "engine_time_s (best of 5) | vs passive |")
    print("|---|---:|---:|---:|")
    base = None
    for name, c in CASES:
        ppfctl.simulate("random", c, duration=0.05)   # compile or load
        runs = [ppfctl.simulate("random", c, duration=50.0) for _ in range(5)]
        best = min(r.metrics["engine_time_s"] for r in runs)
        base = best if base is None else base
        print(f"| {name} | {runs[0].stats['accepted_steps']} | {best:.4f} | "
              f"{best / base:.2f}x |")


if __name__ == "__main__":
    main()
