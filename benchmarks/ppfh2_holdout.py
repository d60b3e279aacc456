"""The ppf-h2 design on held-out roads: the table of docs/tuning.md.

Builds the controller's parameters (``ppfctl.blocks.controllers.ppfh2.ppfh2_parameters``: the
LQR/H2 gain of the nominal car with its weights, the funnels), optionally
writes them as the shipped preset, and runs it with the passive car on
held-out seeds at every speed, judged by the aim's limits and against the
analytic frontier at each run's RMS tyre-load ratio.

    python benchmarks/ppfh2_holdout.py --mu1 300 --write-preset
    python benchmarks/ppfh2_holdout.py --preset --json out.json

The design's choices were made on seeds 0-2 (100 km/h) and 0 (20 km/h);
the default held-out seeds 100-104 were never used.
"""
from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from importlib import resources

import numpy as np

from ppfctl.blocks.controllers.ppfh2 import NAME, ppfh2_parameters
from ppfctl.loop.builtins import ppfh2_spec
from ppfctl.studies.ppfh2 import LIMITS, PRESET_FILE, holdout, preset_spec


def table(rows) -> str:
    """Markdown: per speed, mean and worst-seed reduction, distance to the
    frontier, and the worst value of every limit with its margin."""
    out = ["| speed [km/h] | passive [m/s²] | ppf-h2 [m/s²] | reduction (worst seed) | "
           "RMS tyre ratio | frontier at it [m/s²] | above frontier (worst) | "
           "peak tyre load | max deflection [m] | max |ξ| | max |u| [N] | all hold |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for v in sorted({r["speed"] for r in rows}):
        rs = [r for r in rows if r["speed"] == v]
        m = lambda k: float(np.mean([r[k] for r in rs]))  # noqa: E731
        w = lambda k: float(np.max([r[k] for r in rs]))  # noqa: E731
        ok = all(r["completed"] and r["xi0"] < 1 and r["tyre_load"] <= LIMITS["tyre_load"]
                 and r["deflection"] <= LIMITS["deflection"]
                 and r["funnel"] <= LIMITS["funnel"] and r["force"] <= LIMITS["force"]
                 for r in rs)
        margin = lambda k: 100 * (1 - w(k) / LIMITS[k])  # noqa: E731
        out.append(
            f"| {v:g} | {m('passive_rms_acc'):.4f} | {m('rms_acc'):.4f} | "
            f"{100 * m('reduction'):.1f} % ({100 * min(r['reduction'] for r in rs):.1f} %) | "
            f"{m('rms_tyre_ratio'):.3f} | {m('frontier_acc'):.4f} | "
            f"{100 * m('to_frontier'):+.1f} % ({100 * w('to_frontier'):+.1f} %) | "
            f"{w('tyre_load'):.3f} ({margin('tyre_load'):.0f} %) | "
            f"{w('deflection'):.4f} ({margin('deflection'):.0f} %) | "
            f"{w('funnel'):.3f} ({margin('funnel'):.0f} %) | "
            f"{w('force'):.0f} ({margin('force'):.0f} %) | {'yes' if ok else 'NO'} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", action="store_true", help="evaluate the shipped preset")
    ap.add_argument("--q-tyre", type=float, default=None)
    ap.add_argument("--q-defl", type=float, default=None)
    ap.add_argument("--r-force", type=float, default=None)
    ap.add_argument("--kb1", type=float, default=0.02)
    ap.add_argument("--kb2", type=float, default=20.0)
    ap.add_argument("--rho1", type=float, default=0.08)
    ap.add_argument("--rho2", type=float, default=0.15)
    ap.add_argument("--mu1", type=float, default=None,
                    help="the reference's air damping reference.mu1 [N s/m] (Table 2: 1)")
    ap.add_argument("--speeds", default="20,40,60,100")
    ap.add_argument("--seeds", default="100:105", help="START:STOP (held-out roads)")
    ap.add_argument("--duration", type=float, default=50.0)
    ap.add_argument("--write-preset", action="store_true",
                    help=f"write the parameters to ppfctl/{PRESET_FILE}")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    a = ap.parse_args(argv)
    if a.preset:
        spec, overrides = preset_spec()
    else:
        params = ppfh2_parameters(q_tyre=a.q_tyre, q_defl=a.q_defl, r_force=a.r_force,
                                  kb1=a.kb1, kb2=a.kb2, rho1=a.rho1, rho2=a.rho2)
        spec = ppfh2_spec(params)
        overrides = {} if a.mu1 is None else {"reference.mu1": a.mu1}
    if a.write_preset:
        args = list(sys.argv[1:] if argv is None else argv)
        if "--json" in args:  # where the rows go is not part of the design
            i = args.index("--json")
            del args[i:i + 2]
        cmd = "python benchmarks/ppfh2_holdout.py " + shlex.join(args)
        rec = {"name": NAME, "controller": NAME, "scenario": "random", "command": cmd,
               "parameters": spec.parameters, "overrides": overrides}
        path = resources.files("ppfctl").joinpath(PRESET_FILE)
        path.write_text(json.dumps(rec, indent=2) + "\n")
    lo, hi = (int(s) for s in a.seeds.split(":"))
    t0 = time.perf_counter()
    rows = holdout(spec, overrides, speeds=[float(s) for s in a.speeds.split(",")],
                   seeds=range(lo, hi), duration=a.duration)
    print(table(rows))
    print(f"\n{len(rows)} runs in {time.perf_counter() - t0:.0f} s")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump([{k: (None if isinstance(v, float) and math.isnan(v) else v)
                        for k, v in r.items()} for r in rows], fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
