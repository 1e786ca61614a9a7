"""Tangent lines between circles, by one signed-radius construction.

The paper lists four kinds of tangent (Sec. II-A1, Eqs. 4-7): inner tangents
between two circles, outer tangents between circles of different and of equal
radius, and the tangent from a point to a circle. All four are one
construction here. A tendon that travels from circle 1 to circle 2 and wraps
circle *i* with sense ``s_i`` (+1 counter-clockwise: the circle lies on the
tendon's left; -1 clockwise: on its right) leaves circle 1 at

    t1 = c1 - s1 * r1 * n,     arrives on circle 2 at  t2 = c2 - s2 * r2 * n,

where ``n`` is the unit normal to the left of the travel direction. ``n`` is
fixed by ``(c2 - c1) . n = s2 r2 - s1 r1``. Equal senses give an outer
tangent (Eq. 7, or the perpendicular construction for equal radii), opposite
senses an inner (crossed) tangent (Eq. 4), and a radius of 0 a point.
"""

from __future__ import annotations

import numpy as np

__all__ = ["tangent_points", "tangent_normal", "TOUCH_TOLERANCE"]

TOUCH_TOLERANCE = 1e-12
"""How far ``1 - (offset / distance)^2`` may fall below 0 from rounding and still count as touching."""


def tangent_normal(dx, dy, offset):
    """Unit left normal ``n`` of the directed tangent, from the centre offset ``(dx, dy) = c2 - c1``.

    ``offset = s2 r2 - s1 r1`` (mm). Solves ``(dx, dy) . n = offset`` with the travel direction
    pointing from circle 1 towards circle 2. Returns ``(nx, ny)``, NaN where no tangent exists
    (``|offset| > |c2 - c1|``) or the centres coincide. Works on components so that the hot path
    avoids stacking arrays.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        # sqrt of the sum of squares: ~10x faster than np.hypot, and no overflow at mm scales
        inv = 1.0 / np.sqrt(dx * dx + dy * dy)
        cos_part = offset * inv
        # Touching circles (|offset| = distance) round either way: within TOUCH_TOLERANCE they
        # have the one tangent through the contact point; beyond it, sqrt(-1) gives NaN.
        # (maximum keeps NaN; subtracting the bool is cheaper than np.where on the hot path)
        q = 1.0 - cos_part * cos_part
        sin_part = np.sqrt(np.maximum(q, 0.0) - (q < -TOUCH_TOLERANCE))
        ex, ey = dx * inv, dy * inv
    # n = cos_part * e + sin_part * rot90(e), rot90(e) = (-ey, ex)
    return cos_part * ex - sin_part * ey, cos_part * ey + sin_part * ex


def tangent_points(centre1, radius1, sense1, centre2, radius2, sense2):
    """Tangent points of the directed tangent from circle 1 to circle 2.

    Parameters
    ----------
    centre1, centre2 : array_like, shape (..., 2)
        Circle centres (mm).
    radius1, radius2 : array_like, shape (...)
        Radii (mm), >= 0; 0 is a point.
    sense1, sense2 : array_like, shape (...)
        Wrap sense of each circle: +1 counter-clockwise, -1 clockwise.

    Returns
    -------
    departure : ndarray, shape (..., 2)
        Where the tendon leaves circle 1.
    arrival : ndarray, shape (..., 2)
        Where it arrives on circle 2.
    exists : ndarray of bool, shape (...)
        False where no such tangent exists (one circle inside or overlapping
        the other, for the sense pair asked); the points are NaN there.
    """
    c1 = np.asarray(centre1, dtype=float)
    c2 = np.asarray(centre2, dtype=float)
    k1 = np.asarray(sense1) * np.asarray(radius1, dtype=float)
    k2 = np.asarray(sense2) * np.asarray(radius2, dtype=float)
    nx, ny = tangent_normal(c2[..., 0] - c1[..., 0], c2[..., 1] - c1[..., 1], k2 - k1)
    normal = np.stack([nx, ny], axis=-1)
    exists = np.isfinite(nx) & np.isfinite(ny)
    departure = c1 - k1[..., None] * normal
    arrival = c2 - k2[..., None] * normal
    return departure, arrival, exists
