"""The analytic frontier against simulation: the cancelling LQR on the nonlinear car.

    python benchmarks/bench_frontier.py                       # 100 km/h, seeds 0-2, 50 s
    python benchmarks/bench_frontier.py --speeds 20,40,60,100 --seeds 0,1,2
    python benchmarks/bench_frontier.py --no-front --design knee

For a fixed LQR weighting (``--design``: a point of the frontier near an RMS
tyre-load ratio of 0.2 at 100 km/h, or its knee) it simulates the cancelling law on the nonlinear
car with python-control (``ppfctl.blocks.controllers.lqr.lqr_response``, slow: minutes per
50 s run) and prints, per speed, the mean over seeds of each RMS value beside
:func:`ppfctl.analysis.covariance.covariance_metrics`, and the same for the passive car
(the default engine; the passive car is nonlinear, the analysis linear).
Also prints the frontier's reductions at RMS tyre-load ratios 0.15 and 0.20
and at its knee. Accuracy, not timing: the numbers go to the report.
"""
import argparse
import os

# before numpy loads BLAS: the front's thousands of 6x6 matrix exponentials are
# 10-30x slower with a multi-threaded BLAS on 2 cores (as in ppfctl frontier)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import ppfctl  # noqa: E402
from ppfctl.analysis.covariance import covariance_metrics  # noqa: E402
from ppfctl.analysis.frontier import frontier, frontier_at, knee  # noqa: E402
from ppfctl.blocks.controllers.lqr import lqr_design, lqr_response  # noqa: E402
from ppfctl.analysis.signals import rms  # noqa: E402
from ppfctl.params.scenario import paper_scenario  # noqa: E402

#: frontier points at 100 km/h: near an RMS tyre-load ratio of 0.20, and the knee (0.113)
DESIGNS = {"tyre020": {"q_acc": 1.0, "q_tyre": 0.0316, "q_defl": 0.1, "r_force": 1e-3},
           "knee": {"q_acc": 1.0, "q_tyre": 0.316, "q_defl": 0.1, "r_force": 0.1}}
SIM_KEYS = {"rms_acc": "zs_ddot", "rms_tyre_load_ratio": "tyre_load_ratio",
            "rms_deflection": "z1", "rms_force": "u"}


def fronts(speeds):
    print("| speed | passive RMS acc (held / white) | red. @ tyre 0.15 | red. @ 0.20 "
          "| knee: tyre, red. |")
    print("|---:|---:|---:|---:|---|")
    for v, f in frontier(paper_scenario("random"), speeds=speeds).items():
        white = covariance_metrics(paper_scenario("random", speed_kmh=v), noise="white")
        cells = []
        for x in (0.15, 0.20):
            try:
                cells.append(f"{100 * f.reduction(frontier_at(f, x)):.1f} %")
            except ValueError:
                cells.append("outside the front")
        k = knee(f)
        print(f"| {v:g} | {f.passive['rms_acc']:.4f} / {white['rms_acc']:.4f} | "
              f"{cells[0]} | {cells[1]} | {f.rms_tyre[k]:.3f}, "
              f"{100 * f.reduction(f.rms_acc[k]):.1f} % |")


def check(speeds, seeds, duration, weights):
    """Simulated means against the stationary analysis and against the mean squares
    expected over the run from rest (``horizon``): the road's slow mode is far from
    stationary after 50 s, which the deflection of a position feedback shows."""
    print(f"\nCancelling LQR {weights}, nonlinear car, {duration:g} s, seeds {seeds}")
    print("| speed | quantity | stationary | from rest, horizon | simulated (mean) "
          "| vs stationary | vs from rest |")
    print("|---:|---|---:|---:|---:|---:|---:|")
    for v in speeds:
        scn = paper_scenario("random", speed_kmh=v)
        d = lqr_design(scn, cancel=True, **weights)
        ana = covariance_metrics(scn, d)
        rest = covariance_metrics(scn, d, horizon=duration)
        sims = {k: [] for k in SIM_KEYS}
        for s in seeds:
            r = lqr_response(scn.with_overrides({"road.seed": s}), d, duration=duration)
            for k, name in SIM_KEYS.items():
                sims[k].append(rms(r.outputs[r.output_labels.index(name)], r.time))
            print(f"  seed {s} at {v:g} km/h: " + ", ".join(
                f"{k} {sims[k][-1]:.4g}" for k in SIM_KEYS), flush=True)
        for k in SIM_KEYS:
            m = float(np.mean(sims[k]))
            print(f"| {v:g} | {k} | {ana[k]:.4g} | {rest[k]:.4g} | {m:.4g} | "
                  f"{100 * (m / ana[k] - 1):+.1f} % | {100 * (m / rest[k] - 1):+.1f} % |",
                  flush=True)
        pas = covariance_metrics(scn)
        sim_p = np.mean([ppfctl.simulate("random", "passive", speed_kmh=v, seed=s,
                                         duration=duration).metrics["rms_acc"] for s in seeds])
        pas_rest = covariance_metrics(scn, horizon=duration)
        print(f"| {v:g} | passive rms_acc | {pas['rms_acc']:.4g} | {pas_rest['rms_acc']:.4g} | "
              f"{sim_p:.4g} | {100 * (sim_p / pas['rms_acc'] - 1):+.1f} % | "
              f"{100 * (sim_p / pas_rest['rms_acc'] - 1):+.1f} % |", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--speeds", default="100")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--duration", type=float, default=50.0)
    ap.add_argument("--design", choices=sorted(DESIGNS), default="tyre020")
    ap.add_argument("--no-sim", action="store_true")
    ap.add_argument("--no-front", action="store_true")
    a = ap.parse_args()
    speeds = tuple(float(x) for x in a.speeds.split(","))
    if not a.no_front:
        fronts(speeds)
    if not a.no_sim:
        check(speeds, tuple(int(x) for x in a.seeds.split(",")), a.duration,
              DESIGNS[a.design])
