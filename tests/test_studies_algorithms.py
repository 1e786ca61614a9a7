"""Each optimiser runs within its budget, improves on the clipped initial design, and is reproducible."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tendon_model import design_objectives, paper_gripper
from tendon_model.analysis.objectives import Constraint, ProblemSpec
from tendon_model.model.contact import in_contact
from tendon_model.model.stroke import stroke_extremes, stroke_metrics
from tendon_model.specs.study import ALGORITHM_OPTIONS, POLISHED_ALGORITHMS, PROBLEMS, RunSpec, Task
from tendon_model.studies.problems import CountedProblem, EvaluationCounter
from tendon_model.studies.records import initial_point
from tendon_model.studies.scipy_methods import polish
from tendon_model.studies.task import polish_budget, run_task

SMALL = {
    "ga": {"pop_size": 20},
    "de": {"pop_size": 20},
    "cmaes": {},
    "nsga2": {"pop_size": 20},
    "nsga3": {"pop_size": 20, "partitions": 4},
    "scipy-de": {"popsize": 3},
    "vector-de": {"pop_size": 20},
    "slsqp": {},
    "slsqp-multistart": {"n_starts": 2},
}


def make_task(algorithm, seed=7, budget=1200, **options):
    opts = {k: v for k, (_, v) in ALGORITHM_OPTIONS[algorithm].items()}
    opts.update(SMALL[algorithm], **options)
    problem = ProblemSpec(PROBLEMS["bi" if algorithm == "nsga2" else "single"])
    if algorithm == "nsga3":
        problem = ProblemSpec(("fte", "fte_min_stroke", "contact_margin_stroke"))
    return Task("t", RunSpec(algorithm, opts, problem, budget), seed, paper_gripper())


@pytest.fixture(scope="module")
def initial_cost():
    g = paper_gripper()
    return float(design_objectives(g, initial_point(g)[0]).cost)


def test_initial_point_is_clipped():
    x, note = initial_point(paper_gripper())
    assert x[0] == -11.0 and "x_RP0 -13.9 -> -11" in note


@pytest.mark.parametrize("algorithm", list(ALGORITHM_OPTIONS))
def test_algorithm_improves_within_budget(algorithm, initial_cost):
    result = run_task(make_task(algorithm))
    run = result.run
    assert run["status"] == "ok", run["message"]
    assert 0 < run["n_evals"] <= run["budget"]
    assert run["best_cost"] < initial_cost
    gens = result.generations
    assert gens and [g["generation"] for g in gens] == list(range(1, len(gens) + 1))
    assert np.all(np.diff([g["n_evals"] for g in gens]) > 0)
    assert np.all(np.diff([g["best_cost"] for g in gens]) <= 0)
    assert gens[-1]["n_evals"] == run["n_evals"]
    if algorithm in ("nsga2", "nsga3"):
        assert result.pareto and all("contact_margin" in p and "fte_min_stroke" in p for p in result.pareto)
    if algorithm == "slsqp":
        assert "clipped" in run["message"]


@pytest.mark.parametrize("algorithm", list(ALGORITHM_OPTIONS))
def test_same_seed_same_run(algorithm):
    a, b = run_task(make_task(algorithm, budget=400)), run_task(make_task(algorithm, budget=400))
    a.run.pop("wall_time_s"), b.run.pop("wall_time_s")
    assert a.run == b.run and a.pareto == b.pareto
    # NaN (no feasible single objective yet, or a multi-objective run) equals itself here
    pd.testing.assert_frame_equal(pd.DataFrame(a.generations), pd.DataFrame(b.generations), check_exact=True)


def test_different_seeds_differ():
    a, b = run_task(make_task("ga", seed=1, budget=400)), run_task(make_task("ga", seed=2, budget=400))
    assert a.run["best_cost"] != b.run["best_cost"]


def test_budget_stops_slsqp_and_counts_finite_differences():
    run = run_task(make_task("slsqp", budget=50)).run
    # a gradient (8 shifted designs, one model call) is evaluated whole or not at all
    assert 50 - 8 < run["n_evals"] <= 50 and "budget" in run["message"]
    # with 8 variables a single gradient costs 8 evaluations on top of f(x)
    assert run_task(make_task("slsqp", budget=9)).run["n_evals"] == 9


def test_problems_one_call_per_population():
    g = paper_gripper()
    counter = EvaluationCounter(g, budget=15)
    X = np.random.default_rng(0).uniform(g.lower, g.upper, (10, 8))
    out = {}
    CountedProblem(counter)._evaluate(X, out)
    assert out["F"].shape == (10, 1) and counter.n_evals == 10
    np.testing.assert_allclose(out["F"][:, 0], design_objectives(g, X).cost)
    out = {}
    counter.spec = ProblemSpec(PROBLEMS["bi"])
    CountedProblem(counter)._evaluate(X, out)  # only 5 left in the budget
    assert counter.n_evals == 15 and out["F"].shape == (10, 2)
    obj = design_objectives(g, X[:5])
    np.testing.assert_allclose(out["F"][:5, 0], np.where(obj.valid, -obj.fte, 1.0))
    assert np.all(out["F"][5:, 1] == 1e6)


def test_stroke_extremes_of_paper_optimum_loses_contact():
    g = paper_gripper()
    fte_min, contact_min = stroke_extremes(g.replace(wrapping="paper"), g.design("paper-optimum"))
    # docs/model.md (the paper's wrapping): contact distance -2.05 mm at theta1 = 0; lowest FTE
    # 0.760 (Fig. 8: 0.76)
    assert contact_min == pytest.approx(-2.05, abs=0.005) and fte_min == pytest.approx(0.760, abs=0.0005)
    # taut wrapping: P1 left there, its contact minus the straight tendon's clearance (1.307 mm, the
    # brute-force oracle of tests/test_taut.py); the lowest FTE, at the stretched end, unchanged
    fte_min, contact_min = stroke_extremes(g, g.design("paper-optimum"))
    assert contact_min == pytest.approx(-1.307, abs=0.005) and fte_min == pytest.approx(0.760, abs=0.0005)


def test_vectorised_finite_differences_change_no_slsqp_number():
    """SLSQP given our batched forward differences follows scipy's own path exactly."""
    from scipy.optimize import minimize

    from tendon_model import paper_cost, paper_gripper
    from tendon_model.studies.scipy_methods import forward_difference_steps

    g = paper_gripper()
    lo, hi = np.asarray(g.lower), np.asarray(g.upper)
    x0 = np.clip(g.initial_design, lo, hi)

    def f(x):
        return float(paper_cost(g, x))

    def jac(x):
        h = forward_difference_steps(x, lo, hi)
        return (paper_cost(g, x + np.diag(h)) - f(x)) / h

    options = {"maxiter": 15, "ftol": 1e-12}
    own = minimize(f, x0, method="SLSQP", bounds=list(zip(lo, hi, strict=True)), options=options)
    ours = minimize(f, x0, method="SLSQP", jac=jac, bounds=list(zip(lo, hi, strict=True)), options=options)
    np.testing.assert_array_equal(ours.x, own.x)
    assert ours.nit == own.nit


# hard constraints; every algorithm takes the problem it can handle
STROKE_PROBLEM = ProblemSpec(("fte_min_stroke",), (Constraint("contact_stroke", margin_mm=0.0),))


@pytest.mark.parametrize("algorithm", ["ga", "de", "vector-de", "cmaes", "scipy-de", "slsqp", "slsqp-multistart"])
def test_whole_stroke_problem_with_hard_contact_constraint(algorithm):
    opts = {k: v for k, (_, v) in ALGORITHM_OPTIONS[algorithm].items()}
    opts.update(SMALL[algorithm])
    if algorithm == "slsqp":
        opts["objective"] = "cost"
    task = Task("t", RunSpec(algorithm, opts, STROKE_PROBLEM, 1500), 7, paper_gripper())
    result = run_task(task)
    run = result.run
    assert run["status"] == "ok", run["message"]
    assert run["problem"] == "single" and "fte_min_stroke" in run["objectives"]
    # the clipped initial design is feasible (contact 0.84 mm over the stroke, compare.md), so
    # every method ends on a feasible design, whose stroke summaries are recomputed independently
    # (in contact by the one contact rule: an optimum may sit at margin -1e-15, rounding)
    assert run["feasible"] and run["in_contact_stroke"] and in_contact(run["contact_min_stroke"])
    x = np.array([run[v] for v in paper_gripper().variable_names])
    fte_min, contact_min = stroke_extremes(paper_gripper(), x)
    assert run["fte_min_stroke"] == pytest.approx(float(fte_min), abs=1e-12)
    # per design: q*, the four soft-constraint end points, and the factorised 21 x 21 grid (43
    # configurations), to which taut wrapping adds a second plan (at most the grid, 441) where the
    # tendon leaves an element somewhere, and the full grid where it leaves an anchor
    assert stroke_metrics(paper_gripper(), x).n_configurations_evaluated >= 43
    assert run["n_evals"] * (1 + 4 + 43) <= run["n_configurations"] <= run["n_evals"] * (1 + 4 + 43 + 2 * 441)
    if algorithm in ("cmaes", "scipy-de"):
        assert "constraints as a penalty" in run["message"]
    if algorithm.startswith("slsqp"):
        assert "inequality constraints as SLSQP constraints" in run["message"]


# the polish, counted in the budget
@pytest.mark.parametrize("algorithm", list(POLISHED_ALGORITHMS))
def test_polish_runs_inside_the_budget_and_never_worsens(algorithm):
    task = make_task(algorithm, budget=1500)
    reserve = polish_budget(task)
    assert reserve == 150  # polish_share 0.1 of 1500
    run = run_task(task).run
    assert run["status"] == "ok", run["message"]
    assert run["polished"] and run["n_evals_polish"] > 0
    assert run["n_evals"] <= run["budget"]
    # the global phase stopped at the budget less the reserve
    assert run["n_evals"] - run["n_evals_polish"] <= run["budget"] - reserve
    assert "polished by SLSQP" in run["message"]
    # never worse: the paper cost of the polished design is at most the unpolished one's
    assert run["best_cost"] <= run["best_cost_unpolished"]
    # the stored summaries are those of the stored design, recomputed here
    x = np.array([run[v] for v in paper_gripper().variable_names])
    assert run["best_cost"] == pytest.approx(float(design_objectives(paper_gripper(), x).cost), rel=1e-12)


@pytest.mark.parametrize("algorithm", ["ga", "nsga2"])
def test_no_polish_uses_the_whole_budget_and_repeats_the_design(algorithm):
    run = run_task(make_task(algorithm, budget=600, polish=False)).run
    assert not run["polished"] and run["n_evals_polish"] == 0 and "polished" not in run["message"]
    assert run["n_evals"] == 600
    for column in ("best_cost", "fte_design", "fte_min_stroke", "contact_min_stroke", "in_contact_stroke", "feasible"):
        assert run[f"{column}_unpolished"] == run[column]


def test_polish_from_a_near_optimum_reaches_slsqp_s_own_optimum():
    """Independent check: SLSQP (scipy's own finite differences) on log F(p) from the same start."""
    from scipy.optimize import minimize

    g = paper_gripper()
    lo, hi = np.asarray(g.lower), np.asarray(g.upper)
    # the best design of a studies/all.toml run (FTE 0.7490, rounded to 1e-4 mm), moved by 0.05 mm
    x0 = np.array([-11.0, -10.0, 5.0079, 9.0, 7.384, 31.6358, -5.9157, 9.654]) + 0.05
    x0 = np.clip(x0, lo, hi)
    counter = EvaluationCounter(g, 2000)
    task = make_task("ga", budget=2000)
    polished = polish(task, counter, x0)
    x, status = polished.x, polished.message
    own = minimize(
        lambda z: float(np.log(design_objectives(g, z).cost)),
        x0,
        method="SLSQP",
        bounds=list(zip(lo, hi, strict=True)),
        options={"ftol": 1e-10, "maxiter": 500},
    )
    assert "terminated successfully" in status
    # same optimiser, same differences (test_vectorised_finite_differences...): the same optimum
    assert float(design_objectives(g, x).cost) == pytest.approx(float(np.exp(own.fun)), rel=1e-9)


def test_polish_keeps_hard_constraints():
    opts = {k: v for k, (_, v) in ALGORITHM_OPTIONS["de"].items()} | {"pop_size": 20}
    run = run_task(Task("t", RunSpec("de", opts, STROKE_PROBLEM, 1500), 7, paper_gripper())).run
    assert run["status"] == "ok" and run["polished"], run["message"]
    assert run["feasible"] and run["feasible_unpolished"]
    assert run["fte_min_stroke"] >= run["fte_min_stroke_unpolished"]


def test_vector_de_selection_by_feasibility_then_objective():
    """Independent check of Deb's rule on the stored rows: the best-so-far never gets worse and
    the run ends on the counter's best, which a plain loop over the generation rows confirms."""
    result = run_task(make_task("vector-de", budget=2000, polish=False))
    run, gens = result.run, result.generations
    assert run["status"] == "ok" and "DE/rand/1/bin vectorised in numpy, population 20" in run["message"]
    # one model call per generation: 20 evaluations each, the first (Latin hypercube) included
    assert [r["n_evals"] for r in gens] == list(range(20, 2001, 20))
    costs = [r["best_cost"] for r in gens]
    assert all(b <= a for a, b in zip(costs, costs[1:], strict=False))
    assert run["best_cost"] == pytest.approx(costs[-1], rel=1e-12)


def _dex_offspring(crossover, low: float, high: float, seed: int = 11) -> np.ndarray:
    """Offspring of ``crossover`` on 40 matings of a 3-variable population in [low, high]^3, bounds [0, 1]."""
    from pymoo.core.population import Population
    from pymoo.core.problem import Problem

    problem = Problem(n_var=3, xl=0.0, xu=1.0)
    rng = np.random.default_rng(3)
    pop = Population.new("X", rng.uniform(low, high, (60, 3)))
    parents = np.array([rng.choice(60, 3, replace=False) for _ in range(40)])
    return crossover.do(problem, pop, parents, random_state=np.random.default_rng(seed)).get("X")


@pytest.mark.parametrize("F", [None, 0.5])
def test_seeded_dex_is_pymoos_dex_where_nothing_leaves_the_bounds(F):
    """SeededDEX is pymoo's DEX.do copied but for the seeded bound repair: from one seed, on a
    population whose offspring stay inside the bounds (x1 + F (x2 - x3) in [0.2, 0.8]), the two give
    the same offspring. A pymoo release that changes DEX fails here: copy its DEX.do again."""
    from pymoo.operators.crossover.dex import DEX

    from tendon_model.studies.pymoo_methods import SeededDEX

    ours = _dex_offspring(SeededDEX(F=F, CR=0.7), 0.4, 0.6)
    theirs = _dex_offspring(DEX(F=F, CR=0.7), 0.4, 0.6)
    assert ours.shape == (40, 3) and np.all((ours > 0.0) & (ours < 1.0))
    np.testing.assert_array_equal(ours, theirs)


def test_seeded_dex_repairs_reproducibly_and_pymoos_dex_does_not():
    """Offspring beyond the bounds: SeededDEX's repair draws from the run's generator (same seed, same
    offspring); pymoo 0.6.2's DEX draws it from the OS's entropy. When the second assertion fails,
    pymoo passes ``random_state`` to ``repair_random_init``: drop SeededDEX for pymoo's DEX."""
    from pymoo.operators.crossover.dex import DEX

    from tendon_model.studies.pymoo_methods import SeededDEX

    first = _dex_offspring(SeededDEX(F=0.9, CR=0.9), 0.0, 1.0)
    assert np.all((first >= 0.0) & (first <= 1.0))
    np.testing.assert_array_equal(first, _dex_offspring(SeededDEX(F=0.9, CR=0.9), 0.0, 1.0))
    a, b = _dex_offspring(DEX(F=0.9, CR=0.9), 0.0, 1.0), _dex_offspring(DEX(F=0.9, CR=0.9), 0.0, 1.0)
    assert not np.array_equal(a, b), "pymoo's DEX repair is seeded now: use it instead of SeededDEX"
