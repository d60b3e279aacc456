"""
Ride comfort: ISO 2631 weighting, PSD and transmissibility
==========================================================

The passive suspension, the fuzzy adaptive comparator (FAC) and the
approximation-free controller (the paper's printed set and the ``tuned``
preset of ``ppfctl tune``) on the paper's random road at 100 km/h
(seed 0, 30 s), judged by ISO 2631-1: the :math:`W_k`-weighted RMS
acceleration :math:`a_w`, the vibration dose value and the standard's comfort
reaction; then the spectra behind those numbers and the Bode plots of the
linearised passive car and reference model. See ``docs/comfort.md``.

With the printed parameters the proposed controller leaves its third funnel
after about 4.6 s and the run stops there (the log barrier of eq. 12 is
singular at the wall). Its numbers and spectra cover those seconds only and
are labelled so; they are not comparable to the 30 s runs, least of all the
VDV, which accumulates with time.
"""
# %%
# Four runs
# ---------
import matplotlib.pyplot as plt

import ppfctl
from ppfctl.analysis import comfort
from ppfctl.plotting.spectra import plot_bode, plot_psd, plot_transmissibility, plot_weighting
from ppfctl.params.presets import preset

runs = {c: ppfctl.simulate("random", c, speed_kmh=100, seed=0, duration=30.0)
        for c in ("passive", "fac", "proposed")}
runs["tuned"] = ppfctl.simulate("random", "proposed", speed_kmh=100, seed=0, duration=30.0,
                                overrides=preset("tuned"))
for name, r in runs.items():
    m = r.metrics
    print(f"{name:9s} t_end {r.t_end:5.2f} s  RMS {m['rms_acc']:.4f}  "
          f"a_w {m['rms_acc_wk']:.4f} m/s^2  VDV {m['vdv']:.4f} m/s^1.75  "
          f"crest {comfort.crest_factor(r.outputs['zs_ddot'], r.time):.2f}  "
          f"-> {comfort.comfort_class(m['rms_acc_wk'])}")
    if not r.completed:
        print(f"{'':9s} {r.message}")

# %%
# Acceleration PSD, plain and weighted
# ------------------------------------
# The weighting keeps 4-8 Hz whole and halves the ~1.2 Hz body mode, so the
# wheel-hop band (13 Hz) counts more in :math:`a_w` than in the plain RMS.
# The plotting functions draw into the axes they are given (``ax=``, as
# python-control's), so the figures here are pyplot's and the gallery shows
# them; called without ``ax`` they make a figure of their own, and with a
# ``path`` they write it as PNG.
labels = list(runs)
results = list(runs.values())
fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
plot_psd(results, labels, ax=axes, title="random road, 100 km/h, seed 0")

# %%
# Transmissibility
# ----------------
# H1 estimate of :math:`|Z_s/Z_r|` from the records; the dashed line is the
# passive car linearised at rest. The proposed run's 4.6 s are a single Welch
# segment, so its coherence is 1 by construction and tells nothing.
fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True,
                         gridspec_kw={"height_ratios": (3, 1)})
plot_transmissibility(results, labels, ax=axes)

# %%
# Bode plots of the linearised models
# -----------------------------------
fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
plot_bode(ax=axes)

# %%
# The weighting filter against ISO 2631-1 Table 3
# -----------------------------------------------
fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True,
                         gridspec_kw={"height_ratios": (3, 1)})
plot_weighting(ax=axes)
plt.show()
