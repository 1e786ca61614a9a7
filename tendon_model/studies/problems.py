"""The optimisation problems: one vectorised model call per population, counted.

:class:`EvaluationCounter` is the one place where model evaluations are counted, for every
method alike (one design evaluated = one evaluation; finite-difference points included). It
also keeps the best design so far by the paper's cost, and enforces the budget.
"""

from __future__ import annotations

import time

import numpy as np
from pymoo.core.problem import Problem

from ..cost import INVALID_COST, design_objectives
from ..gripper import Gripper

__all__ = ["EvaluationCounter", "BudgetExhausted", "SingleObjectiveProblem", "BiObjectiveProblem", "make_problem"]

INVALID_FTE_OBJECTIVE = 1.0
"""-FTE of a design with no tendon path (valid designs have -FTE in [-1, 0))."""
INVALID_MARGIN_OBJECTIVE = 1e6
"""-margin (mm) of a design with no tendon path: worse than any real contact distance."""


class BudgetExhausted(Exception):
    """Raised by :meth:`EvaluationCounter.evaluate_one` once the budget is used up."""


class EvaluationCounter:
    """Evaluate designs through :func:`tendon_model.design_objectives`, counting each one.

    Parameters
    ----------
    gripper : Gripper
        With its design configuration (``design_q``) and design space.
    budget : int
        Model evaluations allowed; designs beyond it are not evaluated.

    Attributes
    ----------
    n_evals : int
        Designs evaluated so far.
    best_cost, best_fte : float
        Lowest F(p) so far and the FTE of that design.
    best_x : ndarray or None
        The design with the lowest F(p) so far.
    model_time : float
        Seconds spent inside the model (for the benchmark).
    """

    def __init__(self, gripper: Gripper, budget: int):
        self.gripper = gripper
        self.budget = int(budget)
        self.n_evals = 0
        self.best_cost = np.inf
        self.best_fte = np.nan
        self.best_x: np.ndarray | None = None
        self.model_time = 0.0

    @property
    def remaining(self) -> int:
        return max(self.budget - self.n_evals, 0)

    def evaluate(self, X):
        """Evaluate a batch (n, n_variables) within the budget; return ``(objectives, n_done)``.

        Only the first ``min(n, remaining)`` rows are evaluated; the objectives cover those rows.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = min(len(X), self.remaining)
        start = time.perf_counter()
        obj = design_objectives(self.gripper, X[:n])
        self.model_time += time.perf_counter() - start
        self.n_evals += n
        if n:
            i = int(np.argmin(obj.cost))
            if obj.cost[i] < self.best_cost:
                self.best_cost = float(obj.cost[i])
                self.best_fte = float(obj.fte[i])
                self.best_x = X[i].copy()
        return obj, n

    def evaluate_one(self, x) -> float:
        """F(p) of one design, for scipy; raises :class:`BudgetExhausted` past the budget."""
        if self.remaining <= 0:
            raise BudgetExhausted
        obj, _ = self.evaluate(np.asarray(x, dtype=float)[None, :])
        return float(obj.cost[0])


class _CountedProblem(Problem):
    """A pymoo problem (elementwise=False) whose ``_evaluate`` makes one model call."""

    def __init__(self, counter: EvaluationCounter, n_obj: int):
        g = counter.gripper
        super().__init__(
            n_var=g.n_variables, n_obj=n_obj, xl=np.array(g.lower), xu=np.array(g.upper), elementwise=False
        )
        self.counter = counter


class SingleObjectiveProblem(_CountedProblem):
    """Minimise the paper's cost F(p) (Eq. 12) at the design configuration.

    Finite everywhere (designs with no path cost ``INVALID_COST``), so CMA-ES never sees inf.
    Rows beyond the budget get ``INVALID_COST`` without a model call.
    """

    def __init__(self, counter: EvaluationCounter):
        super().__init__(counter, 1)

    def _evaluate(self, X, out, *args, **kwargs):
        obj, n = self.counter.evaluate(X)
        F = np.full((len(X), 1), INVALID_COST)
        F[:n, 0] = obj.cost
        out["F"] = F


class BiObjectiveProblem(_CountedProblem):
    """Maximise FTE at the design configuration and the stroke-contact margin (mm).

    pymoo minimises ``(-fte, -contact_margin)``; designs with no tendon path (and rows beyond
    the budget) get ``(INVALID_FTE_OBJECTIVE, INVALID_MARGIN_OBJECTIVE)``.
    """

    def __init__(self, counter: EvaluationCounter):
        super().__init__(counter, 2)

    def _evaluate(self, X, out, *args, **kwargs):
        obj, n = self.counter.evaluate(X)
        F = np.empty((len(X), 2))
        F[:, 0], F[:, 1] = INVALID_FTE_OBJECTIVE, INVALID_MARGIN_OBJECTIVE
        valid = obj.valid
        F[:n, 0] = np.where(valid, -np.nan_to_num(obj.fte), INVALID_FTE_OBJECTIVE)
        F[:n, 1] = np.where(valid, -np.where(valid, obj.contact_margin, 0.0), INVALID_MARGIN_OBJECTIVE)
        out["F"] = F


def make_problem(kind: str, counter: EvaluationCounter) -> _CountedProblem:
    """``"single"`` -> :class:`SingleObjectiveProblem`, ``"bi"`` -> :class:`BiObjectiveProblem`."""
    if kind == "single":
        return SingleObjectiveProblem(counter)
    if kind == "bi":
        return BiObjectiveProblem(counter)
    raise ValueError(f"`problem` must be 'single' or 'bi'; got {kind!r}")
