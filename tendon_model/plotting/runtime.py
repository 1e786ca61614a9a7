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

from .convergence import evaluation_grid
from .style import LOCAL_ALGORITHMS, algorithm_colour, new_figure, save_figure, styled

__all__ = ["default_targets", "runtimes", "runtime_figure"]


def default_targets(generations: pd.DataFrame, reference_fte: float | None = None) -> list[float]:
    """Three FTE targets from the data: 50 %, 90 % and 99 % of the way to the best FTE found.

    The way starts at ``reference_fte`` (the initial design's FTE) if given and
    below the best, else at the lowest final FTE of any run.
    """
    final = generations.sort_values("n_evals").groupby("task_id")["best_fte"].last().dropna()
    best = float(final.max())
    start = reference_fte if reference_fte is not None and reference_fte < best else float(final.min())
    if not best > start:
        return [best]
    return [round(start + q * (best - start), 4) for q in (0.5, 0.9, 0.99)]


def runtimes(generations: pd.DataFrame, target: float) -> pd.DataFrame:
    """Evaluations each run needed to reach ``target`` (NaN if never), with its algorithm."""
    out = []
    for task, rows in generations.sort_values("n_evals").groupby("task_id", sort=True):
        hit = rows[rows["best_fte"] >= target]
        out.append(
            {
                "task_id": task,
                "algorithm": rows["algorithm"].iloc[0],
                "n_evals": float(hit["n_evals"].iloc[0]) if len(hit) else np.nan,
            }
        )
    return pd.DataFrame(out)


@styled
def runtime_figure(generations: pd.DataFrame, path_stem, *, targets=None, reference_fte: float | None = None):
    """One panel per FTE target: share of each algorithm's runs that reached it, against evaluations.

    Parameters
    ----------
    generations : DataFrame
        ``generations.parquet`` rows.
    path_stem : path
    targets : sequence of float, optional
        FTE targets; :func:`default_targets` if None.
    reference_fte : float, optional
        The initial design's FTE, the start of the default targets.

    Returns
    -------
    files : list of Path
    targets : list of float
    """
    targets = list(targets) if targets else default_targets(generations, reference_fte)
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
