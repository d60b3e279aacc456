"""
Drive over a measured road file
===============================

A measured road profile is a CSV file with a header row: ``t,zr`` (time [s],
height [m]), ``t,zr,zr_dot`` or, as here, ``x,zr`` (distance [m]) together
with the speed. :func:`ppfctl.blocks.roads.read_road_csv` reads and checks it (a bad
cell is reported with its line and column) and returns a
:class:`~ppfctl.params.roads.FileRoad`, which any scenario can use. From the shell
the same run is::

    ppfctl simulate --road file --road-file road.csv --speed 36 --controller passive
"""
import csv
import dataclasses
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np

import ppfctl
from ppfctl.blocks.roads import read_road_csv

# %%
# Write a small road file
# -----------------------
# 40 m of road sampled every 5 cm: a little roughness, a 4 cm speed bump at
# 10 m and a 3 cm pothole at 25 m. Your own file would come from a profilometer.
x = np.arange(0.0, 40.0 + 1e-9, 0.05)
rough = 0.002 * np.sin(2 * np.pi * x / 1.7) + 0.001 * np.sin(2 * np.pi * x / 0.6)
bump = np.where(np.abs(x - 10.0) < 0.5, 0.02 * (1 + np.cos(np.pi * (x - 10.0) / 0.5)), 0.0)
pothole = np.where(np.abs(x - 25.0) < 0.3, -0.03, 0.0)
zr = rough + bump + pothole

path = os.path.join(tempfile.mkdtemp(), "road.csv")
with open(path, "w", newline="") as fh:
    w = csv.writer(fh)
    w.writerow(["x", "zr"])
    w.writerows(zip(np.round(x, 4), np.round(zr, 6)))
print(open(path).read()[:60])

# %%
# Read it and simulate
# --------------------
# At 36 km/h (10 m/s) the 40 m take 4 s. ``zr_dot`` is not in the file, so it
# is the finite-difference gradient of ``zr``. The road replaces the random
# road of Sec. 4.1; everything else is the paper's parameter set. The
# proposed controller, with the parameters the paper printed for the random
# road, does not get past the speed bump: :math:`\xi_3` leaves its funnel there and the
# run stops (``funnel_breach``), while the passive car drives on.
road = read_road_csv(path, speed_kmh=36.0)
print(road.t[-1], road.source)
scn = dataclasses.replace(ppfctl.paper_scenario("random"), name="file", road=road,
                          duration=float(road.t[-1]))
passive = ppfctl.simulate(scn, "passive")
proposed = ppfctl.simulate(scn, "proposed")
for r in (passive, proposed):
    print(f"{r.controller:9s} {r.message}; RMS acc. {r.metrics['rms_acc']:.3f} m/s², "
          f"max deflection {r.metrics['max_deflection'] * 1e3:.1f} mm")

# %%
# Plot
# ----
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
axes[0].plot(road.t, road.zr * 1e3, color="0.3")
axes[0].set_ylabel("road $z_r$ [mm]")
for r in (passive, proposed):
    axes[1].plot(r.time, r.outputs["zs_ddot"], lw=0.8, label=r.controller)
    axes[2].plot(r.time, r.outputs["z1"] * 1e3, lw=0.8)
axes[1].set_ylabel("sprung acc. [m/s²]")
axes[1].legend(fontsize=8)
axes[2].set_ylabel("deflection $z_1$ [mm]")
axes[2].set_xlabel("time [s]")
fig.tight_layout()
plt.show()
