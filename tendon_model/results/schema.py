"""The column names of the assembled results tables (runs, generations, pareto), as ``results/README.md`` gives them.

The study parser checks design-variable names against them (a variable must not be named like
another column), and the part files and readers write and check tables with them.
"""

from __future__ import annotations

from ..model.gripper import Gripper

__all__ = ["GENERATION_COLUMNS", "UNPOLISHED_COLUMNS", "pareto_columns", "result_columns", "run_columns"]

_KEY = ["study", "task_id", "algorithm", "label", "seed"]
_RUN_HEAD = _KEY + ["problem", "objectives", "gripper", "options", "budget", "n_evals", "n_configurations"]
_RUN_TAIL = ["best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke"]
_RUN_TAIL += ["in_contact_stroke", "feasible"]
# the best design before the polish (the same as the final one where no polish ran)
_UNPOLISHED = ["best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke"]
_UNPOLISHED += ["in_contact_stroke", "feasible"]
UNPOLISHED_COLUMNS = {c: f"{c}_unpolished" for c in _UNPOLISHED}
"""Run column -> the column holding the same figure for the best design before the polish."""
_RUN_TAIL += ["polished", "n_evals_polish", *UNPOLISHED_COLUMNS.values()]
_RUN_TAIL += ["wall_time_s", "status", "message"]
GENERATION_COLUMNS = _KEY + ["generation", "n_evals", "best_cost", "best_fte", "best_objective", "n_feasible"]


def run_columns(gripper: Gripper) -> list[str]:
    """The columns of ``runs.parquet`` for a study of ``gripper``: one per design variable."""
    return _RUN_HEAD + list(gripper.variable_names) + _RUN_TAIL


def pareto_columns(gripper: Gripper) -> list[str]:
    return (
        _KEY
        + list(gripper.variable_names)
        + ["fte_design", "contact_margin", "fte_min_stroke", "contact_margin_stroke"]
    )


def result_columns(kind: str, gripper: Gripper) -> list[str]:
    """The columns of an assembled results file (``results/README.md``)."""
    return {"runs": run_columns, "pareto": pareto_columns}.get(kind, lambda g: GENERATION_COLUMNS)(gripper)
