"""The study layer's cheaper fixed costs keep every result: parts written from memory are
the bytes the pandas path wrote, their rows the ones a resumed run reads, tasks import nothing
once prepared, and the per-phase timings account for a task's time. No wall times asserted."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tendon_model.io import write_parquet_atomic
from tendon_model.results.schema import (
    GENERATION_COLUMNS,
    KEY_COLUMNS,
    pareto_columns,
    run_columns,
    typed,
    typed_rows,
)
from tendon_model.specs.study import load_study
from tendon_model.studies import parts as P
from tendon_model.studies import task as task_module
from tendon_model.studies.runner import run_study
from tendon_model.studies.task import run_task

# one single-objective method with a polish, NSGA-II for pareto rows; small budgets
STUDY = """
name = "speed"
budget = 200
[seeds]
root = 18
count = 2
[[run]]
algorithm = "vector-de"
options = { pop_size = 10 }
[[run]]
algorithm = "nsga2"
options = { pop_size = 10 }
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    path = tmp_path_factory.mktemp("speed") / "speed.toml"
    path.write_text(STUDY)
    return load_study(path)


@pytest.fixture(scope="module")
def results(study):
    return [run_task(t) for t in study.tasks()]


def _pandas_part(tmp, study, result):
    """A part written the way parts were first written (typed pandas frame, pyarrow's from_pandas)."""
    key = {k: result.run[k] for k in KEY_COLUMNS}
    meta = P.study_metadata(study)
    meta["tendon.part.generations"] = json.dumps(P._rows(result.generations, key, GENERATION_COLUMNS))
    meta["tendon.part.pareto"] = json.dumps(P._rows(result.pareto, key, pareto_columns(study.gripper)))
    frame = typed(pd.DataFrame([result.run]), run_columns(study.gripper))
    return write_parquet_atomic(tmp / "pandas.parquet", frame, meta).read_bytes()


def test_parts_from_memory_are_the_pandas_paths_bytes_and_read_back_as_their_rows(study, results, tmp_path):
    """store_part's bytes equal the old pandas path's (so checksums and resume are those of
    before), the file holds exactly them, and part_frames gives what read_part parses of the
    file: same values to the last bit, same dtypes (a resumed and an uninterrupted study
    assemble the same tables)."""
    P._PANDAS_SCHEMA.clear()
    P.warm_storage(study)  # the pandas metadata of a blank row, as a run's start-up caches it
    stored = [P.store_part(tmp_path, study, r) for r in results]
    frames = P.part_frames(study, [rows for _, _, rows in stored])
    assert any(len(f[2]) for f in frames), "no task wrote pareto rows: the test would not cover them"
    for (path, data, _), fresh, result in zip(stored, frames, results, strict=True):
        assert path.read_bytes() == data
        assert P.verified_bytes(path) == data
        assert data == _pandas_part(tmp_path, study, result)
        for mine, read in zip(fresh, P.read_part(path, study), strict=True):
            pd.testing.assert_frame_equal(mine, read, check_exact=True)
            assert list(mine.dtypes) == list(read.dtypes)


def test_typed_rows_equals_typed_frames():
    """The column-wise builder gives typed()'s frame, NaN, inf and empty tables included."""
    rows = [["s", "t", "a", "l", 3, 1, 40, 1.5, np.nan, np.inf, 2], ["s", "t", "a", "l", 3, 2, 80, -1.0, 0.7, -0.0, 0]]
    for r in (rows, rows[:1], []):
        expected = typed(pd.DataFrame(r, columns=GENERATION_COLUMNS), GENERATION_COLUMNS)
        got = typed_rows(r, GENERATION_COLUMNS)
        pd.testing.assert_frame_equal(got, expected, check_exact=True)
        assert list(got.dtypes) == list(expected.dtypes)


def test_timings_account_for_each_task(study, tmp_path):
    """Every task reports its phases; they add up to its wall time (the rest is ``other``) and
    the phases that ran are positive; start-up is timed apart and left out of the study's time."""
    summary = run_study(study, tmp_path, jobs=1, progress=False)
    assert set(summary.task_timings) == {t.task_id for t in study.tasks()}
    runs = pd.read_parquet(summary.out_dir / "runs.parquet").set_index("task_id")
    for task_id, t in summary.task_timings.items():
        assert {"global", "polish", "record", "summary", "other", "threads", "storage"} <= set(t)
        assert t["global"] > 0 and t["record"] > 0 and t["summary"] > 0 and t["storage"] > 0
        in_task = sum(v for k, v in t.items() if k not in ("threads", "storage"))
        assert in_task == pytest.approx(runs.loc[task_id, "wall_time_s"], abs=1e-9)
        assert (t["polish"] > 0) == bool(runs.loc[task_id, "polished"])
    assert {"scan", "assemble", "start-up"} <= set(summary.timings)


PREPARED = """
import sys
from tendon_model.specs.study import load_study
from tendon_model.studies.task import prepare, run_task
study = load_study(sys.argv[1])
prepare(study.tasks())
before = set(sys.modules)
for task in study.tasks():
    run_task(task)
print(sorted(set(sys.modules) - before))
"""


def test_prepared_tasks_import_nothing(study):
    """After prepare(), a task of each method imports no module: the first task of a process
    times its own work, not the process's imports."""
    out = subprocess.run(
        [sys.executable, "-c", PREPARED, str(study.path)], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]", f"modules imported inside tasks: {out}"


def test_blas_check_is_skipped_only_while_no_module_is_imported(monkeypatch):
    """The escaped-BLAS check lists the libraries again after any import, and not otherwise."""
    calls = []
    monkeypatch.setattr(task_module, "multi_threaded_blas", lambda: calls.append(1) or [])
    monkeypatch.setitem(task_module._CLEAN_AT, "modules", -1)
    assert task_module._escaped_blas() == [] and len(calls) == 1
    assert task_module._escaped_blas() == [] and len(calls) == 1
    monkeypatch.setitem(sys.modules, "tendon_test_new_module", object())
    assert task_module._escaped_blas() == [] and len(calls) == 2
    monkeypatch.setattr(task_module, "multi_threaded_blas", lambda: ["libopenblas.so"])
    monkeypatch.setitem(sys.modules, "tendon_test_other_module", object())
    assert task_module._escaped_blas() == ["libopenblas.so"]
    assert task_module._escaped_blas() == ["libopenblas.so"], "an escaped library must be reported every time"
