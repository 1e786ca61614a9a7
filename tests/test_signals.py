"""SIGTERM, SIGHUP and Ctrl-C stop `tendon study run` alike: exit 128 + signal, the task they cut short
not stored, no later task started, and a rerun ends with the rows of an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from tendon_model.signals import Terminated, raise_if_signalled, stop_on_signals
from tendon_model.specs.study import load_study
from tendon_model.studies.runner import run_study

TENDON = [sys.executable, "-m", "tendon_model"]

# One task of each run (one seed): "quick" finishes at once, "long" runs for a second or so (long
# enough to be signalled while it runs, short enough for the default suite), "after" would follow.
# CMA-ES's long run restarts so that it uses its budget instead of converging first.
FAMILIES = {
    "pymoo": ("cmaes", "cmaes", 12000, "{ restarts = 12 }"),
    "scipy": ("scipy-de", "scipy-de", 60000, "{}"),
    "slsqp": ("slsqp", "slsqp-multistart", 20000, "{ n_starts = 64 }"),
}


def study_text(family: str) -> str:
    quick, long, budget, options = FAMILIES[family]
    return f"""
name = "sig"
budget = 300
[seeds]
root = 3
count = 1
[[run]]
algorithm = "{quick}"
label = "quick"
[[run]]
algorithm = "{long}"
label = "long"
budget = {budget}
options = {options}
[[run]]
algorithm = "{quick}"
label = "after"
"""


def tables(out) -> dict[str, pd.DataFrame]:
    """The study's runs and generations tables (no pareto.parquet: no multi-objective run), wall times aside."""
    return {
        "runs": pd.read_parquet(out / "runs.parquet").drop(columns="wall_time_s"),
        "generations": pd.read_parquet(out / "generations.parquet"),
    }


def assert_same(a: dict, b: dict) -> None:
    for name in ("runs", "generations"):
        pd.testing.assert_frame_equal(a[name], b[name], check_exact=True)


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """Per family: the study file and the tables of its uninterrupted run."""
    out = {}
    for family in FAMILIES:
        folder = tmp_path_factory.mktemp(family)
        path = folder / "sig.toml"
        path.write_text(study_text(family))
        summary = run_study(load_study(path), folder / "results", jobs=1, progress=False)
        assert summary.n_failed == 0 and summary.n_run == 3
        out[family] = tables(folder / "results" / "sig")
    return out


@pytest.mark.parametrize(
    "family, sig",
    [
        ("pymoo", signal.SIGTERM),
        ("scipy", signal.SIGTERM),
        ("slsqp", signal.SIGTERM),
        ("pymoo", signal.SIGHUP),
        ("pymoo", signal.SIGINT),
    ],
)
def test_a_signal_during_a_task_stops_the_study_like_ctrl_c(references, tmp_path, family, sig):
    """The old code stored the signalled task as `failed: Terminated` (or, for CMA-ES, whose pymoo
    wrapper catches every exception, as ok with a truncated run), ran the rest, and exited 1 or 0."""
    path = tmp_path / "sig.toml"
    path.write_text(study_text(family))
    results = tmp_path / "results"
    parts = results / "sig" / "parts"
    study = load_study(path)
    quick, long, after = (t.task_id for t in study.tasks())
    cmd = [*TENDON, "study", "run", str(path), "--results", str(results), "--jobs", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    # the quick task stored (part and checksum): with --jobs 1 the long one starts right after it
    while time.monotonic() < deadline and not (parts / f"{quick}.parquet.sha256").exists() and proc.poll() is None:
        time.sleep(0.01)
    time.sleep(0.15)
    assert proc.poll() is None, "the study finished before it could be signalled"
    assert not (parts / f"{long}.parquet").exists(), "the long task finished before it could be signalled"
    signalled = time.monotonic()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    waited = time.monotonic() - signalled
    assert proc.returncode == 128 + sig, (proc.returncode, err)
    assert "Traceback" not in err and ("interrupted" if sig == signal.SIGINT else "terminated") in err
    assert waited < 30, f"{waited:.1f} s from the signal to the exit"
    stored = sorted(p.name.removesuffix(".parquet") for p in parts.glob("*.parquet"))
    assert stored == [quick], f"parts after the signal: {stored} (the long task {long}, the next {after})"
    assert not list(parts.glob(".*.tmp")), "a temporary part was left behind"
    assert not (results / "sig" / "runs.parquet").exists()
    summary = run_study(load_study(path), results, jobs=1, progress=False)
    assert (summary.n_run, summary.n_skipped, summary.n_failed) == (2, 1, 0)
    assert_same(tables(results / "sig"), references[family])


def test_a_swallowed_interruption_is_raised_again_and_handlers_are_restored():
    """A library that catches the interruption (a bare ``except``) does not hide it: the block's
    record raises it again; SIGTERM maps to exit 143, SIGHUP to 129; handlers are put back."""
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)}
    raise_if_signalled()  # outside any block: nothing recorded, nothing raised
    with pytest.raises(Terminated) as caught:
        with stop_on_signals(("SIGINT", "SIGTERM", "SIGHUP")):
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1)  # the handler runs here and raises
            except:  # noqa: E722 - what pymoo's CMA-ES does with its generator's exceptions
                pass
            raise_if_signalled()
    assert caught.value.exit_status == 143 and str(caught.value) == "SIGTERM"
    assert Terminated(signal.SIGHUP).exit_status == 129
    assert {s: signal.getsignal(s) for s in before} == before
    raise_if_signalled()  # the record ends with the block


def test_an_ignored_signal_stays_ignored():
    """Under ``nohup`` SIGHUP is ignored: the block leaves it so."""
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        with stop_on_signals():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    finally:
        signal.signal(signal.SIGHUP, previous)
