"""What a task records: its result (runs row, generation rows, front), a method's result, its start point."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.gripper import Gripper
from .problems import EvaluationCounter

__all__ = ["MethodResult", "TaskResult", "initial_point"]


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


@dataclass(frozen=True)
class MethodResult:
    """What a method's run returns, as scipy's methods return an ``OptimizeResult``.

    Every run has the signature ``run(task, counter, seed) -> MethodResult``
    (:class:`~tendon_model.specs.algorithms.Method`); it evaluates designs through the task's one
    :class:`~tendon_model.studies.problems.EvaluationCounter` and calls ``counter.record`` once
    per generation (the generation rows).

    Attributes
    ----------
    x : ndarray or None
        The best design (None: the run evaluated none).
    message : str
        What the run did, for the runs row.
    n_evals : int
        The counter's evaluations when the run ended.
    pareto : tuple of dict
        Multi-objective runs: the front's rows (variables, then its figures).
    """

    x: np.ndarray | None
    message: str
    n_evals: int
    pareto: tuple[dict, ...] = ()

    @property
    def success(self) -> bool:
        """Whether the run found a design."""
        return self.x is not None

    @classmethod
    def from_counter(cls, counter: EvaluationCounter, message: str, x=None, pareto=()) -> MethodResult:
        """The result of a run that ends now: ``x`` (default the counter's best design), the counter's count."""
        return cls(counter.best_x if x is None else x, message, int(counter.n_evals), tuple(pareto))


def initial_point(gripper: Gripper) -> tuple[np.ndarray, str]:
    """The paper's initial design clipped into the bounds, and a note on what was clipped."""
    x0 = np.asarray(gripper.initial_design, dtype=float)
    clipped = np.clip(x0, gripper.lower, gripper.upper)
    names = gripper.variable_names
    changed = [f"{names[i]} {x0[i]:g} -> {clipped[i]:g}" for i in range(len(x0)) if clipped[i] != x0[i]]
    note = ("initial design clipped into the bounds: " + ", ".join(changed)) if changed else ""
    return clipped, note
