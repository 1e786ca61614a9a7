"""FTE targets of runtime-to-target: the defaults, the ones the stored comparison used, and when runs first reach them.

The comparison table (``tendon compare``) and the runtime figure (``tendon plot``) read the
same targets, so that the figure shows what the table counts.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..errors import ResultsError
from .read import read_metadata

__all__ = ["DEFAULT_TARGETS", "first_hits", "stored_targets", "target_key"]

DEFAULT_TARGETS = (0.70, 0.72, 0.74, 0.748)
"""FTE targets for runtime-to-target, chosen from the spread observed in ``studies/all.toml``
(paper's gripper): the clipped initial design has FTE 0.576, single-start SLSQP stops at 0.704,
the runs' best designs spread from 0.69 to 0.749 (the best seen: 0.7490). 0.70 ~ the local
optimum, 0.72 and 0.74 separate the global methods, 0.748 = within 0.001 of the best seen."""


def target_key(t: float) -> str:
    """A target as it appears in column names: ``0.748`` -> ``"0_748"``, ``0.7`` -> ``"0_7"``."""
    return f"{t:.3f}".rstrip("0").rstrip(".").replace(".", "_")


def first_hits(gens: pd.DataFrame, target: float) -> pd.Series:
    """Per task: the cumulative evaluations at which ``best_fte`` first reaches ``target``."""
    hit = gens[gens["best_fte"] >= target]
    return hit.groupby("task_id")["n_evals"].min()


def stored_targets(results) -> tuple[float, ...]:
    """The targets the stored ``compare.parquet`` used, else ``DEFAULT_TARGETS``: figures match the table."""
    path = Path(results) / "compare.parquet"
    if path.is_file():
        try:
            stored = read_metadata(path).get("tendon.compare.targets")
            targets = tuple(float(t) for t in json.loads(stored)) if stored else DEFAULT_TARGETS
        except Exception as exc:  # pyarrow's and json's errors do not name the file
            raise ResultsError(
                f"{path}: unreadable ({type(exc).__name__}: {exc}); run `tendon compare` again or pass --targets"
            ) from None
        return targets
    return DEFAULT_TARGETS
