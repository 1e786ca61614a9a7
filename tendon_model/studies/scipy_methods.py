"""The scipy optimisers of a task: SLSQP (single and multistart), the SLSQP polish, scipy's DE and a numpy DE."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.cost import design_objectives
from ..specs.algorithms import method
from ..specs.study import Task
from .problems import BudgetExhausted, EvaluationCounter
from .records import MethodResult, initial_point

__all__ = [
    "forward_difference_steps",
    "slsqp_batched",
    "polish",
    "run_slsqp",
    "run_slsqp_multistart",
    "run_scipy_de",
    "run_vector_de",
]


def forward_difference_steps(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The steps of SLSQP's default finite differences (scipy ``minimize(method="SLSQP")``, no jac).

    An absolute step ``sqrt(eps)`` (``_slsqp_py._epsilon``), reversed where ``x + h`` would leave
    the bounds, and made exactly representable as ``(x + h) - x``, as ``approx_derivative`` does.
    Giving SLSQP these differences as its ``jac`` changes no number, only the number of model
    calls: one for all eight shifted designs instead of eight.
    """
    h = np.full_like(x, np.sqrt(np.finfo(float).eps))
    h = np.where((x + h > upper) | (x + h < lower), -h, h)
    return (x + h) - x


@dataclass
class _SlsqpPoint:
    """The best point of one SLSQP run by (constraint violation, objective): feasible first."""

    key: tuple = (np.inf, np.inf)
    x: np.ndarray | None = None


def slsqp_batched(values, x0, lower, upper, constrained: bool, options: dict, callback=None):
    """scipy's SLSQP on ``values(X) -> (f, G)`` for batches ``X`` of shape (k, n), bounded.

    ``f`` (k,) is minimised; with ``constrained``, ``G <= 0`` (k, m) are SLSQP inequality
    constraints. Each point is evaluated once (fun and the constraints share the call); gradients
    are scipy's own forward differences (:func:`forward_difference_steps`) with the shifted
    designs in one call. ``options``: ``ftol`` and ``maxiter``. Returns scipy's ``OptimizeResult``;
    an exception raised by ``values`` (a budget) propagates.
    """
    from scipy.optimize import minimize

    last, shifted = {}, {}

    def at(x):
        x = np.asarray(x, dtype=float)
        if "x" not in last or not np.array_equal(last["x"], x):
            f, G = values(x[None, :])
            last["x"], last["f"], last["g"] = x.copy(), float(f[0]), G[0]
        return last["f"], last["g"]

    def differences(x):
        x = np.asarray(x, dtype=float)
        if "x" not in shifted or not np.array_equal(shifted["x"], x):
            f0, g0 = at(x)
            h = forward_difference_steps(x, lower, upper)
            f, G = values(x + np.diag(h))
            shifted["x"] = x.copy()
            shifted["df"] = (f - f0) / h
            shifted["dg"] = ((G - g0) / h[:, None]).T
        return shifted["df"], shifted["dg"]

    constraints = []
    if constrained:
        # scipy's 'ineq' constraints are feasible where >= 0: our G <= 0, so -G
        constraints = [{"type": "ineq", "fun": lambda x: -at(x)[1], "jac": lambda x: -differences(x)[1]}]
    return minimize(
        lambda x: at(x)[0],
        np.asarray(x0, dtype=float),
        method="SLSQP",
        jac=lambda x: differences(x)[0],
        bounds=list(zip(lower, upper, strict=True)),
        constraints=constraints,
        callback=callback,
        options={"ftol": options["ftol"], "maxiter": options["maxiter"]},
    )


def _slsqp(counter: EvaluationCounter, x0, cap: int, objective, constrained: bool, options: dict):
    """SLSQP (:func:`slsqp_batched`) from ``x0`` until it converges or ``counter.n_evals`` would pass ``cap``.

    ``objective(vals)`` maps the counter's :class:`~tendon_model.analysis.objectives.ProblemValues` to the
    minimised values (one per design); ``constrained``: ``vals.G <= 0`` as SLSQP inequality
    constraints. A batch that would pass ``cap`` is not evaluated. Returns SLSQP's message (or
    that the budget stopped it) and the best point it evaluated.
    """
    g = counter.gripper
    lo, hi = np.asarray(g.lower, dtype=float), np.asarray(g.upper, dtype=float)
    best = _SlsqpPoint()

    def values(X):
        if counter.n_evals + len(X) > cap:
            raise BudgetExhausted
        vals, _ = counter.evaluate(X)
        f = objective(vals)
        for i in range(len(X)):
            key = (float(vals.violation[i]) if constrained else 0.0, float(f[i]))
            if key < best.key:
                best.key, best.x = key, np.array(X[i], dtype=float)
        return f, vals.G

    try:
        status = str(slsqp_batched(values, x0, lo, hi, constrained, options, callback=counter.record).message)
    except BudgetExhausted:
        status = "stopped: evaluation budget reached"
    counter.record()
    return status, best


def _slsqp_objective(spec, log: bool):
    """The minimised values SLSQP sees: the problem's first objective, or log F(p) with ``log``."""
    if log and spec.objectives[0] == "paper_cost":
        return lambda vals: np.log(vals.F[..., 0])
    return lambda vals: vals.F[..., 0]


def _slsqp_problem(task: Task, counter: EvaluationCounter) -> tuple:
    """What SLSQP minimises for ``task`` (its objective function), whether it has constraints, and the notes."""
    spec, g = task.problem, counter.gripper
    notes = []
    log = task.options["objective"] == "log-cost" and spec.objectives[0] == "paper_cost"
    if log:
        notes.append("SLSQP on log F(p)")
    constrained = spec.n_constraints(g) > 0
    if constrained:
        notes.append(f"{spec.n_constraints(g)} inequality constraints as SLSQP constraints")
    return _slsqp_objective(spec, log), constrained, notes


def _slsqp_runs(task: Task, counter: EvaluationCounter, starts, objective, constrained: bool, notes) -> MethodResult:
    """SLSQP from each of ``starts`` in turn, the remaining budget shared out evenly among the starts left."""
    statuses = []
    for k, x0 in enumerate(starts):
        cap = counter.n_evals + counter.remaining // (len(starts) - k)
        if counter.remaining <= 0:
            statuses.append("budget exhausted before start")
            continue
        statuses.append(_slsqp(counter, x0, cap, objective, constrained, task.options)[0])
    counts = {s: statuses.count(s) for s in dict.fromkeys(statuses)}
    notes.append("; ".join(f"{s}" + (f" (x{c})" if c > 1 else "") for s, c in counts.items()))
    return MethodResult.from_counter(counter, "; ".join(notes))


def run_slsqp(task: Task, counter: EvaluationCounter, seed: int) -> MethodResult:
    """SLSQP from the gripper's initial design, clipped into the bounds (the paper's local method)."""
    objective, constrained, notes = _slsqp_problem(task, counter)
    x0, note = initial_point(counter.gripper)
    if note:
        notes.append(note)
    return _slsqp_runs(task, counter, [x0], objective, constrained, notes)


def run_slsqp_multistart(task: Task, counter: EvaluationCounter, seed: int) -> MethodResult:
    """SLSQP from ``n_starts`` Latin-hypercube starts (seeded), the budget shared out between them."""
    from scipy.stats import qmc

    g = counter.gripper
    lo, hi = np.asarray(g.lower, dtype=float), np.asarray(g.upper, dtype=float)
    objective, constrained, notes = _slsqp_problem(task, counter)
    n = task.options["n_starts"]
    starts = list(qmc.scale(qmc.LatinHypercube(d=len(lo), seed=seed).random(n), lo, hi))
    notes.append(f"{n} starts by Latin hypercube (seed {seed})")
    return _slsqp_runs(task, counter, starts, objective, constrained, notes)


def polish(task: Task, counter: EvaluationCounter, x0) -> MethodResult:
    """SLSQP from a global run's best design ``x0`` with the counter's remaining budget.

    Single-objective problems: SLSQP on the problem's objective (log F(p) for the paper cost, whose
    values span 1 to 1e218), its hard constraints as SLSQP constraints; the returned design is the
    counter's best (feasible first), never worse than ``x0``. Multi-objective problems (NSGA-II):
    SLSQP on log F(p) from the front member ``x0``; the returned design is the one of lowest F(p)
    among ``x0`` and the points SLSQP evaluated. Like scipy's ``differential_evolution(polish=True)``,
    but inside the budget. The result's message is SLSQP's.
    """
    spec, g = task.problem, counter.gripper
    options = method("slsqp").defaults()
    if spec.n_obj == 1:
        constrained = spec.n_constraints(g) > 0
        status, _ = _slsqp(counter, x0, counter.budget, _slsqp_objective(spec, True), constrained, options)
        return MethodResult.from_counter(counter, status)
    start_cost = float(design_objectives(g, x0).cost)
    status, best = _slsqp(counter, x0, counter.budget, lambda vals: np.log(vals.cost), False, options)
    if best.x is not None and np.exp(best.key[1]) < start_cost:
        return MethodResult.from_counter(counter, status, best.x)
    return MethodResult.from_counter(counter, status, np.asarray(x0, dtype=float))


def run_scipy_de(task: Task, counter: EvaluationCounter, seed: int) -> MethodResult:
    """scipy's ``differential_evolution``, vectorized, seeded, stopped by the evaluation budget.

    ``tol = 0`` and a ``maxiter`` beyond the budget leave the stop to the counter; ``polish`` is off
    (its L-BFGS-B would run outside the budget). Constraints, if any, enter as a penalty
    ``F + penalty * sum(max(G, 0))``, as for CMA-ES, and the message says so.
    """
    from scipy.optimize import differential_evolution

    g, opts = counter.gripper, task.options
    n_constr = task.problem.n_constraints(g)
    population = opts["popsize"] * g.n_variables

    def func(X):
        designs = np.atleast_2d(np.asarray(X, dtype=float).T)  # scipy passes (n_variables, S)
        vals, n = counter.evaluate(designs)
        F = np.full(len(designs), np.inf)
        F[:n] = vals.F[:, 0] + (opts["penalty"] * vals.violation if n_constr else 0.0)
        if n < len(designs) or counter.remaining <= 0:
            raise BudgetExhausted
        return F

    message = f"scipy differential_evolution ({opts['strategy']}, population {population}, vectorized)"
    try:
        # scipy's convergence check takes the std of the energies: 1e250 (no tendon path) squared
        # overflows there, harmlessly (tol = 0 never stops it)
        with np.errstate(over="ignore", invalid="ignore"):
            differential_evolution(
                func,
                list(zip(g.lower, g.upper, strict=True)),
                strategy=opts["strategy"],
                maxiter=counter.budget // population + 2,
                popsize=opts["popsize"],
                tol=0.0,
                atol=0.0,
                mutation=opts["mutation"],
                recombination=opts["recombination"],
                rng=np.random.default_rng(seed),
                callback=counter.record,
                polish=False,
                init="latinhypercube",
                updating="deferred",
                vectorized=True,
            )
        message += "; stopped before the budget"
    except BudgetExhausted:
        message += "; stopped: evaluation budget reached"
    counter.record()
    if n_constr:
        message += f"; constraints as a penalty: F + {opts['penalty']:g} * sum(max(G, 0))"
    return MethodResult.from_counter(counter, message)


def run_vector_de(task: Task, counter: EvaluationCounter, seed: int) -> MethodResult:
    """DE/rand/1/bin in a few numpy operations per generation: one model call per generation and
    no per-individual Python objects, so that its cost per generation is the model's, not an
    optimiser's bookkeeping (pymoo's DE spends 94 % of a run outside the model).

    Storn & Price (1997): each target ``x_i`` gets the trial ``u_i``: for each variable, with
    probability ``CR`` (and for one variable drawn at random, always) ``x_r1 + F (x_r2 - x_r3)``
    with ``r1, r2, r3`` distinct and not ``i``, else ``x_i``. A trial component beyond a bound is
    drawn uniformly between the target's value and that bound (pymoo's ``repair_random_init``).
    Selection is Deb's feasibility rule, as pymoo's: the trial replaces the target when its
    constraint violation is lower, or equal and its objective no higher. The first population is a
    Latin hypercube. Constraints, if any, are the problem's G: no penalty.
    """
    from scipy.stats import qmc

    g, opts = counter.gripper, task.options
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(g.lower, dtype=float), np.asarray(g.upper, dtype=float)
    n, d = opts["pop_size"], g.n_variables
    X = qmc.scale(qmc.LatinHypercube(d=d, seed=rng).random(n), lo, hi)

    def evaluate(designs):
        vals, k = counter.evaluate(designs)
        f = np.full(len(designs), np.inf)
        v = np.full(len(designs), np.inf)
        f[:k], v[:k] = vals.F[:, 0], vals.violation
        return f, v, k

    f, v, _ = evaluate(X)
    counter.record()
    generations = 1
    others = np.arange(1, n)  # r1, r2, r3 are drawn among the n - 1 members other than i
    while counter.remaining > 0:
        picks = np.argsort(rng.random((n, n - 1)), axis=1)[:, :3]
        r = (np.arange(n)[:, None] + others[picks]) % n
        mutant = X[r[:, 0]] + opts["F"] * (X[r[:, 1]] - X[r[:, 2]])
        cross = rng.random((n, d)) < opts["CR"]
        cross[np.arange(n), rng.integers(0, d, n)] = True
        trial = np.where(cross, mutant, X)
        low, high = trial < lo, trial > hi
        u = rng.random((n, d))
        trial = np.where(low, X - u * (X - lo), np.where(high, X + u * (hi - X), trial))
        ft, vt, k = evaluate(trial)
        better = (vt < v) | ((vt == v) & (ft <= f))
        better[k:] = False  # beyond the budget: not evaluated
        X[better], f[better], v[better] = trial[better], ft[better], vt[better]
        generations += 1
        counter.record()
    message = f"DE/rand/1/bin vectorised in numpy, population {n}, {generations} generations"
    return MethodResult.from_counter(counter, message)
