"""The pymoo optimisers of a task: GA, DE, CMA-ES, NSGA-II and NSGA-III, built fresh and stopped by the budget.

Every algorithm object is built fresh for each run (pymoo shares default operator objects
between instances), gets an explicit seed, and stops on the evaluation budget counted by
:class:`~tendon_model.studies.problems.EvaluationCounter`, not by pymoo's own count.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.callback import Callback
from pymoo.core.population import Population
from pymoo.core.termination import Termination
from pymoo.operators.crossover.binx import mut_binomial
from pymoo.operators.crossover.dex import DEX, de_differential, rnd_F
from pymoo.operators.crossover.expx import mut_exp
from pymoo.operators.repair.bounds_repair import is_out_of_bounds_by_problem, repair_random_init
from pymoo.optimize import minimize

from ..analysis.objectives import STROKE_SPEC, problem_values
from ..model.cost import design_objectives
from ..model.gripper import Gripper
from ..specs.algorithms import method
from ..specs.study import Task
from .problems import EvaluationCounter, make_problem
from .records import MethodResult, initial_point

try:  # what pymoo's first run asks of its compiled functions (absent where pymoo is not compiled):
    # loaded with this module, so that a process's first task does not pay for it
    import pymoo.functions.compiled.info  # noqa: F401
except ImportError:
    pass

__all__ = ["SeededDEX", "build_algorithm", "budget_termination", "run_pymoo"]


class SeededDEX(DEX):
    """:class:`pymoo.operators.crossover.dex.DEX` whose bound repair uses the run's generator.

    pymoo 0.6.2's differential-evolution crossover repairs offspring outside the bounds with
    ``repair_random_init`` but does not pass it the run's ``random_state``; pymoo's decorator
    then makes a fresh generator from the operating system's entropy, so two runs with the same
    seed differ as soon as one offspring leaves the bounds (the paper's optimum lies on three
    bounds: often). This is the same crossover with that one call seeded.

    Drop this class (use pymoo's ``DEX``) once pymoo passes ``random_state`` to
    ``repair_random_init`` in ``DEX.do``: ``tests/test_studies_algorithms.py`` checks that the
    two give the same offspring where nothing leaves the bounds (so a change of pymoo's DEX
    fails there), and says when pymoo's repair has become reproducible.
    """

    def do(self, problem, pop, parents=None, *args, random_state, **kwargs):
        # pymoo's DEX.do, line for line, but for `random_state=` on repair_random_init
        if parents is not None:
            pop = [pop[mating] for mating in parents]
        X = np.swapaxes(np.array([[parent.get("X") for parent in mating] for mating in pop]), 0, 1).copy()
        n_parents, n_matings, n_var = X.shape
        m = np.arange(n_matings)
        F = self.F if self.F is not None else rnd_F(m, random_state=random_state)
        Xp = de_differential(X[:, m], F, random_state=random_state)
        if problem.has_bounds():
            for _ in range(self.n_iter):
                m = is_out_of_bounds_by_problem(problem, Xp)
                F = rnd_F(m, random_state=random_state)
                Xp[m] = de_differential(X[:, m], F, random_state=random_state)
            Xp = repair_random_init(Xp, X[0], *problem.bounds(), random_state=random_state)
        mutate = mut_binomial if self.variant == "bin" else mut_exp
        M = mutate(n_matings, n_var, self.CR, at_least_once=self.at_least_once, random_state=random_state)
        X = X[0]
        X[M] = Xp[M]
        return Population.new("X", X)


def budget_termination(counter: EvaluationCounter):
    """A pymoo termination that reports the share of ``counter``'s budget used (done at 1)."""

    class BudgetTermination(Termination):
        def _update(self, algorithm):
            return counter.n_evals / counter.budget

    return BudgetTermination()


def build_algorithm(name: str, options: dict, gripper: Gripper, seed: int, n_obj: int = 2):
    """A fresh pymoo algorithm object for ``name`` with ``options`` (defaults filled in).

    Parameters
    ----------
    name : {"ga", "de", "cmaes", "nsga2"}
    options : dict
        As validated by :mod:`tendon_model.specs.study`.
    gripper : Gripper
        For the bounds and the initial design (``cmaes.x0 = "initial"``).
    seed : int
        Seeds a random starting point for CMA-ES.
    n_obj : int
        Number of objectives (NSGA-III's reference directions).
    """
    opts = method(name).defaults() | dict(options)
    if name == "ga":
        from pymoo.algorithms.soo.nonconvex.ga import GA
        from pymoo.operators.crossover.sbx import SBX
        from pymoo.operators.mutation.pm import PM
        from pymoo.operators.sampling.rnd import FloatRandomSampling

        if opts["crossover"] == "de":
            crossover = SeededDEX(F=opts["crossover_F"], CR=opts["crossover_CR"])
        else:
            crossover = SBX(eta=opts["crossover_eta"], prob_var=opts["crossover_prob_var"])
        return GA(
            pop_size=opts["pop_size"],
            sampling=FloatRandomSampling(),
            crossover=crossover,
            mutation=PM(eta=opts["mutation_eta"]),
            eliminate_duplicates=opts["eliminate_duplicates"],
        )
    if name == "de":
        from pymoo.algorithms.soo.nonconvex.de import DE
        from pymoo.operators.sampling.lhs import LHS

        return DE(pop_size=opts["pop_size"], sampling=LHS(), variant=opts["variant"], CR=opts["CR"], F=opts["F"])
    if name == "cmaes":
        from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

        lo, hi = np.asarray(gripper.lower), np.asarray(gripper.upper)
        if opts["x0"] == "initial":
            x0 = initial_point(gripper)[0]
        else:
            x0 = lo + np.random.default_rng(seed).random(len(lo)) * (hi - lo)
        kwargs = {"pop_size": opts["pop_size"]} if opts["pop_size"] else {}
        return CMAES(x0=x0, sigma=opts["sigma"], restarts=opts["restarts"], tolfun=1e-12, tolx=1e-12, **kwargs)
    if name == "nsga2":
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.operators.crossover.sbx import SBX
        from pymoo.operators.mutation.pm import PM
        from pymoo.operators.sampling.rnd import FloatRandomSampling

        return NSGA2(
            pop_size=opts["pop_size"],
            sampling=FloatRandomSampling(),
            crossover=SBX(),
            mutation=PM(),
            eliminate_duplicates=opts["eliminate_duplicates"],
        )
    if name == "nsga3":
        from pymoo.algorithms.moo.nsga3 import NSGA3
        from pymoo.operators.crossover.sbx import SBX
        from pymoo.operators.mutation.pm import PM
        from pymoo.operators.sampling.rnd import FloatRandomSampling
        from pymoo.util.ref_dirs import get_reference_directions

        ref_dirs = get_reference_directions("das-dennis", n_obj, n_partitions=opts["partitions"])
        return NSGA3(
            ref_dirs=ref_dirs,
            pop_size=max(opts["pop_size"], len(ref_dirs)),
            sampling=FloatRandomSampling(),
            crossover=SBX(),
            mutation=PM(),
            eliminate_duplicates=True,
        )
    raise ValueError(f"`algorithm` {name!r} is not a pymoo algorithm; expected one of ga, de, cmaes, nsga2, nsga3")


def run_pymoo(task: Task, counter: EvaluationCounter, seed: int) -> MethodResult:
    """Run the task's pymoo algorithm: its best design (NSGA: the front member of lowest paper cost,
    the front in ``pareto``) and the runs row's message."""
    penalty = task.options.get("penalty") if task.algorithm == "cmaes" else None
    problem = make_problem(counter, penalty)
    algorithm = build_algorithm(task.algorithm, task.options, counter.gripper, seed, task.problem.n_obj)
    record = counter.record

    class Recorder(Callback):
        def notify(self, algorithm):
            record()

    res = minimize(
        problem,
        algorithm,
        termination=budget_termination(counter),
        seed=seed,
        callback=Recorder(),
        verbose=False,
        copy_algorithm=False,
        copy_termination=False,
    )
    record()
    message = f"{len(counter.generations)} generations"
    if penalty is not None and problem.n_constr_columns:
        message += (
            f"; constraints as a penalty: F + {penalty:g} * sum(max(G, 0)) (CMA-ES gives infeasible points F = inf)"
        )
    if task.problem.n_obj > 1:
        if res.X is None:  # no feasible design found: pymoo returns no front
            return MethodResult.from_counter(counter, message + "; no feasible front")
        X = np.atleast_2d(res.X)
        F = np.atleast_2d(res.F)
        keep = design_objectives(counter.gripper, X).valid
        X, F = X[keep], F[keep]
        obj = design_objectives(counter.gripper, X)
        stroke = problem_values(counter.gripper, X, STROKE_SPEC) if len(X) else None
        order = np.lexsort(tuple(F[:, k] for k in reversed(range(F.shape[1]))))
        front = [
            {
                **dict(zip(counter.gripper.variable_names, map(float, X[i]), strict=True)),
                "fte_design": float(obj.fte[i]),
                "contact_margin": float(obj.contact_margin[i]),
                "fte_min_stroke": float(stroke.values["fte_min_stroke"][i]),
                "contact_margin_stroke": float(stroke.values["contact_margin_stroke"][i]),
            }
            for i in order
        ]
        if not len(order):
            return MethodResult.from_counter(counter, message + "; empty front")
        best = order[int(np.argmin(obj.cost[order]))]
        message += f"; front of {len(order)} designs; best design = front member with the lowest paper cost"
        return MethodResult.from_counter(counter, message, X[best], front)
    return MethodResult.from_counter(counter, message)
