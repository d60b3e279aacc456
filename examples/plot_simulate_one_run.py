"""
Simulate one run and plot it
============================

The paper's random road at 100 km/h (Sec. 4.1), the passive suspension and
the approximation-free controller with the printed parameter set. The
controller run stops where a normalised error leaves its funnel; the result
says which and when.
"""
import matplotlib.pyplot as plt

import ppfctl

# %%
# Two runs
# --------
# :func:`ppfctl.simulate` takes a scenario name (or a
# :class:`~ppfctl.params.scenario.Scenario`), a controller and any overrides, and
# returns a :class:`~ppfctl.simulation.result.SimulationResult`: a
# :class:`control.TimeResponseData` with the run's metrics and status.
passive = ppfctl.simulate("random", "passive", speed_kmh=100, duration=10.0)
proposed = ppfctl.simulate("random", "proposed", speed_kmh=100, duration=10.0)
print("passive :", passive.message, f"RMS {passive.metrics['rms_acc']:.4f} m/s^2")
print("proposed:", proposed.message, proposed.funnel_breach)

# %%
# Signals by name
# ---------------
# Any output or state of the closed loop: ``res.outputs["zs_ddot"]``,
# ``res.outputs["tyre_load_ratio"]``, the controller's ``res.outputs["xi3"]``, ...
print(proposed.output_labels)

fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
for res in (passive, proposed):
    axes[0].plot(res.time, res.outputs["zs_ddot"], lw=0.7, label=res.controller)
    axes[1].plot(res.time, res.outputs["tyre_load_ratio"], lw=0.7)
axes[2].plot(proposed.time, proposed.outputs["xi3"], lw=0.7, color="C1")
axes[2].axhline(1.0, ls="--", color="k", lw=0.6)
axes[2].axhline(-1.0, ls="--", color="k", lw=0.6)
if proposed.funnel_breach:
    for ax in axes:
        ax.axvline(proposed.funnel_breach["time"], color="C3", lw=0.6, ls=":")
axes[0].set_ylabel("sprung acc. [m/s²]")
axes[1].set_ylabel("tyre-load ratio")
axes[2].set_ylabel(r"$\xi_3$ (funnel wall at $\pm 1$)")
axes[2].set_xlabel("time [s]")
axes[0].legend()
fig.tight_layout()
plt.show()
