"""The studies' speed, measured side by side in one run. No asserts: numbers to read.

1. **Race against scipy's DE.** On the paper's problem (F(p), Eq. 12) at 10,000 evaluations, the
   10 seeds of ``studies/all.toml``, one core, in this process: each single-objective global method
   of ``all.toml`` (its settings, polish included) and scipy's ``differential_evolution`` called as a
   user would without this tool (vectorized, tol 0, no polish, on ``paper_cost``; popsize 5 and 40). Per
   method: runs reaching FTE >= 0.748 with contact kept over the whole stroke, median FTE, median
   wall time per run and its ratio to scipy's.
2. **Where a run's time goes.** For the same runs: the share spent in the model (the counter's
   model calls) versus the optimiser (pymoo / scipy / cma bookkeeping and our glue).
3. **A whole study.** ``tendon study run`` of ``studies/all.toml`` with ``--jobs 2`` in a fresh
   process, end to end; with ``--baseline COMMIT``, the same study file of that commit run by that
   commit's code (``git archive``, same interpreter and packages) and by today's, in this run.

4. **Whole stroke**. ``stroke_metrics`` throughput (designs per second, 21 x 21 grid)
   at population-sized batches of designs near the shipped optima and uniform in the bounds, and
   ``tendon study run studies/stroke.toml --jobs 2``, today's code against the commit
   ``--stroke-baseline`` (default 1524a2a, the last before lift-off-aware wrapping), in this run.
   Target: the whole-stroke study at least 1.5x faster than the baseline's.

5. **The product, not the kernel**. A 10-seed x 10,000-evaluation study of
   ``vector-de`` (all.toml's seeds and settings) through ``run_study``, the runner
   ``tendon study run --jobs 1`` calls, in a fresh process: per run, the global phase, the polish,
   the bookkeeping (generation rows; the runs row's summaries of the best design), the storage
   (its part file) and the rest, and the per-task overhead (all but the global phase and the
   polish); next to 10 raw scipy DE runs (popsize 5, tol 0, vectorized, no polish) on
   ``tm.design_objectives(g, X).cost`` in a fresh process, alternated with the study; successes
   with and without the polish; the CLI's printed time and whole command, and those of the commit
   ``--product-baseline`` (default c22712b, the study layer before its fixed costs were cut) on the same study file.
   Targets: study time <= 1.0x scipy's total (stretch 0.5x) with >= 9/10 successes; overhead < 10 ms.
6. **Scale**. The same study (population 5 x variables) on the paper's finger (8
   variables), the three-phalanx finger (9) and a generated five-joint finger (14): time per study,
   per run, per evaluation, overhead per task; and 100 short tasks on a Dask ``LocalCluster`` of two
   single-threaded workers against loky with two jobs.
7. **make study-ga**. ``tendon study run studies/ga.toml --jobs 2``, the baseline
   commit's file and code against today's, in this run: printed time, runs on target, best, and
   the time in tasks outside the model (pymoo's and our bookkeeping). Target: today <= 0.5x.

Usage: ``python benchmarks/bench_studies.py [--seeds 10] [--reps 1] [--baseline 336eadf]
[--stroke-baseline 1524a2a] [--product-baseline c22712b] [--only product|ga|scale]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TARGET = 0.748


def race(n_seeds: int):
    from scipy.optimize import differential_evolution

    from tendon_model import paper_cost
    from tendon_model.specs.study import load_study
    from tendon_model.studies.task import run_task

    study = load_study(ROOT / "studies" / "all.toml")
    seeds = study.seeds[:n_seeds]
    g = study.gripper
    rows = []
    for run in study.runs:
        if run.algorithm not in ("ga", "de", "vector-de", "cmaes", "scipy-de"):
            continue
        results = []
        for task in (t for t in study.tasks() if t.label == run.label and t.seed in seeds):
            r = run_task(task)
            results.append((r.run, r.model_time))
        ok = [x["fte_design"] >= TARGET and x["in_contact_stroke"] for x, _ in results]
        rows.append(
            {
                "method": f"{run.label} (ours)",
                "success": sum(ok),
                "runs": len(results),
                "fte_median": statistics.median(x["fte_design"] for x, _ in results),
                "wall": statistics.median(x["wall_time_s"] for x, _ in results),
                "model_share": statistics.median(m / x["wall_time_s"] for x, m in results),
            }
        )
    # scipy as a user calls it, on paper_cost: population 40 (popsize 5 x 8 variables, as our DE) for
    # 250 generations, and popsize 40 (population 320) for 31 generations: ~10,000 evaluations each
    from tendon_model import design_objectives, stroke_metrics

    bounds = list(zip(g.lower, g.upper, strict=True))
    for popsize in (5, 40):
        maxiter = 10_000 // (popsize * g.n_variables) - 1
        out = []
        for seed in seeds:
            model = [0.0]

            def f(X, model=model):
                start = time.perf_counter()
                value = paper_cost(g, np.asarray(X).T)
                model[0] += time.perf_counter() - start
                return value

            start = time.perf_counter()
            with np.errstate(over="ignore", invalid="ignore"):
                res = differential_evolution(
                    f, bounds, popsize=popsize, tol=0, maxiter=maxiter, polish=False, vectorized=True,
                    updating="deferred", rng=seed,
                )  # fmt: skip
            wall = time.perf_counter() - start
            fte = float(design_objectives(g, res.x).fte)
            keeps = float(stroke_metrics(g, res.x).contact_min) >= 0
            out.append((fte, keeps, wall, model[0] / wall))
        rows.append(
            {
                "method": f"scipy differential_evolution, popsize {popsize}",
                "success": sum(f >= TARGET and k for f, k, *_ in out),
                "runs": len(out),
                "fte_median": statistics.median(f for f, *_ in out),
                "wall": statistics.median(w for _, _, w, _ in out),
                "model_share": statistics.median(s for *_, s in out),
                "scipy": True,
            }
        )
    return rows


def run_cli(study: Path, jobs: int, code: Path | None = None) -> float:
    """Wall time of one fresh ``tendon study run`` (of ``code``'s package if given)."""
    env = dict(os.environ)
    if code is not None:
        env["PYTHONPATH"] = str(code)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "tendon_model", "study", "run", str(study), "--results", tmp, "--jobs", str(jobs)],
            capture_output=True,
            text=True,
            check=True,
            env=env,
            cwd=str(code or ROOT),
        )
        return time.perf_counter() - start


STROKE_SCRIPT = """
import sys, time, numpy as np, tendon_model as tm
g = tm.paper_gripper()
rng = np.random.default_rng(16)
best = np.array([-11.0, -10.0, 5.006582, 9.0, 7.957953, 37.105488, -8.491563, 9.931431])
for label, X in (("near the optimum", best + rng.normal(0, 0.05, (400, 8))),
                 ("uniform in the bounds", rng.uniform(g.lower, g.upper, (400, 8)))):
    for batch in (40, 400):
        Y = X[:batch]
        tm.stroke_metrics(g, Y)
        t, k = time.perf_counter(), 0
        while time.perf_counter() - t < 1.0:
            tm.stroke_metrics(g, Y)
            k += 1
        print(label, batch, k * batch / (time.perf_counter() - t))
"""


def stroke_throughput(code: Path | None = None) -> dict:
    """Designs per second of ``stroke_metrics`` (``code``'s package if given), per (label, batch)."""
    env = dict(os.environ)
    if code is not None:
        env["PYTHONPATH"] = str(code)
    out = subprocess.run(
        [sys.executable, "-c", STROKE_SCRIPT],
        capture_output=True,
        text=True,
        check=True,
        env=env,
        cwd=str(code or ROOT),
    ).stdout
    rows = {}
    for line in out.splitlines():
        *label, batch, rate = line.split()
        rows[(" ".join(label), int(batch))] = float(rate)
    return rows


def checkout(commit: str, into: Path) -> Path:
    into.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into


def whole_stroke(baseline: str, reps: int) -> None:
    print(f"4. whole stroke, one core per process: today's code against {baseline}'s, in this run")
    with tempfile.TemporaryDirectory() as tmp:
        old = checkout(baseline, Path(tmp) / "baseline")
        base, now = stroke_throughput(old), stroke_throughput()
        for key in now:
            print(
                f"   stroke_metrics, {key[0]:22s} batch {key[1]:4d}: {now[key]:9.0f} designs/s today, "
                f"{base[key]:9.0f} at {baseline}  ->  {now[key] / base[key]:.2f}x"
            )
        study = ROOT / "studies" / "stroke.toml"
        then = statistics.median(run_cli(old / "studies" / "stroke.toml", 2, code=old) for _ in range(reps))
        today = statistics.median(run_cli(study, 2) for _ in range(reps))
        print(f"   tendon study run studies/stroke.toml --jobs 2: {then:7.2f} s at {baseline}, {today:7.2f} s today")
        print(f"   ->  {then / today:.2f}x faster (target: 1.5x)")


# --- the product, not the kernel ----------------------------------------------------------------

VDE_STUDY = """name = "{name}"
description = "vector-de as a user runs it (make bench)"
gripper = "{gripper}"
budget = {budget}
{problem}
[seeds]
root = {root}
count = {seeds}

[[run]]
algorithm = "vector-de"
options = {{ pop_size = {pop}, CR = 0.9{extra} }}
"""

# The runner `tendon study run --jobs 1` calls, in a fresh process; prints its summary and timings as JSON
RUNNER_SCRIPT = """
import json, sys, time
t0 = time.perf_counter()
from tendon_model.specs.study import load_study
from tendon_model.studies.runner import run_study
import pandas as pd
study = load_study(sys.argv[1])
s = run_study(study, sys.argv[2], jobs=int(sys.argv[3]), backend=sys.argv[4],
              scheduler=(sys.argv[5] if len(sys.argv) > 5 else None), progress=False)
runs = pd.read_parquet(s.out_dir / "runs.parquet")
columns = ["task_id", "seed", "fte_design", "in_contact_stroke", "fte_design_unpolished",
           "in_contact_stroke_unpolished", "wall_time_s", "n_evals"]
print(json.dumps({"wall": s.wall_time_s, "process": time.perf_counter() - t0, "model": s.model_time_s,
                  "timings": getattr(s, "timings", {}), "tasks": getattr(s, "task_timings", {}),
                  "runs": runs[columns].to_dict("records")}))
"""

# scipy's DE as a user calls it without this tool, on the same cost, same seeds, in a fresh process
SCIPY_SCRIPT = """
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from scipy.optimize import differential_evolution
import tendon_model as tm
g = tm.paper_gripper()
seeds = json.loads(sys.argv[1])
f = lambda X: tm.design_objectives(g, np.asarray(X).T).cost
bounds = list(zip(g.lower, g.upper))
out = []
with np.errstate(over="ignore", invalid="ignore"):
    f(np.array([g.lower, g.upper]).T)  # the compiled kernel loaded, as the study's start-up does
    start_up = time.perf_counter() - t0
    for seed in seeds:
        t = time.perf_counter()
        res = differential_evolution(f, bounds, popsize=5, tol=0, maxiter=10_000 // 40 - 1, polish=False,
                                     vectorized=True, updating="deferred", rng=seed)
        wall = time.perf_counter() - t
        out.append({"seed": seed, "wall": wall, "nfev": int(res.nfev), "fte": float(tm.design_objectives(g, res.x).fte),
                    "contact": bool(float(tm.stroke_metrics(g, res.x).contact_min) >= 0)})
print(json.dumps({"runs": out, "start_up": start_up, "process": time.perf_counter() - t0}))
"""


def _json_run(args: list[str], code: Path | None = None) -> tuple[dict, float]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(code or ROOT)
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, check=True, env=env, cwd=str(code or ROOT)
    )
    import json

    return json.loads(out.stdout.strip().splitlines()[-1]), time.perf_counter() - start


def cli_study(study: Path, code: Path | None = None, jobs: int = 1) -> tuple[float, float, str]:
    """``tendon study run STUDY --jobs JOBS`` in a fresh process: (printed study time s, command wall s, line)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(code or ROOT)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        out = subprocess.run(
            [sys.executable, "-m", "tendon_model", "study", "run", str(study), "--results", tmp, "--jobs", str(jobs)],
            capture_output=True, text=True, check=True, env=env, cwd=str(code or ROOT),
        )  # fmt: skip
        wall = time.perf_counter() - start
    line = out.stdout.strip().splitlines()[-1]
    printed = float(re.search(r", ([0-9.]+) s[ (-]", line).group(1))
    return printed, wall, line


def _ok(fte, contact) -> bool:
    return fte >= TARGET and bool(contact)


def _vde_file(folder: Path, name: str, gripper: str = "paper", seeds: int = 10, polish: bool = True, **kw) -> Path:
    path = folder / f"{name}.toml"
    extra = "" if polish else ", polish = false"
    path.write_text(
        VDE_STUDY.format(
            name=name, gripper=gripper, budget=kw.get("budget", 10000), problem=kw.get("problem", ""),
            root=kw.get("root", 20240600), seeds=seeds, pop=kw.get("pop", 40), extra=extra,
        )
    )  # fmt: skip
    return path


def product(n_seeds: int, baseline: str, reps: int = 2) -> None:
    """Section 5: a vector-de study as `tendon study run --jobs 1` runs it, phase by phase, against raw scipy.

    The study and scipy's runs alternate ``reps`` times, each in a fresh process, and the fastest of
    each is kept: on a loaded machine that compares the two at their least disturbed."""
    print(f"5. the product: {n_seeds} seeds of all.toml x 10,000 evaluations of vector-de through the")
    print("   study runner (`tendon study run --jobs 1`'s run_study, fresh process) and raw scipy DE (popsize 5,")
    print("   tol 0, vectorized, no polish) on tm.design_objectives(g, X).cost, fresh process, same seeds;")
    print(f"   alternated {reps} times in this run, the fastest of each kept")
    from tendon_model.specs.study import load_study

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        polished = _vde_file(tmp, "vde", seeds=n_seeds)
        bare = _vde_file(tmp, "vde-no-polish", seeds=n_seeds, polish=False)
        seeds = [int(s) for s in load_study(polished).seeds]
        scipy_runs, studies, bares = [], [], []
        for k in range(reps):
            scipy_runs.append(_json_run(["-c", SCIPY_SCRIPT, json.dumps(seeds)]))
            studies.append(_json_run(["-c", RUNNER_SCRIPT, str(polished), str(tmp / f"r{k}"), "1", "loky"])[0])
            bares.append(_json_run(["-c", RUNNER_SCRIPT, str(bare), str(tmp / f"b{k}"), "1", "loky"])[0])
        sp, sp_process = min(scipy_runs, key=lambda x: sum(r["wall"] for r in x[0]["runs"]))
        r = min(studies, key=lambda x: x["wall"])
        npr = min(bares, key=lambda x: x["wall"])
        scipy_total = sum(x["wall"] for x in sp["runs"])
        scipy_ok = sum(_ok(x["fte"], x["contact"]) for x in sp["runs"])
        printed, command, _ = cli_study(polished)
        head = ("seed", "global", "polish", "records", "summary", "storage", "other", "overhead", "FTE")
        print("   " + " ".join(f"{h:>9s}" for h in head) + "  ok  ok unpolished")
        overheads = []
        for row in r["runs"]:
            t = r["tasks"][row["task_id"]]
            overhead = sum(v for k, v in t.items() if k not in ("global", "polish"))
            overheads.append(overhead)
            other = t["other"] + t["threads"]
            ms = [t["global"], t["polish"], t["record"], t["summary"], t["storage"], other, overhead]
            ok = _ok(row["fte_design"], row["in_contact_stroke"])
            ok_unpolished = _ok(row["fte_design_unpolished"], row["in_contact_stroke_unpolished"])
            print(
                f"   {row['seed']:>9d} " + " ".join(f"{v * 1e3:7.1f}ms" for v in ms) + f" {row['fte_design']:9.4f}"
                f"  {'y' if ok else 'n':>2s}  {'y' if ok_unpolished else 'n'}"
            )
        ok = sum(_ok(x["fte_design"], x["in_contact_stroke"]) for x in r["runs"])
        ok_bare = sum(_ok(x["fte_design"], x["in_contact_stroke"]) for x in npr["runs"])
        fixed = r["wall"] - sum(sum(t.values()) for t in r["tasks"].values())
        median = statistics.median(overheads)
        print(
            f"   per-task overhead (all but the global phase and the polish): median {median * 1e3:.1f} ms, "
            f"least {min(overheads) * 1e3:.1f} ms, most {max(overheads) * 1e3:.1f} ms (target < 10 ms: "
            f"{'met' if median < 0.010 else 'missed'}); the study's own steps (scan, assemble, loop) "
            f"{fixed * 1e3:.0f} ms"
        )
        wall = statistics.median(x["wall"] for x in sp["runs"])
        n = len(sp["runs"])
        print(f"   raw scipy DE: {scipy_ok}/{n} successes, {scipy_total:.3f} s in all (median {wall:.3f} s)")
        ratio = r["wall"] / scipy_total
        verdict = "stretch met" if ratio <= 0.5 else "met" if ratio <= 1.0 else "missed"
        print(
            f"   the study: {ok}/{len(r['runs'])} successes, {r['wall']:.3f} s  ->  {ratio:.2f}x scipy's total "
            f"(target <= 1.0x, stretch 0.5x: {verdict}); its start-up, outside: {r['timings'].get('start-up', 0):.2f} s"
        )
        print(
            f"   the study without the polish (polish = false: the whole budget global): {ok_bare}/{len(npr['runs'])} "
            f"successes, {npr['wall']:.3f} s  ->  {npr['wall'] / scipy_total:.2f}x"
        )
        print(
            f"   `tendon study run --jobs 1` printed {printed:.1f} s; the whole command {command:.2f} s, against "
            f"{sp_process:.2f} s for the whole scipy script (imports included)"
        )
        if baseline:
            old = checkout(baseline, tmp / "baseline")
            then, then_command, _ = cli_study(polished, code=old)
            now, now_command, _ = cli_study(polished)
            print(
                f"   the same study file at {baseline}: printed {then:.1f} s, whole command {then_command:.2f} s; "
                f"today {now:.1f} s, {now_command:.2f} s (this run)"
            )


def five_joint_finger(n: int = 5) -> dict:
    """A generated finger of ``n`` joints on the three-phalanx finger's pattern (grippers/three-phalanx.toml):
    one pin per phalanx and one in the base, pulleys cw and pins ccw, the tendon on the back; its pins'
    positions (2 per pin) and two radii (P1's, and one for P2..Pn) are the design variables."""
    lengths = [45.0, 35.0, 28.0, 24.0, 22.0, 20.0, 18.0][:n]
    half = [9.0, 8.5, 8.0, 7.5, 7.0, 6.5, 6.0][:n]
    r_pin, r_tip, r1_max, r_max = 1.5, 1.0, 7.5, 6.0
    frames = "BCDEFGHI"
    joints, elements, variables = [], [], []
    for k in range(n):
        joints.append({
            "name": f"j{k + 1}", "frame": frames[k], "parent": "A" if k == 0 else frames[k - 1],
            "x": 0.0, "y": 0.0 if k == 0 else lengths[k - 1], "sense": "cw", "range": [0.0, 1.2],
            "outline": [[-half[k], 0.0], [half[k], 0.0], [half[k], lengths[k]], [-half[k], lengths[k]]],
        })  # fmt: skip

    def pin(name, frame, x, y, r, xb, yb):
        elements.append({"name": name, "kind": "pin", "frame": frame, "sense": "ccw", "x": x, "y": y, "radius": r,
                         "mu": 0.2})  # fmt: skip
        variables.append({"name": f"x_{name}", "targets": [f"{name}.x"], "lower": xb[0], "upper": xb[1], "initial": x})
        variables.append({"name": f"y_{name}", "targets": [f"{name}.y"], "lower": yb[0], "upper": yb[1], "initial": y})

    pin("RP0", "A", -6.0, -15.0, r_pin, (-8.5, 8.5), (-23.5, -(r1_max + r_pin)))
    for k in range(n):
        elements.append({"name": f"P{k + 1}", "kind": "pulley", "frame": frames[k], "sense": "cw", "x": 0.0, "y": 0.0,
                         "radius": 7.0 if k == 0 else 5.5, "journal_radius": 2.0, "mu_bushing": 0.08})  # fmt: skip
        below = (r1_max if k == 0 else r_max) + r_pin
        r = r_tip if k == n - 1 else r_pin
        above = lengths[k] - (r if k == n - 1 else r_max + r_pin)
        w = half[k] - r
        pin(f"RP{k + 1}", frames[k], -(w - 1.5), round((below + above) / 2, 3), r, (-w, w), (below, above))
    variables.append({"name": "r_P1", "targets": ["P1.radius"], "lower": 6.0, "upper": r1_max, "initial": 7.0})
    variables.append({"name": "r_P2n", "targets": [f"P{k + 1}.radius" for k in range(1, n)], "lower": 4.5,
                      "upper": r_max, "initial": 5.5})  # fmt: skip
    return {
        "name": f"{n}-joint", "description": f"generated {n}-joint finger (make bench)", "base_frame": "A",
        "design_q": [math.pi / 4] * n, "base_outline": [[-10.0, -25.0], [10.0, -25.0], [10.0, 0.0], [-10.0, 0.0]],
        "cost": {"alpha": 0.01, "gamma": 1000.0}, "joints": joints,
        "route": {"entry_angle": 0.0, "elements": elements}, "variables": variables,
    }  # fmt: skip


def scale(n_seeds: int = 3, n_dask: int = 100) -> None:
    """Section 6: a study's time by gripper size, and a 100-task study on a local Dask cluster against loky."""
    import tomli_w

    from tendon_model.specs.grippers import load_gripper

    print(f"6. scale: vector-de (population 5 x variables), 10,000 evaluations, {n_seeds} seeds, paper's")
    print("   cost at each gripper's design_q, through the study runner with --jobs 1, fresh process each")
    head = ("gripper", "variables", "study", "per run", "per eval", "overhead/task", "best FTE", "evals")
    widths = (16, 9, 8, 8, 9, 13, 8, 6)
    print(
        "   "
        + " ".join(f"{h:<{w}s}" if i == 0 else f"{h:>{w}s}" for i, (h, w) in enumerate(zip(head, widths, strict=True)))
    )
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        five = tmp / "five-joint.toml"
        five.write_text(tomli_w.dumps(five_joint_finger(5)))
        for label, gripper in (("paper", "paper"), ("three-phalanx", "three-phalanx"), ("five-joint", str(five))):
            d = load_gripper(gripper).n_variables
            path = _vde_file(tmp, f"scale-{label}", gripper=gripper, seeds=n_seeds, pop=5 * d)
            r, _ = _json_run(["-c", RUNNER_SCRIPT, str(path), str(tmp / "r"), "1", "loky"])
            tasks = list(r["tasks"].values())
            evals = sum(x["n_evals"] for x in r["runs"])
            search = sum(t["global"] + t["polish"] for t in tasks)
            overhead = statistics.median(sum(v for k, v in t.items() if k not in ("global", "polish")) for t in tasks)
            best = max(x["fte_design"] for x in r["runs"] if x["in_contact_stroke"]) if r["runs"] else float("nan")
            print(
                f"   {label:16s} {d:9d} {r['wall']:7.2f}s {r['wall'] / len(tasks):7.3f}s {search / evals * 1e6:7.1f}us "
                f"{overhead * 1e3:11.1f}ms {best:8.4f} {evals // len(tasks):6d}"
            )
        # Dask: n_dask short tasks on a local cluster of two single-threaded worker processes, against loky
        path = _vde_file(tmp, "dask-tasks", seeds=n_dask, budget=2000)
        print(f"   {n_dask} tasks of vector-de at 2,000 evaluations, two workers: loky (--jobs 2) against a Dask")
        print("   LocalCluster of two single-threaded worker processes (--backend dask --jobs 2)")
        loky, loky_wall = _json_run(["-c", RUNNER_SCRIPT, str(path), str(tmp / "loky"), "2", "loky"])
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            dask, dask_wall = _json_run(
                ["-c", RUNNER_SCRIPT, str(path), str(tmp / "dask"), "2", "dask", cluster.scheduler_address]
            )
        for name, r in (("loky", loky), ("dask", dask)):
            in_tasks = sum(x["wall_time_s"] for x in r["runs"])
            per_task = (2 * r["wall"] - in_tasks) / len(r["runs"])
            print(
                f"   {name:5s}: study {r['wall']:6.2f} s, {r['wall'] / len(r['runs']) * 1e3:6.1f} ms a task; "
                f"worker time outside the tasks' own {per_task * 1e3:6.1f} ms a task (start-up of the workers included)"
            )
        print(f"   dask / loky: {dask['wall'] / loky['wall']:.2f}x")


def ga_study(baseline: str) -> None:
    """Section 7: `tendon study run studies/ga.toml --jobs 2`, the baseline commit's file and code against today's."""
    print(f"7. make study-ga: tendon study run studies/ga.toml --jobs 2, fresh process, {baseline}'s")
    print("   ga.toml and code against today's, this run; runs with FTE >= 0.7483 and contact over the stroke")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old = checkout(baseline, tmp / "baseline")
        rows = {}
        for label, code in ((baseline, old), ("today", ROOT)):
            study = code / "studies" / "ga.toml"
            printed, command, _ = cli_study(study, code=code, jobs=2)
            r, _ = _json_run(["-c", RUNNER_SCRIPT, str(study), str(tmp / f"r-{label}"), "2", "loky"], code=code)
            ok = sum(x["fte_design"] >= 0.7483 and x["in_contact_stroke"] for x in r["runs"])
            best = max(x["fte_design"] for x in r["runs"] if x["in_contact_stroke"])
            in_tasks = sum(x["wall_time_s"] for x in r["runs"])
            rows[label] = printed
            print(
                f"   {label:8s}: printed {printed:5.1f} s (whole command {command:5.1f} s; run_study again: "
                f"{r['wall']:5.1f} s), {ok}/{len(r['runs'])} runs on target, best {best:.4f}, "
                f"{r['runs'][0]['n_evals']} evaluations a run; time in tasks outside the model (pymoo and our "
                f"bookkeeping) {in_tasks - r['model']:5.1f} s of {in_tasks:5.1f} s ({1 - r['model'] / in_tasks:.0%})"
            )
        ratio = rows["today"] / rows[baseline]
        print(f"   ->  today / {baseline}: {ratio:.2f}x (target <= 0.5x: {'met' if ratio <= 0.5 else 'missed'})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10, help="seeds of all.toml in the race (default 10)")
    parser.add_argument("--reps", type=int, default=1, help="repetitions of the whole-study timing (default 1)")
    parser.add_argument("--baseline", default="", help="a commit whose all.toml and code to time beside today's")
    parser.add_argument(
        "--stroke-baseline", default="1524a2a", help="a commit whose whole-stroke speed to measure beside today's"
    )
    parser.add_argument("--only-stroke", action="store_true", help="only section 4")
    parser.add_argument(
        "--product-baseline", default="c22712b", help="a commit whose `tendon study run` to time in section 5"
    )
    parser.add_argument("--only", choices=["product", "ga", "scale"], help="only that section (5, 6 or 7)")
    args = parser.parse_args(argv)
    if args.only_stroke:
        whole_stroke(args.stroke_baseline, args.reps)
        return 0
    if args.only == "product":
        product(args.seeds, args.product_baseline)
        return 0
    if args.only == "scale":
        scale()
        return 0
    if args.only == "ga":
        ga_study(args.product_baseline)
        return 0

    print(f"1. paper's problem, 10,000 evaluations per run, {args.seeds} seeds of all.toml, one core:")
    print(f"   {'method':48s} {'FTE>=0.748+contact':>18s} {'median FTE':>10s} {'wall/run':>9s} {'vs scipy':>8s}")
    rows = race(args.seeds)
    # the comparison: scipy's fastest setting among those that reach the target as often as ours must
    scipy_rows = [r for r in rows if r.get("scipy")]
    scipy = min([r for r in scipy_rows if r["success"] >= 0.9 * r["runs"]] or scipy_rows, key=lambda r: r["wall"])
    scipy_wall = scipy["wall"]
    for r in rows:
        print(
            f"   {r['method']:48s} {r['success']:>9d}/{r['runs']:<8d} {r['fte_median']:10.4f} {r['wall']:8.3f}s "
            f"{r['wall'] / scipy_wall:7.2f}x"
        )
    good = [r for r in rows if not r.get("scipy") and r["success"] >= 0.9 * r["runs"]]
    if good:
        best = min(good, key=lambda r: r["wall"])
        print(
            f"   fastest of ours with >= 90 % successes: {best['method']}, {best['wall']:.3f} s per run = "
            f"{best['wall'] / scipy_wall:.2f}x scipy's faster DE ({scipy['method']}: {scipy['success']}/"
            f"{scipy['runs']} successes)"
        )
    print("2. share of a run's wall time in the model (median over the seeds); the rest is the optimiser's:")
    for r in rows:
        print(f"   {r['method']:48s} model {r['model_share']:6.1%}   optimiser and glue {1 - r['model_share']:6.1%}")

    print(f"3. tendon study run studies/all.toml --jobs 2, fresh process, median of {args.reps}:")
    now = statistics.median(run_cli(ROOT / "studies" / "all.toml", 2) for _ in range(args.reps))
    print(f"   today's all.toml, today's code: {now:7.2f} s")
    if args.baseline:
        with tempfile.TemporaryDirectory() as tmp:
            old = Path(tmp) / "baseline"
            old.mkdir()
            archive = subprocess.run(
                ["git", "-C", str(ROOT), "archive", args.baseline], capture_output=True, check=True
            )
            subprocess.run(["tar", "-x", "-C", str(old)], input=archive.stdout, check=True)
            study = old / "studies" / "all.toml"
            base = statistics.median(run_cli(study, 2, code=old) for _ in range(args.reps))
            today = statistics.median(run_cli(study, 2) for _ in range(args.reps))
            n_runs = len(re.findall(r"^\[\[run\]\]", study.read_text(), flags=re.M))
            print(f"   {args.baseline}'s all.toml ({n_runs} algorithms), {args.baseline}'s code: {base:7.2f} s")
            print(f"   {args.baseline}'s all.toml, today's code: {today:7.2f} s  ->  {base / today:.2f}x faster")
    if args.stroke_baseline:
        whole_stroke(args.stroke_baseline, args.reps)
    product(args.seeds, args.product_baseline)
    ga_study(args.product_baseline)
    scale()
    return 0


if __name__ == "__main__":
    sys.exit(main())
