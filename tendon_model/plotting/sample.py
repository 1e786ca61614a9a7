"""Small synthetic stored results, following ``results/README.md`` exactly.

For the tests and for trying the figures without running a study: each
"run" is a random search around the paper's designs, evaluated with the real
model, so every number in the files is consistent with the model (costs,
FTE, contact margins), only the optimiser is fake.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..cost import design_objectives
from ..gripper import VARIABLES, paper_gripper
from ..io import write_parquet_atomic
from ..studies.algorithms import stroke_summary

__all__ = ["write_sample_results"]


def write_sample_results(
    results,
    study: str = "all",
    algorithms=("ga", "nsga2"),
    seeds=(1, 2, 3),
    generations: int = 12,
    population: int = 16,
    preset: str = "paper",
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
    preset : str

    Returns
    -------
    Path
        The study folder.
    """
    gripper = paper_gripper(preset)
    lower, upper = np.asarray(gripper.lower), np.asarray(gripper.upper)
    folder = Path(results) / study
    runs, gens, pareto = [], [], []
    for algorithm in algorithms:
        for seed in seeds:
            rng = np.random.default_rng(abs(hash((algorithm, seed))) % 2**32)
            task = f"{algorithm}-{seed}"
            centre = np.clip(np.asarray(gripper.initial_design), lower, upper)
            best_cost, best, best_fte = np.inf, centre, np.nan
            pool, evals = [], 0
            for g in range(1, generations + 1):
                spread = (upper - lower) * 0.25 * (1 - g / (generations + 1))
                designs = np.clip(best + rng.normal(size=(population, 8)) * spread, lower, upper)
                obj = design_objectives(gripper, designs)
                evals += population * 5
                k = int(np.argmin(obj.cost))
                if obj.cost[k] < best_cost:
                    best_cost, best, best_fte = float(obj.cost[k]), designs[k], float(obj.fte[k])
                pool.append((designs, obj))
                gens.append(
                    {
                        "study": study,
                        "task_id": task,
                        "algorithm": algorithm,
                        "seed": seed,
                        "generation": g,
                        "n_evals": evals,
                        "best_cost": best_cost,
                        "best_fte": best_fte,
                    }
                )
            fte_min, contact_min = stroke_summary(gripper, best)
            row = {
                "study": study,
                "task_id": task,
                "algorithm": algorithm,
                "seed": np.int64(seed),
                "problem": "bi" if algorithm == "nsga2" else "single",
                "preset": preset,
                "theta1": gripper.design_theta1,
                "theta2": gripper.design_theta2,
                "options": json.dumps({"population": population}),
                "budget": np.int64(evals),
                "n_evals": np.int64(evals),
            }
            row.update(dict(zip(VARIABLES, best, strict=True)))
            row.update(
                {
                    "best_cost": best_cost,
                    "fte_design": best_fte,
                    "fte_min_stroke": fte_min,
                    "contact_min_stroke": contact_min,
                    "in_contact_stroke": bool(contact_min >= 0),
                    "wall_time_s": 0.01,
                    "status": "ok",
                    "message": "",
                }
            )
            runs.append(row)
            if algorithm == "nsga2":
                designs = np.concatenate([d for d, _ in pool])
                fte = np.concatenate([o.fte for _, o in pool])
                margin = np.concatenate([o.contact_margin for _, o in pool])
                from .pareto import non_dominated

                keep = non_dominated(fte, margin)
                for d, f, m in zip(designs[keep], fte[keep], margin[keep], strict=True):
                    pareto.append(
                        {
                            "study": study,
                            "task_id": task,
                            "algorithm": algorithm,
                            "seed": seed,
                            **dict(zip(VARIABLES, d, strict=True)),
                            "fte_design": f,
                            "contact_margin": m,
                        }
                    )
    meta = {
        "tendon.version": "sample",
        "tendon.git_commit": "sample",
        "tendon.preset": json.dumps(gripper.parameters()),
        "tendon.study": study,
        "tendon.study_sha256": "0" * 64,
    }
    write_parquet_atomic(folder / "runs.parquet", pd.DataFrame(runs), meta)
    gens_frame = pd.DataFrame(gens).astype({"seed": "int64", "generation": "int64", "n_evals": "int64"})
    write_parquet_atomic(folder / "generations.parquet", gens_frame, meta)
    if pareto:
        write_parquet_atomic(folder / "pareto.parquet", pd.DataFrame(pareto).astype({"seed": "int64"}), meta)
    return folder
