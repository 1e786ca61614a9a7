"""Latency of the explorer's slider move, without a browser, one core, per gripper.

1. Everything shown, as data: :meth:`tendon_model.explorer.state.Explorer.view` (FTE and each
   element's factor at the configuration, the stroke metrics over the 21^N grid, the 21 x 21 FTE and
   contact surfaces, the drawing's glyph data) for 300 designs along a random drag through the
   bounds (each a few slider steps from the last), median and 95th percentile per move, and its parts.
2. The same through the Panel app (``ExplorerApp``, no server): a design slider's value set, which
   recomputes the view and copies it into the figures' column data sources and the HTML panes.

Target: a slider move recomputes everything shown in under 50 ms (median and 95th percentile).
The browser's own share (Panel's debounce, the websocket, drawing) is not in these figures: about
60 ms from a key press to the updated text on this machine (browser-testing notes).
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import tendon_model as tm  # noqa: E402
from tendon_model.explorer.state import Explorer  # noqa: E402
from tendon_model.model.evaluation import element_factors  # noqa: E402

MOVES = 300
TARGET_MS = 50.0


def drag(gripper, n: int, seed: int = 20261217) -> np.ndarray:
    """``n`` designs, each a few percent of the range from the last, reflected into the bounds."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(gripper.lower), np.asarray(gripper.upper)
    x = np.clip(np.asarray(gripper.initial_design, dtype=float), lo, hi)
    out = []
    for _ in range(n):
        x = x + rng.normal(size=x.shape) * 0.02 * (hi - lo)
        x = np.where(x < lo, 2 * lo - x, np.where(x > hi, 2 * hi - x, x))
        out.append(x.copy())
    return np.array(out)


def times_ms(fn, items) -> np.ndarray:
    out = []
    for item in items:
        start = time.perf_counter()
        fn(item)
        out.append((time.perf_counter() - start) * 1e3)
    return np.array(out)


def line(label: str, t: np.ndarray) -> str:
    med, p95 = np.median(t), np.percentile(t, 95)
    ok = "met" if p95 < TARGET_MS else "MISSED"
    rate = f"{1e3 / med:6.0f} moves/s; target < {TARGET_MS:g} ms: {ok}"
    return f"  {label:<48} median {med:7.2f} ms  p95 {p95:7.2f} ms  ({rate})"


def part(label: str, t: np.ndarray) -> str:
    return f"    {label:<46} median {np.median(t):7.3f} ms"


def bench(name: str) -> None:
    g = tm.paper_gripper(name)
    e = Explorer(g)
    q = np.asarray(g.design_q, dtype=float)
    designs = drag(g, MOVES)
    e.view(designs[0], q)  # compile / load the kernels once, outside the figures
    print(f"gripper {name!r}: {g.n_variables} variables, {g.n_joints} joints, {e.n}^{g.n_joints} stroke grid")
    print(line("Explorer.view (everything shown, as data)", times_ms(lambda d: e.view(d, q), designs)))
    grid = np.broadcast_to(q, (e.n, e.n, g.n_joints)).copy()
    print(part("evaluate at q (+ tangent points)", times_ms(lambda d: tm.evaluate(g, d, q).arrival, designs)))
    print(part("element factors at q", times_ms(lambda d: element_factors(g, d[None], q[None]), designs)))
    print(part("stroke_metrics (factorised, 21^N)", times_ms(lambda d: tm.stroke_metrics(g, d, e.n), designs)))
    print(part("surface: evaluate on 21 x 21", times_ms(lambda d: tm.evaluate(g, d, grid), designs)))

    try:
        from tendon_model.explorer.app import ExplorerApp
    except ImportError as exc:  # panel missing: the data figure above is the measure
        print(f"  (Panel app not timed: {exc})")
        return
    app = ExplorerApp(e)
    widget = app.design_widgets[0]
    values = designs[:, 0]

    def move(value):
        widget.value = float(value)

    move(values[0])
    print(line("ExplorerApp: slider value set (data + figures)", times_ms(move, values[1:])))


def main() -> int:
    print("Explorer latency per slider move, one core, no browser")
    for name in ("paper", "three-phalanx"):
        bench(name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
