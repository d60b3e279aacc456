"""
Build your own closed loop from the blocks
==========================================

:func:`ppfctl.closed_loop` wires the paper's loop for you. Here the same
blocks are wired by hand with :func:`control.interconnect`, for a different
car (heavier body, stiffer spring), so that you can swap in your own
parameters, your own road or your own controller, and simulate it with
python-control's :func:`control.input_output_response`. The same loop run by
the compiled engine (:func:`ppfctl.simulate`) gives the same answer.
"""
import dataclasses

import control
import matplotlib.pyplot as plt
import numpy as np

import ppfctl
from ppfctl.blocks.signals import CONTROLLER_INPUTS
from ppfctl.blocks.controllers.proposed import proposed_block
from ppfctl.params.roads import BumpRoad
from ppfctl.params.model import ControllerParams, SuspensionParams
from ppfctl.blocks.plant import plant_block
from ppfctl.blocks.reference import reference_block
from ppfctl.blocks.roads import road_blocks

# %%
# The blocks
# ----------
# Every block is a :class:`control.NonlinearIOSystem` with named signals.
# Your car: any field of :class:`~ppfctl.params.model.SuspensionParams` (the others
# keep Table 1's values).
car = SuspensionParams(m_s=320.0, m_u=35.0, k_s1=22000.0, c_s1=1500.0)
road = BumpRoad(speed_kmh=40.0, height=0.1, length=5.0)   # eq. (58)
T = 1.5                                                   # horizon [s]

plant = plant_block(car)                    # eq. (1)-(3), (55): inputs u, zr, zr_dot, w
reference = reference_block()               # eq. (6)-(8), Table 2: input a_base
controller = proposed_block(ControllerParams(), theta=1 / car.m_s)   # eq. (13)-(18)
roads = road_blocks(road, T)                # outputs zr, zr_dot
print(plant)

# %%
# Wiring by signal name
# ---------------------
# The controller measures the plant states and the reference states; the
# reference is driven by the unsprung-mass acceleration (eq. 6). The plant's
# disturbance input ``w`` is left unconnected, i.e. zero (add
# :func:`ppfctl.blocks.roads.disturbance_block` and connect ``plant.w`` for Table 5's).
connections = [["plant.u", "controller.u"], ["reference.a_base", "plant.zu_ddot"],
               ["plant.zr", "road.zr"], ["plant.zr_dot", "road.zr_dot"]]
connections += [[f"controller.{s}", f"{'reference' if s.startswith('y') else 'plant'}.{s}"]
                for s in CONTROLLER_INPUTS]
loop = control.interconnect(
    [plant, reference, controller, *roads],
    connections=connections, inplist=[],
    outlist=["plant.zs_ddot", "plant.z1", "controller.u", "controller.xi3"],
    outputs=["zs_ddot", "z1", "u", "xi3"],
    check_unused=False,          # unwired outputs (and the input w) are fine here
    name="my_car")
print(loop.state_labels)

# %%
# Simulate with python-control
# ----------------------------
# The loop is stiff (the log barrier of eq. 12 near a funnel wall): use an
# implicit method.
t = np.arange(0.0, T + 1e-9, 1e-3)
resp = control.input_output_response(
    loop, t, 0, X0=np.zeros(loop.nstates), solve_ivp_method="Radau",
    solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-9})
print("python-control:", resp.success)

# %%
# The same loop in the compiled engine
# ------------------------------------
# A :class:`~ppfctl.params.scenario.Scenario` with the same car, road and controller.
scn = dataclasses.replace(ppfctl.paper_scenario("random"), name="my car", plant=car,
                          road=road, duration=T)
fast = ppfctl.simulate(scn, "proposed")
zs = fast.outputs["zs_ddot"]
err = np.max(np.abs(resp.outputs[0] - zs)) / np.max(np.abs(zs))
print(f"compiled engine: {fast.message}; {fast.metrics['engine_time_s']:.3f} s")
print(f"largest difference in zs_ddot: {err:.1e} of its peak")

fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
axes[0].plot(resp.time, resp.outputs[0], label="control.input_output_response")
axes[0].plot(fast.time, fast.outputs["zs_ddot"], "--", label="ppfctl.simulate")
axes[0].set_ylabel("sprung acc. [m/s²]")
axes[0].legend(fontsize=8)
axes[1].plot(resp.time, resp.outputs[2])
axes[1].set_ylabel("force $u$ [N]")
axes[2].plot(resp.time, resp.outputs[3])
axes[2].axhline(1.0, ls=":", color="k")
axes[2].axhline(-1.0, ls=":", color="k")
axes[2].set_ylabel(r"$\xi_3$")
axes[2].set_xlabel("time [s]")
fig.suptitle("A 320 kg car over the bump of eq. (58), proposed controller")
fig.tight_layout()
plt.show()
