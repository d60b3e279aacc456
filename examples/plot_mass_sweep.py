"""
Sweep the sprung mass (uncertainty)
===================================

Fig. 6 of the paper: the sprung mass varies from 210 kg to 270 kg in steps of
10 kg while the controllers keep the nominal 240 kg
(``controller.m_s_nominal``). A :class:`~ppfctl.studies.sweep.SweepGrid` is the
Cartesian product of controllers, speeds, seeds and swept parameters; the
ranges are inclusive, as on the command line::

    ppfctl sweep --param plant.m_s=210:270:10 --param controller.m_s_nominal=240 \\
                 --controller passive,fac,proposed --duration 3 --out sweep1

:func:`ppfctl.sweep` appends one CSV row per finished run (and resumes an
interrupted sweep); :func:`ppfctl.run_batch` just returns the rows. A short
horizon keeps this example quick: 3 s, before the proposed controller's
funnel breach on this road.
"""
import os
import tempfile

import matplotlib.pyplot as plt

import ppfctl
from ppfctl.studies.sweep import parse_range

masses = parse_range("210:270:10", "plant.m_s")
print(masses)
grid = ppfctl.SweepGrid(controllers=("passive", "fac", "proposed"), speeds_kmh=(100,),
                        seeds=(0,), duration=3.0,
                        params=(("plant.m_s", masses),
                                ("controller.m_s_nominal", (240.0,))))
print(len(grid.runs()), "runs; columns:", ", ".join(grid.columns()[:8]), "...")

out = tempfile.mkdtemp()
rows = ppfctl.sweep(grid, out, workers=1, progress=False)
print(open(os.path.join(out, "results.csv")).readline().strip())

# %%
# Every run reports whether it completed; a run stopped by a funnel breach
# would say where.
for r in rows:
    if not r["completed"]:
        print("stopped early:", r["controller"], r["plant.m_s"], r["breach_signal"],
              r["breach_time"])
print(sum(r["completed"] for r in rows), "of", len(rows), "runs completed")

# %%
# The same runs without the CSV file (``run_batch``) give the same rows.
again = ppfctl.run_batch(grid.runs()[:2], workers=1)
print([round(r["rms_acc"], 5) for r in again], [round(r["rms_acc"], 5) for r in rows[:2]])

# %%
# Plot
# ----
fig, (ax, ax2) = plt.subplots(2, 1, sharex=True, figsize=(6, 6))
passive = {r["plant.m_s"]: r["rms_acc"] for r in rows if r["controller"] == "passive"}
for c, marker in (("passive", "o"), ("fac", "s"), ("proposed", "^")):
    sel = [r for r in rows if r["controller"] == c]
    m = [r["plant.m_s"] for r in sel]
    ax.plot(m, [r["rms_acc"] for r in sel], marker=marker, label=c)
    if c != "passive":
        ax2.plot(m, [r["rms_acc"] / passive[r["plant.m_s"]] for r in sel], marker=marker,
                 label=f"{c} / passive")
ax.set_ylabel("RMS sprung acc. [m/s²]")
ax.legend(fontsize=8)
ax2.axhline(1.0, color="k", lw=0.6)
ax2.set_ylabel("ratio to passive")
ax2.set_xlabel("sprung mass $m_s$ [kg] (controllers assume 240 kg)")
ax2.legend(fontsize=8)
fig.suptitle("Random road, 100 km/h, first 3 s")
fig.tight_layout()
plt.show()
