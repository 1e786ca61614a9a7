"""pymoo operators with their random numbers drawn from the run's generator only.

pymoo 0.6.2's differential-evolution crossover (``DEX``) repairs offspring outside the bounds with
``repair_random_init`` but does not pass it the run's ``random_state``; pymoo's decorator then makes
a fresh generator from the operating system's entropy, so two runs with the same seed differ as soon
as one offspring leaves the bounds (the paper's optimum lies on three bounds: often). This is the
same crossover with that one call seeded.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.population import Population
from pymoo.operators.crossover.binx import mut_binomial
from pymoo.operators.crossover.dex import DEX, de_differential, rnd_F
from pymoo.operators.crossover.expx import mut_exp
from pymoo.operators.repair.bounds_repair import is_out_of_bounds_by_problem, repair_random_init

__all__ = ["SeededDEX"]


class SeededDEX(DEX):
    """:class:`pymoo.operators.crossover.dex.DEX` whose bound repair uses the run's generator."""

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
