"""Sensitivity analysis files (TOML) and ``tendon sensitivity``: Sobol indices of the gripper's outputs.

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
must be >= 0; got -0.1``); the command exits 2.
"""

from __future__ import annotations

import argparse
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.gripper import Gripper
from ..model.sobol import SobolResult, check_n_base, check_sobol_memory, sobol_analysis, sobol_samples
from ..model.uncertainty import (
    OUTPUTS,
    UncertainParameter,
    UncertaintyError,
    UncertaintySpec,
    gripper_model,
    sample_problem,
    uncertain_gripper,
)

__all__ = [
    "MIN_N_BASE",
    "Analysis",
    "load_analysis",
    "parse_analysis",
    "parse_parameters",
    "run_analysis",
    "result_frame",
    "register",
]

MIN_N_BASE = 64
"""Smallest ``n_base`` of an analysis file. Saltelli's estimators converge as 1/sqrt(n_base): at
n_base = 2 the paper's finger gets S1 = 1.94 (an index is at most 1), and at 64 the bootstrap
confidence half-widths are still ~0.2 (the shipped analysis uses 4096). :func:`sobol_analysis`
itself takes any power of two, for tests."""

_TOP = {"description", "gripper", "designs", "design", "n_base", "seed", "outputs", "parameter"}
_PARAMETER = {"path", "name", "kind", "low", "high", "mean", "sd", "offset"}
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


def _known_keys(fail, prefix: str, table: dict, allowed) -> None:
    """``fail(key, message)`` on the first key of ``table`` not in ``allowed``, named with ``prefix``."""
    for k in table:
        if k not in allowed:
            fail(f"{prefix}{k}", f"is not a known key; expected one of {', '.join(sorted(allowed))}")


def load_analysis(path) -> Analysis:
    """Read and validate an analysis file; UncertaintyError (a ValueError) names the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise UncertaintyError(f"analysis file {str(path)!r} not found")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UncertaintyError(f"{path}: not a valid TOML file: {exc}") from None
    return parse_analysis(data, path)


def parse_analysis(data: dict, path: Path) -> Analysis:
    """Validate an analysis file's table (see the module docstring)."""
    from .study import StudyError, _gripper  # how studies resolve `gripper`: one rule

    where = str(path)

    def fail(key, message):
        raise UncertaintyError(f"{where}: {key} {message}")

    _known_keys(fail, "", data, _TOP)
    try:
        gripper = _gripper(where, path, data.get("gripper", "paper"))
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
        _known_keys(fail, f"{key}.", table, _DESIGN)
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


def parse_parameters(raw, gripper: Gripper, where: str, key: str = "parameter") -> UncertaintySpec:
    """The ``[[parameter]]`` tables of an analysis file (or ``[[uncertainty.parameter]]`` of a
    study file) as an :class:`UncertaintySpec`, checked against ``gripper``.

    Parameters
    ----------
    raw : list of dict
        The tables as TOML gives them.
    gripper : Gripper
        The gripper whose parameters they name.
    where : str
        The file, for messages.
    key : str
        The tables' key, for messages (``parameter[2].sd``).

    Raises
    ------
    UncertaintyError
        ``"<where>: <key>[i].<field> <reason>"``: not tables, an unknown field, a bad distribution,
        a path the gripper does not have.
    """

    def fail(k, message):
        raise UncertaintyError(f"{where}: {k} {message}")

    if not isinstance(raw, list) or not raw:
        fail(key, f"must be one or more [[{key}]] tables (path, kind, low/high or mean/sd)")
    parameters = []
    for i, table in enumerate(raw):
        item = f"{key}[{i}]"
        if not isinstance(table, dict):
            fail(item, "must be a table")
        _known_keys(fail, f"{item}.", table, _PARAMETER)
        for k in ("path", "kind"):
            if k not in table:
                fail(f"{item}.{k}", "is missing")
        try:
            parameters.append(
                UncertainParameter(
                    **{k: tuple(v) if k == "path" and isinstance(v, list) else v for k, v in table.items()}
                )
            )
        except UncertaintyError as exc:
            fail(item, _reason(str(exc)))
    try:
        spec = UncertaintySpec(parameters)
    except UncertaintyError as exc:
        fail(key, str(exc))
    try:
        uncertain_gripper(gripper, spec)
    except UncertaintyError as exc:
        index = next((i for i, p in enumerate(parameters) if repr(p.name) in str(exc)), None)
        fail(key if index is None else f"{key}[{index}].path", str(exc))
    return spec


def _reason(message: str) -> str:
    """``uncertain parameter 'X': <reason>`` -> ``(X) <reason>``, to follow a key path."""
    head, sep, tail = message.partition(": ")
    return f"({head.removeprefix('uncertain parameter ')}) {tail}" if sep else message


def run_analysis(analysis: Analysis, n_grid: int | None = None) -> SobolResult:
    """Sobol indices of every output for every design of ``analysis``: one model call for all
    designs x samples (:func:`tendon_model.model.uncertainty.gripper_model`)."""
    check_sobol_memory(len(analysis.spec), analysis.n_base, len(analysis.designs), len(analysis.outputs))
    ug = uncertain_gripper(analysis.gripper, analysis.spec)
    model = gripper_model(ug, analysis.designs, analysis.outputs, n_grid)
    return sobol_analysis(analysis.spec, model, analysis.n_base, analysis.seed, design_names=analysis.design_names)


def result_frame(analysis: Analysis, result: SobolResult):
    """One row per design x output x parameter: S1, S1_conf, ST, ST_conf, and each output's
    mean and standard deviation over the samples (pandas DataFrame)."""
    import pandas as pd

    rows = []
    for o in result.outputs:
        for d, design in enumerate(analysis.design_names):
            for k, name in enumerate(result.names):
                p = analysis.spec.parameters[k]
                rows.append(
                    {
                        "design": design,
                        "output": o,
                        "parameter": name,
                        "kind": p.kind,
                        "S1": result.S1[o][d, k],
                        "S1_conf": result.S1_conf[o][d, k],
                        "ST": result.ST[o][d, k],
                        "ST_conf": result.ST_conf[o][d, k],
                        "output_mean": result.mean[o][d],
                        "output_std": result.std[o][d],
                    }
                )
    return pd.DataFrame(rows)


def _command(args) -> int:
    from ..io import git_commit, write_parquet_atomic
    from ..paths import ensure_results_dir, results_dir

    analysis = load_analysis(args.file)
    start = time.perf_counter()
    result = run_analysis(analysis)
    frame = result_frame(analysis, result)
    out = ensure_results_dir(results_dir(args.results))
    target = out / "sensitivity" / f"{analysis.name}.parquet"
    metadata = {
        "analysis": analysis.name,
        "gripper": analysis.gripper.name,
        "gripper_sha256": analysis.gripper.sha256,
        "n_base": str(result.n_base),
        "n_samples": str(result.n_samples),
        "seed": str(result.seed),
        "conf_level": str(result.conf_level),
        "commit": git_commit(),
    }
    write_parquet_atomic(target, frame, metadata)
    t = result.timings
    print(
        f"{target}: {len(analysis.design_names)} designs x {result.n_samples} samples "
        f"({len(analysis.spec)} parameters, n_base {result.n_base}) in {time.perf_counter() - start:.1f} s "
        f"(model {t['model']:.1f} s, SALib's sampling {t['sampling']:.1f} s, the indices {t['analysis']:.1f} s)"
    )
    if not args.no_figure:
        from ..plotting.sensitivity import sensitivity_figure

        for path in sensitivity_figure(target, out / "figures" / analysis.name):
            print(path)
    return 0


def register(sub) -> None:
    """Add ``tendon sensitivity`` to the ``tendon`` subparsers."""
    p = sub.add_parser(
        "sensitivity",
        help="Sobol indices (first order, total) of FTE, worst stroke FTE and contact margin to uncertain parameters",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Global sensitivity analysis of an analysis file (see analyses/sensitivity.toml): Saltelli's\n"
            "sampling on a scrambled Sobol sequence and SALib's Sobol estimators, seeded. Writes\n"
            "RESULTS/sensitivity/<name>.parquet (one row per design x output x parameter: S1, S1_conf,\n"
            "ST, ST_conf) and RESULTS/figures/<name>.png/.svg."
        ),
    )
    p.add_argument("file", metavar="FILE.toml", help="the analysis file")
    p.add_argument("--results", metavar="DIR", help="results folder (default: ./results or $TENDON_RESULTS)")
    p.add_argument("--no-figure", action="store_true", help="write the parquet only")
    p.set_defaults(func=_command)
