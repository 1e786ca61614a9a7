"""Running a sensitivity analysis (a parsed analysis file): its Sobol indices, their table, and the results file."""

from __future__ import annotations

from pathlib import Path

from ..analysis.sobol import SobolResult, check_sobol_memory, sobol_analysis
from ..analysis.uncertainty import gripper_model, uncertain_gripper
from ..io import git_commit, write_parquet_atomic
from ..specs.analysis import Analysis

__all__ = ["run_analysis", "result_frame", "write_result"]


def run_analysis(analysis: Analysis, n_grid: int | None = None) -> SobolResult:
    """Sobol indices of every output for every design of ``analysis``: one model call for all
    designs x samples (:func:`tendon_model.analysis.uncertainty.gripper_model`)."""
    check_sobol_memory(len(analysis.spec), analysis.n_base, len(analysis.designs), len(analysis.outputs))
    ug = uncertain_gripper(analysis.gripper, analysis.spec)
    model = gripper_model(ug, analysis.designs, analysis.outputs, n_grid)
    return sobol_analysis(analysis.spec, model, analysis.n_base, analysis.seed, design_names=analysis.design_names)


def result_frame(analysis: Analysis, result: SobolResult):
    """One row per design x output x parameter: S1, S1_conf, ST, ST_conf, and each output's
    mean and standard deviation over the samples (pandas DataFrame)."""
    import pandas as pd

    rows = []
    for o in result.outputs:
        for d, design in enumerate(analysis.design_names):
            for k, name in enumerate(result.names):
                p = analysis.spec.parameters[k]
                rows.append(
                    {
                        "design": design,
                        "output": o,
                        "parameter": name,
                        "kind": p.kind,
                        "S1": result.S1[o][d, k],
                        "S1_conf": result.S1_conf[o][d, k],
                        "ST": result.ST[o][d, k],
                        "ST_conf": result.ST_conf[o][d, k],
                        "output_mean": result.mean[o][d],
                        "output_std": result.std[o][d],
                    }
                )
    return pd.DataFrame(rows)


def write_result(analysis: Analysis, result: SobolResult, results: Path) -> Path:
    """Write :func:`result_frame` to ``results/sensitivity/<analysis name>.parquet`` (atomically), with
    the analysis, its gripper, the sampling and the commit as metadata; returns the file's path."""
    frame = result_frame(analysis, result)
    target = Path(results) / "sensitivity" / f"{analysis.name}.parquet"
    metadata = {
        "analysis": analysis.name,
        "gripper": analysis.gripper.name,
        "gripper_sha256": analysis.gripper.sha256,
        "n_base": str(result.n_base),
        "n_samples": str(result.n_samples),
        "seed": str(result.seed),
        "conf_level": str(result.conf_level),
        "commit": git_commit(),
    }
    write_parquet_atomic(target, frame, metadata)
    return target
