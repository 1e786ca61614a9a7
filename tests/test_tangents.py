"""tendon_model.model.geometry: the signed-radius construction against the paper's Eqs. 4-7.

The paper's closed forms live in conftest.py (``paper_reference``): Eq. 4
(inner crossing point), Eq. 7 (outer external centre), Eqs. 5-6 with the typo
corrected (docs/model.md), the perpendicular construction for equal radii, and
the tangent from a point. Sense convention (geometry.py docstring): +1 CCW, the
circle on the tendon's left; -1 CW, on its right.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tendon_model.model.geometry import tangent_points

FAST = settings(max_examples=200, deadline=None)
SENSE_PAIRS = [(+1, +1), (-1, -1), (+1, -1), (-1, +1)]
IDS = ["CCW-CCW outer", "CW-CW outer", "CCW-CW inner", "CW-CCW inner"]
# Coordinates are O(100) mm: rounding in either construction is O(1e-13) mm.
ATOL = 1e-9


def tp(c1, r1, s1, c2, r2, s2):
    d, a, ok = tangent_points(np.array(c1, float), r1, s1, np.array(c2, float), r2, s2)
    return d, a, bool(ok)


# --- hand cases ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("s1", "s2", "dep", "arr"),
    [
        # both CCW, travel +x, circles on the left (above): y = -1 (closed form)
        (+1, +1, (0.0, -1.0), (4.0, -1.0)),
        # both CW, circles on the right (below the tendon): y = +1
        (-1, -1, (0.0, 1.0), (4.0, 1.0)),
        # CCW then CW: inner tangent through P = (2, 0) (Eq. 4); from P at distance 2 the
        # tangent points on a unit circle are at +-60 deg from the centre line: (1/2, +-sqrt(3)/2)
        (+1, -1, (0.5, -math.sqrt(3) / 2), (3.5, math.sqrt(3) / 2)),
        (-1, +1, (0.5, math.sqrt(3) / 2), (3.5, -math.sqrt(3) / 2)),
    ],
    ids=IDS,
)
def test_two_unit_circles(s1, s2, dep, arr):
    d, a, ok = tp((0, 0), 1.0, s1, (4, 0), 1.0, s2)
    assert ok
    np.testing.assert_allclose(d, dep, atol=1e-15)
    np.testing.assert_allclose(a, arr, atol=1e-15)


def test_point_to_circle_hand_case():
    # From the origin to a unit circle at (2, 0): tangent length sqrt(3); the tangent point
    # is at 60 deg from the centre line seen from the circle's centre: (2 - 1/2, -+sqrt(3)/2).
    d, a, ok = tp((0, 0), 0.0, +1, (2, 0), 1.0, +1)  # CCW: circle on the left, tendon below it
    assert ok
    np.testing.assert_allclose(d, (0.0, 0.0), atol=0)
    np.testing.assert_allclose(a, (1.5, -math.sqrt(3) / 2), atol=1e-15)
    d, a, ok = tp((0, 0), 0.0, +1, (2, 0), 1.0, -1)
    np.testing.assert_allclose(a, (1.5, math.sqrt(3) / 2), atol=1e-15)


@pytest.mark.parametrize(("s1", "s2"), SENSE_PAIRS, ids=IDS)
def test_no_tangent_gives_nan_and_false(s1, s2):
    # Concentric circles: no common tangent of any kind.
    d, a, ok = tp((1, 1), 2.0, s1, (1, 1), 1.0, s2)
    assert not ok
    assert np.all(np.isnan(d)) and np.all(np.isnan(a))


def test_existence_by_kind():
    # Overlapping circles (d = 2 < r1 + r2 = 3): no inner tangent, outer tangents exist.
    assert not tp((0, 0), 2.0, +1, (2, 0), 1.0, -1)[2]
    assert tp((0, 0), 2.0, +1, (2, 0), 1.0, +1)[2]
    # Circle 2 inside circle 1 (d = 0.5 < r1 - r2 = 1): no outer tangent either.
    assert not tp((0, 0), 2.0, +1, (0.5, 0), 1.0, +1)[2]
    # A point inside a circle: no tangent.
    assert not tp((0, 0), 0.0, +1, (0.5, 0), 1.0, +1)[2]


def test_batch_shapes_and_mixed_validity():
    c1 = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    c2 = np.array([[4.0, 0.0], [4.0, 0.0], [1.0, 1.0]])
    d, a, ok = tangent_points(c1, [1.0, 1.0, 2.0], [1, -1, 1], c2, [1.0, 1.0, 1.0], [1, -1, 1])
    assert d.shape == a.shape == (3, 2) and ok.shape == (3,)
    np.testing.assert_array_equal(ok, [True, True, False])
    np.testing.assert_allclose(d[0], (0.0, -1.0), atol=1e-15)  # hand case above
    np.testing.assert_allclose(d[1], (0.0, 1.0), atol=1e-15)


# --- against the paper's closed forms --------------------------------------------------


@st.composite
def circle_pairs(draw, equal_radii=False, point=None):
    """Two circles with a margin of at least 0.05 mm from tangency for every sense pair."""
    x1, y1 = draw(st.floats(-50, 50)), draw(st.floats(-50, 50))
    r1 = draw(st.floats(0.1, 10.0))
    r2 = r1 if equal_radii else draw(st.floats(0.1, 10.0))
    if point == 1:
        r1 = 0.0
    elif point == 2:
        r2 = 0.0
    angle = draw(st.floats(-math.pi, math.pi))
    distance = r1 + r2 + draw(st.floats(0.05, 60.0))
    c2 = (x1 + distance * math.cos(angle), y1 + distance * math.sin(angle))
    return (x1, y1), r1, c2, r2


def _near_one_of(point, candidates):
    return min(math.dist(point, c) for c in candidates) < ATOL


def _check_against_paper(ref, c1, r1, c2, r2, s1, s2):
    d, a, ok = tp(c1, r1, s1, c2, r2, s2)
    assert ok
    ones, twos = ref.candidates(c1, r1, c2, r2, inner=(s1 != s2))
    assert len(ones) >= 1 and len(twos) >= 1
    # one of the paper's solutions (Eqs. 4-7), and exactly the one the senses select
    assert _near_one_of(d, ones)
    assert _near_one_of(a, twos)
    t1, t2 = ref.tangent(c1, r1, s1, c2, r2, s2)
    np.testing.assert_allclose(d, t1, rtol=0, atol=ATOL)
    np.testing.assert_allclose(a, t2, rtol=0, atol=ATOL)


@FAST
@given(circle_pairs(), st.sampled_from(SENSE_PAIRS))
def test_matches_paper_eqs_4_to_7(paper_reference, pair, senses):
    c1, r1, c2, r2 = pair
    assume(abs(r1 - r2) > 1e-3)  # Eq. 7's external centre is finite; equal radii below
    _check_against_paper(paper_reference, c1, r1, c2, r2, *senses)


@FAST
@given(circle_pairs(equal_radii=True), st.sampled_from(SENSE_PAIRS))
def test_matches_paper_equal_radii(paper_reference, pair, senses):
    _check_against_paper(paper_reference, *pair[:2], *pair[2:], *senses)


@FAST
@given(st.sampled_from([1, 2]).flatmap(lambda k: circle_pairs(point=k)), st.sampled_from(SENSE_PAIRS))
def test_matches_paper_point_to_circle(paper_reference, pair, senses):
    _check_against_paper(paper_reference, *pair[:2], *pair[2:], *senses)


def test_paper_reference_needs_the_typo_correction(paper_reference):
    """Eq. 6 as printed (r_1^2 in front of (x_p - x_2)) puts the points off circle 2; corrected, on it.

    A check of the reference itself (docs/model.md: the squared radius is that of the
    circle the points lie on).
    """
    c1, r1, c2, r2 = (0.0, 0.0), 3.0, (10.0, 2.0), 1.0
    p = paper_reference.inner_point(c1, r1, c2, r2)
    dx, dy = p[0] - c2[0], p[1] - c2[1]
    q = dx * dx + dy * dy
    root = math.sqrt(q - r2 * r2)
    printed = ((r1 * r1 * dx + r2 * dy * root) / q + c2[0], (r1 * r1 * dy - r2 * dx * root) / q + c2[1])
    assert abs(math.dist(printed, c2) - r2) > 0.1
    for t in paper_reference.points_from(p, c2, r2):
        assert math.dist(t, c2) == pytest.approx(r2, abs=1e-12)


# --- geometric properties ---------------------------------------------------------------


@FAST
@given(circle_pairs(), st.sampled_from(SENSE_PAIRS))
def test_points_on_circles_and_segment_perpendicular_to_radii(pair, senses):
    c1, r1, c2, r2 = pair
    s1, s2 = senses
    d, a, ok = tp(c1, r1, s1, c2, r2, s2)
    assert ok
    # |t - c| = r (definition of a tangent point); rounding on O(100) mm
    assert math.dist(d, c1) == pytest.approx(r1, abs=ATOL)
    assert math.dist(a, c2) == pytest.approx(r2, abs=ATOL)
    u = np.subtract(a, d)
    u = u / np.linalg.norm(u)
    # tangent line perpendicular to both radii
    assert abs(u @ np.subtract(d, c1)) < ATOL
    assert abs(u @ np.subtract(a, c2)) < ATOL
    # sense: cross(u, c - t) = +r on the left (CCW), -r on the right (CW)
    cross1 = u[0] * (c1[1] - d[1]) - u[1] * (c1[0] - d[0])
    cross2 = u[0] * (c2[1] - a[1]) - u[1] * (c2[0] - a[0])
    assert cross1 == pytest.approx(s1 * r1, abs=ATOL)
    assert cross2 == pytest.approx(s2 * r2, abs=ATOL)


def test_touching_circles_exact_distance_have_inner_tangent():
    # |(5.4, 7.2)| = 9 = 7.5 + 1.5 with no rounding: the common tangent at the contact point (4.5, 6)
    d, a, ok = tp((0.0, 0.0), 7.5, +1, (5.4, 7.2), 1.5, -1)
    assert ok
    np.testing.assert_allclose(d, (4.5, 6.0), atol=1e-12)
    np.testing.assert_allclose(a, (4.5, 6.0), atol=1e-12)


def test_touching_circles_rounded_distance_have_inner_tangent():
    # c2 = c1 + 9 (cos a, sin a) for a random a (numpy default_rng(0)); the computed distance is
    # 9 - 3.6e-15: the circles touch to within rounding, so the tangent at the contact point exists
    c1 = (4.362499146542284, 43.50724237877682)
    c2 = (1.4481565446158924, 52.022323540961764)
    assert math.dist(c1, c2) == pytest.approx(9.0, abs=1e-14)
    d, a, ok = tp(c1, 7.5, +1, c2, 1.5, -1)
    assert ok
    assert math.dist(d, a) < 1e-6  # both at the contact point
