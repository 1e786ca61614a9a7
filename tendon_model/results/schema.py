"""The schema of stored results: the columns of every results table, their types, and the tables a study writes.

Layout and schemas are those of ``results/README.md``. The writers (:mod:`tendon_model.studies.parts`,
:mod:`tendon_model.studies.sample`) and the readers (:mod:`tendon_model.results.read`) take the
columns from here, and so does the study-file parser (names of a study's columns are checked
against them), so the three cannot drift apart.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from ..model.gripper import Gripper

__all__ = [
    "ASSEMBLED_TABLES",
    "GENERATION_COLUMNS",
    "KEY_COLUMNS",
    "OBJECTIVE_COLUMNS",
    "UNPOLISHED_COLUMNS",
    "gripper_metadata",
    "pareto_columns",
    "result_columns",
    "run_columns",
    "run_problem",
    "typed",
    "typed_rows",
    "arrow_types",
    "blank_row",
]

KEY_COLUMNS = ["study", "task_id", "algorithm", "label", "seed"]
"""The columns that identify a task's rows in every results table (``label``: the run's name in its study)."""

_RUN_HEAD = KEY_COLUMNS + ["problem", "objectives", "gripper", "options", "budget", "n_evals", "n_configurations"]
_RUN_TAIL = ["best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke"]
_RUN_TAIL += ["in_contact_stroke", "feasible"]
# the best design before the polish (the same as the final one where no polish ran)
_UNPOLISHED = ["best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke"]
_UNPOLISHED += ["in_contact_stroke", "feasible"]
UNPOLISHED_COLUMNS = {c: f"{c}_unpolished" for c in _UNPOLISHED}
"""Run column -> the column holding the same figure for the best design before the polish."""
_RUN_TAIL += ["polished", "n_evals_polish", *UNPOLISHED_COLUMNS.values()]
_RUN_TAIL += ["wall_time_s", "status", "message"]
OBJECTIVE_COLUMNS = {
    "paper_cost": "best_cost",
    "fte": "fte_design",
    "fte_min_stroke": "fte_min_stroke",
    "fte_mean_stroke": "fte_mean_stroke",
    "contact_margin_stroke": "contact_min_stroke",
}
"""Objective -> the ``runs.parquet`` column holding the run's best design's value of it (natural
form); objectives not listed (the robust ones, ``contact_margin_ends``) are not stored per run."""
GENERATION_COLUMNS = KEY_COLUMNS + ["generation", "n_evals", "best_cost", "best_fte", "best_objective", "n_feasible"]
"""The columns of ``generations.parquet``: one row per generation of each task."""

ASSEMBLED_TABLES = ("runs", "generations", "pareto")
"""The tables a study run assembles into its folder (``<name>.parquet``)."""


def run_columns(gripper: Gripper) -> list[str]:
    """The columns of ``runs.parquet`` for a study of ``gripper``: one per design variable."""
    return _RUN_HEAD + list(gripper.variable_names) + _RUN_TAIL


def pareto_columns(gripper: Gripper) -> list[str]:
    """The columns of ``pareto.parquet`` for a study of ``gripper``: one per design variable."""
    return (
        KEY_COLUMNS
        + list(gripper.variable_names)
        + ["fte_design", "contact_margin", "fte_min_stroke", "contact_margin_stroke"]
    )


def result_columns(kind: str, gripper: Gripper) -> list[str]:
    """The columns of an assembled results file (``results/README.md``)."""
    return {"runs": run_columns, "pareto": pareto_columns}.get(kind, lambda g: GENERATION_COLUMNS)(gripper)


_INT_COLUMNS = {"seed", "budget", "n_evals", "n_configurations", "generation", "n_feasible", "n_evals_polish"}
_BOOL_COLUMNS = {"in_contact_stroke", "feasible", "polished", "in_contact_stroke_unpolished", "feasible_unpolished"}
_STR_COLUMNS = {"study", "task_id", "algorithm", "label", "problem", "objectives", "gripper", "options"}
_STR_COLUMNS |= {"status", "message"}


def typed(frame: pd.DataFrame, columns: list[str]) -> pd.DataFrame:
    """``frame`` with exactly ``columns``, in that order, each of its stored type (int64, str, bool, float64)."""
    frame = frame.reindex(columns=columns)
    for c in columns:
        if c in _INT_COLUMNS:
            frame[c] = frame[c].astype("int64")
        elif c in _STR_COLUMNS:
            frame[c] = frame[c].astype(str)
        elif c in _BOOL_COLUMNS:
            frame[c] = frame[c].astype(bool)
        else:
            frame[c] = frame[c].astype("float64")
    return frame


_DTYPES = {"i": "int64", "b": "bool", "f": "float64"}


def _kind(column: str) -> str:
    if column in _INT_COLUMNS:
        return "i"
    if column in _STR_COLUMNS:
        return "s"
    return "b" if column in _BOOL_COLUMNS else "f"


def typed_rows(rows: list[list], columns: list[str]) -> pd.DataFrame:
    """The frame ``typed(pd.DataFrame(rows, columns=columns), columns)``, built column by column
    from the values (``rows``: lists in the order of ``columns``) in a fraction of its time: one
    numpy array per column instead of a pandas conversion per column (a part file's rows)."""
    values = list(zip(*rows, strict=True)) if rows else [()] * len(columns)
    data = {}
    for c, v in zip(columns, values, strict=True):
        kind = _kind(c)
        if kind == "s":
            data[c] = pd.array([str(x) for x in v], dtype="str")
        else:
            data[c] = np.array(v, dtype=_DTYPES[kind])
    return pd.DataFrame(data, columns=columns)


def blank_row(columns: list[str]) -> list:
    """One row of placeholder values of the columns' stored types (0, "", False, 0.0)."""
    blank = {"i": 0, "s": "", "b": False, "f": 0.0}
    return [blank[_kind(c)] for c in columns]


def arrow_types(columns: list[str]) -> list:
    """The pyarrow type of each column as pyarrow stores a :func:`typed` frame (int64, large
    string, bool, float64)."""
    import pyarrow as pa

    types = {"i": pa.int64(), "s": pa.large_string(), "b": pa.bool_(), "f": pa.float64()}
    return [types[_kind(c)] for c in columns]


def gripper_metadata(gripper: Gripper) -> dict[str, str]:
    """The two metadata keys that carry the complete gripper in every results file."""
    return {"tendon.gripper": json.dumps(gripper.to_dict(), sort_keys=True), "tendon.gripper_sha256": gripper.sha256}


def run_problem(text) -> tuple[tuple[str, ...], tuple[dict, ...]]:
    """Objective names and constraint tables of a ``runs.parquet`` ``objectives`` entry (JSON).

    ``((), ())`` for an empty or unreadable entry.
    """
    try:
        problem = json.loads(text) if isinstance(text, str) and text else {}
    except json.JSONDecodeError:
        problem = {}
    if not isinstance(problem, dict):
        problem = {}
    return tuple(problem.get("objectives") or ()), tuple(problem.get("constraints") or ())
