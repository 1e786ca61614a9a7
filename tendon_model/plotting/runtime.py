"""Runtime to target: the share of runs that reached an FTE target against evaluations (COCO style).

A run reaches target ``t`` at the first generation whose best-cost design has
FTE >= ``t``. The curve of an algorithm at ``n`` evaluations is the share of
its runs that had reached ``t`` within ``n`` evaluations (an empirical
cumulative distribution of the runtime; runs that never reach it keep it
below 1).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..results.targets import DerivedTargets, derived_hits, first_hits
from .convergence import evaluation_grid
from .style import algorithm_colour, is_local, new_figure, save_figure, styled

__all__ = ["derived_runtimes", "runtimes", "runtime_figure"]


def runtimes(generations: pd.DataFrame, target: float) -> pd.DataFrame:
    """Evaluations each run needed to reach ``target`` (NaN if never), with its algorithm.

    The first hits come from the comparison's own ``first_hits`` (via :mod:`.stored`), as in the table.
    """
    algorithms = generations.groupby("task_id", sort=True)["algorithm"].first()
    hits = first_hits(generations, target).reindex(algorithms.index).astype(float)
    return pd.DataFrame({"task_id": algorithms.index, "algorithm": algorithms.to_numpy(), "n_evals": hits.to_numpy()})


def derived_runtimes(generations: pd.DataFrame, targets: DerivedTargets, index: int) -> pd.DataFrame:
    """As :func:`runtimes`, for share number ``index`` of derived targets (each task its own level)."""
    algorithms = generations.groupby("task_id", sort=True)["algorithm"].first()
    hits = derived_hits(generations, targets, index).reindex(algorithms.index).astype(float)
    return pd.DataFrame({"task_id": algorithms.index, "algorithm": algorithms.to_numpy(), "n_evals": hits.to_numpy()})


@styled
def runtime_figure(generations: pd.DataFrame, path_stem, *, targets):
    """One panel per FTE target: share of each algorithm's runs that reached it, against evaluations.

    Parameters
    ----------
    generations : DataFrame
        ``generations.parquet`` rows.
    path_stem : path
    targets : sequence of float or DerivedTargets
        FTE targets, or derived targets with their resolved levels (one panel per share); the CLI
        uses those of the stored comparison table.

    Returns
    -------
    files : list of Path
    targets : list of float
        The FTE targets, or the shares of derived targets.
    """
    derived = isinstance(targets, DerivedTargets)
    panels = list(targets.shares) if derived else list(targets)
    fig, axes = new_figure(4.0 * len(panels) + 0.5, 3.8, 1, len(panels), sharey=True)
    grid = evaluation_grid(generations["n_evals"], 300)
    algorithms = sorted(generations["algorithm"].unique(), key=lambda a: (is_local(a), a))
    for i, (ax, target) in enumerate(zip(axes[0], panels, strict=True)):
        times = derived_runtimes(generations, targets, i) if derived else runtimes(generations, target)
        for algorithm in algorithms:
            t = times.loc[times["algorithm"] == algorithm, "n_evals"].to_numpy()
            share = (t[None, :] <= grid[:, None]).sum(axis=1) / len(t)
            ax.step(
                grid,
                share,
                where="post",
                color=algorithm_colour(algorithm),
                lw=1.8,
                ls="--" if is_local(algorithm) else "-",
                label=f"{algorithm} ({np.isfinite(t).sum()}/{len(t)} runs)",
            )
        ax.set_title(f"target: {100 * target:g} % of the best found" if derived else f"target FTE >= {target:.4f}")
        ax.set_xlabel("model evaluations")
        if grid[-1] / grid[0] >= 100:
            ax.set_xscale("log")
        ax.set_ylim(-0.03, 1.03)
        ax.legend(loc="upper left", fontsize=7)
    axes[0, 0].set_ylabel("share of runs that reached the target")
    fig.suptitle("Runtime to target: empirical cumulative distribution over runs")
    return save_figure(fig, Path(path_stem)), panels
