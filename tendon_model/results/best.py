"""The one rule of "the best run" of stored results: what ``tendon compare`` names as each study's best
design, ``tendon export --run best`` and ``tendon draw runs.parquet:best`` take, the figures call
"our best" and the explorer marks.

The rule:

1. Only finished runs (status ``ok``, a finite design) that satisfy every hard constraint of their
   own problem (``feasible``) compete; none: :class:`~tendon_model.errors.NoFeasibleRun`.
2. Each problem (objectives, constraints and uncertainty of a run) is judged on its *figure*: its
   single objective (natural form, maximised or minimised as :data:`OBJECTIVES` says), the paper
   cost for the paper's ``bi`` front (its runs store the front's least-cost design, judged as the
   paper cost, as the comparison's success is), none for any other front.
3. Runs whose problems share one figure are compared on it (e.g. one objective under two sets of
   constraints): the best value wins, the first such run in the table on a tie. A problem with no
   figure: the highest FTE at the design configuration among its runs that keep contact over the
   stroke (all of them if none does).
4. Problems of different figures have no common order: :func:`best_run` refuses (say which run
   with a task id), or, for a figure that must show one design, takes the highest FTE at the
   design configuration among each figure's best (contact kept first) and says so in a note.

Values come from the ``runs.parquet`` columns (:data:`~tendon_model.results.schema.OBJECTIVE_COLUMNS`,
every objective); results written before a column existed get it evaluated in the model at the
stored designs (the same deterministic function the study used).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..analysis.objectives import OBJECTIVES, ProblemSpec, problem_values
from ..errors import NoFeasibleRun, ResultsError
from ..model.gripper import Gripper
from .schema import OBJECTIVE_COLUMNS

__all__ = ["BestRun", "best_run", "figure_bests", "problem_figure", "run_values"]

BI = ("fte", "contact_margin_ends")
"""The paper's two objectives (``problem = "bi"``): a front judged as the paper cost."""


@dataclass(frozen=True)
class BestRun:
    """The best run by :mod:`this rule <tendon_model.results.best>`.

    Attributes
    ----------
    row : Series
        Its ``runs.parquet`` row.
    figure : str
        The objective it is best by (``""``: by the FTE at the design configuration, see rule 3).
    value : float
        Its value of ``figure`` (natural form), NaN where ``figure`` is ``""``.
    note : str
        What the rule had to assume (rule 4's fallback), else ``""``.
    """

    row: pd.Series
    figure: str
    value: float
    note: str = ""

    @property
    def task_id(self) -> str:
        return str(self.row["task_id"])


def problem_figure(objectives_json) -> str:
    """The figure a run's problem (its ``objectives`` entry, JSON) is judged on: see the module docstring."""
    try:
        names = tuple(json.loads(objectives_json).get("objectives") or ())
    except (TypeError, ValueError, AttributeError):
        return ""
    if len(names) == 1:
        return names[0]
    return "paper_cost" if names == BI else ""


def run_values(gripper: Gripper, runs: pd.DataFrame, objective: str) -> np.ndarray:
    """Each run's value of ``objective`` (natural form): its stored column, or for results written
    before the column existed, the model's value at the stored design (its own uncertainty samples
    for a robust objective)."""
    column = OBJECTIVE_COLUMNS[objective]
    if column in runs:
        return runs[column].to_numpy(dtype=float)
    out = np.full(len(runs), np.nan)
    X = runs[list(gripper.variable_names)].to_numpy(dtype=float)
    for key in pd.unique(runs["objectives"]):
        rows = (runs["objectives"] == key).to_numpy() & np.all(np.isfinite(X), axis=1)
        if not rows.any():
            continue
        robust = None
        data = json.loads(key)
        if "uncertainty" in data:
            from ..analysis.robust import RobustSpec

            robust = RobustSpec.from_dict(data["uncertainty"])
        elif objective.endswith("_robust"):
            continue
        out[rows] = problem_values(gripper, X[rows], ProblemSpec((objective,), robust=robust)).values[objective]
    return out


def _candidates(gripper: Gripper, runs: pd.DataFrame) -> pd.DataFrame:
    ok = runs[runs["status"] == "ok"]
    design = ok[list(gripper.variable_names)].to_numpy(dtype=float)
    ok = ok[np.all(np.isfinite(design), axis=1)]
    return ok[ok["feasible"].astype(bool)]


def _by_fte(rows: pd.DataFrame) -> pd.Series:
    """The run of highest FTE at the design configuration, among those keeping contact if any does."""
    contact = rows[rows["in_contact_stroke"].astype(bool)]
    rows = contact if len(contact) else rows
    return rows.loc[rows["fte_design"].astype(float).idxmax()]


def figure_bests(gripper: Gripper, runs: pd.DataFrame) -> list[BestRun]:
    """Per figure of these runs' problems (rule 2), the best feasible run (rules 1 and 3), in the
    order the figures first appear; empty if no run is feasible."""
    feasible = _candidates(gripper, runs)
    if feasible.empty:
        return []
    figures = feasible["objectives"].map(problem_figure)
    out = []
    for figure in pd.unique(figures):
        rows = feasible[(figures == figure).to_numpy()]
        if not figure:
            out.append(BestRun(_by_fte(rows), "", math.nan))
            continue
        values = run_values(gripper, rows, figure)
        sign = -1.0 if OBJECTIVES[figure][0] == "max" else 1.0
        order = np.where(np.isfinite(values), sign * values, np.inf)
        i = int(np.argmin(order))
        out.append(BestRun(rows.iloc[i], figure, float(values[i])))
    return out


def _no_feasible(runs: pd.DataFrame, where: str) -> NoFeasibleRun:
    ok = runs[runs["status"] == "ok"]
    least = ""
    if "violation" in ok and ok["violation"].notna().any():
        least = f", least violation {float(ok['violation'].min()):.3g}"
    return NoFeasibleRun(
        f"{where}: no run found a design that satisfies its constraints ({len(ok)} finished, none feasible{least}): "
        "there is no best run; name one with its task id to take an infeasible design"
    )


def best_run(gripper: Gripper, runs: pd.DataFrame, where: str, several: str = "refuse") -> BestRun:
    """The best run of ``runs`` (one study's, or several studies' concatenated) by the rule.

    Parameters
    ----------
    gripper : Gripper
        The runs' gripper (for the design columns, and values not stored).
    runs : DataFrame
        ``runs.parquet`` rows.
    where : str
        The study (or studies) named in messages.
    several : {"refuse", "fte"}
        Problems of different figures (rule 4): raise, or take the highest FTE at the design
        configuration among their bests with a note.

    Raises
    ------
    NoFeasibleRun
        No finished run is feasible.
    ResultsError
        Problems of different figures, with ``several="refuse"``: the message names each one's best.
    """
    bests = figure_bests(gripper, runs)
    if not bests:
        raise _no_feasible(runs, where)
    if len(bests) == 1:
        return bests[0]
    listed = ", ".join(f"{b.task_id} (by {b.figure or 'FTE at the design configuration'})" for b in bests)
    if several == "refuse":
        raise ResultsError(
            f"{where}: its problems are judged on different objectives, each with its best run ({listed}): "
            "no one run is best; choose one by its task id"
        )
    rows = pd.DataFrame([b.row for b in bests])
    chosen = _by_fte(rows)
    best = next(b for b in bests if b.row.name == chosen.name and b.task_id == str(chosen["task_id"]))
    note = f"problems judged on different objectives ({listed}): 'our best' is the one of highest FTE at q*"
    return BestRun(best.row, best.figure, best.value, note)
