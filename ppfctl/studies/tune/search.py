"""The search of a controller's parameters (``ppfctl tune``).

:func:`tune` minimises the RMS sprung acceleration of the proposed controller
(eq. 13-18), or of any registered controller over bounds on its named
parameters, over a set of roads with :func:`scipy.optimize.differential_evolution`
and writes the best set as dotted overrides (for the proposed controller, a
file that ``--params`` accepts). The
quantities searched are those of :mod:`ppfctl.studies.tune.space`, each
candidate is scored by :mod:`ppfctl.studies.tune.objective`, and the best is
verified over the full horizon and compared on held-out roads
(:mod:`ppfctl.studies.tune.report`).
"""
from __future__ import annotations

import inspect
import json
import math
import os
import time
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from ..records import json_default
from ...loop.registry import (ControllerSpec, controller_names, get_controller,
                              register_controller)
from ...params.scenario import paper_scenario
from .objective import DEFAULT_CONTROLLER, REFERENCE, Candidate, RunLog, TuneProblem, _Evaluator
from .report import (_comparison, _comparison_md, _verification, _verification_md,
                     _write_candidates)
from .space import _fail

__all__ = ["TuneResult", "check_tune_args", "tune"]


# --------------------------------------------------------------------------
# The search and its reports
# --------------------------------------------------------------------------
@dataclass
class TuneResult:
    """What :func:`tune` found and wrote.

    Attributes
    ----------
    best : Candidate
        The set written to ``params.json`` (verified over the full horizon).
    verified : bool
        `best` kept every constraint over the full horizon on the tuning roads.
    candidates : list of Candidate
        Every candidate of the search, in evaluation order.
    comparison : dict
        Held-out comparison (``comparison.json``).
    verification : list of dict
        Verification reports of the best set, one per road and speed.
    n_simulated, n_reused : int
        Runs simulated by this call, and runs taken from the log.
    wall_time_s : float
    files : dict
        Name -> path of everything written.
    """

    best: Candidate
    verified: bool
    candidates: list
    comparison: dict
    verification: list
    n_simulated: int
    n_reused: int
    wall_time_s: float
    files: dict


def _check_out(out_dir: str, problem: TuneProblem) -> None:
    """Refuse an unusable folder or one holding another problem, before writing."""
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        _fail("out", out_dir, "a folder (it exists and is not one)")
    spec_path = os.path.join(out_dir, "tune.json")
    if os.path.exists(spec_path):
        with open(spec_path) as fh:
            old = json.load(fh)
        # a folder written before the problem named its controller tuned the default
        old.setdefault("controller", DEFAULT_CONTROLLER)
        new = json.loads(json.dumps(problem.to_dict()))
        if old != new:
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            _fail("out", out_dir, "a new folder: it holds a tuning of another problem "
                  f"(differs in {', '.join(diff)})")
    parent = os.path.dirname(os.path.abspath(out_dir))
    target = out_dir if os.path.isdir(out_dir) else parent
    if not os.path.isdir(target) or not os.access(target, os.W_OK):
        _fail("out", out_dir, "a writable folder (or one that can be created)")


def check_tune_args(problem: TuneProblem, out_dir: str | os.PathLike, *,
                    holdout: Sequence[int] = (100, 101, 102, 103, 104),
                    verify_duration: float | None = None) -> tuple[tuple, float]:
    """Check the folder, held-out seeds and verification horizon of :func:`tune`.

    Returns
    -------
    (holdout, verify_duration)
        As :func:`tune` uses them: ``(0,)`` without a random road, and the
        paper's horizon by default.

    Raises
    ------
    ValueError
        Seeds that overlap the tuning seeds, a bad horizon, a file where the
        folder should be, an unwritable place, or a folder of another problem.
    """
    holdout = tuple(holdout)
    if "random" in problem.scenarios:
        if not holdout or any(isinstance(s, bool) or not isinstance(s, (int, np.integer))
                              or s < 0 for s in holdout):
            _fail("holdout", holdout, "integers >= 0")
        if set(holdout) & set(problem.seeds):
            _fail("holdout", holdout, f"disjoint from the tuning seeds {problem.seeds}")
    else:
        holdout = (0,)
    if verify_duration is None:
        verify_duration = max(paper_scenario(n).duration for n in problem.scenarios)
    if not (isinstance(verify_duration, (int, float)) and math.isfinite(verify_duration)
            and verify_duration > 0):
        _fail("verify_duration", verify_duration, "a finite number > 0")
    _check_registered(problem.controller)
    _check_out(os.fspath(out_dir), problem)
    return holdout, float(verify_duration)


def _check_registered(controller) -> None:
    """Refuse a spec whose name the registry holds for another controller."""
    if isinstance(controller, ControllerSpec) and \
            controller.name in controller_names(include_internal=True) and \
            get_controller(controller.name) != controller:
        _fail("controller", controller.name, "a name not registered for another controller "
              "(the runs find the tuned controller by name)")


def _de_kwargs(seed: int) -> dict:
    """The seed argument of differential_evolution (``rng`` since SciPy 1.15)."""
    from scipy.optimize import differential_evolution

    name = "rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"
    return {name: seed}


def _search(ev: _Evaluator, budget: int, seed: int, popsize: int) -> None:
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    bounds = ev.problem.space.box()
    d = len(bounds)
    pop = max(5, min(budget, popsize * d))
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    init = lo + qmc.LatinHypercube(d=d, seed=seed).random(pop) * (hi - lo)

    def objective(X):  # X has shape (d, S): the whole population at once
        return np.array([c.objective for c in ev.evaluate(X.T)])

    differential_evolution(objective, bounds, maxiter=max(0, budget // pop - 1), init=init,
                           polish=False, vectorized=True, updating="deferred",
                           **_de_kwargs(seed))


def _finalists(cands: Iterable[Candidate], n: int) -> list[Candidate]:
    feasible = sorted((c for c in cands if c.feasible), key=lambda c: c.objective)
    if feasible:
        return feasible[:n]
    ranked = sorted((c for c in cands if c.assessment.get("worst")),
                    key=lambda c: c.objective)
    return ranked[:1] or sorted(cands, key=lambda c: c.objective)[:1]


def _verify_best(ev: _Evaluator, finalists: list[Candidate], duration: float
                 ) -> tuple[Candidate, Candidate, bool]:
    """The first finalist feasible over the full horizon (else the least violating).

    Returns ``(search candidate, full-horizon candidate, verified)``.
    """
    full = ev.evaluate_values([c.values for c in finalists], duration)
    for c, f in zip(finalists, full):
        if f.feasible:
            return c, f, True
    k = int(np.argmin([f.objective for f in full]))
    return finalists[k], full[k], False


def tune(problem: TuneProblem, out_dir: str | os.PathLike, *, budget: int = 200,
         seed: int = 0, popsize: int = 5, holdout: Sequence[int] = (100, 101, 102, 103, 104),
         verify_duration: float | None = None, verify_top: int = 3,
         compare_speeds: Sequence[float] | None = None, aim: float = 0.8,
         workers: int | None = None, scheduler: Any = None, progress: bool = True,
         command: str | None = None) -> TuneResult:
    """Search a controller's parameters; verify, compare and write the best.

    Parameters
    ----------
    problem : TuneProblem
        Roads, search horizon, metric, limits, search space and controller (a
        :class:`~ppfctl.loop.registry.ControllerSpec` not registered yet is
        registered, so that worker processes find it by name).
    out_dir : path-like
        Results folder (created). Holds ``tune.json`` (the problem; a folder
        of another problem is refused), ``runs.jsonl`` (the resumable log),
        ``params.json``, ``verification.md``/``.json``, ``comparison.md``/
        ``.json``, ``candidates.csv`` and ``tradeoff.png``.
    budget : int
        Candidates to evaluate (>= 1): differential evolution with a
        population of ``min(budget, popsize * dimensions)`` (at least 5) for
        ``budget // population`` generations.
    seed : int
        Seed of the initial Latin hypercube and of differential evolution.
    popsize : int
        Population per searched dimension.
    holdout : sequence of int
        Random-road seeds of the comparison, disjoint from ``problem.seeds``.
    verify_duration : float, optional
        Horizon of the verification and comparison (default: the paper's, 50 s
        for the random road, 10 s for bump and sine).
    verify_top : int
        Feasible search candidates tried, best first, over the full horizon;
        the first that keeps every constraint there is the result.
    compare_speeds : sequence of float, optional
        Speeds of the verification and the comparison (default: the tuning
        speeds). Tuning on the extreme speeds and comparing on all saves
        time: the fraction of passive hardly depends on the speed, and the
        constraints bind at the highest.
    aim : float
        Reduction against passive (0.8 = 80 %) the comparison checks on every
        held-out seed and speed.
    workers, scheduler
        Local processes or a Dask scheduler (:func:`ppfctl.run_batch`).
    progress : bool
        Show a progress bar (tqdm, stderr).
    command : str, optional
        The command line, recorded in ``params.json``.

    Returns
    -------
    TuneResult

    Raises
    ------
    ValueError
        Bad arguments or an unusable folder -- before anything is written.

    Examples
    --------
    >>> import tempfile
    >>> from ppfctl.studies.tune.space import SearchSpace
    >>> from ppfctl.studies.tune.objective import TuneProblem
    >>> from ppfctl.studies.tune.search import tune
    >>> prob = TuneProblem(speeds_kmh=(100,), seeds=(0,), duration=0.5,
    ...                    space=SearchSpace(fixed={"r": 1, "l": 1, "w1": 0.08,
    ...                                             "w2": 10, "w3": 100}))
    >>> res = tune(prob, tempfile.mkdtemp(), budget=5, holdout=(9,),
    ...            verify_duration=0.5, workers=1, progress=False)   # doctest: +SKIP
    >>> res.n_simulated > 0                                          # doctest: +SKIP
    True
    """
    t0 = time.perf_counter()
    out_dir = os.fspath(out_dir)
    for name, v, low in (("budget", budget, 1), ("popsize", popsize, 1),
                         ("verify_top", verify_top, 1), ("seed", seed, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            _fail(name, v, f"an integer >= {low}")
    if not (isinstance(aim, (int, float)) and 0 < aim < 1):
        _fail("aim", aim, "a fraction in (0, 1)")
    holdout, verify_duration = check_tune_args(problem, out_dir, holdout=holdout,
                                               verify_duration=verify_duration)
    compare_speeds = problem.speeds_kmh if compare_speeds is None else \
        TuneProblem(speeds_kmh=compare_speeds).speeds_kmh

    if isinstance(problem.controller, ControllerSpec):
        register_controller(problem.controller, replace=True)
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "tune.json"), "w") as fh:
        json.dump(problem.to_dict(), fh, indent=2)
    log = RunLog(os.path.join(out_dir, "runs.jsonl"))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=budget * len(problem.cases()), desc="tune", unit="run")
    ev = _Evaluator(problem, log, workers, scheduler, bar)
    _warm_up(problem.controller_name)
    try:
        _search(ev, budget, seed, popsize)
    finally:
        if bar is not None:
            bar.close()
    search_s = time.perf_counter() - t0
    ev.bar = None
    cands = list(ev.candidates)
    best, best_full, verified = _verify_best(ev, _finalists(cands, verify_top),
                                             verify_duration)
    reports = _verification(ev, best.overrides, verify_duration, compare_speeds)
    cmp = _comparison(ev, best.overrides, verify_duration, holdout, compare_speeds, aim)

    files = {n: os.path.join(out_dir, n) for n in (
        "params.json", "verification.md", "verification.json", "comparison.md",
        "comparison.json", "candidates.csv", "tradeoff.png", "runs.jsonl", "tune.json")}
    record = {"name": "tuned", "controller": problem.controller_name,
              "scenario": ",".join(problem.scenarios), "command": command,
              "overrides": best.overrides, "values": best.values,
              "objective_search": best.objective, "ratios_search": best.ratios,
              "full_horizon": {"duration": verify_duration, "feasible": best_full.feasible,
                               "ratios": best_full.ratios, "worst": best_full.assessment["worst"],
                               "reason": best_full.assessment["reason"]},
              "verified": verified, "problem": problem.to_dict(), "budget": budget,
              "holdout": list(holdout), "compare_speeds": list(compare_speeds),
              "seed": seed, "popsize": popsize, "candidates": len(cands),
              "feasible_candidates": sum(c.feasible for c in cands),
              "search_wall_time_s": search_s,
              "runs_simulated": ev.n_simulated, "runs_reused": ev.n_reused}
    with open(files["params.json"], "w") as fh:
        json.dump(record, fh, indent=2, default=json_default)
    with open(files["verification.json"], "w") as fh:
        json.dump(reports, fh, indent=2, default=json_default)
    with open(files["verification.md"], "w") as fh:
        fh.write(_verification_md(reports, problem.limits, verify_duration))
    with open(files["comparison.json"], "w") as fh:
        json.dump(cmp, fh, indent=2, default=json_default)
    with open(files["comparison.md"], "w") as fh:
        fh.write(_comparison_md(cmp))
    _write_candidates(files["candidates.csv"], cands)
    from ...plotting.runs import plot_tradeoff

    plot_tradeoff(cands, best, problem, files["tradeoff.png"])
    return TuneResult(best, verified, cands, cmp, reports, ev.n_simulated, ev.n_reused,
                      time.perf_counter() - t0, files)


def _warm_up(controller: str) -> None:
    """Load the compiled engine and the tuned controller's kernels in this process,
    so forked workers inherit them."""
    from ...simulation.simulate import simulate

    for name in dict.fromkeys((REFERENCE, controller)):
        simulate("random", name, duration=1e-3)
