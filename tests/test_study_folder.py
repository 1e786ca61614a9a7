"""The one reader of a study's results folder: tables, gripper, completeness, best run, and names as data."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest

from tendon_model.errors import ResultsError
from tendon_model.results.best import best_run
from tendon_model.results.folder import StudyFolder, stored_gripper_name, study_names
from tendon_model.studies.sample import write_sample_results


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """One study of every table (ga runs, nsga2 runs with a front) and one of runs only."""
    root = tmp_path_factory.mktemp("results")
    write_sample_results(root, "both", algorithms=("ga", "nsga2"), seeds=(1,), generations=2, population=6)
    write_sample_results(root, "ga", algorithms=("ga",), seeds=(1, 2), generations=2, population=6)
    return root


def test_a_folder_with_every_table(results):
    folder = StudyFolder.open(results, "both")
    assert folder.check_complete() == "0" * 64  # the sample's study-file hash
    runs = folder.runs
    assert set(runs["algorithm"]) == {"ga", "nsga2"}
    assert folder.generations is not None and len(folder.generations)
    assert folder.pareto is not None and len(folder.pareto)
    assert folder.gripper.name == "paper"
    assert list(folder.gripper.variable_names) == [c for c in runs.columns if c in folder.gripper.variable_names]
    assert folder.metadata["tendon.study"] == "both"
    assert folder.version == "0" * 64
    assert folder.runs is runs  # each table is read once


def test_best_is_the_one_rule(results):
    folder = StudyFolder.open(results, "ga")
    best = folder.best()
    expected = best_run(folder.gripper, folder.runs, "study 'ga'")
    assert best.task_id == expected.task_id and best.figure == expected.figure
    assert [b.task_id for b in folder.figure_bests()] == [best.task_id]


def test_a_missing_table_is_none_or_named(results, tmp_path):
    write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2, population=6)
    folder = StudyFolder.open(tmp_path, "ga")
    assert folder.pareto is None and not folder.has("pareto")
    (tmp_path / "ga" / "generations.parquet").unlink()
    assert folder.generations is None
    with pytest.raises(ResultsError, match=r"study 'ga' has no results: .*generations\.parquet not found"):
        folder.table("generations")


def test_no_runs_table_is_no_results(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ResultsError, match=r"study 'empty' has no results: .*runs\.parquet not found"):
        StudyFolder.open(tmp_path, "empty").check_complete()


def test_an_incomplete_study_says_run_study_run(tmp_path):
    folder = write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2, population=6)
    (folder / "parts").mkdir()
    (folder / "runs.parquet").rename(folder / "parts" / "ga-1.parquet")
    with pytest.raises(ResultsError, match=r"study 'ga' is incomplete: .*run `tendon study run` to finish it"):
        StudyFolder.open(tmp_path, "ga").check_complete()


def _rewrite_gripper(path, edit):
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    meta[b"tendon.gripper"] = edit(json.loads(meta[b"tendon.gripper"])).encode()
    pq.write_table(table.replace_schema_metadata(meta), path)


def test_metadata_of_another_gripper_version_is_named(tmp_path):
    """A gripper record the tool cannot read (a key of another version of the gripper format): an
    error naming the file, not a traceback or a guessed gripper."""
    folder = write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2, population=6)
    _rewrite_gripper(folder / "runs.parquet", lambda d: json.dumps({**d, "format_of_a_later_version": 2}))
    study = StudyFolder.open(tmp_path, "ga")
    with pytest.raises(ResultsError, match=r"runs\.parquet"):
        _ = study.gripper
    assert stored_gripper_name(pq.read_schema(folder / "runs.parquet").metadata) == "paper"


def test_a_gripper_record_that_is_not_json_has_no_name():
    assert stored_gripper_name({b"tendon.gripper": b"{not json"}) == "?"
    assert stored_gripper_name({"tendon.gripper": json.dumps(["a list"])}) == "?"
    assert stored_gripper_name({}) == "?"


def test_tables_of_different_grippers_are_refused(tmp_path):
    folder = write_sample_results(tmp_path, "ga", algorithms=("ga",), seeds=(1,), generations=2, population=6)
    _rewrite_gripper(folder / "generations.parquet", lambda d: json.dumps({**d, "name": "another"}))
    with pytest.raises(ResultsError, match="carry different grippers"):
        _ = StudyFolder.open(tmp_path, "ga").generations


@pytest.mark.parametrize("name", ["../ga", "..", ".", "", "a/b", "a\\b", "/tmp/x"])
def test_a_name_that_is_not_one_folder_is_refused(results, name):
    with pytest.raises(ResultsError, match="not one folder name|an empty name"):
        StudyFolder.open(results / "ga", name)


def test_a_hostile_but_plain_name_is_kept_as_data(tmp_path):
    name = "<img src=x onerror=alert(2)>"
    write_sample_results(tmp_path, name, algorithms=("ga",), seeds=(1,), generations=2, population=6)
    assert study_names(tmp_path) == [name]
    folder = StudyFolder.open(tmp_path, name)
    assert folder.path.parent == tmp_path and folder.runs["study"].iloc[0] == name


def test_study_names_are_the_folders_with_runs(results, tmp_path):
    assert study_names(results) == ["both", "ga"]
    (tmp_path / "not-a-study").mkdir()
    assert study_names(tmp_path) == []


@pytest.mark.parametrize("command", ["compare", "plot", "export"])
def test_a_study_name_never_leaves_the_results_folder(command, tmp_path, capsys):
    """``--study ../outside`` names a folder beside ``--results``, with valid results in it: the
    commands refuse the name (one line, exit 2) rather than read, or write next to, that folder."""
    from tendon_model.cli import main

    write_sample_results(tmp_path, "outside", algorithms=("ga",), seeds=(1,), generations=2, population=6)
    results = tmp_path / "results"
    write_sample_results(results, "ga", algorithms=("ga",), seeds=(1,), generations=2, population=6)
    args = [command, "--results", str(results), "--study", "../outside"]
    if command == "export":
        args += ["--format", "csv", "--output", str(tmp_path / "out.csv")]
    if command == "plot":
        args += ["--only", "routing"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not one folder name" in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "out.csv").exists()
