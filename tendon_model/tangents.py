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

__all__ = ["tangent_points"]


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
    delta = c2 - c1
    distance = np.hypot(delta[..., 0], delta[..., 1])
    offset = np.asarray(sense2) * np.asarray(radius2) - np.asarray(sense1) * np.asarray(radius1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_part = offset / distance
        sin_part = np.sqrt(1.0 - cos_part * cos_part)
        exists = np.isfinite(sin_part) & (distance > 0)
        ex = delta[..., 0] / distance
        ey = delta[..., 1] / distance
    # n = cos_part * e + sin_part * rot90(e); rot90(e) = (-ey, ex)
    nx = cos_part * ex - sin_part * ey
    ny = cos_part * ey + sin_part * ex
    normal = np.stack([nx, ny], axis=-1)
    k1 = (np.asarray(sense1) * np.asarray(radius1))[..., None]
    k2 = (np.asarray(sense2) * np.asarray(radius2))[..., None]
    departure = c1 - k1 * normal
    arrival = c2 - k2 * normal
    nan = ~exists[..., None]
    departure = np.where(nan, np.nan, departure)
    arrival = np.where(nan, np.nan, arrival)
    return departure, arrival, exists
