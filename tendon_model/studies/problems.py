"""The optimisation problems: one vectorised model call per population, counted.

:class:`EvaluationCounter` is the one place where model evaluations are counted, for every
method alike (one design evaluated = one evaluation, whatever the problem; finite-difference
points included), with the joint configurations the model evaluated beside. It keeps the best
design so far by the problem (feasible first, then the objective; single-objective problems)
and by the paper's cost (for the runtime-to-target tables), and enforces the budget.
"""

from __future__ import annotations

import time

import numpy as np
from pymoo.core.problem import Problem

from ..analysis.objectives import (
    INVALID_OBJECTIVE,
    INVALID_VIOLATION,
    OBJECTIVES,
    ProblemSpec,
    ProblemValues,
    problem_values,
)
from ..model.gripper import Gripper

__all__ = ["EvaluationCounter", "BudgetExhausted", "CountedProblem", "PenaltyProblem", "make_problem"]


class BudgetExhausted(Exception):
    """Raised by :meth:`EvaluationCounter.evaluate_one` once the budget is used up."""


class EvaluationCounter:
    """Evaluate designs through :func:`tendon_model.analysis.objectives.problem_values`, counting each one.

    Parameters
    ----------
    gripper : Gripper
        With its design configuration (``design_q``) and design space.
    budget : int
        Model evaluations allowed; designs beyond it are not evaluated.
    spec : ProblemSpec
        Objectives and constraints (default: the paper's cost alone).

    Attributes
    ----------
    n_evals : int
        Designs evaluated so far.
    n_configurations : int
        Joint configurations the model evaluated so far (all designs together).
    best_cost, best_fte : float
        Lowest F(p) so far and the FTE of that design.
    best_x : ndarray or None
        Single-objective problems: the best design so far (feasible first, then the lowest
        objective); multi-objective ones: the design with the lowest F(p).
    best_feasible : bool
        Whether ``best_x`` satisfies every constraint.
    best_objective : float
        Single-objective problems: the best feasible objective so far in its natural form (FTE,
        mm, F(p)); NaN while no feasible design has been seen.
    n_feasible : int
        Designs evaluated so far that satisfy every constraint.
    model_time : float
        Seconds spent inside the model (for the benchmark).
    generations : list of dict
        The generation rows :meth:`record` appended: the best so far after each generation.
    record_time : float
        Seconds spent in :meth:`record` (for the benchmark).
    """

    def __init__(self, gripper: Gripper, budget: int, spec: ProblemSpec | None = None):
        self.gripper = gripper
        self.spec = spec or ProblemSpec()
        self.budget = int(budget)
        self.n_evals = 0
        self.n_configurations = 0
        self.best_cost = np.inf
        self.best_fte = np.nan
        self.best_x: np.ndarray | None = None
        self.best_feasible = False
        self._best_key = (np.inf, np.inf)
        self.n_feasible = 0
        self._best_cost_x: np.ndarray | None = None
        self.model_time = 0.0
        self.generations: list[dict] = []
        self.record_time = 0.0

    @property
    def best_objective(self) -> float:
        if self.spec.n_obj != 1 or not self.best_feasible:
            return float("nan")
        value = self._best_key[1]
        return -value if OBJECTIVES[self.spec.objectives[0]][0] == "max" else value

    @property
    def remaining(self) -> int:
        return max(self.budget - self.n_evals, 0)

    def evaluate(self, X) -> tuple[ProblemValues, int]:
        """Evaluate a batch (n, n_variables) within the budget; return ``(values, n_done)``.

        Only the first ``min(n, remaining)`` rows are evaluated; the values cover those rows.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = min(len(X), self.remaining)
        start = time.perf_counter()
        vals = problem_values(self.gripper, X[:n], self.spec)
        self.model_time += time.perf_counter() - start
        self.n_evals += n
        self.n_configurations += n * vals.n_configurations
        if n:
            self.n_feasible += int(np.count_nonzero(vals.violation <= 0))
            i = int(np.argmin(vals.cost))
            if vals.cost[i] < self.best_cost:
                self.best_cost = float(vals.cost[i])
                self.best_fte = float(vals.fte[i])
                self._best_cost_x = X[i].copy()
            if self.spec.n_obj == 1:
                violation = vals.violation
                order = np.lexsort((vals.F[:, 0], violation))
                j = int(order[0])
                key = (float(violation[j]), float(vals.F[j, 0]))
                if key < self._best_key:
                    self._best_key = key
                    self.best_x = X[j].copy()
                    self.best_feasible = key[0] <= 0.0
            else:
                self.best_x = self._best_cost_x
        return vals, n

    def record(self, *_args, **_kwargs) -> None:
        """Append a generation row (the evaluations and best values so far) if the count has moved.

        Every method's callback, once per generation or iteration; its arguments are ignored (and it
        returns None, which never stops scipy's optimisers).
        """
        start = time.perf_counter()
        rows = self.generations
        if not rows or rows[-1]["n_evals"] != self.n_evals:
            rows.append(
                {
                    "generation": len(rows) + 1,
                    "n_evals": self.n_evals,
                    "best_cost": self.best_cost,
                    "best_fte": self.best_fte,
                    "best_objective": self.best_objective,
                    "n_feasible": self.n_feasible,
                }
            )
        self.record_time += time.perf_counter() - start

    def evaluate_one(self, x) -> ProblemValues:
        """One design, for scipy; raises :class:`BudgetExhausted` past the budget."""
        if self.remaining <= 0:
            raise BudgetExhausted
        vals, _ = self.evaluate(np.asarray(x, dtype=float)[None, :])
        return vals


def _padded(vals: ProblemValues, n: int, rows: int, spec: ProblemSpec, n_constr: int):
    """F and G for ``rows`` designs of which the first ``n`` were evaluated (the rest: invalid)."""
    F = np.array([[INVALID_OBJECTIVE[name] for name in spec.objectives]] * rows, dtype=float)
    G = np.full((rows, n_constr), INVALID_VIOLATION)
    F[:n] = vals.F
    G[:n] = vals.G
    return F, G


class CountedProblem(Problem):
    """A pymoo problem (elementwise=False) whose ``_evaluate`` makes one model call per population.

    ``n_obj`` and ``out["G"]`` carry the study's objectives and constraints; rows beyond the
    budget get the invalid values without a model call.
    """

    def __init__(self, counter: EvaluationCounter, constraints_as_g: bool = True):
        g, spec = counter.gripper, counter.spec
        self.n_constr_columns = spec.n_constraints(g)
        super().__init__(
            n_var=g.n_variables,
            n_obj=spec.n_obj,
            n_ieq_constr=self.n_constr_columns if constraints_as_g else 0,
            xl=np.array(g.lower),
            xu=np.array(g.upper),
            elementwise=False,
        )
        self.counter = counter

    def _evaluate(self, X, out, *args, **kwargs):
        vals, n = self.counter.evaluate(X)
        F, G = _padded(vals, n, len(X), self.counter.spec, self.n_constr_columns)
        out["F"] = F
        if self.n_constr_columns:
            out["G"] = G


class PenaltyProblem(CountedProblem):
    """The problem with its constraints folded into the objective: ``F + penalty * sum(max(G, 0))``.

    For pymoo's CMA-ES, which gives infeasible points F = inf (a death penalty) and so cannot
    move towards the feasible region from an infeasible start.
    """

    def __init__(self, counter: EvaluationCounter, penalty: float):
        super().__init__(counter, constraints_as_g=False)
        self.penalty = float(penalty)

    def _evaluate(self, X, out, *args, **kwargs):
        vals, n = self.counter.evaluate(X)
        F, G = _padded(vals, n, len(X), self.counter.spec, self.n_constr_columns)
        if self.n_constr_columns:
            F = F + self.penalty * np.maximum(G, 0.0).sum(axis=1, keepdims=True)
        out["F"] = F


def make_problem(counter: EvaluationCounter, penalty: float | None = None) -> CountedProblem:
    """The pymoo problem of ``counter.spec``; with ``penalty``, constraints as a penalty (CMA-ES)."""
    if penalty is not None and counter.spec.n_constraints(counter.gripper):
        return PenaltyProblem(counter, penalty)
    return CountedProblem(counter)
