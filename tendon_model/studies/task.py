"""The optimisers and one task's run: pymoo GA, CMA-ES, DE, NSGA-II and scipy SLSQP.

Every algorithm object is built fresh for each run (pymoo shares default operator objects
between instances), gets an explicit seed, and stops on the evaluation budget counted by
:class:`~tendon_model.studies.problems.EvaluationCounter`, not by pymoo's own count.
"""

from __future__ import annotations

import json
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from ..model.cost import design_objectives
from ..model.gripper import Gripper
from ..model.objectives import STROKE_SPEC, problem_values
from ..model.stroke import stroke_metrics
from ..specs.algorithms import ALGORITHM_OPTIONS, POLISHED_ALGORITHMS
from ..specs.study import Task, algorithm_seed
from .problems import BudgetExhausted, EvaluationCounter, make_problem

__all__ = ["TaskResult", "run_task", "build_algorithm", "initial_point", "polish", "polish_budget", "slsqp_batched"]


@dataclass
class TaskResult:
    """What one task produces: its ``runs`` row, its generation rows and (NSGA-II) its front."""

    run: dict
    generations: list[dict] = field(default_factory=list)
    pareto: list[dict] = field(default_factory=list)
    model_time: float = 0.0


def initial_point(gripper: Gripper) -> tuple[np.ndarray, str]:
    """The paper's initial design clipped into the bounds, and a note on what was clipped."""
    x0 = np.asarray(gripper.initial_design, dtype=float)
    clipped = np.clip(x0, gripper.lower, gripper.upper)
    names = gripper.variable_names
    changed = [f"{names[i]} {x0[i]:g} -> {clipped[i]:g}" for i in range(len(x0)) if clipped[i] != x0[i]]
    note = ("initial design clipped into the bounds: " + ", ".join(changed)) if changed else ""
    return clipped, note


def _budget_termination(counter: EvaluationCounter):
    from pymoo.core.termination import Termination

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
    opts = {k: v for k, (_, v) in ALGORITHM_OPTIONS[name].items()}
    opts.update(options)
    if name == "ga":
        from pymoo.algorithms.soo.nonconvex.ga import GA
        from pymoo.operators.crossover.sbx import SBX
        from pymoo.operators.mutation.pm import PM
        from pymoo.operators.sampling.rnd import FloatRandomSampling

        if opts["crossover"] == "de":
            from .operators import SeededDEX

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


def _generation_row(task: Task, generation: int, counter: EvaluationCounter) -> dict:
    return {
        "generation": generation,
        "n_evals": counter.n_evals,
        "best_cost": counter.best_cost,
        "best_fte": counter.best_fte,
        "best_objective": counter.best_objective,
        "n_feasible": counter.n_feasible,
    }


def _run_pymoo(task: Task, counter: EvaluationCounter, seed: int, result: TaskResult):
    from pymoo.core.callback import Callback
    from pymoo.optimize import minimize

    penalty = task.options.get("penalty") if task.algorithm == "cmaes" else None
    problem = make_problem(counter, penalty)
    algorithm = build_algorithm(task.algorithm, task.options, counter.gripper, seed, task.problem.n_obj)
    record = _recorder(task, counter, result)

    class Recorder(Callback):
        def notify(self, algorithm):
            record()

    res = minimize(
        problem,
        algorithm,
        termination=_budget_termination(counter),
        seed=seed,
        callback=Recorder(),
        verbose=False,
        copy_algorithm=False,
        copy_termination=False,
    )
    record()
    message = f"{len(result.generations)} generations"
    if penalty is not None and problem.n_constr_columns:
        message += (
            f"; constraints as a penalty: F + {penalty:g} * sum(max(G, 0)) (CMA-ES gives infeasible points F = inf)"
        )
    if task.problem.n_obj > 1:
        if res.X is None:  # no feasible design found: pymoo returns no front
            return counter.best_x, message + "; no feasible front"
        X = np.atleast_2d(res.X)
        F = np.atleast_2d(res.F)
        keep = design_objectives(counter.gripper, X).valid
        X, F = X[keep], F[keep]
        obj = design_objectives(counter.gripper, X)
        stroke = problem_values(counter.gripper, X, STROKE_SPEC) if len(X) else None
        order = np.lexsort(tuple(F[:, k] for k in reversed(range(F.shape[1]))))
        for i in order:
            result.pareto.append(
                {
                    **dict(zip(counter.gripper.variable_names, map(float, X[i]), strict=True)),
                    "fte_design": float(obj.fte[i]),
                    "contact_margin": float(obj.contact_margin[i]),
                    "fte_min_stroke": float(stroke.values["fte_min_stroke"][i]),
                    "contact_margin_stroke": float(stroke.values["contact_margin_stroke"][i]),
                }
            )
        if not len(order):
            return counter.best_x, message + "; empty front"
        best = order[int(np.argmin(obj.cost[order]))]
        message += f"; front of {len(order)} designs; best design = front member with the lowest paper cost"
        return X[best], message
    return counter.best_x, message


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


def _slsqp(counter: EvaluationCounter, x0, cap: int, objective, constrained: bool, options: dict, record):
    """SLSQP (:func:`slsqp_batched`) from ``x0`` until it converges or ``counter.n_evals`` would pass ``cap``.

    ``objective(vals)`` maps the counter's :class:`~tendon_model.model.objectives.ProblemValues` to the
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
        status = str(slsqp_batched(values, x0, lo, hi, constrained, options, callback=record).message)
    except BudgetExhausted:
        status = "stopped: evaluation budget reached"
    record()
    return status, best


def _slsqp_objective(spec, log: bool):
    """The minimised values SLSQP sees: the problem's first objective, or log F(p) with ``log``."""
    if log and spec.objectives[0] == "paper_cost":
        return lambda vals: np.log(vals.F[..., 0])
    return lambda vals: vals.F[..., 0]


def _run_slsqp(task: Task, counter: EvaluationCounter, seed: int, result: TaskResult):
    from scipy.stats import qmc

    g = counter.gripper
    spec = task.problem
    lo, hi = np.asarray(g.lower, dtype=float), np.asarray(g.upper, dtype=float)
    notes = []
    log = task.options["objective"] == "log-cost" and spec.objectives[0] == "paper_cost"
    if log:
        notes.append("SLSQP on log F(p)")
    constrained = spec.n_constraints(g) > 0
    if constrained:
        notes.append(f"{spec.n_constraints(g)} inequality constraints as SLSQP constraints")
    if task.algorithm == "slsqp":
        x0, note = initial_point(g)
        starts = [x0]
        if note:
            notes.append(note)
    else:
        n = task.options["n_starts"]
        starts = list(qmc.scale(qmc.LatinHypercube(d=len(lo), seed=seed).random(n), lo, hi))
        notes.append(f"{n} starts by Latin hypercube (seed {seed})")
    record = _recorder(task, counter, result)
    objective = _slsqp_objective(spec, log)
    statuses = []
    for k, x0 in enumerate(starts):
        cap = counter.n_evals + counter.remaining // (len(starts) - k)
        if counter.remaining <= 0:
            statuses.append("budget exhausted before start")
            continue
        statuses.append(_slsqp(counter, x0, cap, objective, constrained, task.options, record)[0])
    counts = {s: statuses.count(s) for s in dict.fromkeys(statuses)}
    notes.append("; ".join(f"{s}" + (f" (x{c})" if c > 1 else "") for s, c in counts.items()))
    return counter.best_x, "; ".join(notes)


def _recorder(task: Task, counter: EvaluationCounter, result: TaskResult):
    """A callback that appends a generation row whenever the evaluation count has moved."""
    rows = result.generations

    def record(*_args, **_kwargs):
        if not rows or rows[-1]["n_evals"] != counter.n_evals:
            rows.append(_generation_row(task, len(rows) + 1, counter))

    return record


def polish(task: Task, counter: EvaluationCounter, x0, result: TaskResult) -> tuple[np.ndarray, str]:
    """SLSQP from a global run's best design ``x0`` with the counter's remaining budget.

    Single-objective problems: SLSQP on the problem's objective (log F(p) for the paper cost, whose
    values span 1 to 1e218), its hard constraints as SLSQP constraints; the returned design is the
    counter's best (feasible first), never worse than ``x0``. Multi-objective problems (NSGA-II):
    SLSQP on log F(p) from the front member ``x0``; the returned design is the one of lowest F(p)
    among ``x0`` and the points SLSQP evaluated. Like scipy's ``differential_evolution(polish=True)``,
    but inside the budget.
    """
    spec, g = task.problem, counter.gripper
    options = {k: v for k, (_, v) in ALGORITHM_OPTIONS["slsqp"].items()}
    record = _recorder(task, counter, result)
    if spec.n_obj == 1:
        constrained = spec.n_constraints(g) > 0
        status, _ = _slsqp(counter, x0, counter.budget, _slsqp_objective(spec, True), constrained, options, record)
        return counter.best_x, status
    start_cost = float(design_objectives(g, x0).cost)
    status, best = _slsqp(counter, x0, counter.budget, lambda vals: np.log(vals.cost), False, options, record)
    if best.x is not None and np.exp(best.key[1]) < start_cost:
        return best.x, status
    return np.asarray(x0, dtype=float), status


def _run_scipy_de(task: Task, counter: EvaluationCounter, seed: int, result: TaskResult):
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

    record = _recorder(task, counter, result)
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
                callback=record,
                polish=False,
                init="latinhypercube",
                updating="deferred",
                vectorized=True,
            )
        message += "; stopped before the budget"
    except BudgetExhausted:
        message += "; stopped: evaluation budget reached"
    record()
    if n_constr:
        message += f"; constraints as a penalty: F + {opts['penalty']:g} * sum(max(G, 0))"
    return counter.best_x, message


def _run_vector_de(task: Task, counter: EvaluationCounter, seed: int, result: TaskResult):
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
    record = _recorder(task, counter, result)
    X = qmc.scale(qmc.LatinHypercube(d=d, seed=rng).random(n), lo, hi)

    def evaluate(designs):
        vals, k = counter.evaluate(designs)
        f = np.full(len(designs), np.inf)
        v = np.full(len(designs), np.inf)
        f[:k], v[:k] = vals.F[:, 0], vals.violation
        return f, v, k

    f, v, _ = evaluate(X)
    record()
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
        record()
    return counter.best_x, f"DE/rand/1/bin vectorised in numpy, population {n}, {generations} generations"


_BLAS_LOCK = threading.Lock()
_BLAS_STATE = {"depth": 0, "limiter": None}


def _load_blas_libraries() -> None:
    """Load every BLAS a task can call, so that a limit set now covers them all.

    threadpoolctl limits only the libraries loaded when the limit is set. scipy ships its own
    OpenBLAS, loaded on the first ``import scipy.linalg`` (SLSQP, Latin hypercubes, pymoo's
    CMA-ES): loaded inside the first task of a fresh process, it ran on every core, and that
    task's SLSQP rows differed from every later task's (issue 7).
    """
    import scipy.linalg  # noqa: F401
    import scipy.optimize  # noqa: F401


def multi_threaded_blas() -> list[str]:
    """The loaded BLAS libraries that run more than one thread (file names)."""
    from threadpoolctl import threadpool_info

    return [Path(i["filepath"]).name for i in threadpool_info() if i["user_api"] == "blas" and i["num_threads"] != 1]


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
        _BLAS_STATE["depth"] += 1
    try:
        yield
    finally:
        with _BLAS_LOCK:
            _BLAS_STATE["depth"] -= 1
            if _BLAS_STATE["depth"] == 0:
                _BLAS_STATE["limiter"].restore_original_limits()


def run_task(task: Task) -> TaskResult:
    """Run one (algorithm, seed) task serially and return its rows.

    A failure inside the optimiser gives ``status = "failed"`` with the error in ``message``.

    Raises
    ------
    RuntimeError
        A BLAS library loaded during the task escaped the one-thread limit: its numbers could
        depend on the process's history, so they are not returned.
    """
    with single_threaded_blas():
        result = _run_task(task)
        escaped = multi_threaded_blas()
    if escaped:
        raise RuntimeError(f"task {task.task_id}: BLAS {', '.join(escaped)} ran multi-threaded; results not kept")
    return result


def _design_summary(gripper: Gripper, x, spec) -> dict:
    """The runs row's figures of one design: paper cost, FTE at q*, whole stroke, feasibility."""
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):
        nan = float("nan")
        return dict.fromkeys(_SUMMARY, nan) | {"in_contact_stroke": False, "feasible": False}
    obj = design_objectives(gripper, x)
    stroke = stroke_metrics(gripper, x)  # one whole-stroke evaluation for the three summaries
    contact_min = float(stroke.contact_min)
    return {
        "best_cost": float(obj.cost),
        "fte_design": float(obj.fte),
        "fte_min_stroke": float(stroke.fte_min),
        "fte_mean_stroke": float(stroke.fte_mean),
        "contact_min_stroke": contact_min,
        "in_contact_stroke": bool(contact_min >= 0),
        "feasible": bool(np.all(problem_values(gripper, x, spec).G <= 0)),
    }


_SUMMARY = ("best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke")


def polish_budget(task: Task) -> int:
    """Evaluations a task keeps for its polish: ``polish_share`` of the budget (at least one
    SLSQP step: 2 + n_variables), 0 where the run does not polish."""
    if task.algorithm not in POLISHED_ALGORITHMS or not task.options.get("polish", False):
        return 0
    reserve = max(int(round(task.budget * task.options["polish_share"])), 2 + task.gripper.n_variables)
    return min(reserve, task.budget - 1)


def _run_task(task: Task) -> TaskResult:
    start = time.perf_counter()
    gripper = task.gripper
    counter = EvaluationCounter(gripper, task.budget, task.problem)
    seed = algorithm_seed(task.algorithm, task.seed)
    result = TaskResult(run={})
    status = "ok"
    reserve = polish_budget(task)
    unpolished, n_evals_polish = None, 0
    try:
        counter.budget = task.budget - reserve  # the global phase leaves the polish its share
        if task.algorithm in ("slsqp", "slsqp-multistart"):
            best_x, message = _run_slsqp(task, counter, seed, result)
        elif task.algorithm == "scipy-de":
            best_x, message = _run_scipy_de(task, counter, seed, result)
        elif task.algorithm == "vector-de":
            best_x, message = _run_vector_de(task, counter, seed, result)
        else:
            best_x, message = _run_pymoo(task, counter, seed, result)
        counter.budget = task.budget
        if reserve and best_x is not None and counter.remaining > 0:
            unpolished = _design_summary(gripper, best_x, task.problem)
            before = counter.n_evals
            best_x, note = polish(task, counter, best_x, result)
            n_evals_polish = counter.n_evals - before
            message += f"; polished by SLSQP from {before} evaluations ({n_evals_polish} used): {note}"
    except Exception as exc:  # noqa: BLE001 - recorded in the run's row
        status, message, best_x = "failed", f"{type(exc).__name__}: {exc}", counter.best_x
    if best_x is None:
        best_x = np.full(gripper.n_variables, np.nan)
        status = "failed"
    best_x = np.asarray(best_x, dtype=float)
    summary = _design_summary(gripper, best_x, task.problem)
    robust = task.problem.robust
    if robust is not None and np.all(np.isfinite(best_x)):
        from ..model.robust import robust_summary, summary_line

        if task.problem.needs_robust:
            message += f"; every evaluation used {robust.n_samples} uncertainty samples"
        message += "; " + summary_line(robust_summary(gripper, best_x, robust), robust)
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
        **{f"{k}_unpolished": v for k, v in unpolished.items()},
        "wall_time_s": time.perf_counter() - start,
        "status": status,
        "message": message,
    }
    result.model_time = counter.model_time
    return result
