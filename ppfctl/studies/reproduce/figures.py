"""The figures of Sec. 4 (Figs. 4-8): the runs each draws and the mass sweep of
Fig. 6.
"""
from __future__ import annotations

import functools
import os
from typing import Any, Callable, Iterable

from ...loop.registry import get_controller
from ...params.presets import CONTROLLER_PRESETS, controller_preset, preset
from . import FAC, PASSIVE, PROPOSED
from .runs import RunCache
from .tables import _run_record

__all__ = ["mass_sweep", "ROAD_FIGURE_CASES"]


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------
#: Sprung masses of Fig. 6 [kg] (controllers keep the nominal 240 kg).
FIG6_MASSES = tuple(range(210, 271, 10))
_CONTROLLERS3 = (PASSIVE, FAC, PROPOSED)


def mass_sweep(runs: RunCache, masses: Iterable[float] = FIG6_MASSES,
               speed_kmh: float = 100.0, seed: int = 0) -> list[dict]:
    """Fig. 6: RMS acceleration vs the plant's sprung mass, controllers at 240 kg."""
    rows = []
    for m in masses:
        row = {"m_s": m}
        for ctrl in _CONTROLLERS3:
            ov = {"plant.m_s": float(m), "controller.m_s_nominal": 240.0}
            r = runs.get("random", ctrl, speed_kmh, seed, False, ov)
            row[ctrl] = r.metrics["rms_acc"]
            row[f"{ctrl}_completed"] = r.completed
        rows.append(row)
    return rows


#: The curves of Figs. 7-8 (bump and sine road), one ``(label, controller,
#: preset)`` each: a name of :data:`ppfctl.params.presets.PRESETS`, of
#: :data:`~ppfctl.params.presets.CONTROLLER_PRESETS` (a registered controller's
#: shipped set, with its scenario overrides) or a mapping of overrides sets the
#: controller's parameters whatever ``--params`` says (on the printed sets);
#: None leaves the controller's own (``--params`` for the proposed one). With
#: ``--params`` the proposed controller's set is drawn too.
ROAD_FIGURE_CASES = (
    ("passive", "passive", None),
    ("FAC", "fac", None),
    ("proposed (printed set)", "proposed", "paper"),
    ("proposed, ρ20 = 2 (IC holds)", "proposed", {"controller.ppf2.rho0": 2.0}),
    ("proposed, tuned-bumpsine", "proposed", "tuned-bumpsine"),
    ("ppf-h2 (shipped set)", "ppf-h2", "ppfh2"),
)


def _case_overrides(controller: str, name: Any) -> dict:
    """The overrides of a case's preset (see :data:`ROAD_FIGURE_CASES`)."""
    if not isinstance(name, str):
        return dict(name or {})
    if name not in CONTROLLER_PRESETS:
        return preset(name)
    owner, overrides = controller_preset(name)
    if owner != controller:
        raise ValueError(f"preset = {name!r} is invalid for controller {controller!r}: "
                         f"it is a set of {owner!r}")
    return overrides


def _road_figure_cases(params: bool) -> list[tuple[str, str, Any]]:
    """:data:`ROAD_FIGURE_CASES`, and the proposed controller's ``--params`` set if `params`."""
    return list(ROAD_FIGURE_CASES) + ([("proposed (--params)", "proposed", None)]
                                      if params else [])


#: The signals each figure draws (kept in its runs' records).
_FIGURE_SIGNALS = {"fig4": ("zs_ddot",), "fig5": ("tyre_load_ratio", "z1"),
                   "fig7": ("x1", "x2", "y1", "z1"), "fig8": ("x1", "x2", "y1", "z1")}


def _figures(target: str, runs: RunCache, printed: RunCache, out_dir: str, seed: int
             ) -> tuple[str, Any, Callable[[], Any]]:
    """One figure target: the PNG's name, its data for the JSON and the call
    that draws it (a picklable partial, for a worker process); `printed` serves
    the runs of a named set (no ``--params``)."""
    from ...plotting import runs as plotting

    path = os.path.join(out_dir, f"{target}.png")
    signals = _FIGURE_SIGNALS.get(target, ())
    if target in ("fig4", "fig5"):
        res = [runs.get("random", c, 100.0, seed, signals=signals) for c in _CONTROLLERS3]
        panels = (("zs_ddot", "sprung acc. [m/s$^2$]"),) if target == "fig4" else \
            (("tyre_load_ratio", "tyre-load ratio"), ("z1", "deflection $z_1$ [m]"))
        title = ("Fig. 4: sprung-mass acceleration, 100 km/h" if target == "fig4" else
                 "Fig. 5: tyre-load ratio and suspension deflection, 100 km/h")
        data = [{"controller": r.controller} | _run_record(r) for r in res]
        draw = functools.partial(plotting.plot_runs, res, list(_CONTROLLERS3), path,
                                 title=title, panels=panels)
    elif target == "fig6":
        data = mass_sweep(runs, seed=seed)
        draw = functools.partial(plotting.plot_mass_sweep, data, path)
    else:
        road = "bump" if target == "fig7" else "sine"
        cases = _road_figure_cases(bool(runs.params))
        res = []
        for _, ctrl, pre in cases:
            cache = runs if pre is None else printed
            res.append(cache.get(road, ctrl, overrides=_case_overrides(ctrl, pre),
                                 signals=signals))
        data = [{"case": lab, "controller": ctrl, "rms_acc": r.metrics["rms_acc"]}
                | _run_record(r) for (lab, ctrl, _), r in zip(cases, res)]
        # each set's own step-1 funnel (they differ), where it ran: that of the
        # built-in controllers whose first funnel is the scenario's ppf1 (their
        # xi1; a user's kernels, ppf-h2's among them, keep their funnels' own widths)
        funnels = [i for i, ((_, ctrl, _), r) in enumerate(zip(cases, res))
                   if (spec := get_controller(ctrl)).kernel != "user"
                   and "xi1" in spec.funnels and r.n_samples]
        draw = functools.partial(plotting.plot_tracking, res, [lab for lab, _, _ in cases],
                                 path, title=f"Fig. {target[-1]}: {road} road",
                                 funnels=funnels)
    return path, data, draw


def _draw(spec: dict) -> dict:
    """Draw one figure of :func:`_figures` (a worker's task)."""
    spec["draw"]()
    return {}
