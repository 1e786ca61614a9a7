"""Physical limits of design values: which design variables set a limited parameter, and the first design out of range.

A design variable may set a radius, a journal radius or a friction coefficient (each with a lower
limit, :data:`tendon_model.model.route.PARAMETER_LIMITS`), or change a pulley's alpha (Eq. 10),
which must stay above 1. Positions have no limits, so the paper's design space costs nothing here.
"""

from __future__ import annotations

import numpy as np

from .gripper import Gripper
from .route import PARAMETER_LIMITS, parameter_problem

__all__ = ["limited_targets", "first_design_value_problem", "design_value_problem", "check_design_values"]


def limited_targets(gripper: Gripper):
    """(variable index, variable, kind, parameter) for every target that has a lower limit."""
    kinds = {e.name: e.kind for e in gripper.route.elements}
    out = []
    for i, v in enumerate(gripper.variables):
        for t in v.targets:
            owner, _, parameter = t.partition(".")
            if (kinds.get(owner), parameter) in PARAMETER_LIMITS:
                out.append((i, v, kinds[owner], parameter))
    return out


def first_design_value_problem(gripper: Gripper, designs) -> tuple[tuple[int, ...], str] | None:
    """The index of the first design that sets a radius, journal radius or friction coefficient
    out of its range (or a pulley's alpha to <= 1) through a design variable, and what is wrong
    with it; None if there is none. Only variables that set such parameters are looked at, so the
    paper's design space (positions only) costs nothing."""
    limited = limited_targets(gripper)
    if not limited:
        return None
    designs = np.asarray(designs, dtype=float)

    def first(ok):
        return tuple(int(k) for k in np.argwhere(~ok)[0])

    for i, v, kind, parameter in limited:
        low, inclusive, _ = PARAMETER_LIMITS[(kind, parameter)]
        values = designs[..., i]
        ok = np.asarray(values >= low if inclusive else values > low)
        if not ok.all():
            bad = first(ok)
            problem = parameter_problem(kind, parameter, float(values[bad]))
            return bad, f"variable {v.name!r} sets {', '.join(v.targets)}, which {problem}"
    params = {t: designs[..., i] for i, v in enumerate(gripper.variables) for t in v.targets}  # path -> values
    for e in gripper.route.elements:
        paths = [f"{e.name}.{p}" for p in ("radius", "journal_radius", "mu_bushing")]
        if e.kind == "pulley" and any(p in params for p in paths):
            r, rj, mu = (params.get(p, getattr(e, p.partition(".")[2])) for p in paths)
            alpha = np.broadcast_to(r / (rj * mu), designs.shape[:-1])
            ok = alpha > 1
            if not ok.all():
                bad = first(ok)
                return bad, (
                    f"pulley {e.name!r} gets alpha = radius / (journal_radius * mu_bushing) = {float(alpha[bad]):g}; "
                    "must be > 1"
                )
    return None


def design_value_problem(gripper: Gripper, designs, name: str = "designs") -> str | None:
    """:func:`first_design_value_problem` as one message naming ``name`` and the index, or None."""
    found = first_design_value_problem(gripper, designs)
    if found is None:
        return None
    index, problem = found
    return f"`{name}` {problem} at index {index}"


def check_design_values(gripper: Gripper, designs) -> None:
    """Raise ValueError with :func:`design_value_problem`'s message, if any."""
    problem = design_value_problem(gripper, designs)
    if problem:
        raise ValueError(problem)
