"""Helpers of the plotting layer: loading (and the stored gripper), step interpolation, non-domination, cost limits."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tendon_model import paper_gripper
from tendon_model.errors import ResultsError
from tendon_model.io import write_parquet_atomic
from tendon_model.plotting.convergence import cost_limits, evaluation_grid, step_on_grid
from tendon_model.plotting.labels import configuration_text
from tendon_model.plotting.runtime import runtimes
from tendon_model.results.data import load_results
from tendon_model.results.pareto import non_dominated
from tendon_model.results.read import default_studies, read_metadata
from tendon_model.studies.sample import write_sample_results


def test_step_on_grid_holds_the_previous_value():
    grid = np.array([5.0, 10.0, 15.0, 25.0, 40.0])
    out = step_on_grid([10, 20, 30], [3.0, 2.0, 1.0], grid)
    np.testing.assert_array_equal(out[1:], [3.0, 3.0, 2.0, 1.0])
    assert np.isnan(out[0])


def test_evaluation_grid_is_log_over_decades():
    grid = evaluation_grid([10, 100000], 50)
    assert grid[0] == pytest.approx(10) and grid[-1] == pytest.approx(100000)
    assert grid[1] / grid[0] == pytest.approx(grid[-1] / grid[-2])


def test_cost_limits_clip_infeasible():
    lo, hi, log = cost_limits([1.3, 1.4, 1e218, 1e250])
    assert lo < 1.3 and hi < 1e4 and log
    lo, hi, log = cost_limits([1.3, 1.5])
    assert not log and lo < 1.3 < 1.5 < hi


def test_non_dominated():
    fte = np.array([0.8, 0.7, 0.6, 0.75, np.nan])
    margin = np.array([-1.0, 0.5, 1.0, -2.0, 5.0])
    np.testing.assert_array_equal(non_dominated(fte, margin), [True, True, True, False, False])


def test_runtimes_first_hit():
    gens = pd.DataFrame(
        {
            "task_id": ["a-1"] * 3 + ["b-1"] * 2,
            "algorithm": ["a"] * 3 + ["b"] * 2,
            "n_evals": [10, 20, 30, 10, 20],
            "best_fte": [0.5, 0.7, 0.8, 0.5, 0.6],
        }
    )
    t = runtimes(gens, 0.7).set_index("task_id")["n_evals"]
    assert t["a-1"] == 20 and np.isnan(t["b-1"])


def test_load_and_best_run(tmp_path):
    write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1, 2), generations=3)
    assert default_studies(tmp_path) == ["ga"]
    data = load_results(tmp_path)
    assert data.pareto is None and data.generations is not None
    best = data.best_run()
    contact = data.runs[data.runs["in_contact_stroke"]]
    if len(contact):
        assert best["fte_design"] == contact["fte_design"].max()
    assert data.best_design().shape == (data.gripper.n_variables,)
    np.testing.assert_array_equal(data.best_design(), best[list(data.gripper.variable_names)].to_numpy(float))
    with pytest.raises(ResultsError, match="'x'"):
        load_results(tmp_path, ["x"])


def test_the_gripper_comes_from_the_results_not_from_its_name(tmp_path):
    # Named "paper" like the shipped file, but with another design configuration and P1 elsewhere:
    # plotting must use what the results were computed with.
    stored = paper_gripper().to_dict()
    stored["design_q"] = [0.5, 1.0]
    stored["joints"][0]["y"] = -5.0
    gripper = paper_gripper().from_dict(stored)
    assert gripper.name == "paper" and gripper != paper_gripper()
    write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2, gripper=gripper)
    data = load_results(tmp_path)
    assert data.gripper == gripper and data.gripper.sha256 == gripper.sha256
    designs = data.reference_designs()
    assert list(designs)[:2] == ["initial design", "paper-optimum"]
    assert list(designs)[2].startswith("our best: ga-1")
    assert configuration_text(data.gripper) == "(theta1, theta2) = (28.6, 57.3) deg"


def test_results_without_a_stored_gripper_are_refused(tmp_path):
    folder = write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2)
    runs = pd.read_parquet(folder / "runs.parquet")
    write_parquet_atomic(folder / "runs.parquet", runs, {"tendon.study": "ga"})
    with pytest.raises(ResultsError, match="carries no gripper"):
        load_results(tmp_path)


def test_studies_of_different_grippers_are_not_mixed(tmp_path):
    write_sample_results(tmp_path, "a", algorithms=("ga",), seeds=(1,), generations=2)
    write_sample_results(tmp_path, "b", algorithms=("ga",), seeds=(1,), generations=2, gripper="p1-on-axis")
    assert load_results(tmp_path, ["a"]).gripper == paper_gripper()
    with pytest.raises(ResultsError, match=r"different grippers.*'paper'.*'p1-on-axis'"):
        load_results(tmp_path, ["a", "b"])


def test_design_columns_are_the_stored_variable_names(tmp_path):
    folder = write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2)
    runs = pd.read_parquet(folder / "runs.parquet")
    names = list(paper_gripper().variable_names)
    assert list(runs.columns[runs.columns.get_loc("n_configurations") + 1 :][: len(names)]) == names
    assert "theta1" not in runs.columns and "preset" not in runs.columns
    # the same file (metadata and all) without one design column
    write_parquet_atomic(folder / "runs.parquet", runs.drop(columns=[names[3]]), read_metadata(folder / "runs.parquet"))
    with pytest.raises(ResultsError, match=names[3]):
        load_results(tmp_path, ["ga"])


def test_configuration_text():
    g = paper_gripper()
    assert configuration_text(g) == "(theta1, theta2) = (45, 45) deg"
    assert configuration_text(g, [0.0, np.pi / 8]) == "(theta1, theta2) = (0, 22.5) deg"
    assert configuration_text(g, joints=[1]) == "theta2 = 45 deg"
