"""Throughput of ``evaluate``: 10,000 designs x 25 joint configurations, one core, per gripper.

Prints configuration-evaluations per second for the vectorised call and for a
straightforward per-design Python loop (the same function called once per
design and configuration, as a naive user would), measured in the same run,
and their ratio, for the paper's finger and the shipped three-phalanx finger.
Targets (issues 2 and 8): >= 3e6 evaluations/s and >= 150x the loop for the paper's finger.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: numpy's ufuncs are single-threaded anyway

import numpy as np  # noqa: E402

from tendon_model import evaluate, paper_gripper, stroke_grid  # noqa: E402
from tendon_model.gripper_files import preset_names  # noqa: E402

N_DESIGNS, N_ANGLES = 10_000, 5
LOOP_DESIGNS = 200  # the loop is slow: time a sample and scale per evaluation
REPEATS = 5


def best_of(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def bench(gripper):
    rng = np.random.default_rng(20261214)
    designs = rng.uniform(gripper.lower, gripper.upper, size=(N_DESIGNS, gripper.n_variables))
    # 25 configurations: the 5 x 5 grid of a two-joint stroke, 25 points of the grid otherwise
    grid = stroke_grid(gripper, N_ANGLES).reshape(-1, gripper.n_joints)
    q = grid[np.linspace(0, len(grid) - 1, N_ANGLES * N_ANGLES).round().astype(int)]
    n_evals = N_DESIGNS * len(q)

    vec = best_of(lambda: evaluate(gripper, designs[:, None, :], q))

    def loop():
        return [evaluate(gripper, d, a).fte for d in designs[:LOOP_DESIGNS] for a in q]

    loop_time = best_of(loop, repeats=2) * (N_DESIGNS / LOOP_DESIGNS)
    vec_rate, loop_rate = n_evals / vec, n_evals / loop_time
    print(
        f"evaluate, gripper {gripper.name!r} ({gripper.n_joints} joints, {len(gripper.route.elements)} elements): "
        f"{N_DESIGNS} designs x {len(q)} configurations = {n_evals} evaluations (best of {REPEATS})"
    )
    print(f"  vectorised : {vec * 1e3:8.1f} ms  {vec_rate / 1e6:7.2f} M evaluations/s")
    print(
        f"  python loop: {loop_time * 1e3:8.1f} ms  {loop_rate / 1e3:7.2f} k evaluations/s "
        f"(sampled on {LOOP_DESIGNS} designs)"
    )
    print(f"  ratio      : {vec_rate / loop_rate:8.0f} x")
    return vec_rate, vec_rate / loop_rate


def main():
    rate, ratio = bench(paper_gripper("paper"))
    print(f"  paper's finger: {rate / 1e6:.2f} M/s (target >= 3 M/s), {ratio:.0f} x the loop (target >= 150 x)")
    others = [n for n in preset_names() if n not in ("paper", "p1-on-axis")]
    for name in others:
        other, _ = bench(paper_gripper(name))
        print(f"  {name}: {other / 1e6:.2f} M/s, {other / rate:.2f} x the paper's finger in the same run")


if __name__ == "__main__":
    main()
