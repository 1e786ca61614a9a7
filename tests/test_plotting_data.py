"""Helpers of the plotting layer: loading, step interpolation, non-domination, cost limits."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model.plotting.convergence import cost_limits, evaluation_grid, step_on_grid
from tendon_model.plotting.data import ResultsError, default_studies, load_results
from tendon_model.plotting.pareto import non_dominated
from tendon_model.plotting.runtime import runtimes
from tendon_model.plotting.sample import write_sample_results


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
    import pandas as pd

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
    assert data.best_design().shape == (8,)
    with pytest.raises(ResultsError, match="'x'"):
        load_results(tmp_path, ["x"])
