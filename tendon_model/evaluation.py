"""Tendon path, wrap angles (Eq. 8), contact distances (Sec. III-A1) and FTE.

Shape contract: ``designs`` is ``(..., 8)``; ``theta1`` and ``theta2`` (rad)
broadcast against ``designs.shape[:-1]``. With ``S`` the broadcast shape,
every per-configuration result has shape ``S`` and per-element results
``S + (n_elements,)`` (6 for the paper's route).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .friction import pin_efficiency, pulley_efficiency
from .frames import rotate
from .gripper import Gripper
from .route import Route
from .tangents import tangent_points
from .validation import as_angle, as_designs

__all__ = ["Evaluation", "evaluate", "element_centres", "wrap_angle", "contact_distance", "route_path"]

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
        the next circle): ``fte``, ``wrap``, ``contact`` are NaN there.
    centres, arrival, departure : ndarray, S + (6, 2)
        Element centres and the tendon's tangent points in frame A (mm). The
        first arrival is the entry point; the last departure is NaN.
    names : tuple of str
        Element names in route order.
    """

    fte: np.ndarray
    wrap: np.ndarray
    contact: np.ndarray
    valid: np.ndarray
    centres: np.ndarray
    arrival: np.ndarray
    departure: np.ndarray
    names: tuple[str, ...]

    @property
    def in_contact(self) -> np.ndarray:
        """True where the tendon touches every pulley (all contact distances >= 0)."""
        return np.all(self.contact >= 0, axis=-1) & self.valid


def element_centres(gripper: Gripper, designs: np.ndarray, theta1, theta2) -> np.ndarray:
    """Centres of the route's elements in frame A, shape ``S + (n, 2)`` (mm). No validation.

    Frame B sits at P1's centre ``(p1_x, p1_y)`` rotated by theta1; frame C at
    ``(0, L1)`` in B rotated by -theta2 (Eqs. 1-3).
    """
    theta1 = np.asarray(theta1, dtype=float)
    theta2 = np.asarray(theta2, dtype=float)
    shape = np.broadcast_shapes(designs.shape[:-1], theta1.shape, theta2.shape)
    t1 = np.broadcast_to(theta1, shape)
    tc = np.broadcast_to(theta1 - theta2, shape)
    origin_b = np.array([gripper.p1_x, gripper.p1_y])
    origin_c = origin_b + rotate(t1, np.array([0.0, gripper.phalanx1_length]))
    out = []
    for element in gripper.route.elements:
        local = (designs[..., 2 * element.design_slot: 2 * element.design_slot + 2]
                 if element.design_slot is not None else np.asarray(element.centre, dtype=float))
        if element.frame == "A":
            point = np.broadcast_to(local, shape + (2,))
        elif element.frame == "B":
            point = origin_b + rotate(t1, local)
        else:
            point = origin_c + rotate(tc, local)
        out.append(np.broadcast_to(point, shape + (2,)))
    return np.stack(out, axis=-2)


def wrap_angle(centre, arrival, departure, sense):
    """Angle the tendon wraps an element, from arrival to departure in its sense (Eq. 8).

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


def _evaluate(gripper: Gripper, designs, theta1, theta2) -> Evaluation:
    route = gripper.route
    centres = element_centres(gripper, designs, theta1, theta2)
    arrival, departure, valid = route_path(route, centres)
    n = len(route.elements)
    wrap = np.empty(centres.shape[:-1])
    wrap[..., :-1] = wrap_angle(centres[..., :-1, :], arrival[..., :-1, :], departure[..., :-1, :],
                                route.senses[:-1])
    wrap[..., -1] = 0.0
    wrap[~valid] = np.nan
    pulleys = np.array(route.pulley_indices)
    contact = contact_distance(centres[..., pulleys + 1, :], arrival[..., pulleys, :], departure[..., pulleys, :])
    contact[~valid] = np.nan
    is_pulley = np.zeros(n, dtype=bool)
    is_pulley[pulleys] = True
    pins = np.flatnonzero(~is_pulley)
    # Product of pin factors = exp(-mu * sum of pin wraps): one exp per configuration.
    fte = pin_efficiency(wrap[..., pins].sum(axis=-1), gripper.mu_pin)
    for i in pulleys:
        fte = fte * pulley_efficiency(wrap[..., i], gripper.alpha)
    return Evaluation(fte=fte, wrap=wrap, contact=contact, valid=valid, centres=centres,
                      arrival=arrival, departure=departure, names=route.names)
