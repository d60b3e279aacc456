"""Single runs: wall time of the default engine, and the default engine
against python-control's ``input_output_response`` (``engine="control"``).

    python benchmarks/bench_engine.py            # ~5 minutes
    python benchmarks/bench_engine.py --quick    # single runs only

Prints Markdown tables for benchmarks/README.md. Timing lives here only,
never in the tests.
"""
import argparse
import platform
import time

import ppfctl
from ppfctl.params.presets import preset


def timed(*args, repeat=3, **kw):
    """The run and its best wall time of `repeat` (after loading numba's cache)."""
    ppfctl.simulate(*args, **dict(kw, duration=0.05))
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = ppfctl.simulate(*args, **kw)
        walls.append(time.perf_counter() - t0)
    return r, min(walls)


CONVERGENCE_METRICS = ("rms_acc", "max_tyre_load_ratio", "max_deflection", "rms_acc_wk")


def single_runs():
    """50 s runs, each with its convergence check: the largest relative change
    of its metrics when rtol and atol are halved (a run counts as converged
    below 0.5 %)."""
    print("\n| run (50 s horizon, random road, seed 0) | rtol | simulated [s] | wall [s] "
          "| x real time | outcome | steps | change at rtol/2 |")
    print("|---|---:|---:|---:|---:|---|---:|---:|")
    cases = [("passive", 100, None), ("proposed", 100, None), ("proposed", 60, None),
             ("proposed", 40, None), ("proposed", 20, None), ("proposed", 100, "tuned"),
             ("proposed", 20, "tuned"), ("fac", 100, None)]
    for controller, speed, params in cases:
        overrides = preset(params) if params else None
        for rtol in (1e-6, 1e-4):
            kw = dict(speed_kmh=speed, overrides=overrides)
            r, wall = timed("random", controller, rtol=rtol, atol=rtol * 1e-3, **kw)
            half = ppfctl.simulate("random", controller, rtol=rtol / 2, atol=rtol * 5e-4, **kw)
            change = max(abs(half.metrics[k] / r.metrics[k] - 1) for k in CONVERGENCE_METRICS)
            outcome = ("completes" if r.completed else
                       f"{r.funnel_breach['signal']} breach at {r.funnel_breach['time']:.3f} s")
            label = f"{controller}{' (' + params + ')' if params else ''} {speed} km/h"
            print(f"| {label} | {rtol:g} | {r.t_end:g} | {wall:.3f} | "
                  f"{r.t_end / wall:.0f} | {outcome} | {r.stats['accepted_steps']} | "
                  f"{change:.1e} |", flush=True)


def against_control():
    print("\n| loop | horizon [s] | default [s] | control (rtol 1e-6) [s] | speed-up | "
          "rel. error default | rel. error control |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    # both engines at rtol 1e-6; the default engine also at 1e-7, where it is at
    # least as accurate as python-control's Radau on the stiff loop
    for controller, horizon, rtol in [("passive", 5.0, 1e-6), ("proposed", 4.0, 1e-6),
                                      ("proposed", 4.0, 1e-7)]:
        ref = ppfctl.simulate("random", controller, duration=horizon, rtol=1e-10,
                              atol=1e-13).metrics["rms_acc"]
        a, wa = timed("random", controller, duration=horizon, rtol=rtol, atol=rtol * 1e-3)
        b, wb = timed("random", controller, duration=horizon, engine="control")
        ea = abs(a.metrics["rms_acc"] / ref - 1)
        eb = abs(b.metrics["rms_acc"] / ref - 1)
        print(f"| {controller} 100 km/h, default rtol {rtol:g} | {horizon:g} | {wa:.3f} | "
              f"{wb:.1f} | "
              f"{wb / wa:.0f}x | {ea:.1e} | {eb:.1e} |", flush=True)


def controller_cost(n_eval=1_000_000):
    """Cost of one controller evaluation (compiled kernels), proposed vs FAC."""
    import numba
    import numpy as np

    from ppfctl.loop.closedloop import loop_params
    from ppfctl.blocks.controllers.fac import fac_law, pack_fac
    from ppfctl.blocks.controllers.proposed import pack_proposed, proposed_law
    from ppfctl.params.scenario import paper_scenario

    scn = paper_scenario("random")
    pcp = pack_proposed(loop_params("proposed", scn))
    pcf = pack_fac(loop_params("fac", scn))
    n = scn.fac.n_sets ** 2

    @numba.njit
    def run_p(k, u, p):
        s = 0.0
        for i in range(k):
            s += proposed_law(1e-6 * i, u, p)[0]
        return s

    @numba.njit
    def run_f(k, u, w, p):
        s = 0.0
        phi = np.empty(w.size)
        for i in range(k):
            s += fac_law(1e-6 * i, u, w, p, phi)[0]
        return s

    u = np.array([1e-4, 1e-3, 5e-5, 2e-3, 1e-4, 1e-3])
    w = np.linspace(-1, 1, n)
    run_p(10, u, pcp), run_f(10, u, w, pcf)
    t0 = time.perf_counter()
    run_p(n_eval, u, pcp)
    tp = (time.perf_counter() - t0) / n_eval
    t0 = time.perf_counter()
    run_f(n_eval, u, w, pcf)
    tf = (time.perf_counter() - t0) / n_eval
    print(f"\ncontroller evaluation: proposed {tp * 1e9:.0f} ns, FAC ({n} rules) "
          f"{tf * 1e9:.0f} ns: FAC/proposed = {tf / tp:.1f}x (paper's Table 4: "
          f"204.6 s / 44.5 s = 4.6x per run)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="single runs only")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}; python "
          f"{platform.python_version()}; ppfctl {ppfctl.__version__}")
    controller_cost()
    single_runs()
    if not args.quick:
        against_control()


if __name__ == "__main__":
    main()
