"""
Compare the passive suspension, the FAC and the proposed controller
===================================================================

The paper's random road (eq. 56) at 100 km/h with the three controllers of
Sec. 4.1: no actuator, the fuzzy adaptive comparator of eq. (38)-(39) and the
approximation-free controller of eq. (13)-(18) with the printed parameters.

The proposed controller does **not** finish this run: its third normalised
error :math:`\\xi_3` reaches the funnel wall (the singularity of the log
barrier, eq. 12) after a few seconds, and the run stops there, reporting the
signal and the time. That is what the controller as printed does (see the
readings page); the plot shows it rather than hiding it.
"""
import matplotlib.pyplot as plt

import ppfctl
from ppfctl.analysis.signals import rms

runs = {c: ppfctl.simulate("random", c, speed_kmh=100, duration=8.0)
        for c in ("passive", "fac", "proposed")}
for name, r in runs.items():
    print(f"{name:9s} completed={r.completed!s:5s} t_end={r.t_end:6.3f} s  "
          f"RMS acc.={r.metrics['rms_acc']:.4f} m/s²  max |u|={r.metrics['max_force']:.0f} N")
    print(f"{'':9s} {r.message}")

# %%
# The breach
# ----------
# ``funnel_breach`` names the signal and the instant; the outputs stop at the
# last accepted step before it (no NaN reaches them).
breach = runs["proposed"].funnel_breach
print(breach)

# %%
# Metrics are over each run's own span: for the proposed controller that is
# the time before the breach, so its RMS is not comparable with the others'
# 8 s. Over the same span:
for name, r in runs.items():
    keep = r.time <= runs["proposed"].t_end
    print(f"{name:9s} RMS acc. over [0, {runs['proposed'].t_end:.2f}] s: "
          f"{rms(r.outputs['zs_ddot'][keep], r.time[keep]):.4f} m/s²")

# %%
# Plot
# ----
fig, axes = plt.subplots(4, 1, sharex=True, figsize=(7, 8))
for name, r in runs.items():
    axes[0].plot(r.time, r.outputs["zs_ddot"], lw=0.6, label=name)
    axes[1].plot(r.time, r.outputs["u"], lw=0.6)
    axes[2].plot(r.time, r.outputs["tyre_load_ratio"], lw=0.6)
p = runs["proposed"]
axes[3].plot(p.time, p.outputs["xi3"], color="C2", lw=0.8)
axes[3].axhline(1.0, ls=":", color="k")
axes[3].axhline(-1.0, ls=":", color="k")
for ax in axes:
    ax.axvline(breach["time"], color="C3", lw=0.8, ls="--")
axes[3].annotate(f"{breach['signal']} breach at {breach['time']:.2f} s",
                 (breach["time"], 0.0), xytext=(8, 0), textcoords="offset points",
                 color="C3", fontsize=8)
axes[0].set_ylabel("acc. [m/s²]")
axes[1].set_ylabel("force $u$ [N]")
axes[2].set_ylabel("tyre-load ratio")
axes[3].set_ylabel(r"$\xi_3$ (proposed)")
axes[3].set_xlabel("time [s]")
axes[0].legend(fontsize=8, ncol=3)
fig.suptitle("Random road, 100 km/h")
fig.tight_layout()
plt.show()
