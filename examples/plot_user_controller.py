"""
Your own controller: skyhook + groundhook, swept over speeds
============================================================

A controller is two plain functions of ``(t, x, u, params)`` -- here only the
output, the law has no states -- with named measurements taken from the
loop's signals and named parameters. A :class:`~ppfctl.loop.registry.ControllerSpec`
says so; registered, it runs wherever a built-in controller runs
(:func:`ppfctl.simulate` on both engines, :func:`ppfctl.closed_loop`,
sweeps, ``ppfctl simulate --controller module:attr``), at the compiled
engine's speed. The whole controller is the dozen lines below.
"""
import matplotlib.pyplot as plt

import ppfctl
from ppfctl.loop.registry import ControllerSpec, register_controller


def skyhook_groundhook(t, x, u, p):
    """u = [x2, x4]: body and wheel velocity; p = [c_sky, c_ground]."""
    force = -p[0] * u[0] + p[1] * u[1]
    return (force,)   # a tuple: nothing is allocated per call


register_controller(ControllerSpec(
    "sky-ground", outputs=("u",), measurements=("x2", "x4"), output=skyhook_groundhook,
    parameters={"c_sky": 3000.0, "c_ground": 200.0}), replace=True)

# %%
# The controller's parameters are keys like any block's (``--set
# controller.c_sky=...`` on the command line). A sweep over speeds:
grid = ppfctl.SweepGrid(controllers=("passive", "sky-ground"), speeds_kmh=(20, 60, 100),
                        seeds=(0,), duration=10.0)
rows = ppfctl.run_batch(grid.runs(), workers=1)
for r in rows:   # the groundhook term trades comfort for tyre load
    print(f"{r['controller']:>8} {r['speed_kmh']:5.0f} km/h  RMS acc {r['rms_acc']:.4f} "
          f"m/s^2, max tyre load ratio {r['max_tyre_load_ratio']:.3f}")

# %%
fig, ax = plt.subplots()
for c in grid.controllers:
    pts = sorted((r["speed_kmh"], r["rms_acc"]) for r in rows if r["controller"] == c)
    ax.plot(*zip(*pts), "o-", label=c)
ax.set_xlabel("speed [km/h]")
ax.set_ylabel("RMS sprung acceleration [m/s$^2$]")
ax.legend()
plt.show()
