"""Pareto fronts of the multi-objective runs, on the objectives they name, and the single-objective optima.

Every pair of the objectives a run names (``objectives`` of ``runs.parquet``) that
``pareto.parquet`` stores per front member is one panel (:data:`PARETO_COLUMNS`); a
three-objective front is drawn as its three pairwise projections, one row of panels per set of
objectives. NSGA-II on (``fte``, ``contact_margin_ends``), the only problem before objectives were
data, keeps its figure, FTE against the stroke-contact margin. There both objectives are
maximised: FTE at the design configuration and the contact margin (mm, the smallest of the
soft-constraint contact distances, each pulley at both ends of its joint's range; negative means
the tendon leaves a pulley somewhere in the stroke). Designs are read from the variable-name
columns of the stored gripper's design space. Dominance is :mod:`tendon_model.results.pareto`'s.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.objectives import OBJECTIVES, ProblemSpec, problem_values
from ..model.cost import design_objectives
from ..model.gripper import Gripper
from ..results.pareto import non_dominated, non_dominated_set
from ..results.schema import run_problem
from .labels import configuration_text, design_title
from .style import WARNING_COLOUR, algorithm_colour, design_colour, new_figure, save_figure, styled

__all__ = [
    "LEGACY_OBJECTIVES",
    "PARETO_COLUMNS",
    "ObjectiveSet",
    "objective_label",
    "objective_sets",
    "pareto_figure",
    "single_objective_optima",
    "stored_optima",
]


def _mark_optima(ax, optima, x_column: str, y_column: str) -> None:
    """A star per single-objective algorithm's best run, at its (x, y) objective values."""
    for _, row in optima.iterrows():
        ax.plot(
            row[x_column],
            row[y_column],
            marker="*",
            ms=12,
            ls="",
            color=algorithm_colour(row["algorithm"]),
            mec="black",
            mew=0.5,
            label=f"best {row['algorithm']} run ({row['task_id']})",
        )


def single_objective_optima(gripper: Gripper, runs: pd.DataFrame) -> pd.DataFrame:
    """The lowest-cost ``ok`` run of each single-objective algorithm with its FTE and contact margin.

    The margin is not stored in ``runs.parquet``; it is recomputed from the stored
    design with :func:`tendon_model.model.cost.design_objectives`.
    """
    ok = runs[(runs["status"] == "ok") & (runs["problem"] == "single")].dropna(subset=["best_cost"])
    if ok.empty:
        return pd.DataFrame(columns=["algorithm", "task_id", "fte_design", "contact_margin"])
    best = ok.loc[ok.groupby("algorithm")["best_cost"].idxmin()].copy()
    objectives = design_objectives(gripper, best[list(gripper.variable_names)].to_numpy(dtype=float))
    best["contact_margin"] = objectives.contact_margin
    best["fte_design"] = objectives.fte
    return best[["algorithm", "task_id", "fte_design", "contact_margin"]].reset_index(drop=True)


def _legacy_figure(gripper: Gripper, pareto: pd.DataFrame, runs: pd.DataFrame, path_stem):
    """Today's figure of the (fte, contact_margin_ends) case: NSGA-II's final fronts (every seed faint,
    the combined non-dominated set bold) and the optima.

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
    _mark_optima(ax, optima, "contact_margin", "fte_design")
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


PARETO_COLUMNS = {
    "fte": "fte_design",
    "contact_margin_ends": "contact_margin",
    "fte_min_stroke": "fte_min_stroke",
    "contact_margin_stroke": "contact_margin_stroke",
}
"""Objective name -> the ``pareto.parquet`` column holding its natural value for each front member
(``fte_mean_stroke`` and ``paper_cost`` are not stored per member: pairs with them are skipped)."""

LEGACY_OBJECTIVES = ("fte", "contact_margin_ends")
"""The objectives of NSGA-II before objectives were data; also assumed for a run with no readable
``objectives`` entry."""

_ARROWS = {("max", "x"): "\u2192", ("max", "y"): "\u2191", ("min", "x"): "\u2190", ("min", "y"): "\u2193"}


@dataclass
class ObjectiveSet:
    """One row of the Pareto figure: the front members of every run on one set of objectives.

    Attributes
    ----------
    objectives : tuple of str
        As the runs name them (two or three).
    algorithms : list of str
    rows : DataFrame
        The ``pareto.parquet`` rows of those runs.
    pairs : list of (str, str)
        The panels, each ``(y, x)``: every pair of objectives stored per front member.
    skipped : list of str
        Objectives not stored per front member (no panel shows them).
    """

    objectives: tuple[str, ...]
    algorithms: list[str]
    rows: pd.DataFrame
    pairs: list[tuple[str, str]] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)

    @property
    def drawable(self) -> list[str]:
        return [o for o in self.objectives if o in PARETO_COLUMNS]

    def values(self, names=None) -> np.ndarray:
        """Natural values, one column per name (default: every drawable objective)."""
        names = self.drawable if names is None else names
        return self.rows[[PARETO_COLUMNS[n] for n in names]].to_numpy(dtype=float)

    def front_mask(self) -> np.ndarray:
        """Members no other member (of any seed) beats in every drawable objective."""
        return non_dominated_set(self.values(), [OBJECTIVES[n][0] for n in self.drawable])


def objective_sets(pareto: pd.DataFrame, runs: pd.DataFrame) -> list[ObjectiveSet]:
    """The front members grouped by the objectives their runs name, in the runs' order.

    A front member whose run has no readable ``objectives`` entry counts as
    :data:`LEGACY_OBJECTIVES` (results from before objectives were data).
    """
    problems = {}
    for _, run in runs.iterrows():
        objectives, _ = run_problem(run.get("objectives"))
        problems[(run["study"], run["task_id"])] = objectives if len(objectives) > 1 else None
    keys = list(zip(pareto["study"], pareto["task_id"], strict=True))
    found = [problems.get(k) or LEGACY_OBJECTIVES for k in keys]
    order = list(dict.fromkeys(p for p in problems.values() if p)) + [LEGACY_OBJECTIVES]
    sets = []
    for objectives in order:
        mask = np.array([f == objectives for f in found], dtype=bool)
        if not mask.any() or any(s.objectives == objectives for s in sets):
            continue
        rows = pareto[mask].reset_index(drop=True)
        s = ObjectiveSet(objectives, sorted(rows["algorithm"].unique()), rows)
        s.skipped = [o for o in objectives if o not in PARETO_COLUMNS]
        s.pairs = [(a, b) for a, b in combinations(s.drawable, 2)]
        sets.append(s)
    return sets


def objective_label(name: str, axis: str, gripper: Gripper | None = None) -> str:
    """Axis label: the objective's name, unit and meaning, and which way is better."""
    goal, unit, what = OBJECTIVES[name]
    if name == "fte" and gripper is not None:
        what = f"{what} {configuration_text(gripper)}"
    unit_text = f" ({unit})" if unit else ""
    better = f"{'maximised' if goal == 'max' else 'minimised'}, better {_ARROWS[goal, axis]}"
    return f"{name}{unit_text}, {better}\n" + textwrap.fill(what, 48)


def _better_arrow(ax, x_goal: str, y_goal: str) -> None:
    """An arrow labelled "better" pointing at the panel's ideal corner."""
    tip = (0.97 if x_goal == "max" else 0.03, 0.97 if y_goal == "max" else 0.03)
    tail = (tip[0] + (-0.12 if x_goal == "max" else 0.12), tip[1] + (-0.12 if y_goal == "max" else 0.12))
    ax.annotate(
        "better",
        xy=tip,
        xytext=tail,
        xycoords="axes fraction",
        textcoords="axes fraction",
        ha="center",
        va="center",
        fontsize=7.5,
        arrowprops={"arrowstyle": "->", "lw": 1.0, "color": "black"},
    )


def _reference_values(gripper: Gripper, names: list[str]) -> dict[str, dict[str, float]]:
    """Natural values of ``names`` for each of the gripper's reference designs."""
    references = {name: np.asarray(gripper.design(name), dtype=float) for name in gripper.design_names}
    values = problem_values(gripper, np.stack(list(references.values())), ProblemSpec(tuple(names))).values
    return {design: {n: float(values[n][k]) for n in names} for k, design in enumerate(references)}


def stored_optima(gripper: Gripper, runs: pd.DataFrame, names: list[str]) -> pd.DataFrame:
    """The best ``ok`` single-objective run of each algorithm, judged by the run's own objective.

    Feasible runs first (``feasible``), then the best value of the objective the run names; the
    run's stored design is evaluated for ``names`` (natural values, one column each).
    """
    single = runs[(runs["status"] == "ok") & (runs["problem"] == "single")]
    columns = ["algorithm", "task_id", *names]
    if single.empty:
        return pd.DataFrame(columns=columns)
    objectives = [run_problem(t)[0] or ("paper_cost",) for t in single["objectives"]]
    wanted = sorted(set(names) | {o[0] for o in objectives})
    designs = single[list(gripper.variable_names)].to_numpy(dtype=float)
    values = problem_values(gripper, designs, ProblemSpec(tuple(wanted))).values
    out = []
    for algorithm in sorted(single["algorithm"].unique()):
        rows = np.flatnonzero(single["algorithm"].to_numpy() == algorithm)

        def key(i):
            name = objectives[i][0]
            v = float(values[name][i])
            v = -v if OBJECTIVES[name][0] == "max" else v
            feasible = bool(single["feasible"].iloc[i]) if "feasible" in single else True
            return (not feasible, np.inf if not np.isfinite(v) else v)

        i = min(rows, key=key)
        out.append(
            {"algorithm": algorithm, "task_id": single["task_id"].iloc[i], **{n: float(values[n][i]) for n in names}}
        )
    return pd.DataFrame(out, columns=columns)


def _objectives_figure(gripper: Gripper, sets: list[ObjectiveSet], runs: pd.DataFrame, path_stem):
    """One row per objective set, one panel per pair of its objectives (see :func:`pareto_figure`)."""
    sets = [s for s in sets if s.pairs]
    ncols = max(len(s.pairs) for s in sets)
    fig, axes = new_figure(4.6 * ncols + 3.4, 4.8 * len(sets) + 0.3, len(sets), ncols)
    names = sorted({n for s in sets for n in s.drawable})
    references = _reference_values(gripper, names)
    optima = stored_optima(gripper, runs, names)
    fronts = []
    for r, s in enumerate(sets):
        keep = s.front_mask()
        front = s.rows[keep].copy()
        front.insert(0, "objectives", ",".join(s.objectives))
        fronts.append(front)
        for c in range(ncols):
            ax = axes[r, c]
            if c >= len(s.pairs):
                ax.set_visible(False)
                continue
            y_name, x_name = s.pairs[c]
            x_col, y_col = PARETO_COLUMNS[x_name], PARETO_COLUMNS[y_name]
            x_goal, y_goal = OBJECTIVES[x_name][0], OBJECTIVES[y_name][0]
            for (algorithm, seed), rows in s.rows.groupby(["algorithm", "seed"], sort=True):
                first = seed == s.rows.loc[s.rows["algorithm"] == algorithm, "seed"].min()
                ax.scatter(
                    rows[x_col],
                    rows[y_col],
                    s=10,
                    alpha=0.35,
                    color=algorithm_colour(algorithm),
                    lw=0,
                    gid=f"members:{algorithm}:{seed}",
                    label=f"{algorithm}, each seed's final front" if first else None,
                )
            size = f"{len(front)} designs"
            if len(s.drawable) == 2 and x_goal == y_goal == "max":
                line = front.sort_values(x_col)
                ax.step(
                    line[x_col],
                    line[y_col],
                    where="pre",  # between two members the attainable y is the next (higher-x) member's
                    color="#4b2a7b",
                    lw=2.0,
                    marker="o",
                    ms=3.5,
                    gid="front",
                    label=f"combined non-dominated set, 2 objectives ({size})",
                )
            else:
                ax.scatter(
                    front[x_col],
                    front[y_col],
                    s=16,
                    color="#4b2a7b",
                    lw=0,
                    gid="front",
                    label=f"combined non-dominated set, {len(s.drawable)} objectives ({size}), projected",
                )
            for name, draw in ((x_name, ax.axvline), (y_name, ax.axhline)):
                if OBJECTIVES[name][1] == "mm":
                    draw(0.0, color=WARNING_COLOUR, lw=1.0, ls=":", label="contact margin 0 mm")
            _mark_optima(ax, optima, x_name, y_name)
            for k, (design, v) in enumerate(references.items()):
                ax.plot(
                    v[x_name],
                    v[y_name],
                    marker="D",
                    ms=7,
                    ls="",
                    color=design_colour(design, k - 1),
                    mec="black",
                    mew=0.5,
                    label=design_title(design),
                )
            _better_arrow(ax, x_goal, y_goal)
            ax.set_xlabel(objective_label(x_name, "x", gripper))
            ax.set_ylabel(objective_label(y_name, "y", gripper))
            ax.set_title(f"{', '.join(s.algorithms)} on ({', '.join(s.objectives)})\n{y_name} against {x_name}")
    handles = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    fig.legend(list(handles.values()), list(handles.keys()), loc="outside right upper", fontsize=7.5)
    skipped = sorted({o for s in sets for o in s.skipped})
    title = "Pareto fronts: every pair of the objectives each multi-objective run names"
    if skipped:
        title += f" ({', '.join(skipped)} not stored per front member: not drawn)"
    fig.suptitle(title)
    return save_figure(fig, Path(path_stem)), pd.concat(fronts, ignore_index=True)


@styled
def pareto_figure(gripper: Gripper, pareto: pd.DataFrame, runs: pd.DataFrame, path_stem):
    """The final fronts of the multi-objective runs, on the objectives they name.

    Multi-objective runs on exactly (``fte``, ``contact_margin_ends``), NSGA-II's problem before
    objectives were data, get the figure of that case (FTE against the stroke-contact margin).
    Otherwise: one row of panels per set of objectives the runs name (``objectives`` of
    ``runs.parquet``), one panel per pair of them (three objectives: the three pairwise
    projections), axes labelled with the objective, its unit and the better direction. Every
    seed's final front faint, the non-dominated set of all seeds on all the set's objectives bold,
    the best single-objective runs as stars, the gripper's reference designs as diamonds.

    Parameters
    ----------
    gripper : Gripper
        The stored gripper: design columns, reference designs (diamonds) and design configuration.
    pareto : DataFrame
        ``pareto.parquet`` rows.
    runs : DataFrame
        ``runs.parquet`` rows: the objectives of each run, and the single-objective optima.
    path_stem : path

    Returns
    -------
    files : list of Path
    front : DataFrame
        The combined non-dominated set of each objective set (column ``objectives``: the set's
        names, comma-separated, when there is more than the legacy set).

    Raises
    ------
    ValueError
        No objective set has two objectives stored per front member.
    """
    sets = objective_sets(pareto, runs)
    if len(sets) == 1 and sets[0].objectives == LEGACY_OBJECTIVES:
        return _legacy_figure(gripper, pareto, runs, path_stem)
    if not any(s.pairs for s in sets):
        raise ValueError(
            "no multi-objective run names two objectives stored per front member "
            f"({', '.join(PARETO_COLUMNS)}); nothing to draw"
        )
    return _objectives_figure(gripper, sets, runs, path_stem)
