"""Run a study: one task per (algorithm, seed), in parallel across tasks, resumable.

Each task runs serially and vectorised (parallelising inside a pymoo run is slower). Tasks
are spread with joblib: the ``loky`` backend on local cores, or the ``dask`` backend on an
existing Dask cluster. Seeds come from the study file alone, so any number of jobs and
either backend give the same numbers. Each finished task's part file is written as soon as
it arrives; a re-run skips tasks whose part exists, so a study killed at any moment and
restarted ends with exactly the rows of an uninterrupted one.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from concurrent.futures import as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .algorithms import run_task
from .config import Study, StudyError
from .storage import ASSEMBLED_TABLES, assemble, existing_parts, read_part, write_part

__all__ = ["run_study", "StudySummary", "StudyRunning", "Progress", "BACKENDS", "effective_jobs", "study_lock"]

BACKENDS = ("loky", "dask")


@dataclass(frozen=True)
class StudySummary:
    """What :func:`run_study` did."""

    study: str
    out_dir: Path
    n_tasks: int
    n_run: int
    n_skipped: int
    n_failed: int
    best_fte: float
    wall_time_s: float
    model_time_s: float
    files: tuple[Path, ...]
    jobs: int = 1
    failures: tuple[tuple[str, str], ...] = ()
    """(task id, reason) of every failed task."""
    n_infeasible: int = 0
    """Finished tasks whose best design violates a hard constraint (``best_fte`` ignores them)."""
    least_violation: float = float("nan")
    """Where no finished task is feasible: the smallest total violation ``sum max(G, 0)`` of their
    best designs (mm for contact and coordinate constraints); NaN otherwise."""

    @property
    def n_feasible(self) -> int:
        return self.n_tasks - self.n_failed - self.n_infeasible


class Progress:
    """A one-line progress display on a terminal: tasks done / total and the best FTE so far.

    Quiet when ``stream`` is not a TTY (or ``enabled=False``).
    """

    def __init__(
        self, name: str, total: int, done: int = 0, best_fte: float = np.nan, stream=None, enabled: bool | None = None
    ):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.enabled = bool(isatty()) if enabled is None else enabled
        self.name, self.total, self.done, self.best_fte = name, total, done, best_fte
        self.start = time.perf_counter()
        self._draw()

    def update(self, fte: float) -> None:
        self.done += 1
        if np.isfinite(fte) and not fte <= self.best_fte:
            self.best_fte = float(fte)
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        best = f"{self.best_fte:.4f}" if np.isfinite(self.best_fte) else "-"
        elapsed = time.perf_counter() - self.start
        self.stream.write(f"\r{self.name}: {self.done}/{self.total} tasks, best FTE {best}, {elapsed:.0f} s ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _watch_parent(parent_pid: int) -> None:
    """Worker initializer: exit as soon as the process that started the worker is gone.

    A study killed with ``kill -9`` cannot shut its workers down; without this they would
    hold 140-200 MB each until loky's idle timeout, minutes later.
    """

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(0.25)

    threading.Thread(target=watch, name="tendon-parent-watch", daemon=True).start()


# Workers limit BLAS threads through threadpoolctl; the variables only save the threads' start-up.
_WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _local_results(tasks, jobs: int):
    """Yield TaskResults from ``jobs`` loky worker processes, killed on any exit of ours."""
    from joblib.externals.loky import ProcessPoolExecutor

    executor = ProcessPoolExecutor(
        max_workers=jobs, initializer=_watch_parent, initargs=(os.getpid(),), env=_WORKER_ENV
    )
    clean = False
    try:
        futures = [executor.submit(run_task, t) for t in tasks]
        for future in as_completed(futures):
            yield future.result()
        clean = True
    finally:
        if not clean:
            # an interruption, an error or a closed generator: do not leave workers running.
            # Killing them makes loky's manager thread trip over the lost tasks (a KeyError
            # traceback on stderr as we exit); that thread's complaints are expected here.
            previous = threading.excepthook
            threading.excepthook = lambda a: None if a.thread.name == "ExecutorManagerThread" else previous(a)
        executor.shutdown(wait=clean, kill_workers=not clean)


def _parallel_results(tasks, jobs: int, backend: str, scheduler: str | None):
    """Yield TaskResults as they finish (any order)."""
    if backend not in BACKENDS:
        raise ValueError(f"`backend` must be one of {', '.join(BACKENDS)}; got {backend!r}")
    if not tasks:
        return
    if backend == "loky" and jobs == 1:
        for task in tasks:
            yield run_task(task)
        return
    if backend == "loky":
        yield from _local_results(tasks, jobs)
        return
    import joblib

    if not scheduler:
        raise ValueError("`--backend dask` needs `--scheduler ADDRESS` (e.g. tcp://127.0.0.1:8786)")
    try:
        from .cluster import connect
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise ValueError(f"the dask backend needs dask.distributed: {exc}") from None
    client = connect(scheduler)
    try:
        with joblib.parallel_config(backend="dask"):
            parallel = joblib.Parallel(n_jobs=jobs if jobs > 0 else -1, return_as="generator_unordered", batch_size=1)
            yield from parallel(joblib.delayed(run_task)(t) for t in tasks)
    finally:
        client.close()


def effective_jobs(jobs: int, n_tasks: int, backend: str) -> int:
    """The number of parallel tasks actually used: ``jobs``, capped at the number of tasks and,
    on the local backend, at the number of cores (more processes than cores only add start-up
    and switching: ``--jobs 64`` on 2 cores ran a 2-task study 27 times slower)."""
    cap = max(n_tasks, 1)
    if backend == "loky":
        cap = min(cap, os.cpu_count() or 1)
    return max(1, min(jobs, cap))


class StudyRunning(StudyError):
    """Another ``tendon study run`` holds the study folder's lock."""


@contextmanager
def study_lock(out_dir: Path, wait: bool):
    """Hold ``out_dir/.lock`` for the block: one run of a study folder at a time.

    With ``wait`` False a second run stops at once with :class:`StudyRunning`; with ``wait``
    True it waits for the first one to finish (and then finds its tasks done).
    """
    from filelock import FileLock, Timeout

    lock = FileLock(str(out_dir / ".lock"))
    try:
        lock.acquire(timeout=-1 if wait else 0)
    except Timeout:
        raise StudyRunning(
            f"{out_dir}: the study is already running (another `tendon study run` holds {out_dir / '.lock'}); "
            "wait for it to finish, or run again with --wait"
        ) from None
    try:
        yield
    finally:
        lock.release()


def run_study(
    study: Study,
    results,
    jobs: int = 2,
    backend: str = "loky",
    scheduler: str | None = None,
    progress: bool | None = None,
    wait: bool = False,
) -> StudySummary:
    """Run every task of ``study`` that has no successful part file yet, then assemble its tables.

    Parameters
    ----------
    study : Study
        From :func:`tendon_model.studies.config.load_study`.
    results : path
        The results folder; the study writes ``results/<study.name>/``.
    jobs : int
        Parallel tasks; 1 runs in this process. Capped by :func:`effective_jobs`.
    backend : {"loky", "dask"}
        ``"dask"`` runs the tasks on the cluster at ``scheduler`` through joblib's dask backend.
    scheduler : str, optional
        Address of a running Dask scheduler (dask backend only).
    progress : bool, optional
        Show progress on stderr; by default only when stderr is a terminal.
    wait : bool
        If another run holds the study folder, wait for it instead of stopping.

    Returns
    -------
    StudySummary

    Raises
    ------
    StudyError
        A part file is unreadable or belongs to another study (named in the message).
    StudyRunning
        Another run of the same study folder is in progress (and ``wait`` is False).

    Notes
    -----
    Tasks whose part records a failure are run again. Before any task runs, the assembled
    tables of an earlier run are removed, so that an interrupted rerun never leaves tables
    of one version of the study beside parts of another.
    """
    if jobs < 1:
        raise ValueError(f"`--jobs` must be an integer >= 1; got {jobs}")
    start = time.perf_counter()
    out_dir = Path(results) / study.name
    # before any work: a results path that is a file, or a folder we may not write, fails here
    (out_dir / "parts").mkdir(parents=True, exist_ok=True)
    with study_lock(out_dir, wait):
        return _run_locked(study, out_dir, jobs, backend, scheduler, progress, start)


def _run_locked(study, out_dir, jobs, backend, scheduler, progress, start) -> StudySummary:
    parts = existing_parts(out_dir, study)
    retry = {t for t, p in parts.items() if p[0]["status"].iloc[0] != "ok"}
    for task_id in retry:
        del parts[task_id]
    tasks = [t for t in study.tasks() if t.task_id not in parts]
    if tasks:
        for name in ASSEMBLED_TABLES:
            (out_dir / f"{name}.parquet").unlink(missing_ok=True)
    jobs = effective_jobs(jobs, len(tasks), backend)
    done_fte = [float(p[0]["fte_design"].iloc[0]) for p in parts.values()]
    best = max((f for f in done_fte if np.isfinite(f)), default=np.nan)
    bar = Progress(study.name, len(study.tasks()), len(parts), best, enabled=progress)
    model_time = 0.0
    try:
        for result in _parallel_results(tasks, jobs, backend, scheduler):
            path = write_part(out_dir, study, result)
            parts[result.run["task_id"]] = read_part(path, study)
            model_time += result.model_time
            bar.update(result.run["fte_design"])
    finally:
        bar.close()
    files = assemble(out_dir, study, parts)
    runs = [(t, parts[t.task_id][0].iloc[0]) for t in study.tasks()]
    ok = [(t, r) for t, r in runs if r["status"] == "ok"]
    # the best FTE is a feasible design's: an infeasible one's FTE answers no question asked
    ftes = [r["fte_design"] for _, r in ok if bool(r["feasible"]) and np.isfinite(r["fte_design"])]
    infeasible = [(t, r) for t, r in ok if not bool(r["feasible"])]
    least = float("nan")
    if infeasible and len(infeasible) == len(ok):
        found = [v for v in (_violation(t, r) for t, r in infeasible) if not np.isnan(v)]
        least = min(found, default=float("nan"))  # NaN: no run stored a design at all
    failures = tuple((r["task_id"], r["message"]) for _, r in runs if r["status"] != "ok")
    return StudySummary(
        study=study.name,
        out_dir=out_dir,
        n_tasks=len(parts),
        n_run=len(tasks),
        n_skipped=len(parts) - len(tasks),
        n_failed=len(failures),
        best_fte=max(ftes, default=float("nan")),
        wall_time_s=time.perf_counter() - start,
        model_time_s=model_time,
        files=tuple(files),
        jobs=jobs,
        failures=failures,
        n_infeasible=len(infeasible),
        least_violation=least,
    )


def _violation(task, row) -> float:
    """Total constraint violation of a stored run's best design under its task's problem."""
    from ..objectives import problem_values

    x = row[list(task.gripper.variable_names)].to_numpy(dtype=float)
    return float(problem_values(task.gripper, x[None], task.problem).violation[0])
