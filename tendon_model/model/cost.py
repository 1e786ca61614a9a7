"""The paper's cost F(p) (Eq. 12) and the stroke-contact soft constraints (Sec. III-A), for any gripper.

Shape contract as in :mod:`tendon_model.model.evaluation`: designs ``(..., n_variables)``, the
design configuration ``q`` ``(..., n_joints)`` (default: the gripper's ``design_q``),
results of shape ``S``.

The soft constraints generalise the paper's four: each pulley that sits on a joint (at the
origin of that joint's frame or anywhere in it) must keep the tendon at both ends of that
joint's range, the other joints at the design configuration. For the paper's finger these are
P1 at theta1 = 0 and pi/2 and P2 at theta2 = 0 and pi/2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import as_designs, as_q
from .evaluation import _evaluate_numpy, check_broadcast, check_design_values
from .gripper import STROKE_GRID_POINTS, Gripper
from .plan import as_rows, broadcast_table, check_values, gripper_plan, kernels
from .stroke import stroke_metrics

__all__ = [
    "soft_constraint",
    "design_objectives",
    "DesignObjectives",
    "paper_cost",
    "INVALID_COST",
    "stroke_contacts",
    "stroke_contact_names",
    "stroke_extremes",
    "SOFT_LIMIT",
]

SOFT_LIMIT = 500.0
"""Exponent beyond which exp(-gamma D) is continued linearly (exp(500) ~ 1.4e217): the
cost stays finite and strictly increasing in -D, with a continuous slope."""

INVALID_COST = 1e250
"""Cost of a design with no tendon path (a pin inside or overlapping a pulley). Above any
finite cost of a valid design: the soft term stays below ~1e223 for |D| < 1 m."""


def stroke_contacts(gripper: Gripper) -> tuple[tuple[int, int, int], ...]:
    """The soft constraints of Eq. 12: ``(pulley index among the pulleys, joint index, 0 or 1)``
    for each pulley in a joint's frame, at that joint's lower (0) and upper (1) end."""
    out = []
    for p, i in enumerate(gripper.route.pulley_indices):
        joint = gripper.joint_of_frame(gripper.route.elements[i].frame)
        if joint is not None:
            out += [(p, joint, 0), (p, joint, 1)]
    return tuple(out)


def stroke_contact_names(gripper: Gripper) -> tuple[str, ...]:
    """Labels of :func:`stroke_contacts`, e.g. ``"P1 at theta1=lower"``."""
    names = gripper.route.pulley_names
    return tuple(
        f"{names[p]} at {gripper.joints[j].name}={'lower' if end == 0 else 'upper'}"
        for p, j, end in stroke_contacts(gripper)
    )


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

    Attributes (shape ``S``, or ``S + (m,)`` for m soft constraints)
    -----------------------------------------
    fte : FTE at the design configuration, NaN for invalid designs.
    stroke_contact : the contact distances of the soft constraints (mm), in the order of
        :func:`stroke_contacts`; NaN for invalid designs.
    contact_margin : the smallest of them (mm); ``-inf`` for invalid designs.
    cost : F(p) of Eq. 12; ``INVALID_COST`` for invalid designs.
    valid : False where no tendon path exists at one of the configurations.
    """

    fte: np.ndarray
    stroke_contact: np.ndarray
    contact_margin: np.ndarray
    cost: np.ndarray
    valid: np.ndarray


def _stroke_configurations(gripper: Gripper, q: np.ndarray) -> np.ndarray:
    """``q`` with a new axis before the joints: the design configuration, then each soft
    constraint's (its joint at one end of its range), shape ``q.shape[:-1] + (1 + m, n_joints)``."""
    rows = [q]
    for _, joint, end in stroke_contacts(gripper):
        row = q.copy()
        row[..., joint] = gripper.joints[joint].lower if end == 0 else gripper.joints[joint].upper
        rows.append(row)
    return np.stack(rows, axis=-2)


def design_objectives(gripper: Gripper, designs, q=None) -> DesignObjectives:
    """FTE at the design configuration, the stroke contacts of the soft constraints, and F(p) (Eq. 12).

    Parameters
    ----------
    gripper : Gripper
    designs : array_like, shape (..., n_variables)
    q : array_like, shape (..., n_joints), optional
        Design configuration (rad); the gripper's ``design_q`` by default.

    Notes
    -----
    The soft constraints are those of :func:`stroke_contacts`. With the paper's route the
    other joints do not change these distances (model-notes.md).

    Examples
    --------
    >>> import numpy as np, tendon_model as tm
    >>> g = tm.paper_gripper()
    >>> o = tm.design_objectives(g, np.stack([g.initial_design, g.design("paper-optimum")]))
    >>> o.fte.round(4), o.valid
    (array([0.6314, 0.7906]), array([ True,  True]))
    >>> stroke_contact_names(g)[0], round(float(o.stroke_contact[1, 0]), 2)   # the optimum loses P1
    ('P1 at theta1=lower', -1.31)

    Under the default taut wrapping P1 is not touched there, and its contact distance is minus the
    distance by which the straight tendon misses it; the paper's convention gives model-notes' value:

    >>> p = g.replace(wrapping="paper")
    >>> round(float(tm.design_objectives(p, g.design("paper-optimum")).stroke_contact[0]), 2)
    -2.05
    """
    plan = gripper_plan(gripper)
    designs = as_designs(designs, plan.n_variables)
    rows = as_rows(designs, plan.n_variables)
    check_values(plan, gripper, designs, rows)
    if q is None:
        q, q_rows = plan.design_q, plan.design_q_rows
    else:
        q = as_q(q, plan.n_joints)
        check_broadcast(designs, q)
        q_rows = as_rows(q, plan.n_joints)
    shape, size, bc = broadcast_table(designs.shape[:-1], q.shape[:-1])
    m = len(plan.constraints)
    out = np.empty((3, size))  # FTE, contact margin, cost
    stroke_contact = np.empty((size, m))
    valid = np.empty(size, dtype=bool)
    kernels().model_kernel(
        plan.ints,
        plan.floats,
        rows,
        q_rows,
        bc,
        out,
        np.empty((1, plan.n_elements)),  # scratch: one configuration's wraps
        np.empty((1, plan.n_pulleys)),  # and contacts
        stroke_contact,
        valid,
        np.empty((1, plan.n_elements), dtype=bool),  # and which elements are touched
        np.empty((1, 1)),  # no efficiency factors
    )
    return DesignObjectives(
        fte=out[0].reshape(shape),
        stroke_contact=stroke_contact.reshape(shape + (m,)),
        contact_margin=out[1].reshape(shape),
        cost=out[2].reshape(shape),
        valid=valid.reshape(shape),
    )


def _design_objectives_numpy(gripper: Gripper, designs, q=None) -> DesignObjectives:
    """:func:`design_objectives` by the numpy path (:func:`tendon_model.model.evaluation._evaluate_numpy`
    on the design configuration and the soft constraints' configurations, then Eq. 12 in numpy).
    Not used in production; the tests check the compiled kernel against it."""
    designs = as_designs(designs, gripper.n_variables)
    check_design_values(gripper, designs)
    q = as_q(gripper.design_q if q is None else q, gripper.n_joints)
    configurations = _stroke_configurations(gripper, np.array(q, dtype=float))
    result = _evaluate_numpy(gripper, designs[..., None, :], configurations)
    constraints = stroke_contacts(gripper)
    contact = result.contact  # (..., 1 + m, pulleys)
    stroke_contact = np.stack([contact[..., 1 + c, p] for c, (p, _, _) in enumerate(constraints)], axis=-1)
    valid = np.all(result.valid, axis=-1)
    fte = np.where(valid, result.fte[..., 0], np.nan)
    with np.errstate(invalid="ignore"):
        soft = soft_constraint(stroke_contact, gripper.cost_alpha, gripper.cost_gamma).sum(axis=-1)
        cost = np.where(valid, 1.0 / fte + soft, INVALID_COST)
    if constraints:
        margin = np.where(valid, np.min(np.where(valid[..., None], stroke_contact, 0.0), axis=-1), -np.inf)
    else:
        margin = np.where(valid, np.inf, -np.inf)
    return DesignObjectives(
        fte=fte,
        stroke_contact=np.where(valid[..., None], stroke_contact, np.nan),
        contact_margin=margin,
        cost=cost,
        valid=valid,
    )


def paper_cost(gripper: Gripper, designs, q=None) -> np.ndarray:
    """The paper's cost ``F(p) = 1/eta_tendon(q*) + alpha sum exp(-gamma D_contact)`` (Eq. 12).

    Parameters
    ----------
    gripper : Gripper
    designs : array_like, shape (..., n_variables)
    q : array_like, shape (..., n_joints), optional
        Design configuration (rad); the gripper's ``design_q`` by default (one default, the
        gripper's, so that this and :func:`design_objectives` always agree).

    Returns
    -------
    ndarray, shape S
        Finite everywhere: the soft term is continued linearly where the exponential would
        overflow, and designs with no tendon path cost ``INVALID_COST``.
    """
    return design_objectives(gripper, designs, q).cost


def stroke_extremes(gripper: Gripper, designs, n: int = STROKE_GRID_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Lowest FTE and smallest contact distance (mm, every pulley) over the stroke grid.

    Parameters
    ----------
    gripper : Gripper
    designs : array_like, shape (..., n_variables)
    n : int
        Points per joint (:func:`tendon_model.stroke_grid`): ``n ** n_joints`` configurations.

    Returns
    -------
    fte_min, contact_min : ndarray, shape ``designs.shape[:-1]``
        Designs with no tendon path somewhere on the grid give NaN and ``-inf``.

    Notes
    -----
    :func:`tendon_model.stroke_metrics`' ``fte_min`` and ``contact_min``: each element's factor
    is evaluated only over the joints it depends on, which equals the minima of
    :func:`tendon_model.evaluate` over ``stroke_grid(gripper, n)`` within rounding (tests: 1e-12).
    """
    m = stroke_metrics(gripper, designs, n)
    return m.fte_min, m.contact_min
