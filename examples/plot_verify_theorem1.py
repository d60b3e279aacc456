"""
Check Theorem 1 on a run
========================

Theorem 1 promises that every normalised error stays in its funnel,
:math:`-\\delta_{Li} < \\xi_i(t) < \\delta_{Ui}`, provided the initial
condition :math:`\\min\\{\\delta_{Li},\\delta_{Ui}\\}\\rho_{i0} > |e_i(0)|` holds.
:mod:`ppfctl.analysis.verify` checks both, and ride safety (eq. 4-5) and Lemma 1, on
any run; ``ppfctl verify`` does the same from the shell.
"""
import matplotlib.pyplot as plt
import numpy as np

import ppfctl
from ppfctl.blocks.ppf import PrescribedPerformance
from ppfctl.analysis.verify import initial_conditions, verify

# %%
# The initial condition, before simulating
# ----------------------------------------
# On the random road (zero initial state) it holds; with the paper's bump
# parameter set (:math:`x_1(0) = 0.06` m) it does not hold at every step.
for name in ("random", "bump"):
    for row in initial_conditions(ppfctl.paper_scenario(name)):
        print(f"{name:6s} step {row['step']}: holds={row['holds']!s:5s} "
              f"min(delta) rho_0 = {row['lhs']:.4g}, |e(0)| = {row['rhs']}")

# %%
# A run
# -----
# The proposed controller on the random road at 100 km/h, 6 s.
run = ppfctl.simulate("random", "proposed", speed_kmh=100, duration=6.0)
report = verify(run)
for c in report.conditions:
    print(f"{c.id:16s} {'holds' if c.holds else 'FAILS':6s} {c.detail}")
print("Theorem 1 and ride safety hold over the run:", report.holds)

# %%
# The run stops where :math:`\xi_3` reaches its funnel wall: ``funnel3``'s
# worst value is 1 to four digits (the last accepted step is just inside the
# wall), ``completed`` fails and says when. ``lemma1`` compares
# :math:`|\ddot z_u|` with Lemma 1's bound :math:`\delta`, which is tiny for
# Table 2; ``local_stability`` linearises the loop at rest with
# :func:`control.linearize` -- an eigenvalue with a positive real part is an
# unstable mode of the printed controller. The funnel of each step against
# its error:
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
for i, (ax, ppf) in enumerate(zip(axes, run.scenario.controller.ppfs()), start=1):
    f = PrescribedPerformance(ppf)
    lo, hi = f.bounds(run.time)
    ax.fill_between(run.time, lo, hi, color="C0", alpha=0.15, label="funnel $-\\rho_L, \\rho_U$")
    ax.plot(run.time, run.outputs[f"e{i}"], color="C0", lw=0.8, label=f"$e_{i}$")
    ax.set_ylabel(f"$e_{i}$")
    worst = report.condition(f"funnel{i}")
    ax.set_title(f"funnel {i}: worst |xi|/delta = {worst.worst:.3f} at t = {worst.time:.2f} s",
                 fontsize=8)
axes[0].legend(fontsize=8, loc="upper right")
axes[-1].set_xlabel("time [s]")
fig.tight_layout()

# %%
# The ``u_dominates`` condition (:math:`|u| > |u_1 + u_2|`, used by the proof
# of eq. 28) fails only at t = 0, where both sides are zero; it compares a
# force [N] with a velocity [m/s] (see claim ``eq28`` on the errata page).
gap = np.abs(run.outputs["u"]) - np.abs(run.outputs["u1"] + run.outputs["u2"])
print(f"|u| > |u1 + u2| holds {100 * np.mean(gap > 0):.1f} % of the time")
plt.show()
