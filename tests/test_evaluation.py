"""tendon_model.model.evaluation under the paper's wrapping: path, wraps (Eq. 8), contact distances
(Sec. III-A1), FTE.

Reference values: the paper (Sec. IV, Figs. 7-8 captions, Sec. V-2), docs/model.md,
closed forms, and the independent scalar implementation in conftest.py. Every gripper here wraps
every element always (``wrapping = "paper"``), the convention these references are stated in;
tests/test_taut.py tests the default, lift-off-aware wrapping.
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tendon_model import paper_gripper as shipped_gripper
from tendon_model import stroke_grid
from tendon_model.model.evaluation import evaluate, tendon_path_problems
from tendon_model.model.geometry import contact_distance, element_centres, rotate, route_path, wrap_angle


def paper_gripper(preset):
    """A shipped paper preset in the paper's wrapping convention."""
    return shipped_gripper(preset).replace(wrapping="paper")


@pytest.fixture(scope="module")
def paper():
    return paper_gripper("paper")


@pytest.fixture(scope="module")
def on_axis():
    return paper_gripper("p1-on-axis")


TWO_PI = 2 * math.pi
Q = math.pi / 4
STRETCHED = (math.pi / 2, 0.0)  # docs/model.md: theta1 = pi/2, theta2 = 0
FOLDED = (0.0, math.pi / 2)  # docs/model.md: theta1 = 0, theta2 = pi/2
FAST = settings(max_examples=100, deadline=None)
G = paper_gripper("paper")
OPTIMUM = G.design("paper-optimum")
RP2 = G.route.names.index("RP2")
P1 = G.route.names.index("P1")
# Printed coordinates (Appendix B) are rounded to 0.01 mm: each centre is known to within
# a displacement DELTA; a tangent of length L turns by at most DELTA / L (first order).
DELTA = math.hypot(0.005, 0.005)

# Designs strictly inside the Sec. III-B bounds: at a bound a pin can touch a pulley
# (e.g. RP1 at (0, r_P1 + r_RP1)), where the tangent is degenerate; 1e-3 mm keeps away.
SHRINK = 1e-3
design_st = st.tuples(*(st.floats(lo + SHRINK, hi - SHRINK) for lo, hi in zip(G.lower, G.upper, strict=True))).map(
    np.array
)
angle_st = st.floats(0.0, math.pi / 2)


def angular_gap(a, b):
    d = np.mod(np.asarray(a) - np.asarray(b), TWO_PI)
    return np.minimum(d, TWO_PI - d)


def q2(theta1, theta2):
    """The paper's two joint angles as one ``q`` array (last axis: theta1, theta2)."""
    a, b = np.broadcast_arrays(np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float))
    return np.stack([a, b], axis=-1)


def fte(gripper, design, t1, t2):
    return float(evaluate(gripper, design, q2(t1, t2)).fte)


def grid_fte(gripper, design, n=21):
    t = np.linspace(0.0, math.pi / 2, n)
    q = stroke_grid(gripper, n)
    np.testing.assert_array_equal(q[..., 0], t[:, None] + 0 * t)  # axis 0: theta1, axis 1: theta2
    np.testing.assert_array_equal(q[..., 1], t[None, :] + 0 * t[:, None])
    return t, evaluate(gripper, design, q).fte


# --- paper reference values (calibrated "paper" preset) ----------------------------------------


def test_fte_at_design_configuration(paper):
    # paper Sec. IV: 0.6314 and 0.7906 at theta1 = theta2 = pi/4 (these are what the preset is
    # calibrated to, so this checks preset + evaluation together); issue tolerance 5e-4
    assert fte(paper, paper.initial_design, Q, Q) == pytest.approx(0.6314, abs=5e-4)
    assert fte(paper, paper.design("paper-optimum"), Q, Q) == pytest.approx(0.7906, abs=5e-4)


def test_fig7_initial_design_extremes(paper):
    t, f = grid_fte(paper, paper.initial_design)
    # Fig. 7 caption: lowest 0.61 when stretched, highest 0.66 when folded (2 decimals; issue: 0.01)
    i_min = np.unravel_index(np.argmin(f), f.shape)
    i_max = np.unravel_index(np.argmax(f), f.shape)
    assert (t[i_min[0]], t[i_min[1]]) == STRETCHED
    assert (t[i_max[0]], t[i_max[1]]) == FOLDED
    assert f.min() == pytest.approx(0.61, abs=0.01)  # model 0.6139
    assert f.max() == pytest.approx(0.66, abs=0.01)  # model 0.6574 (the text's 0.65 is also within 0.01)


def test_fig8_optimised_design_lowest(paper):
    t, f = grid_fte(paper, paper.design("paper-optimum"))
    i_min = np.unravel_index(np.argmin(f), f.shape)
    assert (t[i_min[0]], t[i_min[1]]) == STRETCHED
    # Fig. 8 caption: lowest 0.76 when stretched; model 0.7599
    assert f.min() == pytest.approx(0.76, abs=0.01)


def test_fig8_optimised_design_highest(paper):
    """Fig. 8 caption: highest 0.83 'when folded'. The model meets 0.01 only for the maximum.

    21 x 21 grid: 0.82008 (gap 0.0099, inside 0.01 by 1e-4); fine grid: 0.82081 (gap 0.0092).
    The maximum is not at the folded corner: under the "paper" preset the tendon loses
    contact with P1 for theta1 < 0.2845 rad (see test_paper_optimum_loses_p1_contact), and
    the model then gives P1 a wrap just below 2 pi. At the folded corner itself the model
    gives 0.8139, 0.0161 below the caption: that claim is met only within 0.017.
    """
    _, f = grid_fte(paper, paper.design("paper-optimum"))
    assert f.max() == pytest.approx(0.83, abs=0.01)  # 0.82008, gap 0.0099
    t1 = np.linspace(0.0, math.pi / 2, 20001)
    fine = evaluate(paper, OPTIMUM, q2(t1, math.pi / 2)).fte
    assert fine.max() == pytest.approx(0.83, abs=0.01)  # 0.82081, gap 0.0092
    # the maximum sits where P1's wrap reaches 0: theta1 = 2 pi - wrap_P1(theta1 = 0)
    onset = TWO_PI - evaluate(paper, OPTIMUM, q2(0.0, math.pi / 2)).wrap[P1]
    assert t1[np.argmax(fine)] == pytest.approx(onset, abs=t1[1])
    corner = fte(paper, OPTIMUM, *FOLDED)
    assert corner == pytest.approx(0.83, abs=0.017)  # 0.8139: gap 0.0161 > 0.01, NOT met at 0.01


@pytest.mark.parametrize("preset", ["paper", "p1-on-axis"])
def test_rp2_redundant_in_paper_optimum(preset):
    """Sec. V-2: RP2 is redundant in the optimised design, i.e. its wrap is ~0.

    RP2's wrap is fixed in frame B (constant over the stroke, any preset). Rounding of
    Appendix B's coordinates (+-0.005 mm) can turn the RP1->RP2 tangent (length L12) by
    DELTA/L12 from each of RP1 and RP2, and the RP2->P2 tangent (length L2P) by DELTA/L2P
    from RP2: an exact zero prints as a wrap below DELTA (2/L12 + 1/L2P) = 0.0019 rad.
    """
    g = paper_gripper(preset)
    e = evaluate(g, g.design("paper-optimum"), stroke_grid(g, 7))
    wrap_rp2 = e.wrap[..., RP2]
    np.testing.assert_allclose(wrap_rp2, wrap_rp2.flat[0], rtol=0, atol=1e-12)  # constant
    arrival, departure = e.arrival[0, 0], e.departure[0, 0]
    l12 = np.linalg.norm(arrival[RP2] - departure[RP2 - 1])
    l2p = np.linalg.norm(arrival[RP2 + 1] - departure[RP2])
    bound = DELTA * (2 / l12 + 1 / l2p)
    assert 0.0 <= wrap_rp2.flat[0] < bound  # model 0.00113 rad
    assert wrap_rp2.flat[0] < 0.01  # the tolerance


def test_paper_optimum_loses_p1_contact(paper):
    """docs/model.md: under "paper", the optimum loses P1 at theta1 = 0 (D = -2.05 mm), against the
    paper's claim (Sec. VI) of contact over the full stroke."""
    e = evaluate(paper, OPTIMUM, q2(0.0, Q))
    assert e.pulley_names == ("P1", "P2")
    assert e.contact[0] == pytest.approx(-2.05, abs=0.005)  # docs/model.md, 2 decimals
    assert not e.in_contact
    # lost contact shows as a wrap just below 2 pi (evaluation docstring)
    assert math.pi < e.wrap[P1] < TWO_PI
    assert evaluate(paper, OPTIMUM, q2(math.pi / 2, Q)).contact[0] > 0


@pytest.mark.parametrize("preset", ["paper", "p1-on-axis"])
def test_p1_wrap_follows_theta1(preset):
    """P1's incoming tangent is fixed in A and its outgoing tangent in B, so wrap_P1 = theta1 + c0
    (mod 2 pi) with c0 the angle between them at theta1 = 0 (closed form, any preset)."""
    g = paper_gripper(preset)
    t = np.linspace(0.0, math.pi / 2, 41)
    e = evaluate(g, g.design("paper-optimum"), q2(t, Q))
    c0 = evaluate(g, g.design("paper-optimum"), q2(0.0, Q)).wrap[P1]
    assert np.max(angular_gap(e.wrap[:, P1], t + c0)) < 1e-12


def test_on_axis_p1_wrap_equals_theta1(on_axis):
    """docs/model.md: with P1 on the axis the paper's optimum keeps P1's contact exactly, its wrap
    equals theta1. Model: wrap - theta1 = 8.7e-5 rad over the stroke, inside the rounding bound
    DELTA (1/L_in + 1/L_out) = 1.07e-3 rad of Appendix B's 0.01 mm coordinates."""
    t = np.linspace(0.0, math.pi / 2, 41)
    e = evaluate(on_axis, on_axis.design("paper-optimum"), q2(t, Q))
    l_in = np.linalg.norm(e.arrival[0, P1] - e.departure[0, P1 - 1])
    l_out = np.linalg.norm(e.arrival[0, P1 + 1] - e.departure[0, P1])
    assert np.max(np.abs(e.wrap[:, P1] - t)) < DELTA * (1 / l_in + 1 / l_out)
    assert np.all(e.contact[:, 0] >= 0)  # contact kept over the whole stroke


def test_on_axis_fte(on_axis):
    # docs/model.md: the paper's optimum at pi/4 is 0.828 under "p1-on-axis" (3 decimals)
    assert fte(on_axis, on_axis.design("paper-optimum"), Q, Q) == pytest.approx(0.828, abs=5e-4)
    # the preset's r_j is fitted to the initial design's 0.6314 (paper Sec. IV)
    assert fte(on_axis, on_axis.initial_design, Q, Q) == pytest.approx(0.6314, abs=5e-4)


# --- against the independent scalar implementation ---------------------------------------------


def _compare_with_reference(ref, gripper, designs, t1, t2):
    e = evaluate(gripper, designs, q2(t1, t2))
    for k in range(designs.shape[0]):
        r = ref.evaluate(gripper, designs[k], (t1[k], t2[k]))
        assert r.valid and e.valid[k]
        # both are double-precision evaluations of the same closed forms: 1e-10 (issue)
        assert abs(e.fte[k] - r.fte) < 1e-10
        assert np.max(angular_gap(e.wrap[k], r.wrap)) < 1e-10
        np.testing.assert_allclose(e.contact[k], r.contact, rtol=0, atol=1e-10)
        np.testing.assert_allclose(e.centres[k], r.centres, rtol=0, atol=1e-10)
        np.testing.assert_allclose(e.arrival[k], r.arrival, rtol=0, atol=1e-10)
        np.testing.assert_allclose(e.departure[k][:-1], r.departure[:-1], rtol=0, atol=1e-10)


@FAST
@given(st.lists(st.tuples(design_st, angle_st, angle_st), min_size=1, max_size=6))
def test_vectorised_matches_scalar_reference(paper_reference, rows):
    designs = np.stack([r[0] for r in rows])
    t1 = np.array([r[1] for r in rows])
    t2 = np.array([r[2] for r in rows])
    _compare_with_reference(paper_reference, G, designs, t1, t2)


@pytest.mark.parametrize("preset", ["paper", "p1-on-axis"])
def test_paper_designs_match_scalar_reference(paper_reference, preset):
    g = paper_gripper(preset)
    t = np.linspace(0.0, math.pi / 2, 5)
    t1, t2 = (a.ravel() for a in np.meshgrid(t, t))
    for design in (g.initial_design, g.design("paper-optimum")):
        _compare_with_reference(paper_reference, g, np.tile(design, (t1.size, 1)), t1, t2)


def test_broadcasting_shapes(paper):
    rng = np.random.default_rng(1)
    designs = rng.uniform(paper.lower, paper.upper, size=(5, 8))
    theta = np.linspace(0.0, math.pi / 2, 3)[:, None]
    e = evaluate(paper, designs, q2(theta, theta))
    assert e.fte.shape == (3, 5)
    assert e.valid.shape == (3, 5)
    assert e.wrap.shape == (3, 5, 6)
    assert e.contact.shape == (3, 5, 2)
    assert e.centres.shape == e.arrival.shape == e.departure.shape == (3, 5, 6, 2)
    assert e.names == ("RP0", "P1", "RP1", "RP2", "P2", "RP3")
    # each entry equals the unbroadcast evaluation
    for i in range(3):
        for j in range(5):
            assert e.fte[i, j] == fte(paper, designs[j], theta[i, 0], theta[i, 0])
    assert evaluate(paper, paper.initial_design, paper.design_q).fte.shape == ()
    assert evaluate(paper, paper.initial_design, q2(np.zeros(4), Q)).fte.shape == (4,)
    # one q for every design, and every design on one grid
    assert evaluate(paper, designs, paper.design_q).fte.shape == (5,)
    assert evaluate(paper, designs[:, None, None, :], stroke_grid(paper, 4)).fte.shape == (5, 4, 4)


# --- properties -----------------------------------------------------------------------------------


@FAST
@given(design_st, angle_st, angle_st)
def test_wraps_in_range_and_last_is_zero(design, t1, t2):
    e = evaluate(G, design, q2(t1, t2))
    assert e.valid
    assert np.all((e.wrap >= 0) & (e.wrap < TWO_PI))
    assert e.wrap[-1] == 0.0  # RP3 is the attachment (route.py, Sec. II-B)
    assert 0 < e.fte <= 1


@FAST
@given(design_st, angle_st, angle_st, angle_st, angle_st)
def test_fte_factorises(design, a, b, c, d):
    """docs/model.md: RP0's and P1's wraps depend on theta1 only, P2's on theta2 only, RP1's and
    RP2's on neither, so FTE(a, b) FTE(c, d) = FTE(a, d) FTE(c, b)."""
    e = evaluate(G, design, q2([a, c, a, c], [b, d, d, b]))
    assert e.fte[0] * e.fte[1] == pytest.approx(e.fte[2] * e.fte[3], rel=1e-12)
    w = e.wrap
    for i, j in ((0, 2), (1, 3)):  # same theta1
        assert np.max(angular_gap(w[i, :2], w[j, :2])) < 1e-10
    for i, j in ((0, 3), (1, 2)):  # same theta2
        assert angular_gap(w[i, 4], w[j, 4]) < 1e-10
    assert np.max(angular_gap(w[:, 2:4], w[0, 2:4])) < 1e-10


@FAST
@given(design_st, angle_st, angle_st, st.floats(-math.pi, math.pi), st.floats(-100, 100), st.floats(-100, 100))
def test_rigid_motion_changes_no_wrap(design, t1, t2, phi, dx, dy):
    centres = element_centres(G, design, q2(t1, t2))
    route = G.route
    arrival, departure, ok = route_path(route, centres)
    assume(bool(ok))
    base = wrap_angle(centres[:-1], arrival[:-1], departure[:-1], route.senses[:-1])
    moved = rotate(phi, centres) + np.array([dx, dy])
    turned = dataclasses.replace(route, entry_angle=route.entry_angle + phi)
    arrival2, departure2, ok2 = route_path(turned, moved)
    assert ok2
    wraps = wrap_angle(moved[:-1], arrival2[:-1], departure2[:-1], route.senses[:-1])
    # rounding on coordinates up to ~200 mm
    assert np.max(angular_gap(wraps, base)) < 1e-9
    np.testing.assert_allclose(arrival2, rotate(phi, arrival) + [dx, dy], rtol=0, atol=1e-9)


def test_element_centres_match_frames(paper_reference, paper):
    t1, t2 = 0.3, 1.1
    got = element_centres(paper, paper.initial_design, q2(t1, t2))
    for k, (name, _, frame, _) in enumerate(paper_reference.route):
        slot = paper_reference.design_slots.get(name)
        local = (0.0, 0.0) if slot is None else paper.initial_design[2 * slot : 2 * slot + 2]
        np.testing.assert_allclose(got[k], paper_reference.frame_point(paper, frame, local, (t1, t2)), atol=1e-12)
    # P1 is the origin of frame B: (p1_x, p1_y); P2 is at (0, L1) in B (docs/model.md)
    p1_x, p1_y = paper.value("theta1.x"), paper.value("theta1.y")
    np.testing.assert_allclose(got[1], [p1_x, p1_y], atol=0)
    np.testing.assert_allclose(got[4], [p1_x - 47.5 * math.sin(t1), p1_y + 47.5 * math.cos(t1)], atol=1e-12)


# --- wrap_angle, contact_distance ---------------------------------------------------------------


def test_wrap_angle_hand_cases():
    c = np.zeros(2)
    # quarter turn from angle 0 to angle pi/2: pi/2 counter-clockwise, 3 pi/2 clockwise (Eq. 8)
    assert wrap_angle(c, [1.0, 0.0], [0.0, 1.0], 1) == pytest.approx(math.pi / 2, abs=1e-15)
    assert wrap_angle(c, [1.0, 0.0], [0.0, 1.0], -1) == pytest.approx(3 * math.pi / 2, abs=1e-15)
    assert wrap_angle(c, [1.0, 0.0], [-1.0, 0.0], 1) == pytest.approx(math.pi, abs=1e-15)
    # no wrap is 0, never 2 pi, in either sense
    assert wrap_angle(c, [1.0, 0.0], [1.0, 0.0], 1) == 0.0
    assert wrap_angle(c, [1.0, 0.0], [1.0, 0.0], -1) == 0.0
    assert wrap_angle(c, [1.0, 0.0], [1.0, -1e-17], 1) < TWO_PI


@FAST
@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi), st.sampled_from([1, -1]))
def test_wrap_angle_matches_eq8_procedure(paper_reference, a, b, sense):
    arrival = [3.0 + 2.0 * math.cos(a), -1.0 + 2.0 * math.sin(a)]
    departure = [3.0 + 2.0 * math.cos(b), -1.0 + 2.0 * math.sin(b)]
    got = wrap_angle(np.array([3.0, -1.0]), arrival, departure, sense)
    assert 0 <= got < TWO_PI
    assert angular_gap(got, paper_reference.wrap((3.0, -1.0), arrival, departure, sense)) < 1e-12


def test_contact_distance_hand_case():
    # |(3,4) - (0,0)| - |(3,4) - (3,0)| = 5 - 4 (closed form)
    assert contact_distance([3.0, 4.0], [0.0, 0.0], [3.0, 0.0]) == pytest.approx(1.0, abs=1e-15)
    assert contact_distance([3.0, 4.0], [3.0, 0.0], [0.0, 0.0]) == pytest.approx(-1.0, abs=1e-15)


# --- bad input -------------------------------------------------------------------------------------


def test_wrong_design_shape_names_designs(paper):
    with pytest.raises(ValueError, match=r"`designs`.*\(\.\.\., 8\)"):
        evaluate(paper, np.zeros((3, 7)), paper.design_q)
    with pytest.raises(ValueError, match="designs"):
        evaluate(paper, 1.0, paper.design_q)
    with pytest.raises(ValueError, match="designs"):
        evaluate(paper, "abc", paper.design_q)


def test_wrong_q_shape_names_q_and_the_joints(paper):
    with pytest.raises(ValueError, match=r"`q` must have shape \(\.\.\., 2\) \(one angle per joint"):
        evaluate(paper, paper.initial_design, Q)
    with pytest.raises(ValueError, match=r"`q`.*\(\.\.\., 2\)"):
        evaluate(paper, paper.initial_design, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="`q`"):
        evaluate(paper, paper.initial_design, "pi/4")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input(paper, bad):
    d = np.array([paper.initial_design, paper.design("paper-optimum")])
    d[1, 3] = bad
    with pytest.raises(ValueError, match="designs"):
        evaluate(paper, d, paper.design_q)
    with pytest.raises(ValueError, match=r"`q` must be finite"):
        evaluate(paper, paper.initial_design, q2(bad, Q))
    with pytest.raises(ValueError, match=r"`q` must be finite"):
        evaluate(paper, paper.initial_design, q2(Q, np.array([0.0, bad])))


def test_degrees_rejected(paper):
    with pytest.raises(ValueError, match=r"`q` must be in radians.*got 45"):
        evaluate(paper, paper.initial_design, q2(45, 0.5))
    with pytest.raises(ValueError, match=r"`q` must be in radians.*got 90"):
        evaluate(paper, paper.initial_design, q2(0.5, np.array([0.0, 90.0])))


def test_shapes_that_do_not_broadcast(paper):
    with pytest.raises(ValueError, match="broadcast"):
        evaluate(paper, np.zeros((5, 8)) + paper.initial_design, q2(np.zeros(3), Q))


def test_no_tangent_rows_are_nan_and_rest_unchanged(paper):
    inside_p1 = paper.initial_design.copy()
    inside_p1[2:4] = 0.0  # RP1 at the centre of P1 (frame B): no tangent P1 -> RP1
    inside_p2 = paper.design("paper-optimum").copy()
    inside_p2[6:8] = [0.0, 1.0]  # RP3 inside P2 (frame C)
    designs = np.stack([paper.initial_design, inside_p1, paper.design("paper-optimum"), inside_p2])
    t1 = np.array([0.1, 0.2, 0.3, 0.4])
    t2 = np.array([1.0, 0.9, 0.8, 0.7])
    e = evaluate(paper, designs, q2(t1, t2))
    np.testing.assert_array_equal(e.valid, [True, False, True, False])
    bad = ~e.valid
    assert np.all(np.isnan(e.fte[bad])) and np.all(np.isnan(e.wrap[bad])) and np.all(np.isnan(e.contact[bad]))
    assert not np.any(e.in_contact[bad])
    good = evaluate(paper, designs[e.valid], q2(t1[e.valid], t2[e.valid]))
    np.testing.assert_array_equal(e.fte[e.valid], good.fte)
    np.testing.assert_array_equal(e.wrap[e.valid], good.wrap)
    np.testing.assert_array_equal(e.contact[e.valid], good.contact)


@FAST
@given(design_st, angle_st, angle_st)
def test_evaluator_normals_agree_with_point_based_eq8(design, t1, t2):
    """evaluate() takes wraps from tangent normals; Eq. 8 on the tangent points must agree."""
    result = evaluate(G, design, q2(t1, t2))
    centres = element_centres(G, design, q2(t1, t2))
    arrival, departure, ok = route_path(G.route, centres)
    assume(bool(ok))
    wraps = wrap_angle(centres[:-1], arrival[:-1], departure[:-1], G.route.senses[:-1])
    assert np.max(angular_gap(result.wrap[:-1], wraps)) < 1e-9  # rounding on mm-scale coordinates
    np.testing.assert_allclose(result.arrival, arrival, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.departure[:-1], departure[:-1], rtol=0, atol=1e-12)


# --- which pair has no tangent ---------------------------------------------------------------------


def test_tendon_path_problems_name_the_pair(paper):
    assert tendon_path_problems(paper) == []  # the initial design at design_q has a path
    inside_p1 = paper.initial_design.copy()
    inside_p1[2:4] = [0.0, 1.0]  # RP1 inside P1 (frame B): P1 -> RP1 needs an inner tangent (CCW -> CW)
    (problem,) = tendon_path_problems(paper, inside_p1)
    assert "route.elements[1] 'P1' to route.elements[2] 'RP1'" in problem
    # r1 + r2 = 7.5 + 1.5 (Appendix A); centres 1 mm apart
    assert "inner tangent" in problem and "r1 + r2 = 9 mm" in problem and "1 mm apart" in problem
    same = paper.initial_design.copy()
    same[4:6] = same[2:4]  # RP2 on RP1: both CW, their centres coincide
    (problem,) = tendon_path_problems(paper, same, paper.design_q)
    assert "'RP1' to route.elements[3] 'RP2'" in problem and "centres coincide" in problem
    # the same designs are invalid in evaluate, and only those pairs are reported
    assert not evaluate(paper, np.stack([inside_p1, same]), paper.design_q).valid.any()
