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

from ..results.targets import first_hits
from .convergence import evaluation_grid
from .style import LOCAL_ALGORITHMS, algorithm_colour, new_figure, save_figure, styled

__all__ = ["runtimes", "runtime_figure"]


def runtimes(generations: pd.DataFrame, target: float) -> pd.DataFrame:
    """Evaluations each run needed to reach ``target`` (NaN if never), with its algorithm.

    The first hits come from the comparison's own ``first_hits`` (via :mod:`.stored`), as in the table.
    """
    algorithms = generations.groupby("task_id", sort=True)["algorithm"].first()
    hits = first_hits(generations, target).reindex(algorithms.index).astype(float)
    return pd.DataFrame({"task_id": algorithms.index, "algorithm": algorithms.to_numpy(), "n_evals": hits.to_numpy()})


@styled
def runtime_figure(generations: pd.DataFrame, path_stem, *, targets):
    """One panel per FTE target: share of each algorithm's runs that reached it, against evaluations.

    Parameters
    ----------
    generations : DataFrame
        ``generations.parquet`` rows.
    path_stem : path
    targets : sequence of float
        FTE targets (the CLI uses those of the stored comparison table).

    Returns
    -------
    files : list of Path
    targets : list of float
    """
    targets = list(targets)
    fig, axes = new_figure(4.0 * len(targets) + 0.5, 3.8, 1, len(targets), sharey=True)
    grid = evaluation_grid(generations["n_evals"], 300)
    algorithms = sorted(generations["algorithm"].unique(), key=lambda a: (a in LOCAL_ALGORITHMS, a))
    for ax, target in zip(axes[0], targets, strict=True):
        times = runtimes(generations, target)
        for algorithm in algorithms:
            t = times.loc[times["algorithm"] == algorithm, "n_evals"].to_numpy()
            share = (t[None, :] <= grid[:, None]).sum(axis=1) / len(t)
            ax.step(
                grid,
                share,
                where="post",
                color=algorithm_colour(algorithm),
                lw=1.8,
                ls="--" if algorithm in LOCAL_ALGORITHMS else "-",
                label=f"{algorithm} ({np.isfinite(t).sum()}/{len(t)} runs)",
            )
        ax.set_title(f"target FTE >= {target:.4f}")
        ax.set_xlabel("model evaluations")
        if grid[-1] / grid[0] >= 100:
            ax.set_xscale("log")
        ax.set_ylim(-0.03, 1.03)
        ax.legend(loc="upper left", fontsize=7)
    axes[0, 0].set_ylabel("share of runs that reached the target")
    fig.suptitle("Runtime to target: empirical cumulative distribution over runs")
    return save_figure(fig, Path(path_stem)), targets
