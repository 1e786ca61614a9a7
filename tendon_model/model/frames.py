"""Planar frames and rotations (paper Eqs. 1-3), as pure array functions.

Angles are in radians, lengths in mm. Every function broadcasts over leading
dimensions: an angle of shape ``S`` gives rotation matrices of shape
``S + (2, 2)`` and homogeneous transforms of shape ``S + (3, 3)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rotation", "homogeneous", "rotate", "transform_point"]


def rotation(angle):
    """Rotation matrix ``R(angle)``, counter-clockwise, shape ``angle.shape + (2, 2)``."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def homogeneous(angle, origin):
    """Homogeneous transform ``H = [[R(angle), origin], [0, 0, 1]]`` (Eqs. 1-2).

    ``origin`` has shape ``(..., 2)`` and broadcasts against ``angle``.
    Compose frames with ``H_A_C = H_A_B @ H_B_C`` (Eq. 3).
    """
    angle = np.asarray(angle, dtype=float)
    origin = np.asarray(origin, dtype=float)
    shape = np.broadcast_shapes(angle.shape, origin.shape[:-1])
    out = np.zeros(shape + (3, 3))
    out[..., :2, :2] = rotation(angle)
    out[..., :2, 2] = origin
    out[..., 2, 2] = 1.0
    return out


def rotate(angle, vector):
    """Rotate ``vector`` (shape ``(..., 2)``) counter-clockwise by ``angle`` (rad).

    Same as ``rotation(angle) @ vector`` without building the matrices: this is
    the form the hot path uses.
    """
    angle = np.asarray(angle, dtype=float)
    vector = np.asarray(vector, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    x, y = vector[..., 0], vector[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def transform_point(h, point):
    """Apply homogeneous transform(s) ``h`` (``(..., 3, 3)``) to points ``(..., 2)``."""
    h = np.asarray(h, dtype=float)
    point = np.asarray(point, dtype=float)
    return np.einsum("...ij,...j->...i", h[..., :2, :2], point) + h[..., :2, 2]
