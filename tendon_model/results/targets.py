"""Targets of runtime-to-target: the paper's FTE levels, levels derived from the results, and when runs reach them.

Two kinds of target. *Absolute* targets are FTE values at the design configuration, reached
when a run's best-so-far ``best_fte`` (generations) is at least the value: the paper's levels
(:data:`DEFAULT_TARGETS`) for the paper's gripper, or what ``--targets`` names. *Derived*
targets (:class:`DerivedTargets`, the default for any other gripper) are shares of the best
value any run of the same problem found, measured on the problem's own objective
(:func:`derived_level`), so they fit whatever finger and objective a study has.

The comparison table (``tendon compare``) and the runtime figure (``tendon plot``) read the
same targets, so that the figure shows what the table counts: the comparison stores them (and,
for derived targets, each task's levels) in ``compare.parquet``'s metadata.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..errors import ResultsError
from .read import read_metadata

__all__ = [
    "DEFAULT_TARGETS",
    "DERIVED_SHARES",
    "DerivedTargets",
    "derived_hits",
    "derived_level",
    "first_hits",
    "stored_targets",
    "target_key",
]

DEFAULT_TARGETS = (0.70, 0.72, 0.74, 0.748)
"""FTE targets for runtime-to-target, chosen from the spread observed in ``studies/all.toml``
(paper's gripper): the clipped initial design has FTE 0.576, single-start SLSQP stops at 0.704,
the runs' best designs spread from 0.69 to 0.749 (the best seen: 0.7490). 0.70 ~ the local
optimum, 0.72 and 0.74 separate the global methods, 0.748 = within 0.001 of the best seen.
They are the paper's finger's levels: other grippers get :class:`DerivedTargets`."""

DERIVED_SHARES = (0.95, 0.99, 0.999)
"""Default derived targets: 95, 99 and 99.9 % of the best value found (99.9 % is the success
threshold of the comparison, ``SUCCESS_TOLERANCE`` = 0.001)."""


@dataclass(frozen=True)
class DerivedTargets:
    """Targets as shares of the best value any run of the same problem found (see :func:`derived_level`).

    ``levels``, once the comparison has resolved them: ``{"<study>/<task_id>": {"column": ...,
    "goal": "max"|"min", "levels": [...]}}``, the generations column each task is measured on and
    its level per share (NaN where its problem has no single figure).
    """

    shares: tuple[float, ...] = DERIVED_SHARES
    levels: dict | None = None

    def __post_init__(self):
        if not self.shares or not all(0 < s <= 1 for s in self.shares):
            raise ValueError(f"derived target shares must lie in (0, 1]; got {list(self.shares)}")

    def to_json(self) -> str:
        return json.dumps({"shares": list(self.shares), "levels": self.levels or {}}, sort_keys=True)


def derived_level(best: float, share: float, goal: str) -> float:
    """The level of a derived target: ``share`` of the way to the best value ``best`` found.

    Within ``1 - share`` of ``|best|`` of it: ``best - (1 - share) |best|`` for a maximised
    objective, ``best + (1 - share) |best|`` for a minimised one (``|best|`` taken as 1 where
    ``best`` is 0, e.g. a contact margin of 0 mm). Natural form, as the objective is stored.

    >>> round(derived_level(0.8, 0.99, "max"), 6), round(derived_level(1.25, 0.99, "min"), 6)
    (0.792, 1.2625)
    """
    scale = abs(best) if best != 0 else 1.0
    return best - (1 - share) * scale if goal == "max" else best + (1 - share) * scale


def target_key(t: float, derived: bool = False) -> str:
    """A target as it appears in column names: ``0.748`` -> ``"0_748"``, ``0.7`` -> ``"0_7"``; a
    derived share: ``0.99`` -> ``"99pct"``, ``0.999`` -> ``"99_9pct"``."""
    if derived:
        return f"{100 * t:.2f}".rstrip("0").rstrip(".").replace(".", "_") + "pct"
    return f"{t:.3f}".rstrip("0").rstrip(".").replace(".", "_")


def first_hits(gens: pd.DataFrame, target: float, column: str = "best_fte", goal: str = "max") -> pd.Series:
    """Per task: the cumulative evaluations at which ``column`` (``best_fte`` by default) first
    reaches ``target`` (at least it for ``goal="max"``, at most for ``"min"``)."""
    values = gens[column]
    hit = gens[values >= target] if goal == "max" else gens[values <= target]
    return hit.groupby("task_id")["n_evals"].min()


def derived_hits(gens: pd.DataFrame, targets: DerivedTargets, index: int) -> pd.Series:
    """Per task of ``gens``: the evaluations at which it first reached its level of share number
    ``index`` of ``targets`` (resolved levels), NaN where it never did or has no level."""
    out = {}
    levels = targets.levels or {}
    for (study, task), g in gens.groupby(["study", "task_id"], sort=False):
        entry = levels.get(f"{study}/{task}")
        level = entry["levels"][index] if entry else math.nan
        if level is None or not math.isfinite(level):
            out[task] = math.nan
            continue
        hits = first_hits(g, level, entry["column"], entry["goal"])
        out[task] = float(hits.iloc[0]) if len(hits) else math.nan
    return pd.Series(out, dtype=float)


def stored_targets(results, default=DEFAULT_TARGETS, derived: bool = False):
    """The targets the stored ``compare.parquet`` used, else ``default``: figures match the table.

    ``derived``: the figure is of a gripper whose comparison derives its targets (not the
    paper's): the stored :class:`DerivedTargets` with their resolved levels, where the comparison
    wrote them. Otherwise (or where it compared on FTE values) the stored FTE values."""
    path = Path(results) / "compare.parquet"
    if not path.is_file():
        return default
    try:
        meta = read_metadata(path)
        if derived and meta.get("tendon.compare.derived_targets"):
            data = json.loads(meta["tendon.compare.derived_targets"])
            return DerivedTargets(tuple(float(s) for s in data["shares"]), data.get("levels") or {})
        stored = meta.get("tendon.compare.targets")
        return tuple(float(t) for t in json.loads(stored)) if stored else default
    except Exception as exc:  # pyarrow's and json's errors do not name the file
        raise ResultsError(
            f"{path}: unreadable ({type(exc).__name__}: {exc}); run `tendon compare` again or pass --targets"
        ) from None
