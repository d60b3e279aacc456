"""Every controller on the same roads against the analytic frontier (``ppfctl frontier``).

A :class:`~ppfctl.studies.frontier.plan.FrontierStudy` (:mod:`~ppfctl.studies.frontier.plan`)
runs each controller on the random road of eq. (56) at every speed and seed --
the same noise sequences for all of them -- through the resumable log of
:func:`ppfctl.studies.sweep.logged_batch`; :func:`~ppfctl.studies.frontier.run.run_study`
(:mod:`~ppfctl.studies.frontier.run`) computes the analytic frontier of
:func:`ppfctl.analysis.frontier.frontier` at each speed, and writes per speed a
figure (:mod:`~ppfctl.studies.frontier.figures`), a table
(:mod:`~ppfctl.studies.frontier.table`: CSV, JSON and Markdown) and, optionally,
the docs page *How good is it?* (:mod:`~ppfctl.studies.frontier.page`).

The defaults and the front's flags are here, not in a submodule, so that the
command line lists them without importing the simulation.

Controllers
-----------
A controller is a registered name (:func:`ppfctl.loop.registry.controller_names`)
or a user's ``module:attr``, optionally followed by ``@PRESET``: the
controller parameter set ``PRESET`` (``paper``, ``tuned`` or the path of a
``params.json`` of ``ppfctl tune``, as ``--params`` takes it). ``proposed``
is the proposed controller with the printed sets, ``proposed@tuned`` with the
shipped random-road preset. The passive car is always run: it is the
reference of the reduction column.

Conventions
-----------
* A marker of the figure is the mean over the seeds; its error bars span the
  smallest to the largest seed's value. A run that stopped early (a funnel
  breach) is kept, with its metrics over the time it ran, and makes its
  controller's marker hollow; the table counts the completed runs.
* The table's RMS values are means over the seeds; its peaks (tyre-load
  ratio, deflection, force) are the largest over the seeds.
* The distance to the frontier is the controller's mean RMS acceleration over
  the frontier's at the controller's mean RMS dynamic tyre-load ratio
  (:func:`~ppfctl.studies.frontier.table.frontier_distance`). The front is the linearised car's stationary
  optimum; the runs start from rest and are nonlinear.
"""

__all__ = ["DEFAULT_CONTROLLERS", "DEFAULT_SPEEDS", "DEFAULT_SEEDS", "RMS_TYRE", "FRONT_FLAGS"]

#: The comparison of a paper: passive, the classical baselines, the LQR family,
#: the fuzzy adaptive comparators (without and with its funnel), the proposed
#: controller as printed and with the shipped ``tuned`` and ``tuned95`` presets,
#: and ``ppf-h2`` with its shipped set.
DEFAULT_CONTROLLERS = ("passive", "skyhook", "groundhook", "hybrid", "lqr", "lqr-cancel",
                       "fac", "fac-ppf", "proposed", "proposed@tuned", "proposed@tuned95",
                       "ppf-h2@ppfh2")


#: Speeds [km/h] of Table 3.
DEFAULT_SPEEDS = (20.0, 40.0, 60.0, 100.0)


#: Seeds of the random road.
DEFAULT_SEEDS = (0, 1, 2, 3, 4)

#: The RMS dynamic tyre-load ratio of a run (a metric of every run, :mod:`ppfctl.analysis.metrics`).
RMS_TYRE = "rms_tyre_load_ratio"

#: The ``ppfctl frontier`` flag of each option of the front (:func:`ppfctl.analysis.frontier.frontier`).
FRONT_FLAGS = {"n_points": "--front-points", "deflection_limit": "--front-deflection-limit",
               "force_limit": "--front-force-limit", "measured": "--front-measured",
               "noise": "--front-noise"}
