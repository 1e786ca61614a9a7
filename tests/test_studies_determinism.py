"""Bit-identical rows for every algorithm whatever the process history, job count, backend or resume.

The in-process reference of ``test_studies_runner`` runs inside pytest, where scipy and pymoo
are long imported; a user's first task runs in a fresh process, where a library loaded during
the task (scipy's own OpenBLAS, loaded by ``import scipy.optimize``) used to escape the
one-thread BLAS limit and change SLSQP's rows. So every run here starts a
fresh interpreter, as `tendon study run` does.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from test_studies_runner import assert_same, tables

TENDON = [sys.executable, "-m", "tendon_model"]

# SLSQP first: the first task of a fresh process is the one that used to differ.
STUDY = """
budget = 400
[seeds]
list = [5, 6]
[[run]]
algorithm = "slsqp"
[[run]]
algorithm = "slsqp-multistart"
options = { n_starts = 2 }
[[run]]
algorithm = "ga"
options = { pop_size = 20 }
[[run]]
algorithm = "de"
options = { pop_size = 20 }
[[run]]
algorithm = "cmaes"
[[run]]
algorithm = "ga"
label = "ga-sbx"
options = { pop_size = 20, crossover = "sbx", eliminate_duplicates = true }
[[run]]
algorithm = "vector-de"
options = { pop_size = 20 }
[[run]]
algorithm = "scipy-de"
options = { popsize = 3 }
[[run]]
algorithm = "nsga2"
options = { pop_size = 20 }
"""


def fresh_env() -> dict:
    """The environment without thread-count variables: a LocalCluster started by an earlier test
    leaves OPENBLAS_NUM_THREADS=1 behind in this process, which would hide the defect."""
    return {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}


def run_cli(*args: str) -> None:
    proc = subprocess.run([*TENDON, *args], capture_output=True, text=True, timeout=300, env=fresh_env())
    assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="module")
def study_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("det") / "det.toml"
    path.write_text(STUDY)
    return path


@pytest.fixture(scope="module")
def jobs1(study_file, tmp_path_factory) -> dict:
    results = tmp_path_factory.mktemp("jobs1")
    run_cli("study", "run", str(study_file), "--results", str(results), "--jobs", "1")
    return tables(results / "det")


def test_jobs_2_in_fresh_workers_equals_jobs_1_in_process(study_file, jobs1, tmp_path):
    run_cli("study", "run", str(study_file), "--results", str(tmp_path), "--jobs", "2")
    assert_same(tables(tmp_path / "det"), jobs1)


def test_resume_in_a_fresh_process_equals_an_uninterrupted_run(study_file, jobs1, tmp_path):
    run_cli("study", "run", str(study_file), "--results", str(tmp_path), "--jobs", "1")
    # drop the later tasks: the resumed process's first task is then one that ran second before
    for part in sorted((tmp_path / "det" / "parts").glob("*.parquet"))[1::2]:
        part.unlink()
    (tmp_path / "det" / "runs.parquet").unlink()
    run_cli("study", "run", str(study_file), "--results", str(tmp_path), "--jobs", "1")
    assert_same(tables(tmp_path / "det"), jobs1)


def test_dask_workers_in_fresh_processes_equal_jobs_1(study_file, jobs1, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        host="127.0.0.1", n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        run_cli(
            "study", "run", str(study_file), "--results", str(tmp_path), "--jobs", "2",
            "--backend", "dask", "--scheduler", cluster.scheduler_address,
        )  # fmt: skip
    assert_same(tables(tmp_path / "det"), jobs1)


def test_every_blas_is_single_threaded_during_a_task():
    """The guard itself: inside a task every loaded BLAS runs one thread, in a fresh process."""
    code = (
        "from threadpoolctl import threadpool_info\n"
        "from tendon_model.studies.task import single_threaded_blas\n"
        "with single_threaded_blas():\n"
        "    import scipy.optimize, scipy.linalg\n"
        "    bad = [i for i in threadpool_info() if i['user_api'] == 'blas' and i['num_threads'] != 1]\n"
        "print(len(bad), bad)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True, env=fresh_env()
    )
    assert out.stdout.startswith("0 "), out.stdout
