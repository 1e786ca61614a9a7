"""The paper's cost F(p) (Eq. 12) and the stroke-contact soft constraints (Sec. III-A).

Shape contract as in :mod:`tendon_model.evaluation`: designs ``(..., 8)``,
design angles broadcasting against ``designs.shape[:-1]``, results of shape ``S``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .evaluation import _evaluate
from .gripper import STROKE, Gripper
from .validation import as_angle, as_designs

__all__ = [
    "soft_constraint",
    "design_objectives",
    "DesignObjectives",
    "paper_cost",
    "INVALID_COST",
    "STROKE_CONTACTS",
    "SOFT_LIMIT",
]

SOFT_LIMIT = 500.0
"""Exponent beyond which exp(-gamma D) is continued linearly (exp(500) ~ 1.4e217): the
cost stays finite and strictly increasing in -D, with a continuous slope."""

INVALID_COST = 1e250
"""Cost of a design with no tendon path (a pin inside or overlapping a pulley). Above any
finite cost of a valid design: the soft term stays below ~1e223 for |D| < 1 m."""

STROKE_CONTACTS = ("P1 at theta1=0", "P1 at theta1=pi/2", "P2 at theta2=0", "P2 at theta2=pi/2")
"""The four soft constraints, in the order of ``DesignObjectives.stroke_contact``."""


def soft_constraint(contact, alpha: float, gamma: float):
    """``alpha * exp(-gamma * contact)``, continued linearly past an exponent of ``SOFT_LIMIT``.

    ``contact`` in mm, any shape; ``gamma`` in 1/mm. Exact wherever the exponential
    is representable comfortably (contact > -0.5 mm for gamma = 1000).
    """
    x = -gamma * np.asarray(contact, dtype=float)
    exact = np.exp(np.minimum(x, SOFT_LIMIT))
    return alpha * np.where(x > SOFT_LIMIT, exact * (1.0 + (x - SOFT_LIMIT)), exact)


@dataclass(frozen=True)
class DesignObjectives:
    """Everything the optimisers need about a design, from one evaluation.

    Attributes (shape ``S``, or ``S + (4,)``)
    -----------------------------------------
    fte : FTE at the design configuration, NaN for invalid designs.
    stroke_contact : the four contact distances of the soft constraints (mm), in the order of
        ``STROKE_CONTACTS``; NaN for invalid designs.
    contact_margin : the smallest of the four (mm); ``-inf`` for invalid designs.
    cost : F(p) of Eq. 12; ``INVALID_COST`` for invalid designs.
    valid : False where no tendon path exists at one of the five configurations.
    """

    fte: np.ndarray
    stroke_contact: np.ndarray
    contact_margin: np.ndarray
    cost: np.ndarray
    valid: np.ndarray


def _stroke_configurations(theta1, theta2):
    """Theta arrays with a trailing axis of 5: the design configuration and the four extremes."""
    lo, hi = STROKE
    t1 = np.asarray(theta1, dtype=float)[..., None]
    t2 = np.asarray(theta2, dtype=float)[..., None]
    shape = np.broadcast_shapes(t1.shape, t2.shape)
    t1, t2 = np.broadcast_to(t1, shape), np.broadcast_to(t2, shape)
    theta1s = np.concatenate([t1, np.full_like(t1, lo), np.full_like(t1, hi), t1, t1], axis=-1)
    theta2s = np.concatenate([t2, t2, t2, np.full_like(t2, lo), np.full_like(t2, hi)], axis=-1)
    return theta1s, theta2s


def design_objectives(gripper: Gripper, designs, theta1=None, theta2=None) -> DesignObjectives:
    """FTE at the design configuration, the four stroke contacts, and F(p) (Eq. 12).

    Parameters
    ----------
    gripper : Gripper
    designs : array_like, shape (..., 8)
        mm, in the order of ``tendon_model.VARIABLES``.
    theta1, theta2 : array_like, optional
        Design configuration (rad); the gripper's (pi/4, pi/4) by default.

    Notes
    -----
    The soft constraints hold P1's contact at theta1 = 0 and pi/2 (theta2 at its design value)
    and P2's at theta2 = 0 and pi/2 (theta1 at its design value). With the paper's route the
    other joint does not change these distances.
    """
    designs = as_designs(designs, gripper.route.n_design)
    theta1 = as_angle(gripper.design_theta1 if theta1 is None else theta1, "theta1")
    theta2 = as_angle(gripper.design_theta2 if theta2 is None else theta2, "theta2")
    theta1s, theta2s = _stroke_configurations(theta1, theta2)
    result = _evaluate(gripper, designs[..., None, :], theta1s, theta2s)
    # configurations: design, theta1 = 0, pi/2, theta2 = 0, pi/2; pulleys: P1 (joint 1), P2 (joint 2)
    contact = result.contact  # (..., 5, 2)
    stroke_contact = np.stack([contact[..., 1, 0], contact[..., 2, 0], contact[..., 3, 1], contact[..., 4, 1]], axis=-1)
    valid = np.all(result.valid, axis=-1)
    fte = np.where(valid, result.fte[..., 0], np.nan)
    with np.errstate(invalid="ignore"):
        soft = soft_constraint(stroke_contact, gripper.cost_alpha, gripper.cost_gamma).sum(axis=-1)
        cost = np.where(valid, 1.0 / fte + soft, INVALID_COST)
    margin = np.where(valid, np.min(np.where(valid[..., None], stroke_contact, 0.0), axis=-1), -np.inf)
    return DesignObjectives(
        fte=fte,
        stroke_contact=np.where(valid[..., None], stroke_contact, np.nan),
        contact_margin=margin,
        cost=cost,
        valid=valid,
    )


def paper_cost(gripper: Gripper, designs, theta1=np.pi / 4, theta2=np.pi / 4) -> np.ndarray:
    """The paper's cost ``F(p) = 1/eta_tendon(theta*) + alpha sum exp(-gamma D_contact)`` (Eq. 12).

    Parameters
    ----------
    gripper : Gripper
    designs : array_like, shape (..., 8)
        mm.
    theta1, theta2 : array_like
        Design configuration (rad), default pi/4 each.

    Returns
    -------
    ndarray, shape S
        Finite everywhere: the soft term is continued linearly where the exponential would
        overflow, and designs with no tendon path cost ``INVALID_COST``.
    """
    return design_objectives(gripper, designs, theta1, theta2).cost
