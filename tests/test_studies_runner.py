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
from study_tables import TABLES, assert_same, tables

from tendon_model.cli.app import main
from tendon_model.results.read import read_metadata, stored_gripper
from tendon_model.results.schema import GENERATION_COLUMNS, pareto_columns, run_columns
from tendon_model.specs.study import load_study
from tendon_model.studies.runner import run_study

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


def write_study(folder: Path, text: str = STUDY, name: str = "mini") -> Path:
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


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
    assert list(pd.read_parquet(out / "runs.parquet").columns) == run_columns(study.gripper)
    assert list(frames["generations"].columns) == GENERATION_COLUMNS
    assert list(frames["pareto"].columns) == pareto_columns(study.gripper)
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
            "tendon.gripper",
            "tendon.gripper_sha256",
            "tendon.study",
            "tendon.study_sha256",
        }
        assert meta["tendon.study"] == "mini" and meta["tendon.study_sha256"] == study.sha256
        # the complete gripper travels with the results
        assert stored_gripper(out / f"{t}.parquet") == study.gripper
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
    study, out, ref = reference
    path = write_study(tmp_path)
    results = tmp_path / "results"
    run_study(study, results, jobs=1, progress=False)
    part = sorted((results / "mini" / "parts").glob("*.parquet"))[0]
    part.write_bytes(b"not a parquet file")
    # a damaged part is named and its task computed again, never used (issue: part checksums)
    assert main(["study", "run", str(path), "--results", str(results), "--jobs", "1"]) == 0
    out_text, err = capsys.readouterr()
    assert part.name in err and "damaged part file" in err and "computed again" in err and "Traceback" not in err
    assert "1 run, 11 already done" in out_text
    assert_same(tables(results / "mini"), ref)
    # an edited study file: the remaining parts are of another version of the study
    path.write_text(STUDY.replace("budget = 300", "budget = 301"))
    assert main(["study", "run", str(path), "--results", str(results)]) == 2
    err = capsys.readouterr().err
    assert f"part file of another version of {path}" in err and ".parquet" in err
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
    # done: the parts with their checksum (a kill between a part and its checksum, the documented
    # gap, leaves a part that the rerun computes again)
    n_done = len(list(parts.glob("*.parquet.sha256")))
    assert 2 <= n_done < 12, "the study finished before it could be killed"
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


def children(pid: int) -> set[int]:
    """Every descendant of ``pid`` (Linux /proc)."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


def alive(pids: set[int]) -> set[int]:
    out = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.add(p)
    return out


LONG = STUDY.replace("budget = 300", "budget = 200000").replace("count = 2", "count = 4")


# no worker outlives an interrupted study
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_do_not_outlive_a_killed_run(tmp_path, sig):
    path = write_study(tmp_path, LONG)
    cmd = [*TENDON, "study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 60
    workers: set[int] = set()
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = children(proc.pid)
    assert len(workers) >= 2, "no workers started"
    time.sleep(1.0)
    workers = children(proc.pid)
    proc.send_signal(sig)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and alive(workers):
        time.sleep(0.1)
    left = alive(workers)
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, f"{len(left)} worker(s) still running 10 s after {sig.name}"
    if sig == signal.SIGTERM:
        err = proc.stderr.read().decode()
        assert proc.returncode == 143 and "terminated" in err and "Traceback" not in err


def test_local_backend_leaves_the_thread_excepthook_as_it_found_it(tmp_path):
    """The loky path kills its workers on an interrupted run with loky's manager thread's KeyError
    silenced only during the kill: the process-wide hook is the same object after a finished run,
    an interrupted one, and a failed one."""
    import threading

    from tendon_model.studies import runner

    tasks = load_study(write_study(tmp_path)).tasks()[:4]
    before = threading.excepthook
    assert len(list(runner._local_results(tasks, 2))) == 4
    assert threading.excepthook is before
    results = runner._local_results(tasks, 2)
    next(results)
    results.close()  # an interruption: the remaining workers are killed
    assert threading.excepthook is before
    with pytest.raises(AttributeError):
        list(runner._local_results([None, *tasks[:1]], 2))  # a task that fails in its worker
    assert threading.excepthook is before


def test_jobs_are_capped_at_the_tasks_and_cores(tmp_path):
    from tendon_model.studies.runner import effective_jobs

    assert effective_jobs(64, 2, "loky") == min(2, os.cpu_count())
    assert effective_jobs(64, 500, "loky") == os.cpu_count()
    assert effective_jobs(64, 3, "dask") == 3
    assert effective_jobs(4, 0, "loky") == 1
    path = write_study(tmp_path, STUDY.replace("count = 2", "count = 1").split('[[run]]\nalgorithm = "nsga2"')[0])
    proc = subprocess.run(
        [*TENDON, "study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "64"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "--jobs 64 capped at 1" in proc.stderr


# a failed task says why, and the next run retries it
def test_failed_tasks_are_reported_and_retried(reference, tmp_path, capsys, monkeypatch):
    import tendon_model.studies.pymoo_methods as pymoo_methods  # where the pymoo methods' records name their run

    study, _, ref = reference
    path = write_study(tmp_path)
    real = pymoo_methods.run_pymoo

    def broken(task, *args):
        if task.algorithm == "de":
            raise RuntimeError("injected failure")
        return real(task, *args)

    monkeypatch.setattr(pymoo_methods, "run_pymoo", broken)
    assert main(["study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "1"]) == 1
    err = capsys.readouterr().err
    for seed in study.seeds:
        assert f"task de-{seed} failed: RuntimeError: injected failure" in err
    monkeypatch.setattr(pymoo_methods, "run_pymoo", real)
    assert main(["study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "1"]) == 0
    assert "2 run, 10 already done, 0 failed" in capsys.readouterr().out
    assert_same(tables(tmp_path / "r" / "mini"), ref)


# one run per study folder; a second one says so, or waits, and nothing is lost
def test_a_second_run_of_a_running_study_stops_or_waits(reference, tmp_path):
    from filelock import FileLock

    study, _, ref = reference
    path = write_study(tmp_path)
    out = tmp_path / "r" / "mini"
    (out / "parts").mkdir(parents=True)
    in_flight = out / "parts" / ".ga-1.parquet.abc.tmp"  # the holder's part being written
    cmd = [*TENDON, "study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "1"]
    with FileLock(str(out / ".lock")):
        in_flight.write_bytes(b"being written")
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2
        assert "already running" in proc.stderr and "--wait" in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        assert in_flight.exists(), "the second run deleted the first one's temporary part"
        waiting = subprocess.Popen([*cmd, "--wait"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(2.0)
        assert waiting.poll() is None, "--wait did not wait"
        in_flight.unlink()
    _, err = waiting.communicate(timeout=120)
    assert waiting.returncode == 0, err
    assert_same(tables(out), ref)


def test_two_concurrent_runs_finish_with_the_rows_of_one(reference, tmp_path):
    study, _, ref = reference
    path = write_study(tmp_path)
    cmd = [*TENDON, "study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "1", "--wait"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=180) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [o[1] for o in outs]
    assert sorted("12 already done" in o[0] for o in outs) == [False, True]
    assert_same(tables(tmp_path / "r" / "mini"), ref)


# an interrupted rerun of an edited study leaves no tables of the old version
@pytest.mark.slow  # waits up to 60 s for a 200,000-evaluation task's first part: make test-all
def test_interrupted_rerun_of_an_edited_study_reports_no_stale_results(reference, tmp_path, capsys):
    import shutil

    path = write_study(tmp_path)
    results = tmp_path / "r"
    run_study(load_study(path), results, jobs=1, progress=False)
    path.write_text(LONG)
    shutil.rmtree(results / "mini" / "parts")  # the error's own advice
    proc = subprocess.Popen(
        [*TENDON, "study", "run", str(path), "--results", str(results), "--jobs", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list((results / "mini" / "parts").glob("*.parquet")):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    for command in (["compare"], ["plot", "--only", "convergence"]):
        assert main([*command, "--results", str(results), "--study", "mini"]) == 2
        err = capsys.readouterr().err
        assert "incomplete" in err and "tendon study run" in err


# reliability issue, item 12: the results folder deleted during a run
def test_results_folder_deleted_mid_run_is_made_again_with_marker_lock_and_parts(
    reference, tmp_path, capsys, monkeypatch
):
    """``rm -rf results`` while a study runs: the run makes the folder again (marker with its
    text, lock, the parts finished so far), holds the new lock, and ends with every part and
    the tables of an uninterrupted run; a rerun finds every task done."""
    import shutil

    from filelock import FileLock, Timeout

    import tendon_model.studies.runner as runner
    from tendon_model.paths import RESULTS_MARKER

    study, _, ref = reference
    path = write_study(tmp_path)
    results = tmp_path / "r"
    out = results / "mini"
    real = runner.store_part
    written, lock_free_after, marker = [], [], {}

    def write_then_delete(out_dir, study_, result, *rest):
        if len(written) == 3:
            marker["text"] = (results / RESULTS_MARKER).read_text()
            shutil.rmtree(results)
        if len(written) == 5:  # after the folder was made again: is the new lock held?
            try:
                FileLock(str(out / ".lock")).acquire(timeout=0)
                lock_free_after.append(True)
            except Timeout:
                lock_free_after.append(False)
            assert (results / RESULTS_MARKER).read_text() == marker["text"]
        written.append(result.run["task_id"])
        return real(out_dir, study_, result, *rest)

    monkeypatch.setattr(runner, "store_part", write_then_delete)
    assert main(["study", "run", str(path), "--results", str(results), "--jobs", "1"]) == 0
    err = capsys.readouterr().err
    assert "was deleted during the run: made it again" in err and "the 3 part file(s) finished so far" in err
    assert lock_free_after == [False], "the lock of the made-again folder is not held"
    assert (results / RESULTS_MARKER).is_file() and (out / ".lock").is_file()
    parts = sorted(p.stem for p in (out / "parts").glob("*.parquet"))
    assert parts == sorted(t.task_id for t in study.tasks())
    assert all((out / "parts" / f"{t}.parquet.sha256").is_file() for t in parts)
    assert_same(tables(out), ref)
    monkeypatch.setattr(runner, "store_part", real)
    assert main(["study", "run", str(path), "--results", str(results), "--jobs", "1"]) == 0
    assert "0 run, 12 already done" in capsys.readouterr().out
    assert_same(tables(out), ref)


# reliability issue, item 13: loky's resource tracker warns of "leaked semlock" objects at its
# exit after a SIGTERM killed the workers; the cleanup it then does is what is wanted
TRACKER = """
import sys
from tendon_model.studies import runner
if sys.argv[1] == "quiet":
    runner._quiet_resource_tracker()
from joblib.externals.loky.backend import resource_tracker
resource_tracker.register("/tendon-test-not-a-semaphore", "semlock")  # never unregistered: "leaked"
"""


@pytest.mark.parametrize("mode", ["quiet", "default"])
def test_loky_resource_tracker_says_nothing_at_shutdown(mode):
    proc = subprocess.run([sys.executable, "-c", TRACKER, mode], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    if mode == "quiet":
        assert proc.stderr == ""
    else:  # the warning the test guards against is real: without the filter it is printed
        assert "leaked semlock" in proc.stderr


def test_a_second_run_of_a_finished_study_writes_nothing(tmp_path, capsys):
    """Nothing to run: the tables keep their bytes and times (so make redoes nothing after them),
    and no note about capping --jobs, which caps nothing when no task runs."""
    path = write_study(tmp_path, STUDY.replace("count = 2", "count = 1").split('[[run]]\nalgorithm = "nsga2"')[0])
    args = ["study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "2"]
    assert main(args) == 0
    assert "--jobs 2 capped at 1" in capsys.readouterr().err  # one task: capped, and said
    out = tmp_path / "r" / "mini"
    files = sorted(out.rglob("*.parquet"))
    assert {f.name for f in files} >= {"runs.parquet", "generations.parquet"}
    for f in files:  # dated well in the past, so a rewrite within the same second still shows
        os.utime(f, ns=(1_000_000_000_000_000_000, 1_000_000_000_000_000_000))
    before = {f: (f.stat().st_mtime_ns, f.read_bytes()) for f in files}
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "0 run, 1 already done" in captured.out
    assert "capped" not in captured.err
    assert {f: (f.stat().st_mtime_ns, f.read_bytes()) for f in sorted(out.rglob("*.parquet"))} == before
    # a table deleted or replaced is written again, from the parts, on the next run
    (out / "runs.parquet").unlink()
    (out / "generations.parquet").write_bytes(b"not parquet")
    assert main(args) == 0
    capsys.readouterr()
    for name in ("runs.parquet", "generations.parquet"):  # the same rows, by the same tool: the same bytes
        assert (out / name).read_bytes() == before[out / name][1], name


def test_an_edited_gripper_file_is_named_not_the_study_file(tmp_path, capsys):
    """The study file unchanged, the gripper file it names edited: the error names the gripper
    file; the study file edited: it names the study file."""
    from tendon_model.paths import GRIPPERS_DIR

    gripper = tmp_path / "finger.toml"
    gripper.write_text((GRIPPERS_DIR / "paper.toml").read_text())
    tiny = STUDY.replace("count = 2", "count = 1").split('[[run]]\nalgorithm = "nsga2"')[0]
    path = write_study(tmp_path, 'gripper = "finger.toml"\n' + tiny)
    args = ["study", "run", str(path), "--results", str(tmp_path / "r"), "--jobs", "1"]
    assert main(args) == 0
    capsys.readouterr()
    gripper.write_text(gripper.read_text().replace('name = "paper"', 'name = "finger"'))
    assert main(args) == 2
    err = capsys.readouterr().err
    assert f"another version of the gripper file {gripper}" in err, err
    assert f"another version of {path}" not in err
    path.write_text(path.read_text().replace("budget = 300", "budget = 301"))
    assert main(args) == 2
    err = capsys.readouterr().err
    assert f"another version of {path}" in err and "gripper file" not in err, err
