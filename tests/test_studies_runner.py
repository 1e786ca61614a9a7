"""Running studies: jobs- and backend-independent results, resume after interruption, bad part files."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from tendon_model.cli import main
from tendon_model.studies.config import StudyError, load_study
from tendon_model.studies.runner import run_study
from tendon_model.studies.storage import GENERATION_COLUMNS, PARETO_COLUMNS, RUN_COLUMNS, read_metadata

TENDON = [sys.executable, "-m", "tendon_model"]
STUDY = """
name = "mini"
budget = 300
[seeds]
root = 11
count = 2
[[run]]
algorithm = "ga"
options = { pop_size = 20 }
[[run]]
algorithm = "nsga2"
options = { pop_size = 20 }
[[run]]
algorithm = "slsqp"
[[run]]
algorithm = "slsqp-multistart"
options = { n_starts = 2 }
[[run]]
algorithm = "de"
options = { pop_size = 20 }
[[run]]
algorithm = "cmaes"
"""

TABLES = ("runs", "generations", "pareto")


def write_study(folder: Path, text: str = STUDY, name: str = "mini") -> Path:
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def tables(out: Path) -> dict[str, pd.DataFrame]:
    frames = {t: pd.read_parquet(out / f"{t}.parquet") for t in TABLES}
    frames["runs"] = frames["runs"].drop(columns="wall_time_s")
    return frames


def assert_same(a: dict, b: dict) -> None:
    for t in TABLES:
        pd.testing.assert_frame_equal(a[t], b[t])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted study, run with --jobs 1."""
    folder = tmp_path_factory.mktemp("ref")
    study = load_study(write_study(folder))
    summary = run_study(study, folder / "results", jobs=1, progress=False)
    assert summary.n_run == 12 and summary.n_failed == 0
    return study, folder / "results" / "mini", tables(folder / "results" / "mini")


def test_schemas_and_metadata(reference):
    study, out, frames = reference
    assert list(pd.read_parquet(out / "runs.parquet").columns) == RUN_COLUMNS
    assert list(frames["generations"].columns) == GENERATION_COLUMNS
    assert list(frames["pareto"].columns) == PARETO_COLUMNS
    assert set(frames["pareto"]["algorithm"]) == {"nsga2"}
    runs = frames["runs"]
    assert runs["task_id"].tolist() == [t.task_id for t in study.tasks()]
    assert (runs["n_evals"] <= runs["budget"]).all()
    assert runs["in_contact_stroke"].dtype == bool and runs["seed"].dtype == "int64"
    for t in TABLES:
        meta = read_metadata(out / f"{t}.parquet")
        assert set(meta) >= {
            "tendon.version",
            "tendon.git_commit",
            "tendon.preset",
            "tendon.study",
            "tendon.study_sha256",
        }
        assert meta["tendon.study"] == "mini" and meta["tendon.study_sha256"] == study.sha256
    assert len(list((out / "parts").glob("*.parquet"))) == 12


def test_jobs_2_gives_identical_results(reference, tmp_path):
    study, _, ref = reference
    run_study(study, tmp_path, jobs=2, progress=False)
    assert_same(tables(tmp_path / "mini"), ref)


def test_rerun_skips_and_resume_after_deleted_parts(reference, tmp_path):
    study, out, ref = reference
    run_study(study, tmp_path, jobs=1, progress=False)
    again = run_study(study, tmp_path, jobs=1, progress=False)
    assert again.n_run == 0 and again.n_skipped == 12
    parts = sorted((tmp_path / "mini" / "parts").glob("*.parquet"))
    for p in parts[::3]:
        p.unlink()
    (tmp_path / "mini" / "runs.parquet").unlink()
    resumed = run_study(study, tmp_path, jobs=2, progress=False)
    assert resumed.n_run == 4 and resumed.n_skipped == 8
    assert_same(tables(tmp_path / "mini"), ref)


def test_corrupt_and_foreign_part_files_are_named(reference, tmp_path, capsys):
    study, out, _ = reference
    path = write_study(tmp_path)
    results = tmp_path / "results"
    run_study(study, results, jobs=1, progress=False)
    part = sorted((results / "mini" / "parts").glob("*.parquet"))[0]
    part.write_bytes(b"not a parquet file")
    with pytest.raises(StudyError, match=part.name):
        run_study(load_study(path), results, jobs=1, progress=False)
    assert main(["study", "run", str(path), "--results", str(results)]) == 2
    err = capsys.readouterr().err
    assert part.name in err and "unreadable" in err and "Traceback" not in err
    part.unlink()
    # an edited study file: the remaining parts are of another version of the study
    path.write_text(STUDY.replace("budget = 300", "budget = 301"))
    assert main(["study", "run", str(path), "--results", str(results)]) == 2
    err = capsys.readouterr().err
    assert "part file of another study" in err and ".parquet" in err
    # a stray part file of a task the study does not have
    path.write_text(STUDY)
    (results / "mini" / "parts" / "ga-999.parquet").write_bytes(b"x")
    assert main(["study", "run", str(path), "--results", str(results)]) == 2
    assert "ga-999.parquet" in capsys.readouterr().err


def test_killed_run_resumes_to_identical_rows(reference, tmp_path):
    """SIGKILL a `tendon study run` mid-run, then re-run: the same rows, no duplicates."""
    study, _, ref = reference
    path = write_study(tmp_path)
    results = tmp_path / "results"
    parts = results / "mini" / "parts"
    cmd = [*TENDON, "study", "run", str(path), "--results", str(results), "--jobs", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(parts.glob("*.parquet"))) < 3:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_done = len(list(parts.glob("*.parquet")))
    assert 3 <= n_done < 12, "the study finished before it could be killed"
    summary = run_study(load_study(path), results, jobs=2, progress=False)
    assert summary.n_skipped == n_done and summary.n_run == 12 - n_done
    assert_same(tables(results / "mini"), ref)


def test_part_files_are_parquet_with_study_metadata(reference):
    study, out, _ = reference
    part = next((out / "parts").glob("*.parquet"))
    meta = pq.read_schema(part).metadata
    assert meta[b"tendon.study_sha256"].decode() == study.sha256


def test_dask_backend_gives_identical_results(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    study, _, ref = reference
    with distributed.LocalCluster(
        host="127.0.0.1", n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        run_study(study, tmp_path, jobs=2, backend="dask", scheduler=cluster.scheduler_address, progress=False)
    assert_same(tables(tmp_path / "mini"), ref)


def test_dask_backend_needs_scheduler(reference, tmp_path):
    study, _, _ = reference
    with pytest.raises(ValueError, match="--scheduler"):
        run_study(study, tmp_path, jobs=2, backend="dask", progress=False)


def test_stale_temporary_part_is_removed_and_not_used(reference, tmp_path):
    study, out, ref = reference
    parts = tmp_path / "mini" / "parts"
    parts.mkdir(parents=True)
    stale = parts / ".ga-1.parquet.abc123.tmp"  # what a kill -9 during a write leaves
    stale.write_bytes(b"half a file")
    run_study(study, tmp_path, jobs=1, progress=False)
    assert not stale.exists()
    assert_same(tables(tmp_path / "mini"), ref)


def test_results_path_that_is_a_file_exits_2_before_running(reference, tmp_path):
    study, _, _ = reference
    a_file = tmp_path / "afile"
    a_file.write_text("")
    proc = subprocess.run(
        [*TENDON, "study", "run", str(study.path), "--results", str(a_file)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and str(a_file) in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_study_list_names_bad_files_and_lists_the_rest(tmp_path, capsys):
    write_study(tmp_path)
    (tmp_path / "broken.toml").write_text('budget = "lots"\n')
    assert main(["study", "list", str(tmp_path)]) == 2
    out, err = capsys.readouterr()
    assert "mini.toml" in out and "broken.toml" in err and "budget" in err
