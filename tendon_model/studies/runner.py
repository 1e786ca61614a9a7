"""Run a study: one task per (algorithm, seed), in parallel across tasks, resumable.

Each task runs serially and vectorised (parallelising inside a pymoo run is slower). Tasks
are spread with joblib: the ``loky`` backend on local cores, or the ``dask`` backend on an
existing Dask cluster. Seeds come from the study file alone, so any number of jobs and
either backend give the same numbers. Each finished task's part file is written as soon as
it arrives; a re-run skips tasks whose part exists, so a study killed at any moment and
restarted ends with exactly the rows of an uninterrupted one.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .algorithms import run_task
from .config import Study
from .storage import assemble, existing_parts, read_part, write_part

__all__ = ["run_study", "StudySummary", "Progress", "BACKENDS"]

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
    import joblib

    if backend == "loky":
        parallel = joblib.Parallel(n_jobs=jobs, backend="loky", return_as="generator_unordered", batch_size=1)
        yield from parallel(joblib.delayed(run_task)(t) for t in tasks)
        return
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


def run_study(
    study: Study,
    results,
    jobs: int = 2,
    backend: str = "loky",
    scheduler: str | None = None,
    progress: bool | None = None,
) -> StudySummary:
    """Run every task of ``study`` that has no part file yet, then assemble its tables.

    Parameters
    ----------
    study : Study
        From :func:`tendon_model.studies.config.load_study`.
    results : path
        The results folder; the study writes ``results/<study.name>/``.
    jobs : int
        Parallel tasks (joblib ``n_jobs``); 1 runs in this process.
    backend : {"loky", "dask"}
        ``"dask"`` runs the tasks on the cluster at ``scheduler`` through joblib's dask backend.
    scheduler : str, optional
        Address of a running Dask scheduler (dask backend only).
    progress : bool, optional
        Show progress on stderr; by default only when stderr is a terminal.

    Returns
    -------
    StudySummary

    Raises
    ------
    StudyError
        A part file is unreadable or belongs to another study (named in the message).
    """
    if jobs < 1:
        raise ValueError(f"`--jobs` must be an integer >= 1; got {jobs}")
    start = time.perf_counter()
    out_dir = Path(results) / study.name
    # before any work: a results path that is a file, or a folder we may not write, fails here
    (out_dir / "parts").mkdir(parents=True, exist_ok=True)
    parts = existing_parts(out_dir, study)
    tasks = [t for t in study.tasks() if t.task_id not in parts]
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
    runs = [p[0].iloc[0] for p in parts.values()]
    ftes = [r["fte_design"] for r in runs if r["status"] == "ok" and np.isfinite(r["fte_design"])]
    return StudySummary(
        study=study.name,
        out_dir=out_dir,
        n_tasks=len(parts),
        n_run=len(tasks),
        n_skipped=len(parts) - len(tasks),
        n_failed=sum(r["status"] != "ok" for r in runs),
        best_fte=max(ftes, default=float("nan")),
        wall_time_s=time.perf_counter() - start,
        model_time_s=model_time,
        files=tuple(files),
    )
