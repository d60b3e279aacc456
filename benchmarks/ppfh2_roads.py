"""ppf-h2's shipped set and ``tuned-bumpsine`` on the bump and sine roads:
the "Bump and sine" tables of docs/ppfh2.md and docs/tuning.md.

The paper's 10 s horizon from its initial state ``x(0) = [0.06, 0, 0, 0]``;
each limit of the aim (:data:`ppfctl.studies.ppfh2.LIMITS`) with the share of
it left, and :math:`\\max_i|\\xi_i(0)|` (Theorem 1's initial condition holds
when < 1).

    python benchmarks/ppfh2_roads.py
"""
from __future__ import annotations

from ppfctl.params.presets import controller_preset, preset
from ppfctl.simulation.simulate import simulate
from ppfctl.studies.ppfh2 import LIMITS, run_metrics

CASES = (("ppf-h2", *controller_preset("ppfh2")),
         ("tuned-bumpsine", "proposed", preset("tuned-bumpsine")))


def main() -> int:
    print("| road | set | passive [m/s²] | RMS acc. [m/s²] | below passive | peak tyre load "
          "| max deflection [m] | funnel ratio max ξ | ξ(0) | max force [N] | completes |")
    print("|---" * 11 + "|")
    for road in ("bump", "sine"):
        passive = simulate(road, "passive", duration=10.0).metrics["rms_acc"]
        for label, controller, overrides in CASES:
            r = simulate(road, controller, duration=10.0, overrides=overrides)
            m = run_metrics(r, r.controller_spec.funnels)
            left = {k: f"{m[k]:{f}} ({1 - m[k] / LIMITS[k]:.0%})" for k, f in
                    (("tyre_load", ".3f"), ("deflection", ".4f"), ("funnel", ".3f"),
                     ("force", ".0f"))}
            print(f"| {road} | {label} | {passive:.4f} | {m['rms_acc']:.4f} | "
                  f"{1 - m['rms_acc'] / passive:.1%} | {left['tyre_load']} | "
                  f"{left['deflection']} | {left['funnel']} | {m['xi0']:.2f} | "
                  f"{left['force']} | {'yes' if m['completed'] else 'no'} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
