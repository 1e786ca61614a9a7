"""The algorithm registry: every method's name, options with defaults, and allowed ranges.

Plain data with no imports, so every layer (study files, optimisers, reports, figures) reads the
same names without importing the study parser.
"""

__all__ = [
    "ALGORITHMS",
    "ALGORITHM_OPTIONS",
    "DE_VARIANTS",
    "LOCAL_ALGORITHMS",
    "MAX_BUDGET",
    "MAX_POP_SIZE",
    "MAX_SEED",
    "MAX_SEEDS",
    "MAX_TASKS",
    "MULTI_OBJECTIVE_ALGORITHMS",
    "OPTION_RANGES",
    "POLISHED_ALGORITHMS",
    "PROBLEMS",
]

PROBLEMS = {"single": ("paper_cost",), "bi": ("fte", "contact_margin_ends")}
"""Shorthands for ``objectives``: ``single`` is the paper's cost F(p); ``bi`` maximises the FTE at
the design configuration and the smallest soft-constraint contact distance."""

MULTI_OBJECTIVE_ALGORITHMS = ("nsga2", "nsga3")
"""Algorithms for two or three objectives; every other one takes exactly one."""

MAX_BUDGET = 1_000_000_000
"""Largest ``budget`` (model evaluations per task): about 10 core-hours of model time."""
MAX_SEEDS = 10_000
"""Most seeds in a study (``seeds.count`` or ``seeds.list``)."""
MAX_TASKS = 100_000
"""Most tasks (algorithms x seeds) in a study."""
MAX_SEED = 2**32 - 1
"""Largest seed value (seeds are 32-bit)."""
MAX_POP_SIZE = 100_000

DE_VARIANTS = tuple(
    f"DE/{selection}/{n_diffs}/{crossover}"
    for selection in ("rand", "best", "target-to-best")
    for n_diffs in (1, 2)
    for crossover in ("bin", "exp")
)
"""pymoo's DE variants: ``DE/selection/number of differences/crossover``."""

_POLISH = {"polish": (bool, True), "polish_share": (float, 0.1)}
"""The polish options of every global method (see ``ALGORITHM_OPTIONS``' notes)."""

POLISHED_ALGORITHMS = ("ga", "de", "vector-de", "cmaes", "scipy-de", "nsga2")
"""Global methods that end, by default, with a bounded SLSQP refinement of their best design."""

# name -> {option: (type, default)}; type is int, float, bool, str, or a tuple of allowed strings.
ALGORITHM_OPTIONS: dict[str, dict[str, tuple]] = {
    "ga": {
        "pop_size": (int, 50),
        "eliminate_duplicates": (bool, False),
        "crossover": (("de", "sbx"), "de"),
        "crossover_F": (float, 0.6),
        "crossover_CR": (float, 0.9),
        "crossover_eta": (float, 15.0),
        "crossover_prob_var": (float, 0.5),
        "mutation_eta": (float, 20.0),
        **_POLISH,
    },
    "de": {
        "pop_size": (int, 40),
        "variant": (DE_VARIANTS, "DE/rand/1/bin"),
        "CR": (float, 0.9),
        "F": (float, 0.6),
        **_POLISH,
    },
    "cmaes": {
        "sigma": (float, 0.25),
        "pop_size": (int, 80),
        "restarts": (int, 4),
        "x0": (("initial", "random"), "initial"),
        "penalty": (float, 1000.0),
        **_POLISH,
    },
    "vector-de": {"pop_size": (int, 40), "CR": (float, 0.9), "F": (float, 0.6), **_POLISH},
    "nsga2": {"pop_size": (int, 60), "eliminate_duplicates": (bool, True), **_POLISH},
    "nsga3": {"pop_size": (int, 92), "partitions": (int, 12)},
    "scipy-de": {
        "popsize": (int, 5),
        "strategy": (
            ("best1bin", "rand1bin", "currenttobest1bin", "best2bin", "rand2bin", "randtobest1bin"),
            "best1bin",
        ),
        "mutation": (float, 0.5),
        "recombination": (float, 0.7),
        "penalty": (float, 1000.0),
        **_POLISH,
    },
    "slsqp": {"ftol": (float, 1e-10), "maxiter": (int, 500), "objective": (("cost", "log-cost"), "cost")},
    "slsqp-multistart": {
        "n_starts": (int, 10),
        "ftol": (float, 1e-10),
        "maxiter": (int, 500),
        "objective": (("cost", "log-cost"), "log-cost"),
    },
}
"""Options of each algorithm with their type and default. ``cmaes.pop_size = 0``: cma's default
(4 + 3 ln n); ``cmaes.restarts``: IPOP restarts with doubling population. ``slsqp*.objective``:
SLSQP minimises F(p) itself (``"cost"``, the paper's local method) or log F(p) (``"log-cost"``,
same minimisers; from random starts F(p) is ~1e218 and SLSQP stops at once with "Inequality
constraints incompatible"). The multistart budget is shared out evenly among the starts.
``cmaes.penalty``: pymoo's CMA-ES gives infeasible points F = inf (a death penalty), so with hard
constraints it minimises ``F + penalty * sum(max(G, 0))`` (G in mm for contact constraints)
instead, and the run says so; ``scipy-de.penalty`` the same for scipy's DE. ``nsga3.partitions``:
Das-Dennis reference directions. ``scipy-de``: ``scipy.optimize.differential_evolution``,
vectorized (one model call per generation), ``tol = 0`` and ``polish = False`` so that the
evaluation budget alone stops it, seeded, population ``popsize`` times the number of variables.

``vector-de``: DE/rand/1/bin written in numpy (one model call and a few array operations per
generation, :func:`~tendon_model.studies.task._run_vector_de`), with pymoo DE's tuned
settings; it exists because pymoo's own bookkeeping is 94 % of a pymoo DE run on this model.

``polish`` (every global method, default on): the run ends with SLSQP from its best design
(:mod:`~tendon_model.studies.task`, the problem's hard constraints as SLSQP constraints),
counted in the same budget, as scipy's ``differential_evolution(polish=True)`` does: the global
phase gets the budget less ``polish_share`` of it, SLSQP whatever is left. NSGA-II polishes its
front member with the lowest paper cost, on the paper cost; its front stays as found. The run
records the best before and after.

``ga.crossover``: ``"de"`` (default) is pymoo's differential-evolution crossover (``DEX``, binomial,
``crossover_F``, ``crossover_CR``) inside the GA's tournament selection, polynomial mutation and
elitist survival; ``"sbx"`` is pymoo's default GA crossover (SBX, ``crossover_eta``,
``crossover_prob_var`` its per-variable probability). ``ga.mutation_eta``: PM's eta.

The defaults come from the tuning study (``studies/tuning.toml``, its own seeds, README; counts
are runs of 10 within 0.1 % of the best FTE with contact kept, after the polish): GA with SBX 0 on
the paper's problem (the optimum lies along a narrow diagonal valley that coordinate-wise
operators do not follow), with the DE crossover 10, as many without pymoo's duplicate
elimination, which costs time; DE with CR 0.9 10 (CR 0.7: 10, but 7 before the polish); CMA-ES
from the initial design 10 (random starts: 8; the others end in a local minimum of F(p) that loses
contact mid-stroke), as many with a population of 40 or 80 as with cma's 10, in half the time (pymoo's and
cma's work per generation dominates a run); scipy's DE with popsize 5 and mutation 0.5 9
(popsize 10: 7; mutation 0.7: 8).
``nsga2.eliminate_duplicates``: on by default (unlike GA's): without it a run costs a fifth less
but its polished best-cost member reached FTE >= 0.7483 in 2 of all.toml's 10 runs instead of 4.
``studies/all.toml`` reports the chosen settings on other seeds."""

ALGORITHMS = tuple(ALGORITHM_OPTIONS)

LOCAL_ALGORITHMS = ("slsqp",)
"""Local methods: one gradient run from the paper's initial design. Everything else, multistart
SLSQP included (a global strategy built from a local method), counts as global in the
comparison and in the figures."""

# option -> (lowest, highest, what is allowed): the range every value of that option must lie in.
OPTION_RANGES: dict[str, tuple[float, float, str]] = {
    "pop_size": (2, MAX_POP_SIZE, f"an integer in [2, {MAX_POP_SIZE}]"),
    "n_starts": (1, 10_000, "an integer in [1, 10000]"),
    "maxiter": (1, 1_000_000, "an integer in [1, 1000000]"),
    "restarts": (0, 100, "an integer in [0, 100]"),
    "partitions": (1, 100, "an integer in [1, 100]"),
    "penalty": (0.0, 1e12, "a number in (0, 1e12]"),
    "popsize": (1, 1000, "an integer in [1, 1000] (population = popsize x variables)"),
    "mutation": (0.0, 2.0, "a number in (0, 2]"),
    "recombination": (0.0, 1.0, "a number in [0, 1]"),
    "sigma": (0.0, 1.0, "a number in (0, 1] (a share of the bounds' width)"),
    "ftol": (0.0, 1.0, "a number in (0, 1)"),
    "polish_share": (0.0, 1.0, "a number in (0, 1) (the share of the budget kept for polishing)"),
    "crossover_eta": (0.0, 1000.0, "a number in (0, 1000]"),
    "crossover_prob_var": (0.0, 1.0, "a number in [0, 1]"),
    "crossover_F": (0.0, 2.0, "a number in (0, 2]"),
    "crossover_CR": (0.0, 1.0, "a number in [0, 1]"),
    "mutation_eta": (0.0, 1000.0, "a number in (0, 1000]"),
    "CR": (0.0, 1.0, "a number in [0, 1]"),
    "F": (0.0, 2.0, "a number in (0, 2]"),
}
_OPEN_LOW = {  # 0 itself not allowed
    "sigma",
    "ftol",
    "F",
    "penalty",
    "mutation",
    "polish_share",
    "crossover_eta",
    "crossover_F",
    "mutation_eta",
}
_OPEN_HIGH = {"ftol", "polish_share"}  # 0 / 1 themselves not allowed
