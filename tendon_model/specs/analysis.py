"""Sensitivity analysis files (TOML) for ``tendon sensitivity``: parsing and validation, one message per bad key.

An analysis file (``analyses/sensitivity.toml``)::

    description = "..."
    gripper = "paper"            # a shipped gripper, a .toml path (relative to this file) or a [gripper] table
    designs = ["initial", "paper-optimum"]   # the gripper's named designs
    n_base = 4096                # base samples, a power of two: (d + 2) n_base model evaluations per design
    seed = 1
    outputs = ["fte", "fte_min", "contact_min"]   # optional, default all three

    [[design]]                   # more designs: one value per design variable, in order
    name = "ga-best"
    values = [-11.0, -10.0, 4.15, 10.38, 6.46, 27.78, -4.54, 9.68]

    [[parameter]]
    path = "P1.mu_bushing"       # or a list of paths sharing one value, with `name`
    kind = "uniform"             # or "normal" with mean, sd
    low = 0.06
    high = 0.10
    # offset = true: a tolerance around the design's value (required for a design variable's target)

Every problem is reported as one line with the file and the key (``analysis.toml: parameter[2].sd
must be >= 0; got -0.1``); the command exits 2. :mod:`tendon_model.studies.sensitivity` runs a
parsed analysis and builds its table.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.sobol import check_n_base, check_sobol_memory, sobol_samples
from ..analysis.uncertainty import (
    OUTPUTS,
    UncertaintySpec,
    sample_problem,
    uncertain_gripper,
)
from ..errors import StudyError, UncertaintyError
from ..model.gripper import Gripper
from .fields import known_keys, read_toml
from .grippers import resolve_gripper
from .problems import parse_parameters

__all__ = ["MIN_N_BASE", "Analysis", "load_analysis", "parse_analysis"]

MIN_N_BASE = 64
"""Smallest ``n_base`` of an analysis file. Saltelli's estimators converge as 1/sqrt(n_base): at
n_base = 2 the paper's finger gets S1 = 1.94 (an index is at most 1), and at 64 the bootstrap
confidence half-widths are still ~0.2 (the shipped analysis uses 4096). :func:`sobol_analysis`
itself takes any power of two, for tests."""

_TOP = {"description", "gripper", "designs", "design", "n_base", "seed", "outputs", "parameter"}
_DESIGN = {"name", "values"}


@dataclass(frozen=True)
class Analysis:
    """A parsed analysis file.

    Attributes
    ----------
    name : str
        The file's stem (the results file's name).
    gripper : Gripper
    spec : UncertaintySpec
    design_names : tuple of str
    designs : ndarray, shape (n_designs, n_variables)
    n_base, seed : int
    outputs : tuple of str
    description : str
    """

    name: str
    gripper: Gripper
    spec: UncertaintySpec
    design_names: tuple[str, ...]
    designs: np.ndarray
    n_base: int
    seed: int
    outputs: tuple[str, ...]
    description: str = ""


def load_analysis(path) -> Analysis:
    """Read and validate an analysis file; UncertaintyError (a ValueError) names the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise UncertaintyError(f"analysis file {str(path)!r} not found")
    data = read_toml(path, UncertaintyError)
    return parse_analysis(data, path)


def parse_analysis(data: dict, path: Path) -> Analysis:
    """Validate an analysis file's table (see the module docstring)."""
    where = str(path)

    def fail(key, message):
        raise UncertaintyError(f"{where}: {key} {message}", where=where, key=key, reason=message)

    known_keys(fail, "", data, _TOP)
    try:
        gripper = resolve_gripper(where, path, data.get("gripper", "paper"))  # as studies resolve it
    except StudyError as exc:
        raise UncertaintyError(str(exc)) from None
    description = data.get("description", "")
    if not isinstance(description, str):
        fail("description", f"must be a string; got {description!r}")
    if "n_base" not in data:
        fail("n_base", "is missing (base samples, a power of two such as 4096)")
    try:
        n_base = check_n_base(data["n_base"], "")
    except UncertaintyError as exc:
        fail("n_base", str(exc).strip())
    if n_base < MIN_N_BASE:
        fail(
            "n_base",
            f"must be at least {MIN_N_BASE} (MIN_N_BASE: below it the Sobol estimates are noise, S1 = 1.94 at "
            f"n_base = 2); got {n_base}",
        )
    seed = data.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        fail("seed", f"must be an integer in [0, 2^32) (every random choice is seeded); got {seed!r}")
    outputs = data.get("outputs", list(OUTPUTS))
    if not (isinstance(outputs, list) and outputs and all(o in OUTPUTS for o in outputs)):
        fail("outputs", f"must be a non-empty list of {', '.join(OUTPUTS)}; got {outputs!r}")
    if len(set(outputs)) != len(outputs):
        fail("outputs", f"names an output twice: {outputs!r}")
    names, rows = [], []
    named = data.get("designs", ["initial"])
    if not (isinstance(named, list) and all(isinstance(n, str) for n in named)):
        fail("designs", f"must be a list of the gripper's design names ({', '.join(gripper.design_names)})")
    for i, n in enumerate(named):
        if n not in gripper.design_names:
            fail(
                f"designs[{i}]",
                f"{n!r} is not a design of gripper {gripper.name!r}; expected one of {', '.join(gripper.design_names)}",
            )
        names.append(n)
        rows.append(np.array(gripper.design(n), dtype=float))
    extra = data.get("design", [])
    if not isinstance(extra, list):
        fail("design", "must be an array of tables ([[design]] with name and values)")
    for i, table in enumerate(extra):
        key = f"design[{i}]"
        if not isinstance(table, dict):
            fail(key, "must be a table with name and values")
        known_keys(fail, f"{key}.", table, _DESIGN)
        n, values = table.get("name"), table.get("values")
        if not isinstance(n, str) or not n:
            fail(f"{key}.name", f"must be a non-empty string; got {n!r}")
        if not (
            isinstance(values, list)
            and len(values) == gripper.n_variables
            and all(isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in values)
        ):
            fail(
                f"{key}.values",
                f"must be {gripper.n_variables} finite numbers, one per design variable "
                f"({', '.join(gripper.variable_names)}); got {values!r}",
            )
        names.append(n)
        rows.append(np.array(values, dtype=float))
    if len(set(names)) != len(names):
        fail("designs", f"names a design twice: {names}")
    if not names:
        fail("designs", "names no design")
    spec = parse_parameters(data.get("parameter"), gripper, where)
    check_sobol_memory(len(spec), n_base, len(names), len(outputs), f"{where}: n_base")  # before sampling
    # the samples are seeded: draw them now, so that one outside the model's limits is refused
    # here rather than failing the analysis after its model call
    found = sample_problem(uncertain_gripper(gripper, spec), np.stack(rows), sobol_samples(spec, n_base, seed), names)
    if found:
        k, field_, why = found
        fail(f"parameter[{k}]{'.' + field_ if field_ else ''}", why)
    return Analysis(
        name=path.stem,
        gripper=gripper,
        spec=spec,
        design_names=tuple(names),
        designs=np.stack(rows),
        n_base=n_base,
        seed=int(seed),
        outputs=tuple(outputs),
        description=description,
    )
