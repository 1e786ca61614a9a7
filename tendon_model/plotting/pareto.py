"""FTE against the stroke-contact margin: NSGA-II's fronts and the single-objective optima.

Both objectives are maximised: FTE at the design configuration and the contact margin (mm,
the smallest of the soft-constraint contact distances, each pulley at both ends of its
joint's range; negative means the tendon leaves a pulley somewhere in the stroke). Designs
are read from the variable-name columns of the stored gripper's design space.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..cost import design_objectives
from ..gripper import Gripper
from .data import configuration_text, design_title
from .style import WARNING_COLOUR, algorithm_colour, design_colour, new_figure, save_figure, styled

__all__ = ["non_dominated", "single_objective_optima", "pareto_figure"]


def non_dominated(fte, margin) -> np.ndarray:
    """Boolean mask of points no other point beats in both FTE and margin (both maximised)."""
    fte = np.asarray(fte, dtype=float)
    margin = np.asarray(margin, dtype=float)
    ok = np.isfinite(fte) & np.isfinite(margin)
    keep = np.zeros(fte.shape, dtype=bool)
    # Sweep in order of decreasing FTE: a point is kept if its margin beats every point seen before.
    order = np.lexsort((-margin, -fte))
    best = -np.inf
    for i in order:
        if ok[i] and margin[i] > best:
            keep[i] = True
            best = margin[i]
    return keep


def single_objective_optima(gripper: Gripper, runs: pd.DataFrame) -> pd.DataFrame:
    """The lowest-cost ``ok`` run of each single-objective algorithm with its FTE and contact margin.

    The margin is not stored in ``runs.parquet``; it is recomputed from the stored
    design with :func:`tendon_model.cost.design_objectives`.
    """
    ok = runs[(runs["status"] == "ok") & (runs["problem"] == "single")].dropna(subset=["best_cost"])
    if ok.empty:
        return pd.DataFrame(columns=["algorithm", "task_id", "fte_design", "contact_margin"])
    best = ok.loc[ok.groupby("algorithm")["best_cost"].idxmin()].copy()
    objectives = design_objectives(gripper, best[list(gripper.variable_names)].to_numpy(dtype=float))
    best["contact_margin"] = objectives.contact_margin
    best["fte_design"] = objectives.fte
    return best[["algorithm", "task_id", "fte_design", "contact_margin"]].reset_index(drop=True)


@styled
def pareto_figure(gripper: Gripper, pareto: pd.DataFrame, runs: pd.DataFrame, path_stem):
    """NSGA-II's final fronts (every seed faint, the combined non-dominated set bold) and the optima.

    Parameters
    ----------
    gripper : Gripper
        The stored gripper: design columns, reference designs (diamonds) and design configuration.
    pareto : DataFrame
        ``pareto.parquet`` rows.
    runs : DataFrame
        ``runs.parquet`` rows, for the single-objective optima.
    path_stem : path

    Returns
    -------
    files : list of Path
    front : DataFrame
        The combined non-dominated set, sorted by contact margin.
    """
    fig, axes = new_figure(10.0, 5.0)
    ax = axes[0, 0]
    for seed, rows in pareto.groupby("seed", sort=True):
        ax.scatter(
            rows["contact_margin"],
            rows["fte_design"],
            s=10,
            alpha=0.35,
            color="#9467bd",
            lw=0,
            label="NSGA-II, each seed's final front" if seed == pareto["seed"].min() else None,
        )
    keep = non_dominated(pareto["fte_design"], pareto["contact_margin"])
    front = pareto[keep].sort_values("contact_margin")
    ax.step(
        front["contact_margin"],
        front["fte_design"],
        # "pre": between two members the attainable FTE is the next (higher-margin) member's.
        where="pre",
        color="#4b2a7b",
        lw=2.0,
        marker="o",
        ms=3.5,
        label=f"combined non-dominated set ({len(front)} designs)",
    )
    ax.axvline(0.0, color=WARNING_COLOUR, lw=1.0, ls=":")
    ax.text(
        0.0,
        0.01,
        " contact kept over the stroke \u2192",
        transform=ax.get_xaxis_transform(),
        ha="left",
        va="bottom",
        fontsize=7.5,
        color=WARNING_COLOUR,
    )

    optima = single_objective_optima(gripper, runs)
    for _, row in optima.iterrows():
        ax.plot(
            row["contact_margin"],
            row["fte_design"],
            marker="*",
            ms=12,
            ls="",
            color=algorithm_colour(row["algorithm"]),
            mec="black",
            mew=0.5,
            label=f"best {row['algorithm']} run ({row['task_id']})",
        )
    # The gripper's reference designs: its initial design and every named design.
    references = {name: np.asarray(gripper.design(name)) for name in gripper.design_names}
    obj = design_objectives(gripper, np.stack(list(references.values())))
    labels = []
    for k, name in enumerate(references):
        colour = design_colour(name, k - 1)
        ax.plot(obj.contact_margin[k], obj.fte[k], marker="D", ms=8, ls="", color=colour, mec="black", mew=0.5)
        labels.append((design_title(name), obj.contact_margin[k], obj.fte[k]))
    # Labels after autoscaling: a point in the right half gets its label on its left, inside the axes.
    mid = np.mean(ax.get_xlim())
    for name, x, y in labels:
        right = x > mid
        ax.annotate(
            name,
            (x, y),
            xytext=(-8 if right else 8, -4),
            textcoords="offset points",
            fontsize=8,
            ha="right" if right else "left",
        )
    ax.set_xlabel("stroke-contact margin (mm): smallest contact distance of the soft constraints")
    ax.set_ylabel(f"FTE at the design configuration {configuration_text(gripper)}")
    ax.set_title("FTE against stroke-contact margin (both maximised)")
    # Outside the axes: the fronts fill the plot area, and a legend there would hide points.
    fig.legend(loc="outside right upper", fontsize=7.5)
    return save_figure(fig, Path(path_stem)), front
