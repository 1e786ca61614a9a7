"""Best cost and best FTE against model evaluations, per algorithm (paper Fig. 6).

Each run's best-so-far is a step function of its evaluation count: it is
sampled on one evaluation grid shared by all runs of an algorithm (the value
of the last generation at or before each grid point), so seeds can be
summarised point-wise by the median and the quartiles.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.ticker import FormatStrFormatter

from .style import LOCAL_ALGORITHMS, algorithm_colour, new_figure, save_figure, styled

__all__ = ["convergence_figure", "step_on_grid", "evaluation_grid", "cost_limits"]


def evaluation_grid(n_evals, n_points: int = 200) -> np.ndarray:
    """A grid from the smallest to the largest evaluation count, log-spaced if it spans a decade."""
    n_evals = np.asarray(n_evals, dtype=float)
    lo, hi = max(float(np.min(n_evals)), 1.0), max(float(np.max(n_evals)), 1.0)
    if hi <= lo:
        return np.array([lo])
    if hi / lo >= 10:
        return np.unique(np.geomspace(lo, hi, n_points))
    return np.linspace(lo, hi, n_points)


def step_on_grid(n_evals, values, grid) -> np.ndarray:
    """Step-wise (previous value) interpolation of one run's best-so-far onto ``grid``.

    NaN before the run's first generation, the last value after its end: a run
    that stopped early keeps its final best, as it would if it were asked again.
    """
    n_evals = np.asarray(n_evals, dtype=float)
    values = np.asarray(values, dtype=float)
    order = np.argsort(n_evals, kind="stable")
    n_evals, values = n_evals[order], values[order]
    idx = np.searchsorted(n_evals, grid, side="right") - 1
    out = np.where(idx >= 0, values[np.clip(idx, 0, None)], np.nan)
    return out


def cost_limits(costs) -> tuple[float, float, bool]:
    """y-range and whether to use a log scale for best-cost curves.

    Infeasible designs cost up to ~1e218 (the soft constraint) or 1e250 (no path):
    the range is clipped at 30 times the best cost (a 1/FTE of ~1.3 plus penalties) so
    the feasible part, where the algorithms differ, stays readable.
    """
    costs = np.asarray(costs, dtype=float)
    costs = costs[np.isfinite(costs) & (costs > 0)]
    if costs.size == 0:
        return 1.0, 2.0, False
    lo = float(costs.min())
    hi = float(min(costs.max(), lo * 30.0))
    log = hi / lo > 10
    if hi <= lo:
        hi = lo * 1.05
    return (lo / 1.15, hi * 1.5, True) if log else (lo - 0.03 * (hi - lo), hi + 0.03 * (hi - lo), False)


@styled
def convergence_figure(generations: pd.DataFrame, path_stem, *, title_suffix: str = "", configuration: str = ""):
    """Best cost (left) and best FTE (right) against model evaluations, for every algorithm.

    Parameters
    ----------
    generations : DataFrame
        ``generations.parquet`` rows (``task_id``, ``algorithm``, ``n_evals``, ``best_cost``, ``best_fte``).
    path_stem : path
        Written as ``<stem>.png`` and ``<stem>.svg``.
    title_suffix : str
        Appended to the title (e.g. the study name).
    configuration : str
        The design configuration the FTE is taken at, as text
        (:func:`tendon_model.plotting.data.configuration_text`), for the FTE panel's title.

    Returns
    -------
    list of Path
    """
    fig, axes = new_figure(11.0, 4.8, 1, 2)
    ax_cost, ax_fte = axes[0]
    lo, hi, log = cost_limits(generations["best_cost"])
    algorithms = sorted(generations["algorithm"].unique(), key=lambda a: (a in LOCAL_ALGORITHMS, a))
    for algorithm in algorithms:
        rows = generations[generations["algorithm"] == algorithm]
        grid = evaluation_grid(rows["n_evals"])
        colour = algorithm_colour(algorithm)
        ls = "--" if algorithm in LOCAL_ALGORITHMS else "-"
        tasks = list(rows.groupby("task_id", sort=True))
        for ax, column in ((ax_cost, "best_cost"), (ax_fte, "best_fte")):
            curves = np.array([step_on_grid(t["n_evals"], t[column], grid) for _, t in tasks])
            if column == "best_cost":
                # Clip so a 1e250 start draws at the top edge instead of stretching the axis.
                curves = np.minimum(curves, hi)
            for curve in curves:
                ax.step(grid, curve, where="post", color=colour, alpha=0.25, lw=0.7, ls=ls)
            with np.errstate(all="ignore"), warnings.catch_warnings():
                # Grid points before a run's first generation are NaN: all-NaN columns are expected.
                warnings.simplefilter("ignore", RuntimeWarning)
                median = np.nanmedian(curves, axis=0)
                q1, q3 = np.nanpercentile(curves, [25, 75], axis=0)
            ax.fill_between(grid, q1, q3, step="post", color=colour, alpha=0.18, lw=0)
            ax.step(
                grid,
                median,
                where="post",
                color=colour,
                lw=2.0,
                ls=ls,
                label=f"{algorithm} (median of {len(tasks)} runs)",
            )
    ax_cost.set_ylim(lo, hi)
    if log:
        ax_cost.set_yscale("log")
        # Plain numbers (1.5, 2, 10) read better than 2 x 10^0 over one or two decades.
        ax_cost.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax_cost.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
    for ax in (ax_cost, ax_fte):
        ax.set_xlabel("model evaluations")
        if generations["n_evals"].max() / max(generations["n_evals"].min(), 1) >= 100:
            ax.set_xscale("log")
    ax_cost.set_ylabel("best cost F(p) so far (Eq. 12, dimensionless)")
    ax_fte.set_ylabel("FTE of the best-cost design so far")
    clipped = float(np.nanmax(generations["best_cost"])) > hi
    ax_cost.set_title(
        "Best cost (faint: seeds, bold: median, band: quartiles" + (f"; clipped at {hi:.3g})" if clipped else ")")
    )
    ax_fte.set_title("FTE at the design configuration" + (f" {configuration}" if configuration else ""))
    # Below the panels: inside, it would cover the curves the reader came for.
    handles, labels = ax_fte.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4), frameon=False)
    fig.suptitle(f"Convergence of every algorithm{title_suffix}")
    return save_figure(fig, Path(path_stem))
