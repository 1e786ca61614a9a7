"""The tendon route as data: an ordered list of pins and pulleys.

A route is a tuple of :class:`Element` in the order the tendon meets them,
from the actuator side to the attachment. A different route is a different
list, not different code: :func:`tendon_model.evaluate` walks any route,
joining consecutive elements by the tangent their wrap senses imply.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Element", "Route", "CCW", "CW", "KINDS", "ELEMENT_PARAMETERS"]

CCW = +1
"""Wrap sense: the element lies on the tendon's left (counter-clockwise)."""
CW = -1
"""Wrap sense: the element lies on the tendon's right (clockwise)."""
KINDS = ("pin", "pulley")

ELEMENT_PARAMETERS = {
    "pin": ("x", "y", "radius", "mu"),
    "pulley": ("x", "y", "radius", "journal_radius", "mu_bushing"),
}
"""The numeric parameters of each kind of element (``<element>.<parameter>`` in a design space)."""


@dataclass(frozen=True)
class Element:
    """One pin or pulley on the route.

    Attributes
    ----------
    name : str
        Label used in tables and drawings, e.g. ``"RP0"``.
    kind : {"pin", "pulley"}
        Pins cost capstan friction (Eq. 9), pulleys bushing friction (Eqs. 10-11).
    frame : str
        The frame the centre is given in: the gripper's base frame or a joint's frame.
    x, y : float
        Centre in that frame (mm).
    radius : float
        Radius (mm), >= 0.
    sense : {+1, -1}
        Wrap sense seen in the base frame, travelling towards the tip (``CCW`` or ``CW``).
    mu : float
        Pins: tendon-pin friction coefficient (Eq. 9). Unused for pulleys.
    journal_radius, mu_bushing : float
        Pulleys: the bushing's journal radius r_j (mm) and friction coefficient, so that
        ``alpha = radius / (journal_radius * mu_bushing)`` (under Eq. 10). Unused for pins.
    """

    name: str
    kind: str
    frame: str
    x: float
    y: float
    radius: float
    sense: int
    mu: float = 0.0
    journal_radius: float = 0.0
    mu_bushing: float = 0.0

    def __post_init__(self):
        problems = element_problems(self.kind, self.sense, {p: getattr(self, p) for p in self.parameters})
        if problems:
            raise ValueError(f"Element {self.name!r}: `{problems[0][0]}` {problems[0][1]}")

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of this element's numeric parameters."""
        return ELEMENT_PARAMETERS.get(self.kind, ())

    @property
    def alpha(self) -> float:
        """Bushing parameter ``alpha = r_P / (r_j mu_bushing)`` (pulleys; under Eq. 10)."""
        return self.radius / (self.journal_radius * self.mu_bushing)

    def to_dict(self) -> dict:
        out = {"name": self.name, "kind": self.kind, "frame": self.frame, "sense": "ccw" if self.sense > 0 else "cw"}
        out.update({p: float(getattr(self, p)) for p in self.parameters})
        return out


def element_problems(kind, sense, values: dict) -> list[tuple[str, str]]:
    """What is wrong with an element's fields, as ``(field, message)`` pairs, or ``[]``."""
    if kind not in KINDS:
        return [("kind", f"must be 'pin' or 'pulley'; got {kind!r}")]
    out = []
    if sense not in (CCW, CW):
        out.append(("sense", f"must be +1 (ccw) or -1 (cw); got {sense!r}"))
    for name in ELEMENT_PARAMETERS[kind]:
        value = values.get(name)
        if not isinstance(value, int | float) or isinstance(value, bool) or not np.isfinite(value):
            out.append((name, f"must be a finite number; got {value!r}"))
    if out:
        return out
    radius = values["radius"]
    if kind == "pin":
        if not radius >= 0:
            out.append(("radius", f"must be >= 0 mm; got {radius!r}"))
        if not values["mu"] >= 0:
            out.append(("mu", f"must be >= 0; got {values['mu']!r}"))
        return out
    if not radius > 0:
        out.append(("radius", f"must be > 0 mm for a pulley; got {radius!r}"))
    if not values["journal_radius"] > 0:
        out.append(("journal_radius", f"must be > 0 mm; got {values['journal_radius']!r}"))
    if not values["mu_bushing"] > 0:
        out.append(("mu_bushing", f"must be > 0; got {values['mu_bushing']!r}"))
    if not out:
        alpha = radius / (values["journal_radius"] * values["mu_bushing"])
        if not alpha > 1:
            out.append(("radius", f"gives alpha = radius / (journal_radius * mu_bushing) = {alpha:g}; must be > 1"))
    return out


@dataclass(frozen=True)
class Route:
    """An ordered tendon route.

    The tendon enters the first element at ``entry_angle`` (rad, polar angle
    in the base frame about that element's centre) and ends at the last element,
    where it is attached: the last element's wrap is 0 by definition, as the
    tendon does not slide there (Sec. II-B: pins beyond the last pulley do not
    affect the efficiency, they only set where the tendon leaves the pulley).
    """

    elements: tuple[Element, ...]
    entry_angle: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "elements", tuple(self.elements))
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
    def pulley_names(self) -> tuple[str, ...]:
        return tuple(self.elements[i].name for i in self.pulley_indices)

    def element(self, name: str) -> Element:
        for e in self.elements:
            if e.name == name:
                return e
        raise KeyError(name)
