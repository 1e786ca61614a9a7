"""One task's run: the method dispatch, the polish's share of the budget, the runs row, on single-threaded BLAS.

A method is its record in :mod:`tendon_model.specs.algorithms`; its run function, named there,
lives in :mod:`.pymoo_methods` (GA, DE, CMA-ES, NSGA-II/III), :mod:`.scipy_methods` (SLSQP,
scipy's and a numpy DE; the polish too) or a module of its own; what a task records, in
:mod:`.records`.
"""

from __future__ import annotations

import importlib
import json
import sys
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from ..analysis.robust import robust_summary, summary_line
from ..model.contact import in_contact
from ..model.cost import design_objectives
from ..model.gripper import Gripper
from ..model.stroke import stroke_metrics
from ..results.schema import problem_record
from ..specs.algorithms import method
from ..specs.study import Task, algorithm_seed
from .problems import EvaluationCounter
from .records import MethodResult, TaskResult, initial_point
from .scipy_methods import polish

__all__ = ["run_task", "prepare", "method_run", "polish_budget", "single_threaded_blas", "multi_threaded_blas"]


_BLAS_LOCK = threading.Lock()
_BLAS_STATE = {"depth": 0, "limiter": None}


def _load_blas_libraries() -> None:
    """Load every BLAS a task can call, so that a limit set now covers them all.

    threadpoolctl limits only the libraries loaded when the limit is set. scipy ships its own
    OpenBLAS, loaded on the first ``import scipy.linalg`` (SLSQP, Latin hypercubes, pymoo's
    CMA-ES): loaded inside the first task of a fresh process, it ran on every core, and that
    task's SLSQP rows differed from every later task's.
    """
    import scipy.linalg  # noqa: F401
    import scipy.optimize  # noqa: F401


def multi_threaded_blas() -> list[str]:
    """The loaded BLAS libraries that run more than one thread (file names)."""
    from threadpoolctl import threadpool_info

    return [Path(i["filepath"]).name for i in threadpool_info() if i["user_api"] == "blas" and i["num_threads"] != 1]


_CLEAN_AT = {"modules": -1}  # len(sys.modules) when multi_threaded_blas last found nothing, under the limit


def _escaped_blas() -> list[str]:
    """:func:`multi_threaded_blas`, skipped while no module has been imported since it last found
    none under the held limit: a BLAS library comes with the import of an extension module, and
    listing the loaded libraries (threadpoolctl) took a millisecond or more per task."""
    if len(sys.modules) == _CLEAN_AT["modules"]:
        return []
    escaped = multi_threaded_blas()
    _CLEAN_AT["modules"] = -1 if escaped else len(sys.modules)
    return escaped


@contextmanager
def single_threaded_blas():
    """Run the block with every BLAS a task uses on one thread (threadpoolctl), then restore.

    SLSQP's numbers depend (in the last bits) on OpenBLAS's thread count, and joblib's loky
    workers run with one thread: so every task runs single-threaded, wherever it runs. Counted,
    so that tasks running in several threads of one process (a Dask worker with
    ``--nthreads 2``) restore the counts only when the last one finishes.
    """
    with _BLAS_LOCK:
        if _BLAS_STATE["depth"] == 0:
            _load_blas_libraries()
            _BLAS_STATE["limiter"] = threadpool_limits(limits=1, user_api="blas")
            _CLEAN_AT["modules"] = -1  # a new limit: check the libraries again
        _BLAS_STATE["depth"] += 1
    try:
        yield
    finally:
        with _BLAS_LOCK:
            _BLAS_STATE["depth"] -= 1
            if _BLAS_STATE["depth"] == 0:
                _BLAS_STATE["limiter"].restore_original_limits()
                _CLEAN_AT["modules"] = -1


def run_task(task: Task) -> TaskResult:
    """Run one (algorithm, seed) task serially and return its rows.

    A failure inside the optimiser gives ``status = "failed"`` with the error in ``message``.

    Raises
    ------
    RuntimeError
        A BLAS library loaded during the task escaped the one-thread limit: its numbers could
        depend on the process's history, so they are not returned.
    """
    start = time.perf_counter()
    with single_threaded_blas():
        result = _run_task(task)
        escaped = _escaped_blas()
    if escaped:
        raise RuntimeError(f"task {task.task_id}: BLAS {', '.join(escaped)} ran multi-threaded; results not kept")
    # the thread limit and its check, around the task's own time
    result.timings["threads"] = time.perf_counter() - start - result.run["wall_time_s"]
    return result


def prepare(tasks) -> None:
    """Start-up of a process that will run ``tasks``: import the modules their methods use and
    load the compiled model kernels they call (from numba's cache), so that a task's time is
    its own work, not the process's first imports (1-2 s, once).

    The model is evaluated once per (gripper, problem) at the gripper's initial design, outside
    any counter: nothing a task records changes. A design the model refuses is left to the task
    to report.
    """
    tasks = list(tasks)
    _load_blas_libraries()
    for name in dict.fromkeys(t.algorithm for t in tasks):
        method_run(name)  # imports the run's module
        for module in method(name).modules:
            importlib.import_module(module)
    seen = set()
    for t in tasks:
        key = (t.gripper.sha256, t.problem.to_json())
        if key in seen:
            continue
        seen.add(key)
        try:
            _design_summary(t.gripper, initial_point(t.gripper)[0], t.problem)
        except ValueError:
            pass


def _design_summary(gripper: Gripper, x, spec) -> dict:
    """The runs row's figures of one design: paper cost, FTE at q*, whole stroke, feasibility."""
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):
        nan = float("nan")
        return dict.fromkeys(_SUMMARY, nan) | {"in_contact_stroke": False} | problem_record(gripper, x, spec)
    obj = design_objectives(gripper, x)
    stroke = stroke_metrics(gripper, x)  # one whole-stroke evaluation for the three summaries
    contact_min = float(stroke.contact_min)
    return {
        "best_cost": float(obj.cost),
        "fte_design": float(obj.fte),
        "fte_min_stroke": float(stroke.fte_min),
        "fte_mean_stroke": float(stroke.fte_mean),
        "contact_min_stroke": contact_min,
        "in_contact_stroke": bool(in_contact(contact_min)),
        **problem_record(gripper, x, spec),  # feasible, every other objective, the constraint values
    }


_SUMMARY = ("best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke")


def method_run(name: str) -> Callable[[Task, EvaluationCounter, int], MethodResult]:
    """The run function of the method ``name``: its record's ``run``, imported from ``"module:function"``."""
    run = method(name).run
    if callable(run):
        return run
    module, _, function = run.partition(":")
    return getattr(importlib.import_module(module), function)


def polish_budget(task: Task) -> int:
    """Evaluations a task keeps for its polish: ``polish_share`` of the budget (at least one
    SLSQP step: 2 + n_variables), 0 where the run does not polish."""
    if not method(task.algorithm).polishes or not task.options.get("polish", False):
        return 0
    reserve = max(int(round(task.budget * task.options["polish_share"])), 2 + task.gripper.n_variables)
    return min(reserve, task.budget - 1)


def _run_task(task: Task) -> TaskResult:
    start = time.perf_counter()
    gripper = task.gripper
    counter = EvaluationCounter(gripper, task.budget, task.problem)
    seed = algorithm_seed(task.algorithm, task.seed)
    result = TaskResult(run={}, generations=counter.generations)  # the rows counter.record appends
    status = "ok"
    reserve = polish_budget(task)
    unpolished, n_evals_polish = None, 0
    timings = result.timings
    timings.update(record=0.0, summary=0.0, polish=0.0)
    clock = time.perf_counter
    try:
        counter.budget = task.budget - reserve  # the global phase leaves the polish its share
        t0 = clock()
        found = method_run(task.algorithm)(task, counter, seed)
        best_x, message = found.x, found.message
        result.pareto.extend(found.pareto)
        timings["global"] = clock() - t0 - counter.record_time  # generation rows: bookkeeping
        counter.budget = task.budget
        if reserve and found.success and counter.remaining > 0:
            t0 = clock()
            unpolished = _design_summary(gripper, best_x, task.problem)
            t1 = clock()
            timings["summary"] += t1 - t0
            recorded = counter.record_time
            polished = polish(task, counter, best_x)
            timings["polish"] = clock() - t1 - (counter.record_time - recorded)
            best_x, n_evals_polish = polished.x, polished.n_evals - found.n_evals
            message += (
                f"; polished by SLSQP from {found.n_evals} evaluations ({n_evals_polish} used): {polished.message}"
            )
    except Exception as exc:  # noqa: BLE001 - recorded in the run's row
        status, message, best_x = "failed", f"{type(exc).__name__}: {exc}", counter.best_x
    if best_x is None:
        best_x = np.full(gripper.n_variables, np.nan)
        status = "failed"
    best_x = np.asarray(best_x, dtype=float)
    t0 = clock()
    summary = _design_summary(gripper, best_x, task.problem)
    robust = task.problem.robust
    if robust is not None and np.all(np.isfinite(best_x)):
        if task.problem.needs_robust:
            message += f"; every evaluation used {robust.n_samples} uncertainty samples"
        message += "; " + summary_line(robust_summary(gripper, best_x, robust), robust)
    timings["summary"] += clock() - t0
    if unpolished is None:
        unpolished = summary
    result.run = {
        "study": task.study,
        "task_id": task.task_id,
        "algorithm": task.algorithm,
        "label": task.label,
        "seed": int(task.seed),
        "problem": task.problem.label,
        "objectives": task.problem.to_json(),
        "gripper": gripper.name,
        "options": json.dumps(task.options, sort_keys=True),
        "budget": int(task.budget),
        "n_evals": int(counter.n_evals),
        "n_configurations": int(round(counter.n_configurations)),
        **dict(zip(gripper.variable_names, map(float, best_x), strict=True)),
        **summary,
        "polished": n_evals_polish > 0,
        "n_evals_polish": int(n_evals_polish),
        **{f"{k}_unpolished": v for k, v in unpolished.items() if k != "constraint_values"},
        "wall_time_s": time.perf_counter() - start,
        "status": status,
        "message": message,
    }
    result.model_time = counter.model_time
    timings["record"] = counter.record_time
    timings.setdefault("global", 0.0)  # the optimiser failed before it was timed
    timings["other"] = result.run["wall_time_s"] - sum(timings.values())
    return result
