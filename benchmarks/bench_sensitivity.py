"""Time of the shipped 8-parameter Sobol analysis (analyses/sensitivity.toml, n_base 2^12) for one
design, split into the model (one vectorised design_objectives + stroke_metrics call on all
samples), SALib's sampling, the indices (SALib's estimators, three outputs, 100 bootstrap resamples
each, as one matrix product: tendon_model.analysis.sobol.sobol_indices) and
our glue; next to the whole-stroke throughput measured in the same run ("Speed").
One core. Run by ``make bench``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tendon_model import stroke_metrics  # noqa: E402
from tendon_model.analysis.sobol import sobol_analysis  # noqa: E402
from tendon_model.analysis.uncertainty import gripper_model, uncertain_gripper  # noqa: E402
from tendon_model.specs.analysis import load_analysis  # noqa: E402

ANALYSIS = Path(__file__).resolve().parents[1] / "analyses" / "sensitivity.toml"
REPEATS = 3


def main():
    a = load_analysis(ANALYSIS)
    ug = uncertain_gripper(a.gripper, a.spec)
    design = a.designs[:1]
    model = gripper_model(ug, design, a.outputs)
    sobol_analysis(a.spec, gripper_model(ug, design, a.outputs), 16, a.seed)  # compile the kernels
    runs = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        r = sobol_analysis(a.spec, model, a.n_base, a.seed)
        runs.append((time.perf_counter() - start, r.timings))
    total, t = min(runs, key=lambda x: x[0])
    glue = total - t["sampling"] - t["model"] - t["analysis"]
    print(
        f"Sobol analysis, {len(a.spec)} parameters, n_base {a.n_base} ({r.n_samples} samples, design "
        f"{a.design_names[0]!r}, outputs {', '.join(a.outputs)}; best of {REPEATS}):"
    )
    print(f"  total          : {total:6.2f} s")
    for key, value in (
        ("model", t["model"]),
        ("SALib sampling", t["sampling"]),
        ("indices (bootstrap)", t["analysis"]),
        ("glue", glue),
    ):
        print(f"  {key:15s}: {value:6.2f} s  ({value / total:5.1%})")
    ext = ug.designs(design, np.tile(a.spec.centres, (r.n_samples, 1)))[0]
    stroke_metrics(ug.gripper, ext[:16])
    start = time.perf_counter()
    stroke_metrics(ug.gripper, ext)
    dt = time.perf_counter() - start
    print(
        f"  whole-stroke throughput on the extended gripper: {r.n_samples / dt:,.0f} designs/s "
        f"({r.n_samples} designs in {dt:.2f} s)"
    )


if __name__ == "__main__":
    main()
