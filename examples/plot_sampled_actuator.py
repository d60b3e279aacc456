"""
Sample the controller, add an actuator lag and sensor noise
===========================================================

The paper's controllers are continuous in time and their force appears
instantly. A digital controller samples the states every :math:`T` seconds and
holds its command until the next sample (a zero-order hold); an actuator
follows the command with a lag, saturates, and the sensors are noisy.
``Scenario.actuator`` (:class:`~ppfctl.params.model.ActuatorParams`) describes that
realisation; any run takes it as overrides::

    ppfctl.simulate("random", "fac", overrides={"actuator.period": 1e-3,
                                                "actuator.lag_hz": 30})

or, on the command line, ``ppfctl simulate --set actuator.period=1e-3``.

Here the FAC of the random-road case (its default gains, the best candidate of
the FAC grid) is sampled ever more slowly. Its gain
:math:`\\lambda_2 = 10^4\\,\\mathrm{s^{-1}}` makes the tracking error obey
:math:`\\dot x_{s2} \\approx -\\lambda_2 x_{s2}`; held over :math:`T`, that is
the discrete map :math:`x_{s2} \\mapsto (1 - \\lambda_2 T)\\,x_{s2}`, stable only
for :math:`T < 2/\\lambda_2` = 0.2 ms, i.e. above 5 kHz.
"""
import matplotlib.pyplot as plt
import numpy as np

import ppfctl
from ppfctl.params.scenario import paper_scenario, plant_mismatch

rates = {"continuous": None, "10 kHz": 1e-4, "5 kHz": 2e-4, "2 kHz": 5e-4}
# outputs at 50 kHz: several per hold, so that RMS values see what the car
# does within a hold (the controller's clock runs out of phase with them)
runs = {label: ppfctl.simulate("random", "fac", duration=1.0, output_dt=2e-5,
                               overrides={"actuator.period": period})
        for label, period in rates.items()}
for label, r in runs.items():
    print(f"{label:10s} RMS acc. {r.metrics['rms_acc']:10.4g} m/s²  "
          f"max |u| {r.metrics['max_force']:10.4g} N  {r.message}")

# %%
# At 2 kHz the loop is lost within a few milliseconds: the force grows
# fourfold every sample until the integration gives up (the run reports
# where). At 5 kHz and 10 kHz the FAC keeps the car, at a price: over this
# first second the RMS acceleration rises by 4 % (10 kHz) and 15 % (5 kHz);
# over the paper's 50 s by less (``ppfctl degrade``).
fig, axes = plt.subplots(2, 1, figsize=(7, 6))
for label, r in runs.items():
    keep = r.time <= 0.03
    axes[0].semilogy(r.time[keep] * 1e3, np.abs(r.outputs["u"][keep]) + 1e-3, lw=0.8, label=label)
    if r.completed:
        axes[1].plot(r.time, r.outputs["zs_ddot"], lw=0.6, label=label)
axes[0].set_xlabel("time [ms]")
axes[0].set_ylabel("|force u| [N]")
axes[0].legend(fontsize=8, ncol=2)
axes[1].set_xlabel("time [s]")
axes[1].set_ylabel("sprung acc. [m/s²]")
axes[1].legend(fontsize=8, ncol=3)
fig.suptitle("FAC, random road at 100 km/h: zero-order hold")
fig.tight_layout()
plt.show()

# %%
# An actuator lag and a force limit
# ---------------------------------
# At 10 kHz, a first-order actuator :math:`\dot F = 2\pi f_a (u_k - F)`
# between the held command and the car (solved exactly between samples, from
# rest), and a 300 N limit on the force (``controller.u_max``, which every
# controller honours, sampled or not). ``u`` is then the force applied.
cases = {"no lag": {}, "lag 100 Hz": {"actuator.lag_hz": 100.0},
         "lag 10 Hz": {"actuator.lag_hz": 10.0},
         "|u| <= 300 N": {"controller.u_max": 300.0}}
lagged = {label: ppfctl.simulate("random", "fac", duration=1.0,
                                 overrides={"actuator.period": 1e-4} | over)
          for label, over in cases.items()}
fig, ax = plt.subplots(figsize=(7, 3.2))
for label, r in lagged.items():
    print(f"{label:14s} RMS acc. {r.metrics['rms_acc']:.4f} m/s²  "
          f"max |u| {r.metrics['max_force']:.0f} N")
    keep = (r.time >= 0.4) & (r.time <= 0.6)
    ax.plot(r.time[keep], r.outputs["u"][keep], lw=0.8, label=label)
ax.set_xlabel("time [s]")
ax.set_ylabel("applied force [N]")
ax.legend(fontsize=8, ncol=2)
fig.tight_layout()
plt.show()

# %%
# Sensor noise and a plant that is not the nominal one
# ----------------------------------------------------
# Noise on the measured states :math:`x_1..x_4` is drawn at the samples from
# its own seed (the same seed, the same numbers). The FAC's gain turns 1 mm/s
# of velocity noise into kilonewtons of force noise.
noisy = ppfctl.simulate("random", "fac", duration=1.0, overrides={
    "actuator.period": 1e-4, "actuator.noise_std": (1e-4, 1e-3, 1e-4, 1e-3),
    "actuator.noise_seed": 7})
print(f"sensor noise: RMS acc. {noisy.metrics['rms_acc']:.4f} m/s², "
      f"RMS force {noisy.metrics['rms_force']:.0f} N "
      f"(without: {lagged['no lag'].metrics['rms_force']:.0f} N)")

# %%
# The controllers use only :math:`\theta = 1/m_s` of the plant
# (``controller.m_s_nominal``); :func:`~ppfctl.params.scenario.plant_mismatch` gives the
# overrides of a car that is heavier, or stiffer, than they believe.
over = plant_mismatch(paper_scenario("random"), m_s=0.2, k_s3=0.5, c_s2=0.5)
print(over)
heavy = ppfctl.simulate("random", "fac", duration=1.0, overrides=over)
print(f"mismatched plant: RMS acc. {heavy.metrics['rms_acc']:.6f} m/s² "
      f"(nominal {runs['continuous'].metrics['rms_acc']:.6f}): the FAC learns the "
      "suspension force")

# %%
# ``ppfctl degrade`` runs the whole comparison (the proposed controller too,
# 50 s each, sampling down to 200 Hz); its tables are on the
# *sampled controller and actuator* page of the user guide.
