"""
Tuned gains against the printed ones
====================================

The approximation-free controller with the paper's random-road parameters and
with the set that ``ppfctl tune`` found (the ``tuned`` preset, shipped as
``ppfctl/data/tuned_random.json`` with the command that produced it), next to
the passive suspension, on the paper's random road at 100 km/h (seed 0, 20 s).
See ``docs/tuning.md``.

With the printed set the third funnel is breached after about 4.6 s and the
run stops there; its numbers cover those seconds only. The tuned set runs the
whole horizon inside its funnels.
"""
# %%
# The preset
# ----------
# ``preset("tuned")`` returns dotted overrides of the controller; the file
# also records how they were found.
import json
from importlib import resources

import matplotlib.pyplot as plt

import ppfctl
from ppfctl.params.presets import preset

record = json.loads(resources.files("ppfctl").joinpath("data/tuned_random.json").read_text())
print(record["command"])
for name, value in record["values"].items():
    print(f"  {name:3s} = {value:.4g}")

# %%
# Three runs
# ----------
tuned = preset("tuned")
runs = {
    "passive": ppfctl.simulate("random", "passive", speed_kmh=100, seed=0, duration=20.0),
    "paper set": ppfctl.simulate("random", "proposed", speed_kmh=100, seed=0,
                                 duration=20.0),
    "tuned set": ppfctl.simulate("random", "proposed", speed_kmh=100, seed=0,
                                 duration=20.0, overrides=tuned),
}
passive_rms = runs["passive"].metrics["rms_acc"]
for name, r in runs.items():
    m = r.metrics
    print(f"{name:9s} t_end {r.t_end:5.2f} s  RMS {m['rms_acc']:.4f} m/s^2 "
          f"({100 * (1 - m['rms_acc'] / passive_rms):5.1f} % below passive)  "
          f"tyre-load {m['max_tyre_load_ratio']:.3f}  |u| {m['max_force']:.0f} N")
    if not r.completed:
        print(f"{'':9s} {r.message}")

# %%
# Time histories
# --------------
# The tuned controller holds the body close to the bioinspired reference; the
# price is a lightly damped wheel: the force on the wheel is the sprung mass
# times its acceleration, so isolating the body leaves the tyre load to the
# 14 Hz wheel-hop mode.
fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
for name, r in runs.items():
    axes[0].plot(r.time, r.outputs["zs_ddot"], lw=0.7, label=name)
    axes[1].plot(r.time, r.outputs["tyre_load_ratio"], lw=0.7, label=name)
    axes[2].plot(r.time, r.outputs["u"], lw=0.7, label=name)
axes[0].set_ylabel("sprung acc. [m/s$^2$]")
axes[1].set_ylabel("tyre-load ratio")
axes[1].axhline(0.95, color="k", ls="--", lw=0.8)
axes[1].axhline(-0.95, color="k", ls="--", lw=0.8)
axes[2].set_ylabel("force $u$ [N]")
axes[2].set_xlabel("t [s]")
axes[0].legend(loc="upper right", fontsize=8)
fig.suptitle("Random road, 100 km/h: passive, printed and tuned controllers")
fig.tight_layout()
plt.show()
