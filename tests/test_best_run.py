"""One best-run rule (:mod:`tendon_model.results.best`): compare, export, ``draw runs.parquet:best``, the
figures and the explorer name the same run, by the study's own objective, mechanics objectives
included; a study with no feasible run has no best run (exit status 3, as ``tendon study run``)."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from tendon_model.analysis.objectives import ProblemSpec, problem_values
from tendon_model.cli.app import main
from tendon_model.cli.study import EXIT_INFEASIBLE
from tendon_model.io import write_parquet_atomic
from tendon_model.reports.tables import comparison_table
from tendon_model.results.read import stored_gripper
from tendon_model.results.schema import PROBLEM_COLUMNS, UNPOLISHED_COLUMNS
from tendon_model.studies.sample import write_sample_results

STUDY = "pins"
PINS = ProblemSpec(("pin_load_max",))
TOLERANCE = 1e-12
"""Stored objective values against the model's at the stored designs: the same function, so equal
but for rounding."""


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pins")
    write_sample_results(
        folder, STUDY, algorithms=("ga", "de"), seeds=(1, 2, 3, 4), generations=3, population=8,
        problems={"ga": PINS, "de": PINS},
    )  # fmt: skip
    return folder


@pytest.fixture(scope="module")
def runs(results):
    return pd.read_parquet(results / STUDY / "runs.parquet")


def _least_pin_load(runs) -> str:
    """The feasible run of least pin load, computed here from the table."""
    feasible = runs[(runs["status"] == "ok") & runs["feasible"]]
    return str(feasible.loc[feasible["pin_load_max"].idxmin(), "task_id"])


def test_every_objective_and_constraint_is_stored_per_run(results, runs):
    g = stored_gripper(results / STUDY / "runs.parquet")
    X = runs[list(g.variable_names)].to_numpy(float)
    every = ProblemSpec(("contact_margin_ends", "excursion", "moment_arm_deviation_stroke", "pin_load_max"))
    values = problem_values(g, X, every).values
    for name in every.objectives:
        np.testing.assert_allclose(runs[name], values[name], rtol=TOLERANCE, atol=TOLERANCE)
    assert set(PROBLEM_COLUMNS) <= set(runs.columns) and UNPOLISHED_COLUMNS["pin_load_max"] in runs
    assert runs["fte_mean_robust"].isna().all()  # no [uncertainty] table: no robust values
    assert (runs["constraint_values"] == "{}").all() and (runs["violation"] == 0).all()  # no constraints


def test_compare_export_draw_figures_and_explorer_name_one_run(results, runs, tmp_path, capsys):
    best = _least_pin_load(runs)
    contact = runs[runs["in_contact_stroke"]]
    # the case the rule must get right: the best by FTE (in contact over the stroke or not) is another run
    assert best != str(runs.loc[runs["fte_design"].idxmax(), "task_id"])
    assert best != str(contact.loc[contact["fte_design"].idxmax(), "task_id"])
    table = comparison_table(results, [STUDY])
    (row,) = table.attrs["best_designs"].to_dict("records")
    assert row["objective"] == "pin_load_max" and row["task_id"] == best
    assert row["objective_value"] == pytest.approx(float(runs["pin_load_max"].min()), rel=TOLERANCE)
    assert main(["compare", "--results", str(results)]) == 0
    md = (results / "compare.md").read_text()
    section = md[md.index(f"### {STUDY}: pin_load_max") :]
    assert re.search(r"run `([^`]+)`", section).group(1) == best
    target = tmp_path / "best.csv"
    capsys.readouterr()
    assert main(["export", "--results", str(results), "--format", "csv", "--output", str(target)]) == 0
    assert f"exported design {STUDY}-{best} " in capsys.readouterr().out
    spec = f"{results / STUDY / 'runs.parquet'}:best"
    assert main(["draw", "--design", spec, "--output", str(tmp_path / "d")]) == 0
    assert capsys.readouterr().out.startswith(f"{best}, design configuration: FTE ")
    assert main(["plot", "--results", str(results), "--only", "routing"]) == 0
    entry = json.loads((results / "figures" / "figures.json").read_text())["figures"]["routing"]
    assert entry["best_task"] == best and entry["best_objective"][0] == "pin_load_max"
    from tendon_model.explorer.state import load_stored

    _, stored = load_stored(results)
    assert list(stored.runs.loc[stored.runs["best"], "task_id"]) == [best]
    assert stored.runs["task_id"].iloc[0] == best  # listed first


def test_results_without_the_added_columns_still_read(results, runs, tmp_path, capsys):
    """A results folder written before the columns of every objective: the rule evaluates the
    objective in the model at the stored designs, and names the same run."""
    best = _least_pin_load(runs)
    old = tmp_path / "old"
    (old / STUDY).mkdir(parents=True)
    path = results / STUDY / "runs.parquet"
    meta = {k.decode(): v.decode() for k, v in pq.read_schema(path).metadata.items() if k.startswith(b"tendon.")}
    added = [c for c in runs if c in PROBLEM_COLUMNS or c.removesuffix("_unpolished") in PROBLEM_COLUMNS]
    write_parquet_atomic(old / STUDY / "runs.parquet", runs.drop(columns=added), meta)
    for name in ("generations",):
        (old / STUDY / f"{name}.parquet").write_bytes((results / STUDY / f"{name}.parquet").read_bytes())
    target = tmp_path / "old.csv"
    assert main(["export", "--results", str(old), "--format", "csv", "--output", str(target)]) == 0
    assert f"exported design {STUDY}-{best} " in capsys.readouterr().out
    (row,) = comparison_table(old, [STUDY]).attrs["best_designs"].to_dict("records")
    assert row["task_id"] == best


@pytest.fixture(scope="module")
def infeasible(tmp_path_factory):
    """A real study whose one constraint no design satisfies: `tendon study run` exits 3."""
    folder = tmp_path_factory.mktemp("inf")
    path = folder / "inf.toml"
    path.write_text(
        'name = "inf"\nbudget = 30\n'
        'constraints = [{kind="linear", coefficients={x_RP1=1.0}, upper=-5.0}, '
        '{kind="linear", coefficients={x_RP1=-1.0}, upper=-6.0}]\n'
        '[seeds]\nlist = [1, 2]\n[[run]]\nalgorithm = "slsqp"\noptions = { maxiter = 3 }\n'
    )
    results = folder / "results"
    argv = ["study", "run", str(path), "--results", str(results), "--jobs", "1", "--quiet"]
    assert main(argv) == EXIT_INFEASIBLE
    return results


def test_best_of_a_study_with_no_feasible_run_is_refused_like_the_study(infeasible, tmp_path, capsys):
    runs = pd.read_parquet(infeasible / "inf" / "runs.parquet")
    assert not runs["feasible"].any() and (runs["violation"] > 0).all()
    # the stored constraint values are the two linear constraints' G, their sum the violation
    for text, violation in zip(runs["constraint_values"], runs["violation"], strict=True):
        values = json.loads(text)
        assert len(values) == 2 and sum(max(v, 0.0) for v in values.values()) == pytest.approx(violation, rel=1e-12)
    capsys.readouterr()
    target = tmp_path / "x.toml"
    argv = ["export", "--results", str(infeasible), "--format", "toml", "--output", str(target)]
    assert main(argv) == EXIT_INFEASIBLE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no run found a design that satisfies its constraints" in err
    assert "Traceback" not in err and not target.exists()
    spec = f"{infeasible / 'inf' / 'runs.parquet'}:best"
    assert main(["draw", "--design", spec, "--output", str(tmp_path / "d")]) == EXIT_INFEASIBLE
    assert not list(tmp_path.glob("d.*"))
    # a task id still takes that (infeasible) run's design
    task = str(runs["task_id"].iloc[0])
    assert main([*argv[:-1], str(target), "--run", task]) == 0 and target.is_file()


def test_a_part_file_of_the_older_schema_is_recomputed(tmp_path, capsys):
    """A part written before the added columns (same study file): its task runs again, and the
    assembled table equals an uninterrupted run's but for the wall time."""
    import pyarrow as pa

    from tendon_model.studies.parts import _write_checksum

    path = tmp_path / "tiny.toml"
    path.write_text('name = "tiny"\nbudget = 30\n[seeds]\nlist = [1, 2]\n[[run]]\nalgorithm = "slsqp"\n')
    results = tmp_path / "results"
    argv = ["study", "run", str(path), "--results", str(results), "--jobs", "1", "--quiet"]
    assert main(argv) == 0
    first = pd.read_parquet(results / "tiny" / "runs.parquet")
    part = sorted((results / "tiny" / "parts").glob("*.parquet"))[0]
    table = pq.read_table(part)
    added = [c for c in table.column_names if c in PROBLEM_COLUMNS or c.removesuffix("_unpolished") in PROBLEM_COLUMNS]
    sink = pa.BufferOutputStream()
    pq.write_table(table.drop_columns(added), sink)
    data = sink.getvalue().to_pybytes()
    part.write_bytes(data)
    _write_checksum(part, data)
    capsys.readouterr()
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "(1 run, 1 already done" in out and "written by an older tendon" in err
    again = pd.read_parquet(results / "tiny" / "runs.parquet")
    pd.testing.assert_frame_equal(first.drop(columns="wall_time_s"), again.drop(columns="wall_time_s"))
