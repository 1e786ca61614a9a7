"""One drawn tendon path: the routing figure, the explorer and the DXF/SVG export draw the same
polyline (tendon_model.model.path), a pulley that lost contact under the paper's wrapping included."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import tendon_model as tm  # noqa: E402
from tendon_model.explorer.state import Explorer  # noqa: E402
from tendon_model.model.path import ARC_STEP_RAD, tendon_path  # noqa: E402
from tendon_model.plotting.routing import draw_routing  # noqa: E402
from tendon_model.reports.export import ExportSource  # noqa: E402
from tendon_model.reports.export import tendon_path as export_path  # noqa: E402

TOL_MM = 1e-9
"""The three drawings come from one description: equal to rounding."""


def _joined(pieces):
    """Consecutive polylines as one, the tangent point two pieces share once."""
    out = []
    for p in pieces:
        p = np.asarray(p, dtype=float)
        if out and np.array_equal(out[-1][-1], p[0]):
            p = p[1:]
        out.append(p)
    return np.concatenate(out)


def _figure_points(g, design, q):
    fig, ax = plt.subplots()
    try:
        d = draw_routing(ax, g, design, q)
    finally:
        plt.close(fig)
    arcs = iter(d.arcs.values())  # drawn in route order, each before the tangent leaving it
    pieces = []
    for (i, _), seg in zip(d.joins, d.segments, strict=True):
        name = g.route.elements[i].name
        if name in d.arcs:
            pieces.append(next(arcs))
        pieces.append(seg)
    return _joined(pieces)


def _explorer_points(g, design, q):
    t = Explorer(g).view(design, q).drawing["tendon"]
    pieces = [np.stack([x, y], axis=-1) for x, y in zip(t["xs"], t["ys"], strict=True)]
    return _joined(pieces[1:])  # the first is the actuator's lead, not the path


CASES = [
    ("paper", "paper", "paper-optimum", (0.0, None)),  # P1 lost: the short way back
    ("taut", "paper", "paper-optimum", (0.0, None)),  # the taut tendon leaves P1
    ("paper", "paper", "initial", (None, None)),
    ("taut", "three-phalanx", "initial", (None, None, None)),
]


@pytest.mark.parametrize(("wrapping", "name", "design_name", "angles"), CASES)
def test_figure_explorer_and_export_draw_the_same_path(wrapping, name, design_name, angles):
    g = tm.paper_gripper(name).replace(wrapping=wrapping)
    design = np.asarray(g.design(design_name), dtype=float)
    q = np.array([g.design_q[j] if a is None else a for j, a in enumerate(angles)], dtype=float)
    exported = export_path(ExportSource(g, design, design_name, {}, q))
    figure, explorer = _figure_points(g, design, q), _explorer_points(g, design, q)
    assert exported.shape == figure.shape == explorer.shape
    np.testing.assert_allclose(figure, exported, atol=TOL_MM, rtol=0)
    np.testing.assert_allclose(explorer, exported, atol=TOL_MM, rtol=0)


def test_a_lost_paper_wrapped_pulley_is_drawn_the_short_way():
    g = tm.paper_gripper().replace(wrapping="paper")
    design = np.asarray(g.design("paper-optimum"), dtype=float)
    q = np.array([0.0, g.design_q[1]])
    ev = tm.evaluate(g, design, q)
    p1 = g.route.names.index("P1")
    path = tendon_path(g, design, q, ev)
    assert path.lost == (p1,)
    (arc,) = [p for p in path.pieces if getattr(p, "element", None) == p1]
    # the model's wrap is just below 2 pi; the tendon runs back by 2 pi - wrap
    assert float(ev.wrap[p1]) > np.pi
    assert abs(arc.sweep) == pytest.approx(2 * np.pi - float(ev.wrap[p1]), abs=1e-12)
    # and the export's polyline runs that short way: its points on P1's circle are the arc's (and
    # the tangent points at its ends), not the near-full loop of a sweep of `wrap` (over 90 points)
    exported = export_path(ExportSource(g, design, "paper-optimum", {}, q))
    centre, r = np.asarray(ev.centres[p1]), g.with_design(design).route.elements[p1].radius
    on_p1 = np.abs(np.hypot(*(exported - centre).T) - r) < 1e-9
    assert on_p1.sum() == len(arc.points())
    assert len(arc.points()) < np.pi / ARC_STEP_RAD
