"""tendon_model.model.geometry: rotations and homogeneous transforms (paper Eqs. 1-3)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_model.model.geometry import homogeneous, rotate, rotation, transform_point

angles = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)
coords = st.floats(-100.0, 100.0, allow_nan=False)
points = st.tuples(coords, coords)
FAST = settings(max_examples=150, deadline=None)


def test_rotation_quarter_turn_is_counter_clockwise():
    # closed form: R(pi/2) maps x onto y (counter-clockwise, Eq. 1)
    np.testing.assert_allclose(rotation(np.pi / 2) @ [1.0, 0.0], [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(rotation(np.pi / 2) @ [0.0, 1.0], [-1.0, 0.0], atol=1e-15)


def test_rotation_matches_eq1_entries():
    a = 0.3
    # Eq. 1: [[cos, -sin], [sin, cos]]
    expected = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    np.testing.assert_allclose(rotation(a), expected, rtol=0, atol=1e-16)


@FAST
@given(angles, angles)
def test_rotation_is_orthonormal_and_composes(a, b):
    r = rotation(a)
    # closed form: R R^T = I, det R = 1, R(a) R(b) = R(a + b); rounding only
    np.testing.assert_allclose(r @ r.T, np.eye(2), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(rotation(a) @ rotation(b), rotation(a + b), atol=1e-13)


def test_rotation_and_homogeneous_shapes():
    theta = np.zeros((4, 3))
    assert rotation(theta).shape == (4, 3, 2, 2)
    assert homogeneous(theta, np.zeros(2)).shape == (4, 3, 3, 3)
    assert homogeneous(np.zeros(5), np.zeros((5, 2))).shape == (5, 3, 3)
    assert rotate(np.zeros((3, 1)), np.zeros((5, 2))).shape == (3, 5, 2)


@FAST
@given(angles, points)
def test_rotate_equals_matrix_product(a, v):
    # rotate() is documented as rotation(angle) @ vector without the matrix
    np.testing.assert_allclose(rotate(a, v), rotation(a) @ np.array(v), rtol=0, atol=1e-12)


@FAST
@given(angles, points)
def test_homogeneous_layout_eq1(a, origin):
    h = homogeneous(a, origin)
    # Eq. 1: rotation block, translation column, last row (0, 0, 1)
    np.testing.assert_array_equal(h[:2, :2], rotation(a))
    np.testing.assert_array_equal(h[:2, 2], origin)
    np.testing.assert_array_equal(h[2], [0.0, 0.0, 1.0])


@FAST
@given(angles, angles, points, points)
def test_eq3_composition_matches_model_doc_formula(theta1, theta2, p_b, p_c):
    """H_A^C = H_A^B H_B^C (Eq. 3); frame C is rotated by -theta2 (Eq. 2, theta2 clockwise).

    docs/model.md: p_C sits at B + R(theta1) @ ((0, L1) + R(-theta2) @ p_C) in A.
    """
    l1 = 47.5
    h_ab = homogeneous(theta1, p_b)
    h_bc = homogeneous(-theta2, [0.0, l1])
    got = transform_point(h_ab @ h_bc, p_c)
    c1, s1 = math.cos(theta1), math.sin(theta1)
    c2, s2 = math.cos(-theta2), math.sin(-theta2)
    wx, wy = c2 * p_c[0] - s2 * p_c[1], l1 + s2 * p_c[0] + c2 * p_c[1]
    expected = [p_b[0] + c1 * wx - s1 * wy, p_b[1] + s1 * wx + c1 * wy]
    # scale ~150 mm, rounding ~1e-13
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-11)


@FAST
@given(angles, points, points)
def test_transform_point_inverse(a, origin, p):
    h = homogeneous(a, origin)
    back = transform_point(np.linalg.inv(h), transform_point(h, p))
    # closed form: H^-1 H = I; rounding on 100 mm coordinates
    np.testing.assert_allclose(back, p, rtol=0, atol=1e-11)


def test_transform_point_broadcasts():
    h = homogeneous(np.linspace(0, 1, 4), np.zeros(2))
    pts = np.ones((4, 2))
    out = transform_point(h, pts)
    assert out.shape == (4, 2)
    for k in range(4):
        np.testing.assert_allclose(out[k], rotation(np.linspace(0, 1, 4)[k]) @ pts[k], atol=1e-15)


@pytest.mark.parametrize("name", ["paper", "three-phalanx"])
def test_chain_poses_are_eq3_products(name):
    """Every frame of a serial chain is H_A^F = H_A^B H_B^C ... (Eq. 3), each factor a joint's
    origin in its parent and its rotation sense * q (Eq. 2); evaluation.frame_poses gives the same."""
    from tendon_model import paper_gripper, stroke_grid
    from tendon_model.model.geometry import frame_poses

    g = paper_gripper(name)
    q = stroke_grid(g, 3).reshape(-1, g.n_joints)
    poses = frame_poses(g, g.initial_design, q)
    h = {g.base_frame: np.broadcast_to(np.eye(3), (len(q), 3, 3))}
    for k, j in enumerate(g.joints):
        h[j.frame] = h[j.parent] @ homogeneous(j.sense * q[:, k], [j.x, j.y])
        ox, oy, angle = poses[j.frame]
        np.testing.assert_allclose(np.broadcast_to(ox, len(q)), h[j.frame][:, 0, 2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.broadcast_to(oy, len(q)), h[j.frame][:, 1, 2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(rotation(angle), h[j.frame][:, :2, :2], rtol=0, atol=1e-15)
