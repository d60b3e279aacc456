"""Every controller on the same roads against the analytic frontier (``ppfctl frontier``).

A :class:`FrontierStudy` runs each controller on the random road of eq. (56)
at every speed and seed -- the same noise sequences for all of them -- through
the resumable log of :func:`ppfctl.sweep.logged_batch`, computes the
analytic frontier of :func:`ppfctl.frontier.frontier` at each speed, and
writes per speed a figure (:func:`plot_study`), a table (:func:`study_table`:
CSV, JSON and Markdown) and, optionally, the docs page *How good is it?*
(:func:`docs_page`).

Controllers
-----------
A controller is a registered name (:func:`ppfctl.registry.controller_names`)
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
  (:func:`frontier_distance`). The front is the linearised car's stationary
  optimum; the runs start from rest and are nonlinear.
"""
from __future__ import annotations

import contextlib
import csv
import itertools
import json
import math
import multiprocessing as mp
import os
import shutil
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .frontier import Front, frontier, frontier_at
from .metrics import METRIC_NAMES, rms
from .params import load_params, paper_scenario
from .plotting import _figure, _finish
from .registry import controller_names, get_controller
from .sweep import RESULT_METRICS, logged_batch, run_one

__all__ = ["DEFAULT_CONTROLLERS", "DEFAULT_SPEEDS", "DEFAULT_SEEDS", "TABLE_COLUMNS",
           "FRONT_FLAGS",
           "FrontierStudy", "parse_controller", "run_study", "load_fronts",
           "frontier_distance", "study_table", "plot_study", "write_table",
           "format_table", "docs_page", "write_docs"]

#: The comparison of a paper: passive, the classical baselines, the LQR family,
#: the fuzzy adaptive comparators (without and with its funnel) and the proposed
#: controller as printed and with the shipped ``tuned`` preset.
DEFAULT_CONTROLLERS = ("passive", "skyhook", "groundhook", "hybrid", "lqr", "lqr-cancel",
                       "fac", "fac-ppf", "proposed", "proposed@tuned")
#: Speeds [km/h] of Table 3.
DEFAULT_SPEEDS = (20.0, 40.0, 60.0, 100.0)
#: Seeds of the random road.
DEFAULT_SEEDS = (0, 1, 2, 3, 4)

#: The RMS dynamic tyre-load ratio of a run, a metric of the study.
RMS_TYRE = "rms_tyre_ratio"
_ROW_METRICS = RESULT_METRICS + (() if RMS_TYRE in RESULT_METRICS else (RMS_TYRE,))
_COLUMNS = ("run_id", "controller", "speed_kmh", "seed") + _ROW_METRICS

#: Columns of :func:`study_table`.
TABLE_COLUMNS = ("speed_kmh", "controller", "runs", "completed", "rms_acc", "rms_acc_min",
                 "rms_acc_max", "reduction_pct", "peak_tyre_ratio", "rms_tyre_ratio",
                 "peak_deflection_m", "peak_force_n", "frontier_rms_acc", "frontier_ratio",
                 "frontier_position")


def parse_controller(text: str) -> tuple[str, str, dict]:
    """``(label, registered name, overrides)`` of a controller ``NAME[@PRESET]``.

    Parameters
    ----------
    text : str
        A registered name or ``module:attr`` (loaded and registered), then
        optionally ``@`` and a parameter set (``paper``, ``tuned`` or a
        ``params.json``; :func:`ppfctl.params.load_params`).

    Returns
    -------
    tuple
        The label (`text` stripped), the controller's registered name and the
        preset's dotted overrides (empty without a preset).

    Raises
    ------
    ValueError
        An unknown controller (the message lists the registered ones) or preset.

    Examples
    --------
    >>> from ppfctl.frontier_study import parse_controller
    >>> label, name, overrides = parse_controller("proposed@tuned")
    >>> label, name, round(overrides["controller.k3"], 3)
    ('proposed@tuned', 'proposed', 21.93)
    """
    from .registry import load_controller, register_controller

    label = str(text).strip()
    ref, at, preset = label.partition("@")
    if ":" in ref:
        spec = load_controller(ref)
        if spec.name not in controller_names():
            register_controller(spec)
        name = spec.name
    elif ref in controller_names():
        name = ref
    else:
        raise ValueError(f"controller = {ref!r} is invalid: must be one of "
                         + ", ".join(controller_names()) + " or module:attr, optionally "
                         "followed by @PRESET")
    if at and not preset:
        raise ValueError(f"controller = {label!r} is invalid: '@' must be followed by a "
                         "parameter set (paper, tuned or a params.json)")
    try:
        overrides = load_params(preset) if at else {}
    except ValueError as exc:
        raise ValueError(f"controller = {label!r} is invalid: {exc}") from None
    return label, name, dict(overrides)


#: The ``ppfctl frontier`` flag of each option of the front (:func:`ppfctl.frontier.frontier`).
FRONT_FLAGS = {"n_points": "--front-points", "deflection_limit": "--front-deflection-limit",
               "force_limit": "--front-force-limit", "measured": "--front-measured",
               "noise": "--front-noise"}


def _check_options(front: Mapping[str, Any]) -> dict:
    """The front's options, checked before any run (the front is computed last)."""
    rules = {"n_points": (lambda v: isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                          and v >= 2, "an integer >= 2"),
             "deflection_limit": (lambda v: isinstance(v, (int, float)) and math.isfinite(v)
                                  and v > 0, "a finite number > 0 [m]"),
             "force_limit": (lambda v: isinstance(v, (int, float)) and math.isfinite(v)
                             and v > 0, "a finite number > 0 [N]"),
             "measured": (lambda v: v in ("plant", "full"), "'plant' or 'full'"),
             "noise": (lambda v: v in ("held", "white"), "'held' or 'white'")}
    for k, v in front.items():
        if k not in rules:
            raise ValueError(f"front option {k!r} is invalid: must be one of "
                             + ", ".join(rules))
        ok, rule = rules[k]
        if not ok(v):
            raise ValueError(f"front option {k} = {v!r} is invalid: must be {rule}")
    return dict(front)


@dataclass(frozen=True)
class FrontierStudy:
    """The runs of ``ppfctl frontier``: controllers x speeds x seeds on the random road.

    Parameters
    ----------
    controllers : tuple of str
        Controllers as :func:`parse_controller` reads them; ``"passive"`` is
        put first when missing.
    speeds_kmh : tuple of float
        Road speeds.
    seeds : tuple of int
        Random-road seeds, the same for every controller.
    duration : float
        Horizon of every run [s].
    output_dt : float
        Output sampling period of each run [s].
    front : dict
        Keyword arguments of :func:`ppfctl.frontier.frontier` (``n_points``,
        ``deflection_limit``, ``force_limit``, ``measured``, ``noise``); its
        defaults otherwise.

    Raises
    ------
    ValueError
        An empty or repeated list, an unknown controller or preset, a speed
        <= 0, a seed that is not an integer >= 0 or a bad horizon -- before
        any run.

    Examples
    --------
    >>> from ppfctl.frontier_study import FrontierStudy
    >>> s = FrontierStudy(controllers=("fac",), speeds_kmh=(100,), seeds=(0, 1), duration=2)
    >>> s.controllers, len(s.runs())
    (('passive', 'fac'), 4)
    """

    controllers: tuple = ("passive",)
    speeds_kmh: tuple = DEFAULT_SPEEDS
    seeds: tuple = DEFAULT_SEEDS
    duration: float = 50.0
    output_dt: float = 1e-3
    front: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("controllers", "speeds_kmh", "seeds"):
            if isinstance(getattr(self, name), (str, int, float)):
                object.__setattr__(self, name, (getattr(self, name),))
        for name in ("controllers", "speeds_kmh", "seeds"):
            if not tuple(getattr(self, name)):
                raise ValueError(f"{name} is empty: the study has no runs")
        speeds = []
        for v in self.speeds_kmh:
            try:
                v = float(v)
            except (TypeError, ValueError):
                v = math.nan
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"speed = {v!r} is invalid: must be a finite number > 0")
            speeds.append(v)
        if len(set(speeds)) != len(speeds):
            raise ValueError(f"speeds = {tuple(speeds)} is invalid: a speed is listed twice")
        object.__setattr__(self, "speeds_kmh", tuple(speeds))
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
                raise ValueError(f"seed = {s!r} is invalid: must be an integer >= 0")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds = {tuple(self.seeds)} is invalid: a seed is listed twice")
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        for name in ("duration", "output_dt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} is invalid: must be a finite number > 0")
        labels = tuple(str(c).strip() for c in self.controllers)
        for c in labels:
            if labels.count(c) > 1:
                raise ValueError(f"controller = {c!r} is invalid: it is listed twice")
        if "passive" not in labels:
            labels = ("passive",) + labels
        resolved = {c: parse_controller(c) for c in labels}
        object.__setattr__(self, "controllers", labels)
        object.__setattr__(self, "_resolved", resolved)
        object.__setattr__(self, "front", _check_options(self.front))

    def resolved(self, label: str) -> tuple[str, dict]:
        """``(registered name, overrides)`` of a controller label."""
        _, name, overrides = self._resolved[label]
        return name, overrides

    def runs(self) -> list[dict]:
        """Every run as a spec of :func:`ppfctl.sweep.run_one` plus its ``label``.

        The stiff controllers' runs come first, so that the longest runs do
        not finish alone at the end of a parallel batch; ``run_id`` is the
        index in ``controllers x speeds x seeds``.
        """
        out = []
        for i, (c, v, s) in enumerate(itertools.product(self.controllers, self.speeds_kmh,
                                                        self.seeds)):
            name, overrides = self.resolved(c)
            out.append({"run_id": i, "label": c, "controller": name, "scenario": "random",
                        "speed_kmh": v, "seed": s, "params": overrides,
                        "duration": float(self.duration), "disturbance": False,
                        "output_dt": float(self.output_dt)})
        return sorted(out, key=lambda r: not get_controller(r["controller"]).stiff)

    def to_dict(self) -> dict:
        """JSON-ready description (the log's ``sweep.json``): labels, the overrides
        each stands for, speeds, seeds, horizon and output step."""
        d = {"study": "frontier", "controllers": list(self.controllers),
             "overrides": {c: self.resolved(c)[1] for c in self.controllers},
             "speeds_kmh": list(self.speeds_kmh), "seeds": list(self.seeds),
             "duration": float(self.duration), "output_dt": float(self.output_dt)}
        return json.loads(json.dumps(d))


def _study_run(spec: dict) -> dict:
    """One run's row of ``results.csv``: :func:`~ppfctl.sweep.run_one`'s, labelled."""
    if RMS_TYRE in METRIC_NAMES:
        row = run_one(spec)
    else:
        # a run's metrics do not carry the RMS tyre load: computed from its output
        row = run_one(dict(spec, attributes=("time", "outputs", "output_labels")))
        t, y, labels = (row.pop(k) for k in ("time", "outputs", "output_labels"))
        row[RMS_TYRE] = (rms(y[labels.index("tyre_load_ratio")], t) if t.size
                         else None)
    out = {k: row[k] for k in _ROW_METRICS}
    out.update(run_id=spec["run_id"], controller=spec["label"], speed_kmh=spec["speed_kmh"],
               seed=spec["seed"])
    return out


def _front_record(front: Front) -> dict:
    return {"speed_kmh": front.speed_kmh, "rms_tyre": front.rms_tyre.tolist(),
            "rms_acc": front.rms_acc.tolist(), "rms_deflection": front.rms_deflection.tolist(),
            "rms_force": front.rms_force.tolist(), "weights": list(front.weights),
            "passive": front.passive, "measured": front.measured}


def _front_of(record: Mapping) -> Front:
    arr = {k: np.asarray(record[k], dtype=float)
           for k in ("rms_tyre", "rms_acc", "rms_deflection", "rms_force")}
    return Front(float(record["speed_kmh"]), arr["rms_tyre"], arr["rms_acc"],
                 arr["rms_deflection"], arr["rms_force"], tuple(record["weights"]),
                 dict(record["passive"]), record["measured"])


def _front_records(speeds: Sequence[float], options: Mapping) -> list[dict]:
    """The fronts at `speeds` as JSON records (a worker's task)."""
    import warnings

    from scipy.linalg import LinAlgWarning

    with warnings.catch_warnings():
        # the sweep's extreme weightings make ill-conditioned Riccati solves; the
        # covariance of the gain returned is exact all the same, so each point is a
        # design that exists
        warnings.simplefilter("ignore", LinAlgWarning)
        fronts = frontier(paper_scenario("random"), speeds=tuple(speeds), **options)
    return [_front_record(fronts[float(v)]) for v in speeds]


#: BLAS thread variables set to 1 for the process computing the fronts.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def _fronts_in_background(speeds: Sequence[float], options: Mapping):
    """Compute the fronts in a fresh process while the runs proceed; yields its result.

    The front solves thousands of 6x6 matrix exponentials: a multi-threaded
    BLAS makes them ~10-30x slower on a loaded 2-core machine, and a process
    reads its thread count only when it starts, hence a spawned one with one
    thread. If the runs fail, the process is ended at once.
    """
    saved = {k: os.environ.get(k) for k in _BLAS_THREADS}
    os.environ.update(dict.fromkeys(_BLAS_THREADS, "1"))
    try:
        pool = mp.get_context("spawn").Pool(1)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        yield pool.apply_async(_front_records, (list(speeds), dict(options)))
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


def load_fronts(out_dir: str | os.PathLike) -> dict[float, Front]:
    """The fronts a study stored in ``DIR/fronts.json`` (``{speed_kmh: Front}``)."""
    with open(os.path.join(os.fspath(out_dir), "fronts.json")) as fh:
        data = json.load(fh)
    return {float(r["speed_kmh"]): _front_of(r) for r in data["fronts"]}


def _cached_fronts(path: str, speeds: Sequence[float], options: Mapping) -> list | None:
    """The stored fronts of `path` when they are those of `speeds` and `options`."""
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        data = json.load(fh)
    if data.get("options") != json.loads(json.dumps(dict(options))) \
            or [r["speed_kmh"] for r in data.get("fronts", [])] != list(speeds):
        return None
    return data["fronts"]


def run_study(study: FrontierStudy, out_dir: str | os.PathLike, *, workers: int | None = None,
              scheduler: Any = None, progress: bool = True,
              docs: str | os.PathLike | None = None) -> dict:
    """Run a study (resuming its log), then write its fronts, table and figures.

    Parameters
    ----------
    study : FrontierStudy
        The runs.
    out_dir : path-like
        Results folder: ``sweep.json`` and ``results.csv`` (the log of
        :func:`ppfctl.sweep.logged_batch`: a rerun repeats no finished run),
        ``fronts.json``, ``table.csv``, ``table.json``, ``table.md`` and
        ``frontier_<V>kmh.png`` per speed.
    workers, scheduler
        See :func:`ppfctl.sweep.run_batch`.
    progress : bool
        Show a progress bar on stderr.
    docs : path-like, optional
        Also write the docs page there (:func:`write_docs`).

    Returns
    -------
    dict
        ``rows`` (one per run, by ``run_id``), ``table`` (:func:`study_table`),
        ``fronts`` (``{speed_kmh: Front}``) and ``files`` (name -> path).

    Raises
    ------
    ValueError
        As :func:`ppfctl.sweep.logged_batch`, before any run.
    """
    from .simulate import warm_up

    out_dir = os.fspath(out_dir)
    fronts_path = os.path.join(out_dir, "fronts.json")
    cached = _cached_fronts(fronts_path, study.speeds_kmh, study.front)
    record = study.to_dict()
    with contextlib.ExitStack() as stack:
        pending = None if cached is not None else stack.enter_context(
            _fronts_in_background(study.speeds_kmh, study.front))
        if scheduler is None:  # workers forked after it share the loaded engines
            warm_up(tuple(dict.fromkeys(study.resolved(c)[0] for c in study.controllers)))
        rows = logged_batch(study.runs(), out_dir, columns=_COLUMNS, record=record,
                            runner=_study_run, workers=workers, scheduler=scheduler,
                            progress=progress, desc="frontier")
        fronts_rec = cached if pending is None else pending.get()
    if cached is None:
        with open(fronts_path, "w") as fh:
            json.dump({"options": json.loads(json.dumps(study.front)), "fronts": fronts_rec},
                      fh, indent=1)
    fronts = {float(r["speed_kmh"]): _front_of(r) for r in fronts_rec}
    table = study_table(rows, fronts, study.controllers)
    files = write_table(table, out_dir)
    for v in study.speeds_kmh:
        path = os.path.join(out_dir, _figure_name(v))
        plot_study(rows, v, fronts[v], path=path)
        files[_figure_name(v)] = path
    if docs is not None:
        files["docs"] = write_docs(docs, table, [files[_figure_name(v)]
                                                 for v in study.speeds_kmh], study)
    return {"rows": rows, "table": table, "fronts": fronts, "files": files}


def _figure_name(speed_kmh: float) -> str:
    return f"frontier_{speed_kmh:g}kmh.png"


def frontier_distance(front: Front, rms_acc: float, rms_tyre: float
                      ) -> tuple[float | None, float | None, str]:
    """A controller's distance to the frontier at its own RMS tyre load.

    Parameters
    ----------
    front : Front
        The speed's front.
    rms_acc, rms_tyre : float
        The controller's RMS acceleration [m/s^2] and RMS dynamic tyre-load ratio.

    Returns
    -------
    tuple
        ``(frontier RMS acceleration, ratio rms_acc / it, position)``.
        ``position`` is ``"within"`` the front's range of tyre loads
        (:func:`ppfctl.frontier.frontier_at`); ``"above"`` it: no design of
        the sweep needs that much tyre load, the front's last point (its
        lowest acceleration) is the reference and the ratio a lower bound of
        the distance; or ``"below"`` it: no design of the sweep holds the
        tyre load that low within its limits, and there is no ratio (None).

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.frontier import Front
    >>> from ppfctl.frontier_study import frontier_distance
    >>> f = Front(100.0, np.array([0.1, 0.2]), np.array([0.2, 0.1]), np.zeros(2),
    ...           np.zeros(2), ({}, {}), {"rms_acc": 0.26}, "plant")
    >>> ref, ratio, where = frontier_distance(f, 0.3, 0.15)
    >>> round(ref, 12), round(ratio, 12), where
    (0.15, 2.0, 'within')
    >>> frontier_distance(f, 0.3, 0.05)
    (None, None, 'below')
    """
    lo, hi = float(front.rms_tyre[0]), float(front.rms_tyre[-1])
    if not math.isfinite(rms_tyre) or rms_tyre < lo:
        return None, None, "below"
    if rms_tyre > hi:
        ref, where = float(front.rms_acc[-1]), "above"
    else:
        ref, where = frontier_at(front, rms_tyre), "within"
    return ref, rms_acc / ref, where


def _values(rows: Sequence[dict], key: str) -> np.ndarray:
    return np.array([r[key] for r in rows if r[key] is not None], dtype=float)


def study_table(rows: Sequence[dict], fronts: Mapping[float, Front],
                controllers: Sequence[str] | None = None) -> list[dict]:
    """Per speed and controller: the seeds' summary and the distance to the frontier.

    Parameters
    ----------
    rows : sequence of dict
        Run rows (``results.csv``: ``controller`` is the label).
    fronts : mapping
        ``{speed_kmh: Front}``.
    controllers : sequence of str, optional
        Order of the controllers (default: as they first appear in `rows`).

    Returns
    -------
    list of dict
        :data:`TABLE_COLUMNS`: ``runs`` and ``completed`` counts; ``rms_acc``
        mean (and the seeds' min and max) [m/s^2]; ``reduction_pct``
        :math:`100(1 - \\overline{a}/\\overline{a}_{passive})` (None without
        passive runs); ``peak_tyre_ratio``, ``peak_deflection_m`` and
        ``peak_force_n`` the largest over the seeds; ``rms_tyre_ratio`` the
        mean; ``frontier_rms_acc``, ``frontier_ratio`` and
        ``frontier_position`` of :func:`frontier_distance`.

    Examples
    --------
    >>> import numpy as np
    >>> from ppfctl.frontier import Front
    >>> from ppfctl.frontier_study import study_table
    >>> f = Front(100.0, np.array([0.1, 0.2]), np.array([0.2, 0.1]), np.zeros(2),
    ...           np.zeros(2), ({}, {}), {"rms_acc": 0.26}, "plant")
    >>> run = dict(speed_kmh=100.0, completed=True, max_tyre_load_ratio=0.5,
    ...            max_deflection=0.01, max_force=100.0)
    >>> rows = [dict(run, controller="passive", rms_acc=0.4, rms_tyre_ratio=0.25),
    ...         dict(run, controller="x", rms_acc=0.3, rms_tyre_ratio=0.15)]
    >>> t = study_table(rows, {100.0: f})
    >>> round(t[1]["reduction_pct"], 9), round(t[1]["frontier_ratio"], 9)
    (25.0, 2.0)
    >>> t[0]["frontier_position"]
    'above'
    """
    order = list(dict.fromkeys(controllers or [r["controller"] for r in rows]))
    out = []
    for v in sorted({float(r["speed_kmh"]) for r in rows}):
        at_v = [r for r in rows if float(r["speed_kmh"]) == v]
        passive = _values([r for r in at_v if r["controller"] == "passive"], "rms_acc")
        for c in order:
            rs = [r for r in at_v if r["controller"] == c]
            if not rs:
                continue
            acc, tyre = _values(rs, "rms_acc"), _values(rs, RMS_TYRE)
            mean_acc = float(np.mean(acc)) if acc.size else math.nan
            mean_tyre = float(np.mean(tyre)) if tyre.size else math.nan
            ref, ratio, where = frontier_distance(fronts[v], mean_acc, mean_tyre)

            def peak(key):
                x = _values(rs, key)
                return float(np.max(x)) if x.size else None

            out.append({
                "speed_kmh": v, "controller": c, "runs": len(rs),
                "completed": sum(bool(r["completed"]) for r in rs),
                "rms_acc": mean_acc,
                "rms_acc_min": float(np.min(acc)) if acc.size else None,
                "rms_acc_max": float(np.max(acc)) if acc.size else None,
                "reduction_pct": (100.0 * (1.0 - mean_acc / float(np.mean(passive)))
                                  if passive.size else None),
                "peak_tyre_ratio": peak("max_tyre_load_ratio"), "rms_tyre_ratio": mean_tyre,
                "peak_deflection_m": peak("max_deflection"), "peak_force_n": peak("max_force"),
                "frontier_rms_acc": ref, "frontier_ratio": ratio, "frontier_position": where})
    return out


_MARKERS = "osD^vP*Xph<>"


def plot_study(rows: Sequence[dict], speed_kmh: float, front: Front | None = None,
               path: str | os.PathLike | None = None, *, title: str = "", ax=None) -> Figure:
    """RMS acceleration against the peak and the RMS dynamic tyre-load ratio at one speed.

    Parameters
    ----------
    rows : sequence of dict
        Run rows (``results.csv``); those at `speed_kmh` are drawn.
    speed_kmh : float
        The speed.
    front : Front, optional
        Drawn as a line on the RMS panel.
    path : path-like, optional
        PNG file to write.
    title : str
        Default: the speed and the seeds' count.
    ax : array of 2 Axes, optional
        Draw into these (peak panel, RMS panel).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Each controller is one marker at the mean over its seeds, with error bars
    from the smallest to the largest seed's value on both axes; the marker is
    hollow (face colour ``"none"``) when a run stopped early. The peak panel
    has the tyre-load limit of eq. (4), a ratio of 1, as a vertical line.

    Examples
    --------
    >>> from ppfctl.frontier_study import plot_study
    >>> run = dict(speed_kmh=100.0, seed=0, controller="passive", completed=True,
    ...            rms_acc=0.26, max_tyre_load_ratio=0.2, rms_tyre_ratio=0.04)
    >>> fig = plot_study([run], 100.0)
    >>> [a.get_xlabel() for a in fig.axes]
    ['peak tyre-load ratio', 'RMS dynamic tyre-load ratio']
    """
    at_v = [r for r in rows if float(r["speed_kmh"]) == float(speed_kmh)]
    fig, axes = _figure(ax, (1, 2), (11, 4.6), sharey=True)
    peak_ax, rms_ax = axes[0]
    colours = [f"C{i}" for i in range(10)]
    labels = list(dict.fromkeys(r["controller"] for r in at_v))
    for i, c in enumerate(labels):
        rs = [r for r in at_v if r["controller"] == c]
        hollow = not all(r["completed"] for r in rs)
        y = _values(rs, "rms_acc")
        colour, marker = colours[i % len(colours)], _MARKERS[i % len(_MARKERS)]
        for a, key in ((peak_ax, "max_tyre_load_ratio"), (rms_ax, RMS_TYRE)):
            x = _values(rs, key)
            if not (x.size and y.size):
                continue
            xm, ym = float(np.mean(x)), float(np.mean(y))
            a.errorbar([xm], [ym], xerr=[[xm - x.min()], [x.max() - xm]],
                       yerr=[[ym - y.min()], [y.max() - ym]], fmt="none", ecolor=colour,
                       elinewidth=0.8, capsize=2)
            a.plot([xm], [ym], linestyle="none", marker=marker, markersize=8,
                   markeredgecolor=colour, markerfacecolor="none" if hollow else colour,
                   label=c + (" (stopped early)" if hollow else ""))
    peak_ax.axvline(1.0, color="k", linestyle="--", linewidth=1.0,
                    label="tyre-load limit, eq. (4)")
    if front is not None:
        rms_ax.plot(front.rms_tyre, front.rms_acc, color="k", linewidth=1.2,
                    label=f"analytic frontier (LQR, {front.measured} states)")
    peak_ax.set_xlabel("peak tyre-load ratio")
    rms_ax.set_xlabel("RMS dynamic tyre-load ratio")
    peak_ax.set_ylabel("RMS sprung acceleration [m/s$^2$]")
    for a in (peak_ax, rms_ax):
        a.set_yscale("log")
        a.grid(True, which="both", alpha=0.3)
    rms_ax.legend(fontsize=7, loc="upper right")
    peak_ax.legend(handles=peak_ax.get_lines()[-1:], fontsize=7, loc="upper right")
    n = len({r["seed"] for r in at_v})
    return _finish(fig, ax, path, title or f"{speed_kmh:g} km/h, {n} seed{'s' * (n != 1)} "
                   "(marker: mean; bars: seeds' range; hollow: a run stopped early)")


def write_table(table: Sequence[dict], out_dir: str | os.PathLike) -> dict:
    """Write `table` as ``table.csv``, ``table.json`` and ``table.md``; their paths."""
    out_dir = os.fspath(out_dir)
    files = {n: os.path.join(out_dir, n) for n in ("table.csv", "table.json", "table.md")}
    with open(files["table.csv"], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TABLE_COLUMNS)
        w.writeheader()
        w.writerows(table)
    with open(files["table.json"], "w") as fh:
        json.dump(list(table), fh, indent=1)
    with open(files["table.md"], "w") as fh:
        fh.write(format_table(table))
    return files


def _f(v, spec: str) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def format_table(table: Sequence[dict], speed_kmh: float | None = None) -> str:
    """Markdown of :func:`study_table` (one speed, or every speed with a column for it).

    Examples
    --------
    >>> from ppfctl.frontier_study import format_table
    >>> row = dict(speed_kmh=100.0, controller="x", runs=2, completed=1, rms_acc=0.1,
    ...            reduction_pct=60.0, peak_tyre_ratio=0.7, rms_tyre_ratio=0.2,
    ...            peak_deflection_m=0.03, peak_force_n=1500.0, frontier_rms_acc=0.05,
    ...            frontier_ratio=2.0, frontier_position="above")
    >>> format_table([row], 100.0).splitlines()[2]
    '| x | 1 / 2 | 0.1 | 60.0 % | 0.700 | 0.200 | 30.0 | 1500 | 0.05 | ≥ 2.00 |'
    """
    rows = [r for r in table if speed_kmh is None or r["speed_kmh"] == float(speed_kmh)]
    lead = "" if speed_kmh is not None else "| V [km/h] "
    lines = [lead + "| controller | completed / runs | RMS acc. [m/s²] | reduction vs passive "
             "| peak tyre-load ratio | RMS tyre-load ratio | peak deflection [mm] "
             "| peak force [N] | frontier RMS acc. [m/s²] | distance to frontier |",
             ("" if speed_kmh is not None else "|---:") + "|---|---:|---:|---:|---:|---:|---:"
             "|---:|---:|---:|"]
    for r in rows:
        ratio = {"within": _f(r["frontier_ratio"], ".2f"),
                 "above": "≥ " + _f(r["frontier_ratio"], ".2f"),
                 "below": "below the front"}[r["frontier_position"]]
        defl = None if r["peak_deflection_m"] is None else 1e3 * r["peak_deflection_m"]
        lines.append(
            ("" if speed_kmh is not None else f"| {r['speed_kmh']:g} ")
            + f"| {r['controller']} | {r['completed']} / {r['runs']} | {_f(r['rms_acc'], '.4g')} "
            f"| {_f(r['reduction_pct'], '.1f')} % | {_f(r['peak_tyre_ratio'], '.3f')} "
            f"| {_f(r['rms_tyre_ratio'], '.3f')} | {_f(defl, '.1f')} "
            f"| {_f(r['peak_force_n'], '.0f')} | {_f(r['frontier_rms_acc'], '.4g')} | {ratio} |")
    return "\n".join(lines) + "\n"


def _command(study: Mapping, docs: str) -> str:
    """The ``ppfctl frontier`` command of a study record (the results folder left generic)."""
    return ("ppfctl frontier --speeds " + ",".join(f"{v:g}" for v in study["speeds_kmh"])
            + " --seeds " + ",".join(str(s) for s in study["seeds"])
            + f" --duration {study['duration']:g} --controllers "
            + ",".join(study["controllers"])
            + "".join(f" {FRONT_FLAGS[k]} {v}" for k, v in study.get("front", {}).items())
            + f" --out frontier-study --docs {docs}")


def docs_page(table: Sequence[dict], figures: Mapping[float, str], study: Mapping,
              docs_path: str = "docs/frontier.md") -> str:
    """The docs page *How good is it?* (Markdown) from a study's table.

    Parameters
    ----------
    table : sequence of dict
        :func:`study_table`.
    figures : mapping
        ``{speed_kmh: figure path relative to the page}``.
    study : mapping
        :meth:`FrontierStudy.to_dict` and ``front``, the front's options (the
        study's command is quoted).
    docs_path : str
        The page's path as the quoted command names it.

    Returns
    -------
    str
    """
    speeds = sorted({r["speed_kmh"] for r in table})
    parts = [
        "# How good is it?", "",
        f"Generated by `{_command(study, docs_path)}` (`ppfctl.frontier_study`); do not edit "
        "by hand.", "",
        "Every controller on the same random roads (eq. 56, the seeds "
        + ", ".join(str(s) for s in study["seeds"]) + f", {study['duration']:g} s from rest), "
        "against the best that a force between the two masses can do: the analytic "
        "frontier of `ppfctl.frontier.frontier`, the Pareto front of RMS body "
        "acceleration against RMS dynamic tyre load over a sweep of LQR weightings of "
        "the linearised car, stationary, with RMS deflection and force held within "
        "limits. The front is the linearised car's stationary optimum over state "
        "feedbacks; the runs are the nonlinear car's, from rest. `NAME@PRESET` is a "
        "controller with a parameter set "
        "(`proposed@tuned`: the shipped `tuned` preset; `proposed`: the printed sets).", "",
        "How to read it:", "",
        "- a marker is the mean over the seeds, its bars the seeds' range; a hollow "
        "marker: a run stopped early (a funnel breach), its metrics taken over the time "
        "it ran; *completed / runs* counts them;",
        "- RMS values are means over the seeds, peaks the largest over the seeds; the "
        "reduction is against the passive car's mean RMS acceleration at the same speed;",
        "- *distance to frontier*: the controller's RMS acceleration over the frontier's "
        "at the controller's RMS tyre-load ratio (1 is on the front). Above the front's "
        "range of tyre loads the front's last point is the reference and the value a "
        "lower bound (≥); below it no LQR of the sweep holds the tyre load that low, "
        "and there is no value;",
        "- the peak panel's dashed line is the tyre-load limit of eq. (4): the wheel "
        "leaves the road at a ratio of 1.", ""]
    for v in speeds:
        rows = [r for r in table if r["speed_kmh"] == v]
        parts += [f"## {v:g} km/h", ""]
        near = [r for r in rows if r["frontier_ratio"] is not None
                and r["completed"] == r["runs"] and r["controller"] != "passive"
                and r["peak_tyre_ratio"] is not None and r["peak_tyre_ratio"] < 1.0]
        lead = ("Closest to the frontier among the controllers whose runs all complete "
                "with the wheel on the road (peak tyre-load ratio < 1): ")
        if near:
            best = min(near, key=lambda r: r["frontier_ratio"])
            parts += [lead + f"{best['controller']}, {best['frontier_ratio']:.2f} times the "
                      f"frontier's RMS acceleration at its tyre load "
                      f"({_f(best['reduction_pct'], '.1f')} % below passive).", ""]
        else:
            parts += [lead + "none.", ""]
        if v in figures:
            parts += [f"![RMS acceleration against the peak and the RMS tyre-load ratio at "
                      f"{v:g} km/h]({figures[v]})", ""]
        parts += [format_table(table, v)]
    return "\n".join(parts)


def write_docs(page: str | os.PathLike, table: Sequence[dict], figure_paths: Sequence[str],
               study: FrontierStudy) -> str:
    """Write the docs page, its figures (folder ``<page stem>/`` beside it) and its table.

    The table goes beside the figures as ``table.json``, so that the page can be
    regenerated from it (:func:`docs_page`) without running the study again.

    Returns
    -------
    str
        The page's path.
    """
    page = os.fspath(page)
    stem = os.path.splitext(os.path.basename(page))[0]
    folder = os.path.join(os.path.dirname(os.path.abspath(page)), stem)
    os.makedirs(folder, exist_ok=True)
    figures = {}
    for src in figure_paths:
        name = os.path.basename(src)
        shutil.copyfile(src, os.path.join(folder, name))
        figures[float(name[len("frontier_"):-len("kmh.png")])] = f"{stem}/{name}"
    record = study.to_dict() | {"front": json.loads(json.dumps(study.front))}
    with open(os.path.join(folder, "table.json"), "w") as fh:
        json.dump({"study": record, "table": list(table),
                   "figures": {f"{k:g}": p for k, p in figures.items()}}, fh, indent=1)
    with open(page, "w") as fh:
        fh.write(docs_page(table, figures, record, _docs_name(page)))
    return page


def _docs_name(page: str) -> str:
    """The page's path from its ``docs`` folder on (how the command quotes it)."""
    parts = os.path.abspath(page).split(os.sep)
    return "/".join(parts[parts.index("docs"):]) if "docs" in parts else os.path.basename(page)
