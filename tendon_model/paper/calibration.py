"""Fit the parameters the paper does not give to the efficiencies it publishes.

The paper gives FTE 0.6314 for its initial design and 0.7906 for its optimised
design at theta1 = theta2 = pi/4 (Sec. IV), but neither P1's position in
frame A nor the bushing's journal radius r_j. Each preset names which
parameters are free and which published numbers they are fitted to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.evaluation import evaluate
from ..model.gripper import Gripper
from ..specs.grippers import paper_gripper

__all__ = [
    "calibrate",
    "Calibration",
    "PUBLISHED_FTE",
    "CALIBRATION_SETUP",
    "CALIBRATED_PARAMETERS",
    "calibrated_values",
    "with_calibrated",
]

PUBLISHED_FTE = {"initial": 0.6314, "paper-optimum": 0.7906}
"""Sec. IV: FTE of the named designs at theta1 = theta2 = pi/4."""

CALIBRATED_PARAMETERS = {
    # what the paper does not give, as parameter paths of the paper's gripper files: P1's y in
    # frame A (the first joint's origin) and the journal radius, one for both pulleys
    "p1_y": ("theta1.y",),
    "journal_radius": ("P1.journal_radius", "P2.journal_radius"),
}

CALIBRATION_SETUP = {
    # preset: (free parameters, their starting values, the published numbers fitted)
    "paper": (("p1_y", "journal_radius"), (-5.0, 3.0), ("initial", "paper-optimum")),
    "p1-on-axis": (("journal_radius",), (3.0,), ("initial",)),
}


def with_calibrated(gripper: Gripper, values: dict[str, float]) -> Gripper:
    """The paper's gripper with calibrated parameters (``CALIBRATED_PARAMETERS`` names) replaced."""
    return gripper.with_values({path: v for name, v in values.items() for path in CALIBRATED_PARAMETERS[name]})


def calibrated_values(gripper: Gripper) -> dict[str, float]:
    """The values a paper gripper holds for ``CALIBRATED_PARAMETERS``."""
    return {name: gripper.value(paths[0]) for name, paths in CALIBRATED_PARAMETERS.items()}


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`."""

    preset: str
    parameters: dict[str, float]
    targets: dict[str, float]
    model: dict[str, float]
    residuals: dict[str, float]
    gripper: Gripper

    @property
    def max_abs_residual(self) -> float:
        return max(abs(r) for r in self.residuals.values())


RESIDUAL_FLOOR = 1e-12
"""Residuals below this print as "below 1e-12": their digits are rounding (about 1e-15 here),
which depends on the CPU and the BLAS build, so printing them would make reports differ
between machines (docs/model.md: the fit's residuals are below 1e-12)."""


def format_residual(residual: float) -> str:
    """A residual as text that no machine's rounding changes: ``"below 1e-12"`` under
    :data:`RESIDUAL_FLOOR`, else two significant digits with its sign (``"+3.2e-05"``)."""
    return f"below {RESIDUAL_FLOOR:.0e}" if abs(residual) < RESIDUAL_FLOOR else f"{residual:+.1e}"


def calibrate(preset: str = "paper") -> Calibration:
    """Least-squares fit of a preset's free parameters to the published FTEs.

    Parameters
    ----------
    preset : {"paper", "p1-on-axis"}
        ``"paper"`` fits P1's y (mm, frame A) and r_j (mm) to both published
        efficiencies; ``"p1-on-axis"`` holds P1 at y = 0 and fits r_j to the
        initial design's efficiency only.

    Returns
    -------
    Calibration
        Fitted parameters, model values, residuals (model - paper) and the fitted gripper (the
        preset with the fitted values, its ``wrapping`` unchanged). The fit evaluates under
        ``wrapping = "paper"``, the convention of the published numbers.
    """
    from scipy.optimize import least_squares  # here: `import tendon_model` should not pay for scipy

    if preset not in CALIBRATION_SETUP:
        raise ValueError(f"`preset` must be one of {sorted(CALIBRATION_SETUP)}; got {preset!r}")
    base = paper_gripper(preset)
    # Fitted under the paper's wrapping convention: the targets are the paper's numbers, computed
    # with every element wrapped. At theta1 = theta2 = pi/4 the fitted designs touch every element,
    # so taut wrapping is the same path there and would give the same fit; but on the way to the
    # fit, least squares tries other parameters at which the taut tendon might leave an element,
    # and that is no part of the paper's model. The fitted gripper keeps the preset's wrapping.
    paper_convention = base.replace(wrapping="paper")
    names, start, fitted = CALIBRATION_SETUP[preset]
    designs = np.stack([base.design(name) for name in fitted])
    targets = np.array([PUBLISHED_FTE[name] for name in fitted])

    def residual(x):
        gripper = with_calibrated(paper_convention, dict(zip(names, x, strict=True)))
        return evaluate(gripper, designs, gripper.design_q).fte - targets

    fit = least_squares(residual, np.array(start), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    parameters = {n: float(v) for n, v in zip(names, fit.x, strict=True)}
    gripper = with_calibrated(base, parameters)
    res = residual(fit.x)
    return Calibration(
        preset=preset,
        parameters=parameters,
        targets={n: float(t) for n, t in zip(fitted, targets, strict=True)},
        model={n: float(t + r) for n, t, r in zip(fitted, targets, res, strict=True)},
        residuals={n: float(r) for n, r in zip(fitted, res, strict=True)},
        gripper=gripper,
    )
