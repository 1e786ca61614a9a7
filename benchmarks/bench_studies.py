"""Throughput of the study runner: `tendon study run studies/ga.toml` with --jobs 1 and 2.

Prints, from one invocation:

* wall time of the GA study end to end (a fresh `tendon` process, as `make study-ga` runs it)
  with --jobs 1 and --jobs 2, median of 3 repetitions each (interleaved), the throughput in
  model evaluations per second, and the parallel speed-up;
* for one task of each algorithm (the GA study's budget): the share of the run's time spent
  in model evaluations (the problem's `_evaluate` / the SLSQP objective) versus the
  optimiser's own bookkeeping.

Usage: ``python benchmarks/bench_studies.py [--reps 3] [--study studies/ga.toml]``. No asserts.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TENDON = [sys.executable, "-c", "import sys; from tendon_model.cli import main; sys.exit(main())"]


def run_cli(study: Path, jobs: int) -> tuple[float, float]:
    """End-to-end and runner-internal wall time of one fresh `tendon study run`."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        out = subprocess.run(
            [*TENDON, "study", "run", str(study), "--results", tmp, "--jobs", str(jobs), "--quiet"],
            capture_output=True,
            text=True,
            check=True,
        )
        total = time.perf_counter() - start
    inner = re.search(r", ([0-9.]+) s -> ", out.stdout)
    return total, float(inner.group(1)) if inner else float("nan")


def model_shares(study_path: Path) -> list[tuple[str, int, float, float]]:
    import numpy as np

    from tendon_model.studies.algorithms import run_task
    from tendon_model.studies.config import ALGORITHM_OPTIONS, Task, load_study

    study = load_study(study_path)
    budget = study.runs[0].budget
    rows = []
    for algorithm, schema in ALGORITHM_OPTIONS.items():
        opts = {k: v for k, (_, v) in schema.items()}
        if algorithm == study.runs[0].algorithm:
            opts.update(study.runs[0].options)
        task = Task(
            "bench",
            algorithm,
            study.seeds[0],
            opts,
            "bi" if algorithm == "nsga2" else "single",
            study.gripper,
            budget,
        )
        result = run_task(task)
        wall = result.run["wall_time_s"]
        rows.append((algorithm, result.run["n_evals"], wall, result.model_time / wall))
    _ = np
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--study", type=Path, default=ROOT / "studies" / "ga.toml")
    parser.add_argument("--reps", type=int, default=3)
    args = parser.parse_args(argv)

    from tendon_model.studies.config import load_study

    study = load_study(args.study)
    n_evals = sum(t.budget for t in study.tasks())
    print(f"study {study.name}: {len(study.tasks())} tasks, {n_evals} model evaluations in all")
    times = {1: [], 2: []}
    for _ in range(args.reps):
        for jobs in (1, 2):
            times[jobs].append(run_cli(args.study, jobs))
    med = {j: (statistics.median(t for t, _ in v), statistics.median(i for _, i in v)) for j, v in times.items()}
    for jobs in (1, 2):
        total, inner = med[jobs]
        print(
            f"  --jobs {jobs}: {total:6.2f} s end to end (runner {inner:6.2f} s), "
            f"{n_evals / total:8.0f} evaluations/s end to end; median of {args.reps}"
        )
    print(
        f"  speed-up --jobs 2 over --jobs 1: {med[1][0] / med[2][0]:.2f}x end to end, "
        f"{med[1][1] / med[2][1]:.2f}x runner only"
    )
    print("one task per algorithm (budget of the study; time in the model vs the optimiser's bookkeeping):")
    for algorithm, n, wall, share in model_shares(args.study):
        print(
            f"  {algorithm:17s} {n:6d} evals  {wall:6.2f} s  {n / wall:8.0f} evals/s  "
            f"model {share:5.1%}  optimiser {1 - share:5.1%}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
