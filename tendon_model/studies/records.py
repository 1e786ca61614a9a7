"""What a task records: its result (runs row, generation rows, front), its start point and its generation rows."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..model.gripper import Gripper
from ..specs.study import Task
from .problems import EvaluationCounter

__all__ = ["TaskResult", "initial_point", "generation_row", "recorder"]


@dataclass
class TaskResult:
    """What one task produces: its ``runs`` row, its generation rows and (NSGA-II) its front."""

    run: dict
    generations: list[dict] = field(default_factory=list)
    pareto: list[dict] = field(default_factory=list)
    model_time: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)
    """Seconds of the task's phases (for ``make bench``, never stored in a results file): ``global``
    and ``polish`` (the optimisers, model calls included), ``record`` (generation rows),
    ``summary`` (the runs row's figures of the best design), ``other`` (the rest of the task); the
    runner adds ``storage`` (its part file written, checked and read back)."""


def initial_point(gripper: Gripper) -> tuple[np.ndarray, str]:
    """The paper's initial design clipped into the bounds, and a note on what was clipped."""
    x0 = np.asarray(gripper.initial_design, dtype=float)
    clipped = np.clip(x0, gripper.lower, gripper.upper)
    names = gripper.variable_names
    changed = [f"{names[i]} {x0[i]:g} -> {clipped[i]:g}" for i in range(len(x0)) if clipped[i] != x0[i]]
    note = ("initial design clipped into the bounds: " + ", ".join(changed)) if changed else ""
    return clipped, note


def generation_row(task: Task, generation: int, counter: EvaluationCounter) -> dict:
    """One ``generations`` row: the counter's evaluations and best values so far."""
    return {
        "generation": generation,
        "n_evals": counter.n_evals,
        "best_cost": counter.best_cost,
        "best_fte": counter.best_fte,
        "best_objective": counter.best_objective,
        "n_feasible": counter.n_feasible,
    }


def recorder(task: Task, counter: EvaluationCounter, result: TaskResult):
    """A callback that appends a generation row whenever the evaluation count has moved."""
    rows, timings = result.generations, result.timings
    timings.setdefault("record", 0.0)

    def record(*_args, **_kwargs):
        start = time.perf_counter()
        if not rows or rows[-1]["n_evals"] != counter.n_evals:
            rows.append(generation_row(task, len(rows) + 1, counter))
        timings["record"] += time.perf_counter() - start

    return record
