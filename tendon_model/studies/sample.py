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

from ..analysis.objectives import OBJECTIVES, STROKE_SPEC, ProblemSpec, problem_values
from ..io import write_parquet_atomic
from ..model.contact import in_contact
from ..results.pareto import non_dominated_set
from ..results.schema import gripper_metadata, problem_record, result_columns
from ..specs.grippers import load_gripper

FRONT_SPEC = ProblemSpec(("fte", "contact_margin_ends", "fte_min_stroke", "contact_margin_stroke"))

__all__ = ["write_sample_results"]


def write_sample_results(
    results,
    study: str = "all",
    algorithms=("ga", "nsga2"),
    seeds=(1, 2, 3),
    generations: int = 12,
    population: int = 16,
    gripper="paper",
    problems=None,
) -> Path:
    """Write ``<results>/<study>/{runs,generations,pareto}.parquet`` from a fake random search.

    Parameters
    ----------
    results : path
        Results folder (created).
    study : str
    algorithms : sequence of str
        By default ``nsga2`` runs get objectives (``fte``, ``contact_margin_ends``) and pareto rows,
        the others ``paper_cost``.
    problems : dict of str to ProblemSpec, optional
        The problem of an algorithm's runs instead (objectives and constraints): a single-objective
        one records ``best_objective`` (the best feasible value so far, natural form) and
        ``n_feasible`` as a study does; a multi-objective one writes the non-dominated set of every
        design the fake run evaluated, on its objectives, as the run's front.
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
    problems = dict(problems or {})
    for algorithm in algorithms:
        spec = problems.get(algorithm) or ProblemSpec(
            ("fte", "contact_margin_ends") if algorithm == "nsga2" else ("paper_cost",)
        )
        multi = spec.n_obj > 1
        goal = OBJECTIVES[spec.objectives[0]][0]
        for seed in seeds:
            # deterministic across processes (hash() of a str is not)
            rng = np.random.default_rng([int(seed), *algorithm.encode()])
            task = f"{algorithm}-{seed}"
            key = {"study": study, "task_id": task, "algorithm": algorithm, "label": algorithm, "seed": int(seed)}
            best = np.clip(np.asarray(gripper.initial_design), lower, upper)
            best_cost, best_fte = np.inf, np.nan
            # single-objective bookkeeping as a study's: feasible first, then the objective
            best_key, best_x, best_feasible = (np.inf, np.inf), best, False
            pool, evals, n_feasible = [], 0, 0
            for g in range(1, generations + 1):
                spread = (upper - lower) * 0.25 * (1 - g / (generations + 1))
                centre = best if multi else best_x
                designs = np.clip(centre + rng.normal(size=(population, len(names))) * spread, lower, upper)
                vals = problem_values(gripper, designs, spec)
                evals += population
                violation = vals.violation
                n_feasible += int(np.count_nonzero(violation <= 0))
                k = int(np.argmin(vals.cost))
                if vals.cost[k] < best_cost:
                    best_cost, best, best_fte = float(vals.cost[k]), designs[k], float(vals.fte[k])
                if not multi:
                    j = int(np.lexsort((vals.F[:, 0], violation))[0])
                    if (float(violation[j]), float(vals.F[j, 0])) < best_key:
                        best_key = (float(violation[j]), float(vals.F[j, 0]))
                        best_x, best_feasible = designs[j], bool(violation[j] <= 0)
                pool.append((designs, vals))
                if multi or not best_feasible:
                    objective = float("nan")
                else:
                    objective = -best_key[1] if goal == "max" else best_key[1]
                gens.append(
                    {
                        **key,
                        "generation": g,
                        "n_evals": evals,
                        "best_cost": best_cost,
                        "best_fte": best_fte,
                        "best_objective": objective,
                        "n_feasible": n_feasible,
                    }
                )
            chosen = best if multi else best_x
            summary = problem_values(gripper, chosen, STROKE_SPEC)
            fte_min, fte_mean = float(summary.values["fte_min_stroke"]), float(summary.values["fte_mean_stroke"])
            contact_min = float(summary.values["contact_margin_stroke"])
            if not np.isfinite(contact_min):
                contact_min = float("-inf")
            record = problem_record(gripper, chosen, spec)
            feasible = record.pop("feasible")
            constraint_values = record.pop("constraint_values")
            figures = {
                "best_cost": best_cost if multi else float(summary.cost),
                "fte_design": best_fte if multi else float(summary.fte),
                "fte_min_stroke": fte_min,
                "fte_mean_stroke": fte_mean,
                "contact_min_stroke": contact_min,
                "in_contact_stroke": bool(in_contact(contact_min)),
                "feasible": feasible,
                **record,
            }
            runs.append(
                {
                    **key,
                    "problem": spec.label,
                    "objectives": spec.to_json(),
                    "gripper": gripper.name,
                    "options": json.dumps({"pop_size": population}),
                    "budget": evals,
                    "n_evals": evals,
                    "n_configurations": evals * vals.n_configurations,
                    **dict(zip(names, map(float, chosen), strict=True)),
                    **figures,
                    "constraint_values": constraint_values,
                    "polished": False,  # the fake optimiser does not polish
                    "n_evals_polish": 0,
                    **{f"{k}_unpolished": v for k, v in figures.items()},
                    "wall_time_s": 0.01,
                    "status": "ok",
                    "message": "",
                }
            )
            if multi:
                designs = np.concatenate([d for d, _ in pool])
                F = np.concatenate([v.F for _, v in pool])
                G = np.concatenate([v.violation for _, v in pool])
                # the front of a constrained problem holds feasible designs only
                keep = non_dominated_set(np.where((G <= 0)[:, None], F, np.nan), ["min"] * spec.n_obj)
                front = problem_values(gripper, designs[keep], FRONT_SPEC).values
                for i, d in enumerate(designs[keep]):
                    pareto.append(
                        {
                            **key,
                            **dict(zip(names, map(float, d), strict=True)),
                            "fte_design": float(front["fte"][i]),
                            "contact_margin": float(front["contact_margin_ends"][i]),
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
        "n_evals_polish": "int64",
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
