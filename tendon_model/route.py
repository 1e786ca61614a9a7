"""The tendon route as data: an ordered list of pins and pulleys.

A route is a tuple of :class:`Element` in the order the tendon meets them,
from the actuator side to the attachment. A different route is a different
list, not different code: :func:`tendon_model.evaluate.evaluate` walks any
route, joining consecutive elements by the tangent their wrap senses imply.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Element", "Route", "CCW", "CW", "FRAMES"]

CCW = +1
"""Wrap sense: the element lies on the tendon's left (counter-clockwise)."""
CW = -1
"""Wrap sense: the element lies on the tendon's right (clockwise)."""
FRAMES = ("A", "B", "C")
"""Base frame A, first phalanx B (centre of P1), second phalanx C (centre of P2)."""


@dataclass(frozen=True)
class Element:
    """One pin or pulley on the route.

    Attributes
    ----------
    name : str
        Label used in tables and drawings, e.g. ``"RP0"``.
    kind : {"pin", "pulley"}
        Pins cost capstan friction (Eq. 9), pulleys bushing friction (Eq. 11).
    frame : {"A", "B", "C"}
        The frame the centre is given in.
    radius : float
        Radius in mm.
    sense : {+1, -1}
        Wrap sense seen in frame A, travelling towards the tip (``CCW`` or ``CW``).
    design_slot : int or None
        Index ``k`` such that the centre is ``design[2k:2k+2]``; None for a
        fixed centre (the pulleys, at their frames' origins).
    centre : tuple of float
        Fixed centre in its frame (mm), used when ``design_slot`` is None.
    """

    name: str
    kind: str
    frame: str
    radius: float
    sense: int
    design_slot: int | None = None
    centre: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        if self.kind not in ("pin", "pulley"):
            raise ValueError(f"Element {self.name!r}: `kind` must be 'pin' or 'pulley'; got {self.kind!r}")
        if self.frame not in FRAMES:
            raise ValueError(f"Element {self.name!r}: `frame` must be one of {FRAMES}; got {self.frame!r}")
        if self.sense not in (CCW, CW):
            raise ValueError(f"Element {self.name!r}: `sense` must be +1 or -1; got {self.sense!r}")
        if not self.radius >= 0:
            raise ValueError(f"Element {self.name!r}: `radius` must be >= 0 mm; got {self.radius!r}")


@dataclass(frozen=True)
class Route:
    """An ordered tendon route.

    The tendon enters the first element at ``entry_angle`` (rad, polar angle
    in frame A about that element's centre) and ends at the last element,
    where it is attached: the last element's wrap is 0 by definition, as the
    tendon does not slide there (Sec. II-B: pins beyond the last pulley do not
    affect the efficiency, they only set where the tendon leaves the pulley).
    """

    elements: tuple[Element, ...]
    entry_angle: float = 0.0

    def __post_init__(self):
        if len(self.elements) < 2:
            raise ValueError("a Route needs at least two elements")
        names = [e.name for e in self.elements]
        if len(set(names)) != len(names):
            raise ValueError(f"Route element names must be unique; got {names}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.elements)

    @property
    def radii(self) -> np.ndarray:
        return np.array([e.radius for e in self.elements])

    @property
    def senses(self) -> np.ndarray:
        return np.array([e.sense for e in self.elements], dtype=float)

    @property
    def pulley_indices(self) -> tuple[int, ...]:
        return tuple(i for i, e in enumerate(self.elements) if e.kind == "pulley")

    @property
    def n_design(self) -> int:
        """Length of the design vector: two numbers per movable element."""
        slots = [e.design_slot for e in self.elements if e.design_slot is not None]
        return 2 * (max(slots) + 1) if slots else 0
