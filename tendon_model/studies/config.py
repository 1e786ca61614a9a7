"""Declarative study files (TOML): parsing, validation and the task list.

A study file names the problem, the preset, the design configuration, the
seeds, the evaluation budget, and one ``[[run]]`` table per algorithm::

    name = "ga"                 # optional; must be the file's stem (results go to results/<stem>/)
    description = "..."         # optional
    preset = "paper"            # tendon_model.PRESETS; default "paper"
    problem = "single"          # "single" (F(p)) or "bi" (FTE vs contact margin); optional
    theta1 = 0.7853981633974483 # design configuration (rad); default pi/4 each
    theta2 = 0.7853981633974483
    budget = 6000               # model evaluations per task

    [seeds]                     # either root + count ...
    root = 20240601
    count = 10
    # list = [1, 2, 3]          # ... or an explicit list of seeds

    [[run]]
    algorithm = "ga"            # ga, cmaes, de, nsga2, slsqp, slsqp-multistart
    options = { pop_size = 60 } # algorithm options (see ALGORITHM_OPTIONS)
    # problem = "single"        # per-run override
    # budget = 3000             # per-run override

Seeds from ``root`` + ``count`` are ``numpy.random.SeedSequence(root).spawn(count)``,
each turned into a 31-bit integer, so they never depend on the number of jobs or the
backend. Every error names the file, the key and what was expected.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..gripper import PRESETS

__all__ = [
    "ALGORITHMS",
    "ALGORITHM_OPTIONS",
    "PROBLEMS",
    "StudyError",
    "Study",
    "RunSpec",
    "Task",
    "load_study",
    "parse_study",
    "algorithm_seed",
    "DE_VARIANTS",
    "OPTION_RANGES",
    "MAX_BUDGET",
    "MAX_SEEDS",
    "MAX_SEED",
    "MAX_TASKS",
    "MAX_POP_SIZE",
]

PROBLEMS = ("single", "bi")
"""``single``: the paper's cost F(p). ``bi``: minimise (-FTE, -contact margin)."""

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

# name -> {option: (type, default)}; type is int, float, bool, str, or a tuple of allowed strings.
ALGORITHM_OPTIONS: dict[str, dict[str, tuple]] = {
    "ga": {"pop_size": (int, 50), "eliminate_duplicates": (bool, True)},
    "de": {"pop_size": (int, 40), "variant": (DE_VARIANTS, "DE/rand/1/bin"), "CR": (float, 0.7), "F": (float, 0.6)},
    "cmaes": {
        "sigma": (float, 0.25),
        "pop_size": (int, 0),
        "restarts": (int, 4),
        "x0": (("random", "initial"), "random"),
    },
    "nsga2": {"pop_size": (int, 60)},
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
constraints incompatible"). The multistart budget is shared out evenly among the starts."""

ALGORITHMS = tuple(ALGORITHM_OPTIONS)

# option -> (lowest, highest, what is allowed): the range every value of that option must lie in.
OPTION_RANGES: dict[str, tuple[float, float, str]] = {
    "pop_size": (2, MAX_POP_SIZE, f"an integer in [2, {MAX_POP_SIZE}]"),
    "n_starts": (1, 10_000, "an integer in [1, 10000]"),
    "maxiter": (1, 1_000_000, "an integer in [1, 1000000]"),
    "restarts": (0, 100, "an integer in [0, 100]"),
    "sigma": (0.0, 1.0, "a number in (0, 1] (a share of the bounds' width)"),
    "ftol": (0.0, 1.0, "a number in (0, 1)"),
    "CR": (0.0, 1.0, "a number in [0, 1]"),
    "F": (0.0, 2.0, "a number in (0, 2]"),
}
_OPEN_LOW = {"sigma", "ftol", "F"}  # 0 itself not allowed
_OPEN_HIGH = {"ftol"}

_DEFAULT_PROBLEM = {"nsga2": "bi"}
_TOP_KEYS = {"name", "description", "preset", "problem", "theta1", "theta2", "budget", "seeds", "run"}
_RUN_KEYS = {"algorithm", "options", "problem", "budget"}
_SEED_KEYS = {"root", "count", "list"}


class StudyError(ValueError):
    """A study file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class RunSpec:
    """One ``[[run]]`` table: an algorithm with its options (defaults filled in)."""

    algorithm: str
    options: dict
    problem: str
    budget: int

    @property
    def options_json(self) -> str:
        return json.dumps(self.options, sort_keys=True)


@dataclass(frozen=True)
class Task:
    """One (algorithm, seed) run of a study: the unit of work and of storage."""

    study: str
    algorithm: str
    seed: int
    options: dict
    problem: str
    preset: str
    theta1: float
    theta2: float
    budget: int

    @property
    def task_id(self) -> str:
        return f"{self.algorithm}-{self.seed}"


@dataclass(frozen=True)
class Study:
    """A parsed, validated study file."""

    path: Path
    name: str
    description: str
    preset: str
    theta1: float
    theta2: float
    seeds: tuple[int, ...]
    runs: tuple[RunSpec, ...]
    sha256: str
    source: str = field(repr=False, default="")

    def tasks(self) -> list[Task]:
        """Every (algorithm, seed) task, in file order: runs, then seeds."""
        return [
            Task(self.name, r.algorithm, s, r.options, r.problem, self.preset, self.theta1, self.theta2, r.budget)
            for r in self.runs
            for s in self.seeds
        ]


def algorithm_seed(algorithm: str, seed: int) -> int:
    """The integer seed an algorithm's random generator gets for a task (31 bits).

    ``SeedSequence([seed, crc32(algorithm)])``: independent streams per algorithm, and the same
    numbers whatever the number of jobs or the backend.
    """
    ss = np.random.SeedSequence([int(seed), zlib.crc32(algorithm.encode())])
    return int(ss.generate_state(1, dtype=np.uint32)[0] >> 1)


def _type_name(expected) -> str:
    if isinstance(expected, tuple):
        return "one of " + ", ".join(f"'{v}'" for v in expected)
    return {int: "an integer", float: "a number", bool: "true or false", str: "a string"}[expected]


def _check(where: str, key: str, value, expected):
    """Validate ``value`` against ``expected`` (a type or a tuple of allowed strings)."""
    ok = True
    if isinstance(expected, tuple):
        ok = isinstance(value, str) and value in expected
    elif expected is bool:
        ok = isinstance(value, bool)
    elif expected is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif expected is float:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        value = float(value) if ok else value
    elif expected is str:
        ok = isinstance(value, str)
    if not ok:
        raise StudyError(f"{where}: key `{key}` must be {_type_name(expected)}; got {value!r}")
    return value


def _positive(where, key, value, minimum=1, maximum=None):
    value = _check(where, key, value, int)
    if value < minimum or (maximum is not None and value > maximum):
        bound = f"in [{minimum}, {maximum}]" if maximum is not None else f">= {minimum}"
        raise StudyError(f"{where}: key `{key}` must be an integer {bound}; got {value!r}")
    return value


def _unknown(where, prefix, keys, allowed):
    extra = sorted(set(keys) - set(allowed))
    if extra:
        raise StudyError(f"{where}: unknown key `{prefix}{extra[0]}`; expected one of {', '.join(sorted(allowed))}")


def _seeds(where: str, table) -> tuple[int, ...]:
    if not isinstance(table, dict):
        raise StudyError(f"{where}: key `seeds` must be a table (root + count, or list); got {table!r}")
    _unknown(where, "seeds.", table, _SEED_KEYS)
    if "list" in table:
        if set(table) - {"list"}:
            raise StudyError(f"{where}: key `seeds` takes either `list` or `root` + `count`, not both")
        values = table["list"]
        if not isinstance(values, list) or not values:
            raise StudyError(f"{where}: key `seeds.list` must be a non-empty list of integers; got {values!r}")
        if len(values) > MAX_SEEDS:
            raise StudyError(f"{where}: key `seeds.list` may hold at most {MAX_SEEDS} seeds; got {len(values)}")
        seeds = tuple(_positive(where, f"seeds.list[{i}]", v, 0, MAX_SEED) for i, v in enumerate(values))
        if len(set(seeds)) != len(seeds):
            raise StudyError(f"{where}: key `seeds.list` has repeated seeds: {list(seeds)!r}")
        return seeds
    for key in ("root", "count"):
        if key not in table:
            raise StudyError(f"{where}: key `seeds.{key}` is missing (or give `seeds.list`)")
    root = _positive(where, "seeds.root", table["root"], 0)
    count = _positive(where, "seeds.count", table["count"], 1, MAX_SEEDS)
    children = np.random.SeedSequence(root).spawn(count)
    return tuple(int(c.generate_state(1, dtype=np.uint32)[0] >> 1) for c in children)


def _options(where: str, index: int, algorithm: str, options) -> dict:
    key = f"run[{index}].options"
    if not isinstance(options, dict):
        raise StudyError(f"{where}: key `{key}` must be a table; got {options!r}")
    schema = ALGORITHM_OPTIONS[algorithm]
    extra = sorted(set(options) - set(schema))
    if extra:
        raise StudyError(
            f"{where}: unknown key `{key}.{extra[0]}` for algorithm `{algorithm}`; expected one of {', '.join(schema)}"
        )
    out = {}
    for name, (expected, default) in schema.items():
        if name not in options:
            out[name] = default
            continue
        value = _check(where, f"{key}.{name}", options[name], expected)
        if name in OPTION_RANGES and not (algorithm == "cmaes" and name == "pop_size" and value == 0):
            low, high, allowed = OPTION_RANGES[name]
            if algorithm == "cmaes" and name == "pop_size":
                allowed += " or 0 (cma's default)"
            too_low = value <= low if name in _OPEN_LOW else value < low
            too_high = value >= high if name in _OPEN_HIGH else value > high
            if too_low or too_high:
                raise StudyError(f"{where}: key `{key}.{name}` must be {allowed}; got {value!r}")
        out[name] = value
    return out


def parse_study(text: str, path: str | Path = "<string>") -> Study:
    """Parse and validate a study from TOML text.

    Parameters
    ----------
    text : str
        The TOML source.
    path : str or Path
        Where it came from, for error messages and the default name.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        Unknown key, unknown algorithm, wrong type or value; the message names the file and key.
    """
    path = Path(path)
    where = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{where}: not valid TOML: {exc}") from None
    _unknown(where, "", data, _TOP_KEYS)
    name = _check(where, "name", data.get("name", path.stem), str)
    if name != path.stem:
        raise StudyError(
            f"{where}: key `name` must be the file's stem {path.stem!r} (results/<stem>/ holds its results); "
            f"got {name!r}"
        )
    if not name or name.startswith("."):
        raise StudyError(f"{where}: the study name (the file's stem) must be a plain folder name; got {name!r}")
    description = _check(where, "description", data.get("description", ""), str)
    preset = _check(where, "preset", data.get("preset", "paper"), tuple(PRESETS))
    top_problem = _check(where, "problem", data["problem"], PROBLEMS) if "problem" in data else None
    theta = {}
    for key in ("theta1", "theta2"):
        value = _check(where, key, data.get(key, math.pi / 4), float)
        if not 0.0 <= value <= math.pi / 2:
            raise StudyError(f"{where}: key `{key}` must be a number in [0, pi/2] (rad); got {value!r}")
        theta[key] = value
    if "budget" not in data:
        raise StudyError(f"{where}: key `budget` is missing (model evaluations per task, an integer)")
    budget = _positive(where, "budget", data["budget"], 1, MAX_BUDGET)
    if "seeds" not in data:
        raise StudyError(f"{where}: key `seeds` is missing (a table with root + count, or list)")
    seeds = _seeds(where, data["seeds"])
    runs_data = data.get("run")
    if not isinstance(runs_data, list) or not runs_data or not all(isinstance(r, dict) for r in runs_data):
        raise StudyError(f"{where}: key `run` must be one or more [[run]] tables; got {runs_data!r}")
    runs, seen = [], set()
    for i, run in enumerate(runs_data):
        _unknown(where, f"run[{i}].", run, _RUN_KEYS)
        if "algorithm" not in run:
            raise StudyError(f"{where}: key `run[{i}].algorithm` is missing; expected one of {', '.join(ALGORITHMS)}")
        algorithm = run["algorithm"]
        if not isinstance(algorithm, str) or algorithm not in ALGORITHM_OPTIONS:
            raise StudyError(
                f"{where}: key `run[{i}].algorithm` must be one of {', '.join(ALGORITHMS)}; got {algorithm!r}"
            )
        if algorithm in seen:
            raise StudyError(f"{where}: key `run[{i}].algorithm`: `{algorithm}` appears twice (task ids would clash)")
        seen.add(algorithm)
        options = _options(where, i, algorithm, run.get("options", {}))
        if "problem" in run:
            problem = _check(where, f"run[{i}].problem", run["problem"], PROBLEMS)
        else:
            problem = _DEFAULT_PROBLEM.get(algorithm, "single") if top_problem is None else top_problem
        wanted = "bi" if algorithm == "nsga2" else "single"
        if problem != wanted:
            raise StudyError(
                f"{where}: key `run[{i}].problem` must be '{wanted}' for algorithm `{algorithm}`; got {problem!r}"
            )
        run_budget = _positive(where, f"run[{i}].budget", run["budget"], 1, MAX_BUDGET) if "budget" in run else budget
        runs.append(RunSpec(algorithm, options, problem, run_budget))
    if len(runs) * len(seeds) > MAX_TASKS:
        raise StudyError(
            f"{where}: {len(runs)} runs x {len(seeds)} seeds = {len(runs) * len(seeds)} tasks; the limit is {MAX_TASKS}"
        )
    return Study(
        path=path,
        name=name,
        description=description,
        preset=preset,
        theta1=theta["theta1"],
        theta2=theta["theta2"],
        seeds=seeds,
        runs=tuple(runs),
        sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
        source=text,
    )


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (see the module docstring for the format).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    StudyError
        The file is not a valid study.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: study file not found")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise StudyError(f"{path}: not a UTF-8 text file") from None
    study = parse_study(text, path)
    # hash the exact bytes
    object.__setattr__(study, "sha256", hashlib.sha256(raw).hexdigest())
    return study
