"""Small synthetic stored results, following the results files' schema exactly.

For the tests and for trying the figures without running a study: each "run" is a random
search around the gripper's initial design, evaluated with the real model, so every number
in the files is consistent with the model (costs, FTE, stroke extremes, contact margins);
only the optimiser is fake. The files carry the gripper in their metadata, as a study's do.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..cost import design_objectives
from ..gripper_files import load_gripper
from ..io import write_parquet_atomic
from ..objectives import ProblemSpec, problem_values
from .stored import gripper_metadata, result_columns

STROKE_SPEC = ProblemSpec(("fte_min_stroke", "fte_mean_stroke", "contact_margin_stroke"))

__all__ = ["write_sample_results"]


def write_sample_results(
    results,
    study: str = "all",
    algorithms=("ga", "nsga2"),
    seeds=(1, 2, 3),
    generations: int = 12,
    population: int = 16,
    gripper="paper",
) -> Path:
    """Write ``<results>/<study>/{runs,generations,pareto}.parquet`` from a fake random search.

    Parameters
    ----------
    results : path
        Results folder (created).
    study : str
    algorithms : sequence of str
        ``nsga2`` runs get problem ``bi`` and pareto rows; the others ``single``.
    seeds : sequence of int
    generations, population : int
        Size of each fake run.
    gripper : Gripper, dict, shipped name or .toml path
        The gripper the results are computed with (and stored with); default ``"paper"``.

    Returns
    -------
    Path
        The study folder.
    """
    gripper = load_gripper(gripper)
    names = list(gripper.variable_names)
    lower, upper = np.asarray(gripper.lower), np.asarray(gripper.upper)
    folder = Path(results) / study
    runs, gens, pareto = [], [], []
    for algorithm in algorithms:
        for seed in seeds:
            # deterministic across processes (hash() of a str is not)
            rng = np.random.default_rng([int(seed), *algorithm.encode()])
            task = f"{algorithm}-{seed}"
            key = {"study": study, "task_id": task, "algorithm": algorithm, "seed": int(seed)}
            best = np.clip(np.asarray(gripper.initial_design), lower, upper)
            best_cost, best_fte = np.inf, np.nan
            pool, evals = [], 0
            for g in range(1, generations + 1):
                spread = (upper - lower) * 0.25 * (1 - g / (generations + 1))
                designs = np.clip(best + rng.normal(size=(population, len(names))) * spread, lower, upper)
                obj = design_objectives(gripper, designs)
                evals += population
                k = int(np.argmin(obj.cost))
                if obj.cost[k] < best_cost:
                    best_cost, best, best_fte = float(obj.cost[k]), designs[k], float(obj.fte[k])
                pool.append((designs, obj))
                gens.append(
                    {
                        **key,
                        "generation": g,
                        "n_evals": evals,
                        "best_cost": best_cost,
                        "best_fte": best_fte,
                        "best_objective": best_cost if algorithm != "nsga2" else float("nan"),
                        "n_feasible": evals,
                    }
                )
            summary = problem_values(gripper, best, STROKE_SPEC)
            fte_min, fte_mean = float(summary.values["fte_min_stroke"]), float(summary.values["fte_mean_stroke"])
            contact_min = float(summary.values["contact_margin_stroke"])
            if not np.isfinite(contact_min):
                contact_min = float("-inf")
            spec = ProblemSpec(("fte", "contact_margin_ends") if algorithm == "nsga2" else ("paper_cost",))
            runs.append(
                {
                    **key,
                    "problem": spec.label,
                    "objectives": spec.to_json(),
                    "gripper": gripper.name,
                    "options": json.dumps({"pop_size": population}),
                    "budget": evals,
                    "n_evals": evals,
                    "n_configurations": evals * summary.n_configurations,
                    **dict(zip(names, map(float, best), strict=True)),
                    "best_cost": best_cost,
                    "fte_design": best_fte,
                    "fte_min_stroke": fte_min,
                    "fte_mean_stroke": fte_mean,
                    "contact_min_stroke": contact_min,
                    "in_contact_stroke": bool(contact_min >= 0),
                    "feasible": True,
                    "wall_time_s": 0.01,
                    "status": "ok",
                    "message": "",
                }
            )
            if algorithm == "nsga2":
                from .pareto import non_dominated

                designs = np.concatenate([d for d, _ in pool])
                fte = np.concatenate([o.fte for _, o in pool])
                margin = np.concatenate([o.contact_margin for _, o in pool])
                keep = non_dominated(fte, margin)
                front = problem_values(gripper, designs[keep], STROKE_SPEC).values
                for i, (d, f, m) in enumerate(zip(designs[keep], fte[keep], margin[keep], strict=True)):
                    pareto.append(
                        {
                            **key,
                            **dict(zip(names, map(float, d), strict=True)),
                            "fte_design": f,
                            "contact_margin": m,
                            "fte_min_stroke": float(front["fte_min_stroke"][i]),
                            "contact_margin_stroke": float(front["contact_margin_stroke"][i]),
                        }
                    )
    meta = {
        "tendon.version": "sample",
        "tendon.git_commit": "sample",
        **gripper_metadata(gripper),
        "tendon.study": study,
        "tendon.study_sha256": "0" * 64,
    }
    ints = {
        "seed": "int64",
        "budget": "int64",
        "n_evals": "int64",
        "n_configurations": "int64",
        "generation": "int64",
        "n_feasible": "int64",
    }

    def frame(rows, kind):
        columns = result_columns(kind, gripper)
        out = pd.DataFrame(rows, columns=columns)
        return out.astype({c: t for c, t in ints.items() if c in columns})

    write_parquet_atomic(folder / "runs.parquet", frame(runs, "runs"), meta)
    write_parquet_atomic(folder / "generations.parquet", frame(gens, "generations"), meta)
    if pareto:
        write_parquet_atomic(folder / "pareto.parquet", frame(pareto, "pareto"), meta)
    return folder
