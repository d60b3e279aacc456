"""
An LQR from python-control on the nonlinear car
===============================================

:func:`control.linearize` of the plant block at rest gives the quarter car's
linear model; :func:`control.lqr` designs a state feedback ``u = -K x`` on it.
``ppfctl.simulate`` takes the gain with the names of the signals it
multiplies, ``(K, ("x1", "x2", "x3", "x4"))``, or the same law as a
``control.StateSpace`` whose inputs are those names, and runs it on the
nonlinear car (its hardening spring, its tyre that can leave the road) at
the compiled engine's speed.
"""
import control
import matplotlib.pyplot as plt
import numpy as np

import ppfctl
from ppfctl.blocks.plant import plant_block

plant = plant_block()
lin = control.linearize(plant, np.zeros(plant.nstates), np.zeros(plant.ninputs))
A, B = lin.A, lin.B[:, [plant.input_labels.index("u")]]
# weights: the body's velocity and the suspension's deflection z1 = x1 - x3
Q = np.diag([0.0, 1e4, 0.0, 0.0])
Q += 1e4 * np.outer([1, 0, -1, 0], [1, 0, -1, 0])
K, _, _ = control.lqr(A, B, Q, [[1e-4]])
print("K =", np.round(K, 1))

# %%
# The gain and the equivalent StateSpace give the same run.
states = ("x1", "x2", "x3", "x4")
gain = ppfctl.simulate("random", (K, states), duration=10.0)
ss = control.ss([], [], [], -K, inputs=list(states), outputs=["u"])
same = ppfctl.simulate("random", ss, duration=10.0)
print("max |u_gain - u_ss| =", float(np.max(np.abs(gain.outputs["u"] - same.outputs["u"]))))
passive = ppfctl.simulate("random", "passive", duration=10.0)
for name, r in (("passive", passive), ("LQR", gain)):
    print(f"{name:>8}: RMS acc {r.metrics['rms_acc']:.4f} m/s^2, max |z1| "
          f"{r.metrics['max_deflection'] * 1e3:.1f} mm")

# %%
fig, ax = plt.subplots()
for name, r in (("passive", passive), ("LQR", gain)):
    ax.plot(r.time, r.outputs["zs_ddot"], label=name)
ax.set_xlabel("t [s]")
ax.set_ylabel("sprung acceleration [m/s$^2$]")
ax.legend()
plt.show()
