"""Robustness of the shipped ppf-h2 preset: the table of docs/tuning.md.

Three studies on held-out roads, each run beside the passive car on the
same road and plant: the sprung mass over 210-270 kg with the controller
designed for 240 kg (Fig. 6's study), the controller sampled at 1 kHz
through a 100 Hz first-order actuator lag with the sensor noise of
``ppfctl degrade`` (``ppfctl.studies.degrade.SENSOR_NOISE``), and an ISO 8608
class C road (the paper's roughness with the standard's unit-PSD white
noise, ``road.noise = "white"``, instead of the held samples of eq. 56).

    python benchmarks/ppfh2_robustness.py --json out.json
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ppfctl.simulation.simulate import simulate
from ppfctl.studies.degrade import SENSOR_NOISE
from ppfctl.studies.ppfh2 import LIMITS, preset_spec, run_metrics

AIM = 0.80
MASSES = (210.0, 225.0, 240.0, 255.0, 270.0)
SAMPLED = {"actuator.period": 1e-3, "actuator.lag_hz": 100.0,
           "actuator.noise_std": tuple(SENSOR_NOISE)}


def studies(speeds):
    """``(label, overrides)`` of every row."""
    rows = [(f"m_s = {m:g} kg", {"plant.m_s": m}) for m in MASSES]
    rows.append(("1 kHz, lag 100 Hz, sensor noise", SAMPLED))
    rows.append(("ISO 8608 class C (white noise)", {"road.noise": "white"}))
    return [(label, ov, v) for label, ov in rows for v in speeds]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="20,40,60,100")
    ap.add_argument("--seeds", default="100:103", help="START:STOP (held-out roads)")
    ap.add_argument("--duration", type=float, default=50.0)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    spec, base = preset_spec()
    lo, hi = (int(s) for s in a.seeds.split(":"))
    t0 = time.perf_counter()
    out = []
    print("| case | speed [km/h] | reduction (worst seed) | peak tyre load | max deflection [m] "
          "| max |ξ| | max |u| [N] | limits hold | aim ≥ 80 % |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, ov, v in studies([float(s) for s in a.speeds.split(",")]):
        rs = []
        for seed in range(lo, hi):
            kw = dict(speed_kmh=v, seed=seed, duration=a.duration, overrides=base | ov)
            r = simulate("random", spec, **kw)
            m = run_metrics(r, spec.funnels)
            m["reduction"] = 1 - m["rms_acc"] / simulate("random", "passive", **kw).metrics[
                "rms_acc"]
            rs.append(m)
        w = {k: max(m[k] for m in rs) for k in LIMITS}
        hold = all(m["completed"] for m in rs) and all(w[k] <= LIMITS[k] for k in LIMITS)
        red = [m["reduction"] for m in rs]
        aim = hold and min(red) >= AIM
        cell = lambda k, f: f"{w[k]:{f}} ({100 * (1 - w[k] / LIMITS[k]):.0f} %)"  # noqa: E731
        print(f"| {label} | {v:g} | {100 * np.mean(red):.1f} % ({100 * min(red):.1f} %) | "
              f"{cell('tyre_load', '.3f')} | {cell('deflection', '.4f')} | "
              f"{cell('funnel', '.3f')} | {cell('force', '.0f')} | {'yes' if hold else 'NO'} | "
              f"{'yes' if aim else 'no'} |", flush=True)
        out.append({"case": label, "speed": v, "runs": rs})
    print(f"\n{sum(len(o['runs']) for o in out)} runs in {time.perf_counter() - t0:.0f} s")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
