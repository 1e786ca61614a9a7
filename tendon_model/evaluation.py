"""Tendon path, wrap angles (Eq. 8), contact distances (Sec. III-A1) and FTE.

Shape contract: ``designs`` is ``(..., 8)``; ``theta1`` and ``theta2`` (rad)
broadcast against ``designs.shape[:-1]``. With ``S`` the broadcast shape,
every per-configuration result has shape ``S`` and per-element results
``S + (n_elements,)`` (6 for the paper's route).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .frames import rotate
from .friction import pin_efficiency, pulley_efficiency_from_cos
from .gripper import Gripper
from .route import Route
from .tangents import tangent_normal, tangent_points
from .validation import as_angle, as_designs

__all__ = ["Evaluation", "evaluate", "element_centres", "frame_poses", "wrap_angle", "contact_distance", "route_path"]

TWO_PI = 2 * np.pi


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` returns. Shapes with ``S`` the broadcast shape.

    Attributes
    ----------
    fte : ndarray, S
        Force transmission efficiency of the tendon, NaN where ``valid`` is False.
    wrap : ndarray, S + (6,)
        Wrap angle of each element (rad, in [0, 2 pi)), in route order
        (RP0, P1, RP1, RP2, P2, RP3). The last element is the attachment: 0.
    contact : ndarray, S + (2,)
        Contact distance of each pulley (mm), P1 then P2; positive while the
        tendon touches the pulley.
    valid : ndarray of bool, S
        False where some tangent does not exist (a pin inside or overlapping
        the next circle): ``fte``, ``wrap``, ``contact`` and the points are NaN there.
    names : tuple of str
        Element names in route order.
    centres, arrival, departure : ndarray, S + (6, 2)
        Element centres and the tendon's tangent points in frame A (mm), built
        on first access. The first arrival is the entry point; the last departure is NaN.
    """

    fte: np.ndarray
    wrap: np.ndarray
    contact: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...]
    _inputs: tuple = field(repr=False)  # (gripper, designs, theta1, theta2), for the points

    @property
    def in_contact(self) -> np.ndarray:
        """True where the tendon touches every pulley (all contact distances >= 0)."""
        return np.all(self.contact >= 0, axis=-1) & self.valid

    @cached_property
    def _points(self):
        # built once, on first access to centres / arrival / departure (not on the hot path)
        gripper, designs, theta1, theta2 = self._inputs
        centres, normals, k = _route_geometry(gripper, designs, theta1, theta2)
        shape, n = self.fte.shape, len(centres)

        def stack(points):
            out = np.stack(
                [np.stack([np.broadcast_to(x, shape), np.broadcast_to(y, shape)], axis=-1) for x, y in points], axis=-2
            )
            out[~self.valid] = np.nan
            out.setflags(write=False)  # cached and shared between accesses
            return out

        # normals[i] is the left normal of the tangent into element i (normals[0]: the entry)
        arrival = [(cx - k[i] * normals[i][0], cy - k[i] * normals[i][1]) for i, (cx, cy) in enumerate(centres)]
        departure = [
            (cx - k[i] * normals[i + 1][0], cy - k[i] * normals[i + 1][1])
            for i, (cx, cy) in enumerate(centres[: n - 1])
        ] + [(np.nan, np.nan)]
        return stack(centres), stack(arrival), stack(departure)

    @property
    def centres(self) -> np.ndarray:
        return self._points[0]

    @property
    def arrival(self) -> np.ndarray:
        return self._points[1]

    @property
    def departure(self) -> np.ndarray:
        return self._points[2]


def frame_poses(gripper: Gripper, theta1, theta2) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Origin (frame A, mm, shape ``theta.shape + (2,)``) and rotation (rad) of frames A, B and C.

    Frame B sits at P1's centre ``(p1_x, p1_y)`` rotated by theta1; frame C at ``(0, L1)`` in B,
    rotated by -theta2 from B (Eqs. 1-3). No validation.
    """
    theta1, theta2 = np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float)
    origin_b = np.array([gripper.p1_x, gripper.p1_y])
    origin_c = origin_b + rotate(theta1, np.array([0.0, gripper.phalanx1_length]))
    return {"A": (np.zeros(2), np.zeros(())), "B": (origin_b, theta1), "C": (origin_c, theta1 - theta2)}


def _centre_components(gripper: Gripper, designs: np.ndarray, theta1, theta2):
    """Per element, the centre's (x, y) in frame A as arrays broadcasting to ``S`` (mm).

    Poses from :func:`frame_poses`; cosines are taken on the angle arrays before
    broadcasting against the designs.
    """
    poses = {
        name: (origin[..., 0], origin[..., 1], np.cos(angle), np.sin(angle))
        for name, (origin, angle) in frame_poses(gripper, theta1, theta2).items()
        if name != "A"
    }
    out = []
    for element in gripper.route.elements:
        if element.design_slot is not None:
            lx, ly = designs[..., 2 * element.design_slot], designs[..., 2 * element.design_slot + 1]
        else:
            lx, ly = element.centre
        if element.frame == "A":
            out.append((lx, ly))
        else:
            ox, oy, c, s = poses[element.frame]
            out.append((ox + c * lx - s * ly, oy + s * lx + c * ly))
    return out


def element_centres(gripper: Gripper, designs: np.ndarray, theta1, theta2) -> np.ndarray:
    """Centres of the route's elements in frame A, shape ``S + (n, 2)`` (mm). No validation."""
    theta1, theta2 = np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float)
    shape = np.broadcast_shapes(designs.shape[:-1], theta1.shape, theta2.shape)
    parts = _centre_components(gripper, designs, theta1, theta2)
    return np.stack(
        [np.stack([np.broadcast_to(x, shape), np.broadcast_to(y, shape)], axis=-1) for x, y in parts], axis=-2
    )


def wrap_angle(centre, arrival, departure, sense):
    """Angle the tendon wraps an element, from arrival to departure in its sense (Eq. 8).

    The point-based form of Eq. 8, for callers that hold tangent points; :func:`evaluate`
    gets the same angle from the tangent normals without building points, and the tests
    check the two against each other.

    Parameters
    ----------
    centre, arrival, departure : array_like, shape (..., 2)
        Centre and the tendon's tangent points (mm).
    sense : array_like, shape (...)
        +1 counter-clockwise, -1 clockwise.

    Returns
    -------
    ndarray, shape (...)
        In [0, 2 pi) rad. A tendon that has lost contact shows a wrap just below 2 pi.
    """
    a = np.asarray(arrival) - centre
    d = np.asarray(departure) - centre
    # Angle of d relative to a: atan2(a x d, a . d), one call instead of two.
    cross = a[..., 0] * d[..., 1] - a[..., 1] * d[..., 0]
    dot = a[..., 0] * d[..., 0] + a[..., 1] * d[..., 1]
    wrap = np.mod(np.asarray(sense) * np.arctan2(cross, dot), TWO_PI)
    # mod of a tiny negative number rounds to exactly 2 pi: that is a zero wrap.
    return np.where(wrap >= TWO_PI, 0.0, wrap)


def contact_distance(next_centre, arrival, departure):
    """``|c_next - arrival| - |c_next - departure|`` (mm), positive while in contact (Sec. III-A1)."""
    ea = np.asarray(next_centre) - arrival
    ed = np.asarray(next_centre) - departure
    return np.hypot(ea[..., 0], ea[..., 1]) - np.hypot(ed[..., 0], ed[..., 1])


def route_path(route: Route, centres: np.ndarray):
    """Tangent points of the tendon along ``route`` for centres ``(..., n, 2)`` in frame A.

    Returns ``arrival``, ``departure`` (each ``(..., n, 2)``, NaN where undefined)
    and ``valid`` (``(...)``, False where some tangent does not exist).
    """
    radii = route.radii
    senses = route.senses
    departure_pts, arrival_pts, exists = tangent_points(
        centres[..., :-1, :], radii[:-1], senses[:-1], centres[..., 1:, :], radii[1:], senses[1:]
    )
    entry = centres[..., 0, :] + radii[0] * np.array([np.cos(route.entry_angle), np.sin(route.entry_angle)])
    arrival = np.concatenate([entry[..., None, :], arrival_pts], axis=-2)
    nan_end = np.full(centres.shape[:-2] + (1, 2), np.nan)
    departure = np.concatenate([departure_pts, nan_end], axis=-2)
    return arrival, departure, np.all(exists, axis=-1)


def evaluate(gripper: Gripper, designs, theta1, theta2) -> Evaluation:
    """Evaluate designs at joint angles: FTE, wrap angles, contact distances.

    Parameters
    ----------
    gripper : Gripper
        From :func:`tendon_model.paper_gripper`.
    designs : array_like, shape (..., 8)
        Pin positions (mm), in the order of ``tendon_model.VARIABLES``.
    theta1, theta2 : array_like
        Joint angles (rad), broadcasting against ``designs.shape[:-1]``.

    Returns
    -------
    Evaluation
        ``fte`` (shape S), ``wrap`` (S + (6,)), ``contact`` (S + (2,)), ``valid`` (S).
        The efficiency is ``eta_RP0 eta_P1 eta_RP1 eta_RP2 eta_P2`` (the text's
        reading of Eq. 12; RP3 is the attachment, its wrap is 0).

    Raises
    ------
    ValueError
        Wrong shape, non-finite numbers, or angles outside [-2 pi, 2 pi].
    """
    route = gripper.route
    designs = as_designs(designs, route.n_design)
    theta1 = as_angle(theta1, "theta1")
    theta2 = as_angle(theta2, "theta2")
    try:
        np.broadcast_shapes(designs.shape[:-1], theta1.shape, theta2.shape)
    except ValueError:
        raise ValueError(
            f"`designs` (leading shape {designs.shape[:-1]}), `theta1` {theta1.shape} and "
            f"`theta2` {theta2.shape} must broadcast together"
        ) from None
    return _evaluate(gripper, designs, theta1, theta2)


def _angle(y, x):
    """``arctan2(y, x)`` as ``arctan(y / x)`` plus the quadrant: twice as fast in numpy 2.

    Where ``x = 0`` the quotient is +-inf and arctan gives +-pi/2, as arctan2 does; where
    ``y = +-0`` and ``x < 0`` the result is +-pi, which is the same wrap.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.arctan(y / x) + np.copysign(np.pi, y) * (x < 0)


CHUNK = 16_384
"""Configurations per block in :func:`_evaluate`: blocks this size keep every temporary
array in cache, which is ~20 % faster than one call on 250,000 configurations."""


def _route_geometry(gripper: Gripper, designs, theta1, theta2):
    """Centres (per element (x, y)), tangent normals (entry first) and signed radii."""
    route = gripper.route
    centres = _centre_components(gripper, designs, theta1, theta2)
    senses = route.senses
    k = senses * route.radii
    normals = [(-senses[0] * np.cos(route.entry_angle), -senses[0] * np.sin(route.entry_angle))]
    for i in range(len(centres) - 1):
        (x1, y1), (x2, y2) = centres[i], centres[i + 1]
        normals.append(tangent_normal(x2 - x1, y2 - y1, k[i + 1] - k[i]))
    return centres, normals, k


def _evaluate(gripper: Gripper, designs, theta1, theta2) -> Evaluation:
    """Validated inputs -> Evaluation, in blocks of about ``CHUNK`` configurations along axis 0."""
    shape = np.broadcast_shapes(designs.shape[:-1], np.shape(theta1), np.shape(theta2))
    per_row = int(np.prod(shape[1:], dtype=np.int64)) if shape else 1
    rows = max(1, CHUNK // max(per_row, 1))
    if not shape or shape[0] <= rows:
        fte, wrap, contact = _evaluate_block(gripper, designs, theta1, theta2, shape)
    else:
        ndim = len(shape)

        def block(a, lo, hi, trailing=0):
            # slice arrays that run along the broadcast's first axis; others broadcast as they are
            a = np.asarray(a)
            aligned = a.ndim - trailing
            return a[lo:hi] if aligned == ndim and a.shape[0] > 1 else a

        parts = [
            _evaluate_block(
                gripper,
                block(designs, lo, lo + rows, 1),
                block(theta1, lo, lo + rows),
                block(theta2, lo, lo + rows),
                (min(rows, shape[0] - lo), *shape[1:]),
            )
            for lo in range(0, shape[0], rows)
        ]
        fte, wrap, contact = (np.concatenate(p, axis=0) for p in zip(*parts, strict=True))
    valid = np.isfinite(fte)
    if not valid.all():
        wrap[~valid] = np.nan
        contact[~valid] = np.nan
    return Evaluation(
        fte=fte,
        wrap=wrap,
        contact=contact,
        valid=valid,
        names=gripper.route.names,
        _inputs=(gripper, designs, theta1, theta2),
    )


def _evaluate_block(gripper: Gripper, designs, theta1, theta2, shape):
    """The hot path. Works on (x, y) components and tangent normals, never on stacked points.

    With ``n_in`` and ``n_out`` the left normals of the tangents into and out of an element,
    the tangent points are ``c - s r n``, so the wrap (Eq. 8) is the angle from ``n_in`` to
    ``n_out`` in the element's sense, and ``cos(theta_t) = cos(pi - wrap) = -n_in . n_out``.
    Returns ``fte``, ``wrap``, ``contact`` of shapes ``shape``, ``shape + (n,)``, ``shape + (pulleys,)``.
    """
    route = gripper.route
    senses = route.senses
    centres, normals, k = _route_geometry(gripper, designs, theta1, theta2)
    n = len(centres)
    wraps, cos_t = [], []
    for i in range(n - 1):
        (ax, ay), (bx, by) = normals[i], normals[i + 1]
        cross, dot = ax * by - ay * bx, ax * bx + ay * by
        signed = senses[i] * _angle(cross, dot)  # in [-pi, pi]
        wraps.append(signed + TWO_PI * (signed < 0))  # into [0, 2 pi], cheaper than np.mod
        cos_t.append(-dot)
    pulleys = route.pulley_indices
    fte = pin_efficiency(sum(wraps[i] for i in range(n - 1) if i not in pulleys), gripper.mu_pin)
    contact = np.empty(shape + (len(pulleys),))
    for j, i in enumerate(pulleys):
        fte = fte * pulley_efficiency_from_cos(cos_t[i], gripper.alpha)
        (cx, cy), (nx, ny) = centres[i], centres[i + 1]
        ax, ay = cx - k[i] * normals[i][0], cy - k[i] * normals[i][1]
        dx, dy = cx - k[i] * normals[i + 1][0], cy - k[i] * normals[i + 1][1]
        ex, ey, fx, fy = nx - ax, ny - ay, nx - dx, ny - dy
        contact[..., j] = np.sqrt(ex * ex + ey * ey) - np.sqrt(fx * fx + fy * fy)
    fte = np.broadcast_to(fte, shape).copy()
    # the last element is the attachment: no wrap
    wrap = np.stack([np.broadcast_to(w, shape) for w in wraps] + [np.zeros(shape)], axis=-1)
    # -1e-17 + 2 pi rounds to exactly 2 pi: that is a zero wrap.
    wrap[wrap >= TWO_PI] = 0.0
    return fte, wrap, contact
