"""Running a study of ``ppfctl frontier``: its runs through the resumable log
while the fronts are computed in a process of their own, then its table,
figures and docs page.
"""
from __future__ import annotations

import contextlib
import json
import multiprocessing as mp
import os
from typing import Any, Mapping, Sequence

import numpy as np

from ...analysis.frontier import Front, frontier
from ...params.scenario import paper_scenario
from ..sweep import logged_batch
from .figures import plot_study
from .page import write_docs
from .plan import COLUMNS, FrontierStudy, _study_run
from .table import study_table, write_table

__all__ = ["run_study", "load_fronts"]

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
        :func:`ppfctl.studies.sweep.logged_batch`: a rerun repeats no finished run),
        ``fronts.json``, ``table.csv``, ``table.json``, ``table.md`` and
        ``frontier_<V>kmh.png`` per speed.
    workers, scheduler
        See :func:`ppfctl.studies.sweep.run_batch`.
    progress : bool
        Show a progress bar on stderr.
    docs : path-like, optional
        Also write the docs page there (:func:`~ppfctl.studies.frontier.page.write_docs`).

    Returns
    -------
    dict
        ``rows`` (one per run, by ``run_id``), ``table`` (:func:`~ppfctl.studies.frontier.table.study_table`),
        ``fronts`` (``{speed_kmh: Front}``) and ``files`` (name -> path).

    Raises
    ------
    ValueError
        As :func:`ppfctl.studies.sweep.logged_batch`, before any run.
    """
    from ...simulation.simulate import warm_up

    out_dir = os.fspath(out_dir)
    fronts_path = os.path.join(out_dir, "fronts.json")
    cached = _cached_fronts(fronts_path, study.speeds_kmh, study.front)
    record = study.to_dict()
    with contextlib.ExitStack() as stack:
        pending = None if cached is not None else stack.enter_context(
            _fronts_in_background(study.speeds_kmh, study.front))
        if scheduler is None:  # workers forked after it share the loaded engines
            warm_up(tuple(dict.fromkeys(study.resolved(c)[0] for c in study.controllers)))
        rows = logged_batch(study.runs(), out_dir, columns=COLUMNS, record=record,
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
