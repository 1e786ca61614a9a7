"""Throughput of ``evaluate``: 10,000 designs x 25 joint configurations, one core.

Prints configuration-evaluations per second for the vectorised call and for a
straightforward per-design Python loop (the same function called once per
design and configuration, as a naive user would), measured in the same run,
and their ratio. Targets (issue 2): >= 3e6 evaluations/s and >= 150x the loop.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: numpy's ufuncs are single-threaded anyway

import numpy as np  # noqa: E402

from tendon_model import evaluate, paper_gripper  # noqa: E402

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


def main():
    gripper = paper_gripper()
    rng = np.random.default_rng(20261214)
    designs = rng.uniform(gripper.lower, gripper.upper, size=(N_DESIGNS, 8))
    t = np.linspace(0, np.pi / 2, N_ANGLES)
    theta1, theta2 = np.repeat(t, N_ANGLES), np.tile(t, N_ANGLES)  # 25 configurations
    n_evals = N_DESIGNS * theta1.size

    vec = best_of(lambda: evaluate(gripper, designs[:, None, :], theta1, theta2))

    def loop():
        return [
            evaluate(gripper, d, a, b).fte for d in designs[:LOOP_DESIGNS] for a, b in zip(theta1, theta2, strict=True)
        ]

    loop_time = best_of(loop, repeats=2) * (N_DESIGNS / LOOP_DESIGNS)
    vec_rate, loop_rate = n_evals / vec, n_evals / loop_time
    print(f"evaluate, {N_DESIGNS} designs x {theta1.size} configurations = {n_evals} evaluations (best of {REPEATS})")
    print(f"  vectorised : {vec * 1e3:8.1f} ms  {vec_rate / 1e6:7.2f} M evaluations/s   (target >= 3 M/s)")
    print(
        f"  python loop: {loop_time * 1e3:8.1f} ms  {loop_rate / 1e3:7.2f} k evaluations/s "
        f"(sampled on {LOOP_DESIGNS} designs)"
    )
    print(f"  ratio      : {vec_rate / loop_rate:8.0f} x   (target >= 150 x)")


if __name__ == "__main__":
    main()
