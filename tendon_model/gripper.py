"""The paper's gripper: parameters, bounds, designs and the two presets.

All lengths in mm, angles in rad. Appendix A of the paper gives the geometry,
Sec. III-B the bounds, Appendix B the initial and the optimised designs;
``model-notes.md`` the topology and the two parameters the paper leaves out
(P1's y in frame A and the bushing journal radius r_j), which the ``paper``
presets take from :func:`tendon_model.calibration.calibrate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .friction import bushing_alpha
from .route import CCW, CW, Element, Route

__all__ = [
    "Gripper",
    "paper_gripper",
    "paper_route",
    "PRESETS",
    "VARIABLES",
    "STROKE",
    "STROKE_GRID_POINTS",
    "stroke_grid",
]

VARIABLES = ("x_RP0", "y_RP0", "x_RP1", "y_RP1", "x_RP2", "y_RP2", "x_RP3", "y_RP3")
"""Design variables in order (mm): RP0 in frame A, RP1 and RP2 in B, RP3 in C."""

STROKE = (0.0, np.pi / 2)
"""Range of both joint angles (rad); theta1 = pi/2, theta2 = 0 is the stretched finger."""

STROKE_GRID_POINTS = 21
"""Samples per joint when a result is summarised over the stroke (a 21 x 21 grid)."""


def stroke_grid(n: int = STROKE_GRID_POINTS):
    """Joint angles covering the stroke: ``theta1`` of shape (n, 1) and ``theta2`` (1, n), rad."""
    t = np.linspace(*STROKE, n)
    return t[:, None], t[None, :]


# Calibrated by `tendon calibrate` (least squares on the paper's two published
# efficiencies, 0.6314 and 0.7906); tests check that calibration reproduces them.
CALIBRATED_P1_Y = -6.86677027
CALIBRATED_JOURNAL_RADIUS = 2.81390712
# 'p1-on-axis': P1 held at y = 0, r_j fitted to the initial design's 0.6314 alone.
ON_AXIS_JOURNAL_RADIUS = 2.94369143


def _frozen(values) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


def paper_route(pulley_radius: float = 7.5, pin_radius: float = 1.5) -> Route:
    """The route of the paper's third tendon: entry -> RP0 -> P1 -> RP1 -> RP2 -> P2 -> RP3.

    Wrap senses from ``model-notes.md``: the tendon runs on the palm side of
    both pulleys and the pins hold it against bow-stringing.
    """
    return Route(
        (
            Element("RP0", "pin", "A", pin_radius, CCW, design_slot=0),
            Element("P1", "pulley", "B", pulley_radius, CCW),
            Element("RP1", "pin", "B", pin_radius, CW, design_slot=1),
            Element("RP2", "pin", "B", pin_radius, CW, design_slot=2),
            Element("P2", "pulley", "C", pulley_radius, CCW),
            Element("RP3", "pin", "C", pin_radius, CW, design_slot=3),
        ),
        entry_angle=0.0,
    )


@dataclass(frozen=True, eq=False)
class Gripper:
    """An immutable description of one finger.

    Attributes (mm unless said otherwise)
    -------------------------------------
    preset : str
        Name of the preset this came from.
    width : float
        W, width of the phalanges and the base.
    pulley_radius, pin_radius : float
        r_P1 = r_P2 and r_RP0..r_RP3.
    base_length, phalanx1_length, phalanx2_length : float
        L0, L1, L2.
    p1_x, p1_y : float
        Centre of P1 (origin of frame B) in frame A. ``p1_y`` is calibrated.
    journal_radius : float
        r_j, inner radius of the pulleys' bushings. Calibrated.
    mu_pin, mu_bushing : float
        Friction coefficients of pins (Eq. 9) and bushings (Eq. 11).
    cost_alpha, cost_gamma : float
        alpha and gamma (1/mm) of the soft constraints in Eq. 12.
    design_theta1, design_theta2 : float
        The configuration the cost optimises for (rad).
    route : Route
        Pins and pulleys in tendon order.
    initial_design, paper_optimum, lower, upper : ndarray, shape (8,)
        Appendix B's designs and Sec. III-B's bounds, in the order of ``VARIABLES``.
    """

    preset: str
    p1_y: float
    journal_radius: float
    width: float = 10.0
    pulley_radius: float = 7.5
    pin_radius: float = 1.5
    base_length: float = 40.0
    phalanx1_length: float = 47.5
    phalanx2_length: float = 47.5
    p1_x: float = -20.0
    mu_pin: float = 0.2
    mu_bushing: float = 0.08
    cost_alpha: float = 0.01
    cost_gamma: float = 1000.0
    design_theta1: float = np.pi / 4
    design_theta2: float = np.pi / 4
    description: str = ""
    route: Route = field(default_factory=paper_route)
    initial_design: np.ndarray = field(
        default_factory=lambda: _frozen([-13.90, -10.00, -4.80, 20.66, -4.80, 35.98, -6.30, 13.40])
    )
    paper_optimum: np.ndarray = field(
        default_factory=lambda: _frozen([-10.99, -10.00, 4.75, 16.50, 5.97, 25.27, -5.61, 9.01])
    )

    @property
    def alpha(self) -> float:
        """Bushing parameter alpha = r_P / (r_j mu_bushing) (under Eq. 10)."""
        return bushing_alpha(self.pulley_radius, self.journal_radius, self.mu_bushing)

    @property
    def variables(self) -> tuple[str, ...]:
        return VARIABLES

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of Sec. III-B, as printed (y_RP0's has no radius term)."""
        W, rp, rr = self.width, self.pulley_radius, self.pin_radius
        L0, L1 = self.base_length, self.phalanx1_length
        return _frozen([-0.5 * L0 + rp + rr, -W, -W + rr, rp + rr, -W + rr, 0.5 * L1 + rr, -W + rr, rp + rr])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of Sec. III-B."""
        W, rp, rr = self.width, self.pulley_radius, self.pin_radius
        L1, L2 = self.phalanx1_length, self.phalanx2_length
        return _frozen([0.0, W - rr, W - rr, 0.5 * L1 - rr, W - rr, L1 - rp - rr, W - rr, L2 - rr - 2 * W])

    def with_parameters(self, **changes) -> Gripper:
        """A copy with some fields changed (the gripper itself is immutable)."""
        return replace(self, **changes)

    def parameters(self) -> dict[str, float]:
        """Scalar parameters by name, for metadata and reports."""
        names = (
            "width pulley_radius pin_radius base_length phalanx1_length phalanx2_length p1_x p1_y "
            "journal_radius mu_pin mu_bushing cost_alpha cost_gamma design_theta1 design_theta2"
        ).split()
        return {"preset": self.preset, **{n: float(getattr(self, n)) for n in names}}


PRESETS: dict[str, str] = {
    "paper": (
        "Calibrated reading (default). P1 at (-20, p1_y) in frame A and the bushing journal "
        "radius r_j fitted by least squares to the paper's two published efficiencies "
        "(0.6314 initial, 0.7906 optimised, at theta1 = theta2 = pi/4): "
        f"p1_y = {CALIBRATED_P1_Y} mm, r_j = {CALIBRATED_JOURNAL_RADIUS} mm. Under it the "
        "paper's optimum loses contact with P1 at the folded end (theta1 = 0)."
    ),
    "p1-on-axis": (
        "Alternative reading: P1 at (-20, 0) in frame A, on the base's axis, and r_j fitted to "
        f"the initial design's published 0.6314 alone: r_j = {ON_AXIS_JOURNAL_RADIUS} mm. The "
        "paper's optimum keeps contact with P1 exactly (P1's wrap equals theta1) but its FTE "
        "at pi/4 is no longer the published 0.7906."
    ),
}


def paper_gripper(preset: str = "paper") -> Gripper:
    """The paper's gripper under a named preset.

    Parameters
    ----------
    preset : {"paper", "p1-on-axis"}
        ``"paper"`` (default): P1's y and r_j calibrated to the paper's two
        published efficiencies. ``"p1-on-axis"``: P1 at (-20, 0) mm in frame A,
        r_j fitted to the initial design's efficiency. See ``PRESETS`` for each one's assumptions.

    Returns
    -------
    Gripper
    """
    if preset == "paper":
        return Gripper(
            "paper", p1_y=CALIBRATED_P1_Y, journal_radius=CALIBRATED_JOURNAL_RADIUS, description=PRESETS["paper"]
        )
    if preset == "p1-on-axis":
        return Gripper("p1-on-axis", p1_y=0.0, journal_radius=ON_AXIS_JOURNAL_RADIUS, description=PRESETS["p1-on-axis"])
    raise ValueError(f"`preset` must be one of {sorted(PRESETS)}; got {preset!r}")
