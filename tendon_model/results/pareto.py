"""Dominance among stored designs: which rows of a table of objective values no other row beats.

One rule, :func:`non_dominated_set`; :func:`non_dominated` is its two-objective form (FTE and
contact margin, both maximised) that keeps one of identical points, as a drawn front does.
The synthetic-results writer (:mod:`tendon_model.studies.sample`) and the Pareto figure use it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["non_dominated", "non_dominated_set"]


def non_dominated_set(values, goals) -> np.ndarray:
    """Boolean mask of the rows of ``values`` (n, k) that no other row dominates.

    ``goals`` gives ``"max"`` or ``"min"`` per column. Rows with a non-finite value are never kept;
    of identical rows, all are kept.
    """
    values = np.asarray(values, dtype=float)
    sign = np.array([-1.0 if g == "max" else 1.0 for g in goals])
    f = values * sign  # minimisation form
    ok = np.all(np.isfinite(f), axis=1)
    keep = ok.copy()
    idx = np.flatnonzero(ok)
    g = f[idx]
    for i, row in zip(idx, g, strict=True):
        dominated = np.all(g <= row, axis=1) & np.any(g < row, axis=1)
        keep[i] = not dominated.any()
    return keep


def non_dominated(fte, margin) -> np.ndarray:
    """Boolean mask of points no other point beats in both FTE and margin (both maximised).

    :func:`non_dominated_set` on the two columns, keeping of identical points only the first.
    """
    fte = np.asarray(fte, dtype=float)
    margin = np.asarray(margin, dtype=float)
    keep = non_dominated_set(np.column_stack([fte.ravel(), margin.ravel()]), ("max", "max"))
    seen = set()
    for i in np.flatnonzero(keep):
        point = (float(fte.flat[i]), float(margin.flat[i]))  # 0.0 == -0.0, as the comparison says
        keep[i] = point not in seen
        seen.add(point)
    return keep.reshape(fte.shape)
