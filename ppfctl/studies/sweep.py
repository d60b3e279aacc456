"""Batches of runs and resumable parameter sweeps.

A sweep is the Cartesian product of controllers x speeds x seeds x swept
parameters (:class:`SweepGrid`). :func:`sweep` runs it on local processes (or
a Dask cluster) and appends one CSV row per finished run to
``DIR/results.csv``, flushed and synced, so that an interrupted sweep (Ctrl-C
or ``kill -9``) started again with the same grid resumes: no run lost, none
duplicated. ``DIR/sweep.json`` records the grid; a results folder from a
different grid is refused before any run starts.

Notes
-----
Testing hook: with the environment variable ``PPFCTL_SWEEP_HOLD_AFTER=N``
(an integer >= 1) :func:`sweep` stops making progress once it has written N
rows, and waits until it is killed. A test can then kill a sweep known to be
mid-way, on a fast machine or a slow one. It is for tests only; leave it
unset.
"""
from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..loop.registry import controller_names, get_controller
from ..analysis.metrics import METRIC_NAMES
from ..params.scenario import SCENARIOS, paper_scenario
from ..simulation.result import TIMING_FIELDS
from .records import drop_partial_line

__all__ = ["SweepGrid", "parse_range", "run_one", "run_batch", "sweep", "logged_batch",
           "RESULT_METRICS", "read_results"]

#: Per-run result columns after the identifiers and swept parameters.
RESULT_METRICS = METRIC_NAMES + ("completed", "t_end", "breach_signal", "breach_time"
                                 ) + TIMING_FIELDS


def parse_range(text: str, name: str, integer: bool = False) -> tuple:
    """Values of an inclusive range ``start:stop[:step]`` or a list ``a,b,c``.

    Parameters
    ----------
    text : str
        ``"210:270:10"`` (inclusive, as the CLI documents), ``"0:99"`` (step
        1), ``"20,40,60,100"`` or a single value.
    name : str
        What the values are for, used in error messages.
    integer : bool
        Require integers (seeds).

    Examples
    --------
    >>> from ppfctl.studies.sweep import parse_range
    >>> parse_range("210:270:20", "plant.m_s")
    (210.0, 230.0, 250.0, 270.0)
    >>> parse_range("0:3", "--seeds", integer=True)
    (0, 1, 2, 3)
    """
    conv = int if integer else float
    kind = "integers" if integer else "numbers"
    t = str(text).strip()
    try:
        if ":" in t:
            parts = [conv(p) for p in t.split(":")]
            if len(parts) not in (2, 3):
                raise ValueError
            start, stop = parts[0], parts[1]
            step = parts[2] if len(parts) == 3 else conv(1)
            if not step > 0:
                raise ValueError(f"{name} = {text!r} is invalid: the step must be > 0")
            if stop < start:
                raise ValueError(f"{name} = {text!r} is invalid: empty range (stop < start)")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            vals = tuple(conv(start + i * step) for i in range(n))
            if not integer:
                vals = tuple(round(v, 12) for v in vals)
        else:
            vals = tuple(conv(p) for p in t.split(",") if p.strip() != "")
    except ValueError as exc:
        if str(exc).startswith(name):
            raise
        raise ValueError(f"{name} = {text!r} is invalid: must be start:stop[:step] "
                         f"or a comma-separated list of {kind}") from None
    if not vals:
        raise ValueError(f"{name} = {text!r} is invalid: no values")
    if not integer and not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{name} = {text!r} is invalid: values must be finite")
    return vals


@dataclass(frozen=True)
class SweepGrid:
    """The runs of a sweep: controllers x speeds x seeds x swept parameters.

    Parameters
    ----------
    controllers : tuple of str
        Registered controller names (:func:`ppfctl.loop.registry.controller_names`;
        a user's controller once :func:`~ppfctl.loop.registry.register_controller`
        has registered it).
    speeds_kmh : tuple of float
        Road speeds.
    seeds : tuple of int
        Random-road seeds.
    params : tuple of (key, values)
        Swept parameters by dotted key (``("plant.m_s", (210.0, 220.0))``).
    scenario : {"random", "bump", "sine"}
        Base scenario (:func:`~ppfctl.params.scenario.paper_scenario`).
    duration : float
        Horizon of every run [s].
    disturbance : bool
        Add Table 5's disturbance.
    output_dt : float
        Output sampling period of each run (metrics are computed from it).

    Raises
    ------
    ValueError
        An empty grid, an unknown controller, scenario or parameter key, or a
        parameter value that breaks its field's rule -- before any run.
    """

    controllers: tuple = ("passive",)
    speeds_kmh: tuple = (100.0,)
    seeds: tuple = (0,)
    params: tuple = field(default=())
    scenario: str = "random"
    duration: float = 50.0
    disturbance: bool = False
    output_dt: float = 1e-3

    def __post_init__(self) -> None:
        norm = lambda v: tuple(v) if isinstance(v, (list, tuple)) else (v,)  # noqa: E731
        object.__setattr__(self, "controllers", norm(self.controllers))
        object.__setattr__(self, "speeds_kmh", tuple(float(v) for v in norm(self.speeds_kmh)))
        object.__setattr__(self, "seeds", norm(self.seeds))
        object.__setattr__(self, "params", tuple((str(k), tuple(float(x) for x in norm(v)))
                                                 for k, v in self.params))
        if self.scenario not in SCENARIOS:
            raise ValueError(f"scenario = {self.scenario!r} is invalid: must be one of "
                             + ", ".join(SCENARIOS))
        for name in ("controllers", "speeds_kmh", "seeds"):
            if not getattr(self, name):
                raise ValueError(f"{name} is empty: the grid has no runs")
        for c in self.controllers:
            if c not in controller_names():
                raise ValueError(f"controller = {c!r} is invalid: must be one of "
                                 + ", ".join(controller_names()))
        for v in self.speeds_kmh:
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"speed = {v!r} is invalid: must be > 0")
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
                raise ValueError(f"seed = {s!r} is invalid: must be an integer >= 0")
        if self.scenario != "random" and self.seeds != (0,):
            raise ValueError(f"seeds = {self.seeds} is invalid: the {self.scenario!r} road "
                             "is deterministic (leave the seeds at 0)")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration = {self.duration!r} is invalid: must be > 0")
        if not (math.isfinite(self.output_dt) and self.output_dt > 0):
            raise ValueError(f"output_dt = {self.output_dt!r} is invalid: must be > 0")
        keys = [k for k, _ in self.params]
        if len(set(keys)) != len(keys):
            raise ValueError(f"params = {keys} is invalid: a key is swept twice")
        base = paper_scenario(self.scenario)
        for k, vals in self.params:
            if k in ("road.speed_kmh", "road.seed", "duration"):
                raise ValueError(f"--param {k} is invalid: sweep it with --speeds, "
                                 "--seeds or --duration")
            if not vals:
                raise ValueError(f"--param {k} has no values: the grid has no runs")
        # every combination of swept values must make a valid scenario, each
        # controller taking its own parameters (a user's) from it
        for combo in itertools.product(*[v for _, v in self.params]):
            for c in self.controllers:
                base.with_overrides(get_controller(c).split_overrides(
                    dict(zip(keys, combo)))[1])

    def param_keys(self) -> list[str]:
        """The swept parameter keys, in column order."""
        return [k for k, _ in self.params]

    def runs(self) -> list[dict]:
        """Every run as a dict, with a stable ``run_id`` (its index in the grid)."""
        out = []
        value_lists = [v for _, v in self.params]
        for i, (c, v, s, combo) in enumerate(itertools.product(
                self.controllers, self.speeds_kmh, self.seeds,
                itertools.product(*value_lists))):
            out.append({"run_id": i, "controller": c, "scenario": self.scenario,
                        "speed_kmh": v, "seed": s,
                        "params": dict(zip(self.param_keys(), combo)),
                        "duration": self.duration, "disturbance": self.disturbance,
                        "output_dt": self.output_dt})
        return out

    def columns(self) -> list[str]:
        """Column names of ``results.csv``."""
        return (["run_id", "controller", "scenario", "speed_kmh", "seed"]
                + self.param_keys() + list(RESULT_METRICS))

    def to_dict(self) -> dict:
        """JSON-ready description (stored as ``sweep.json``)."""
        d = asdict(self)
        d["params"] = [[k, list(v)] for k, v in self.params]
        for k in ("controllers", "speeds_kmh", "seeds"):
            d[k] = list(d[k])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "SweepGrid":
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        d["params"] = tuple((k, tuple(v)) for k, v in d.get("params", []))
        return cls(**d)


def run_one(spec: dict) -> dict:
    """Simulate one run of a grid and return its result row (no time series).

    `spec` is a dict of :meth:`SweepGrid.runs`. Optional entries:
    ``"attributes"`` names further :class:`~ppfctl.simulation.result.SimulationResult`
    attributes to copy into the row (``("worst_funnel_ratio",)`` for
    :mod:`ppfctl.studies.tune.search`), ``"options"`` more keyword arguments of
    :func:`~ppfctl.simulation.simulate.simulate` (``{"max_steps": 100000}``). Without
    attributes only the run's summary is made
    (:func:`~ppfctl.simulation.simulate.simulate_summary`), not its time response.
    """
    from ..simulation.simulate import simulate, simulate_summary

    kw = {"speed_kmh": spec["speed_kmh"], "duration": spec["duration"],
          "disturbance": spec["disturbance"], "overrides": spec["params"],
          "output_dt": spec["output_dt"], **spec.get("options", {})}
    if spec["scenario"] == "random":
        kw["seed"] = spec["seed"]
    attributes = spec.get("attributes", ())
    if attributes:
        result = simulate(spec["scenario"], spec["controller"], **kw)
        r = result.summary()
    else:
        r = simulate_summary(spec["scenario"], spec["controller"], **kw)
    row = {"run_id": spec["run_id"], "controller": spec["controller"],
           "scenario": spec["scenario"], "speed_kmh": spec["speed_kmh"],
           "seed": spec["seed"]}
    row.update(spec["params"])
    row.update({k: r[k] for k in METRIC_NAMES})
    fb = r["funnel_breach"] or {}
    row.update(completed=r["completed"], t_end=r["t_end"], breach_signal=fb.get("signal", ""),
               breach_time=fb.get("time", ""))
    row.update({k: r[k] for k in TIMING_FIELDS})
    for name in attributes:
        row[name] = getattr(result, name)
    return row


def _default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))


def run_batch(specs: Sequence[dict], workers: int | None = None, scheduler: Any = None,
              on_result: Callable[[dict], None] | None = None,
              runner: Callable[[dict], dict] = run_one) -> list[dict]:
    """Run `specs` (as from :meth:`SweepGrid.runs`) and return their rows.

    Parameters
    ----------
    specs : sequence of dict
        Runs.
    workers : int, optional
        Local worker processes (default: the usable cores); 1 runs in-process.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``"tcp://host:8786"``) or client: runs go to
        that cluster, whose workers must have ppfctl installed.
    on_result : callable, optional
        Called with each row as soon as its run finishes (in completion order).
    runner : callable
        Turns one spec into its row (default :func:`run_one`); another one, a
        module-level function so that workers can import it, runs other
        experiments on the same pool (:func:`ppfctl.studies.degrade.degradation`).

    Returns
    -------
    list of dict
        Rows in completion order.
    """
    rows: list[dict] = []

    def take(row):
        rows.append(row)
        if on_result is not None:
            on_result(row)

    if not specs:
        return rows
    if scheduler is not None:
        from distributed import Client, as_completed as dask_completed

        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futures = client.map(runner, list(specs), pure=False)
            for fut in dask_completed(futures):
                take(fut.result())
        finally:
            if client is not scheduler:
                client.close()
        return rows
    workers = _default_workers() if workers is None else int(workers)
    if workers <= 1:
        for spec in specs:
            take(runner(spec))
        return rows
    import multiprocessing as mp

    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(runner, s) for s in specs]
        try:
            for fut in as_completed(futures):
                take(fut.result())
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    return rows


#: Environment variable of the testing hook (see the module's Notes).
HOLD_AFTER_ENV = "PPFCTL_SWEEP_HOLD_AFTER"


def _hold_after() -> int | None:
    """N of the testing hook ``PPFCTL_SWEEP_HOLD_AFTER=N``, or None when unset."""
    text = os.environ.get(HOLD_AFTER_ENV, "").strip()
    if not text:
        return None
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"{HOLD_AFTER_ENV} = {text!r} is invalid: must be an integer >= 1")
    return n


def read_results(out_dir: str | os.PathLike) -> list[dict]:
    """Rows of ``DIR/results.csv`` (numbers parsed), one per finished run."""
    path = os.path.join(os.fspath(out_dir), "results.csv")
    if not os.path.exists(path):
        return []
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k, v in r.items():
            if k in ("controller", "scenario", "breach_signal"):
                continue
            if v in ("True", "False"):
                r[k] = v == "True"
            elif v == "":
                r[k] = None
            else:
                try:
                    r[k] = int(v) if k in ("run_id", "seed") else float(v)
                except ValueError:
                    pass
    return rows


def logged_batch(runs: Sequence[dict], out_dir: str | os.PathLike, *, columns: Sequence[str],
                 record: dict, runner: Callable[[dict], dict] = run_one,
                 workers: int | None = None, scheduler: Any = None, progress: bool = True,
                 desc: str = "sweep") -> list[dict]:
    """Run `runs` through the resumable log ``DIR/results.csv``; resume if started again.

    The machinery of :func:`sweep`, for a study whose runs are not a
    :class:`SweepGrid`'s (:mod:`ppfctl.studies.frontier`).

    Parameters
    ----------
    runs : sequence of dict
        The runs, each with a unique ``run_id``; `runner` turns one into its row.
    out_dir : path-like
        Results folder (created if needed).
    columns : sequence of str
        Columns of ``results.csv``; every row has exactly these keys.
    record : dict
        JSON-ready description of the runs, stored as ``sweep.json``; a folder
        holding another one is refused.
    runner : callable
        Module-level function (workers import it), default :func:`run_one`.
    workers, scheduler
        See :func:`run_batch`.
    progress : bool
        Show a progress bar on stderr.
    desc : str
        The progress bar's label.

    Returns
    -------
    list of dict
        All rows, ordered by ``run_id``.

    Raises
    ------
    ValueError
        An unwritable folder, or a folder holding results of other runs --
        before any run starts.
    """
    hold_after = _hold_after()
    out_dir = os.fspath(out_dir)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise ValueError(f"out = {out_dir!r} is invalid: it exists and is not a folder")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"out = {out_dir!r} is invalid: cannot create it ({exc.strerror})") \
            from None
    if not os.access(out_dir, os.W_OK):
        raise ValueError(f"out = {out_dir!r} is invalid: the folder is not writable")
    grid_path = os.path.join(out_dir, "sweep.json")
    res_path = os.path.join(out_dir, "results.csv")
    if os.path.exists(grid_path):
        with open(grid_path) as fh:
            old = json.load(fh)
        if old != record:
            diff = sorted(k for k in set(old) | set(record) if old.get(k) != record.get(k))
            raise ValueError(f"out = {out_dir!r} holds results of a different grid "
                             f"(differs in {', '.join(diff)}); use a new folder")
    elif os.path.exists(res_path):
        raise ValueError(f"out = {out_dir!r} has results.csv but no sweep.json: "
                         "not a ppfctl sweep folder")
    columns = list(columns)
    if os.path.exists(res_path):
        drop_partial_line(res_path)
        with open(res_path, newline="") as fh:
            header = next(csv.reader(fh), None)
        if header is not None and header != columns:
            raise ValueError(f"out = {out_dir!r}: results.csv columns do not match the grid")
    else:
        with open(grid_path, "w") as fh:
            json.dump(record, fh, indent=2)
    done = {r["run_id"] for r in read_results(out_dir)}
    pending = [r for r in runs if r["run_id"] not in done]
    new_file = not os.path.exists(res_path) or os.path.getsize(res_path) == 0
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(runs), initial=len(runs) - len(pending), desc=desc,
                   unit="run")
    with open(res_path, "a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        if new_file:
            writer.writeheader()
            fh.flush()

        written = 0

        def write(row):
            nonlocal written
            # one whole line per run, on disk before the next is counted
            buf = io.StringIO()
            csv.DictWriter(buf, fieldnames=columns).writerow(row)
            fh.write(buf.getvalue())
            fh.flush()
            os.fsync(fh.fileno())
            if bar is not None:
                bar.update(1)
            written += 1
            if written == hold_after:  # the testing hook: wait to be killed
                while True:
                    time.sleep(60)

        try:
            run_batch(pending, workers=workers, scheduler=scheduler, on_result=write,
                      runner=runner)
        finally:
            if bar is not None:
                bar.close()
    rows = read_results(out_dir)
    rows.sort(key=lambda r: r["run_id"])
    return rows


def sweep(grid: SweepGrid, out_dir: str | os.PathLike, *, workers: int | None = None,
          scheduler: Any = None, progress: bool = True) -> list[dict]:
    """Run a grid, appending each finished run to ``DIR/results.csv``; resume if started again.

    Parameters
    ----------
    grid : SweepGrid
        The runs.
    out_dir : path-like
        Results folder (created if needed). Holds ``sweep.json`` (the grid) and
        ``results.csv`` (one row per run: ``run_id, controller, scenario,
        speed_kmh, seed``, one column per swept key, then the metrics).
    workers, scheduler
        See :func:`run_batch`.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    list of dict
        All rows of the grid, ordered by ``run_id``.

    Raises
    ------
    ValueError
        An unwritable folder, or a folder holding results of another grid --
        before any run starts.

    Examples
    --------
    >>> import tempfile, ppfctl
    >>> g = ppfctl.SweepGrid(controllers=("passive",), speeds_kmh=(20, 100), seeds=(0,),
    ...                      duration=1.0)
    >>> rows = ppfctl.sweep(g, tempfile.mkdtemp(), workers=1, progress=False)
    >>> [round(r["rms_acc"], 3) for r in rows]
    [0.118, 0.264]
    """
    return logged_batch(grid.runs(), out_dir, columns=grid.columns(), record=grid.to_dict(),
                        workers=workers, scheduler=scheduler, progress=progress)
