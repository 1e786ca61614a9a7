"""Tendon path, wrap angles (Eq. 8), contact distances (Sec. III-A1) and FTE, for any gripper.

Shape contract: ``designs`` is ``(..., n_variables)``; joint angles ``q`` (rad) are
``(..., n_joints)``, their leading shape broadcasting against ``designs.shape[:-1]``. With
``S`` the broadcast shape, every per-configuration result has shape ``S``, per-element
results ``S + (n_elements,)`` and per-pulley results ``S + (n_pulleys,)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .checks import as_designs, as_q
from .friction import bushing_alpha, pin_efficiency, pulley_efficiency_from_cos
from .gripper import Gripper
from .plan import as_rows, broadcast_table, check_values, gripper_plan, kernels
from .route import PARAMETER_LIMITS, Route, parameter_problem
from .tangents import tangent_normal, tangent_points

__all__ = [
    "Evaluation",
    "evaluate",
    "element_centres",
    "frame_poses",
    "design_parameters",
    "wrap_angle",
    "contact_distance",
    "route_path",
    "tendon_path_problems",
    "design_value_problem",
]

TWO_PI = 2 * np.pi


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` returns. Shapes with ``S`` the broadcast shape.

    Attributes
    ----------
    fte : ndarray, S
        Force transmission efficiency of the tendon, NaN where ``valid`` is False.
    wrap : ndarray, S + (n_elements,)
        Wrap angle of each element (rad, in [0, 2 pi)), in route order. The last element
        is the attachment: 0.
    contact : ndarray, S + (n_pulleys,)
        Contact distance of each pulley (mm), in route order; positive while the tendon
        touches the pulley.
    valid : ndarray of bool, S
        False where some tangent does not exist (a pin inside or overlapping
        the next circle): ``fte``, ``wrap``, ``contact`` and the points are NaN there.
    touched : ndarray of bool, S + (n_elements,)
        Which elements the tendon touches. Under the gripper's default ``wrapping = "taut"``
        an element between the first and the last is touched iff the tendon's path without it
        would pass through it or on the side opposite to its wrap sense; an untouched element
        has wrap 0 and efficiency 1, no tangent points (NaN), and an untouched pulley's contact
        distance is minus the distance by which the straight tendon misses it. Under
        ``"paper"`` every element is touched. False where ``valid`` is False.
    names : tuple of str
        Element names in route order.
    pulley_names : tuple of str
        Pulley names, in the order of ``contact``.
    centres, arrival, departure : ndarray, S + (n_elements, 2)
        Element centres and the tendon's tangent points in frame A (mm), built
        on first access. The first arrival is the entry point; the last departure is NaN, and so
        are an untouched element's tangent points.
    """

    fte: np.ndarray
    wrap: np.ndarray
    contact: np.ndarray
    valid: np.ndarray
    touched: np.ndarray
    names: tuple[str, ...]
    pulley_names: tuple[str, ...]
    _inputs: tuple = field(repr=False)  # (gripper, designs, q), for the points

    @property
    def in_contact(self) -> np.ndarray:
        """True where the tendon touches every pulley (all contact distances >= 0)."""
        return np.all(self.contact >= 0, axis=-1) & self.valid

    @cached_property
    def _points(self):
        # built once, on first access to centres / arrival / departure (not on the hot path)
        gripper, designs, q = self._inputs
        if gripper.wrapping == "taut":
            return self._taut_points()
        centres, normals, k = _route_geometry(gripper, designs, q)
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

    def _taut_points(self):
        # the taut path's tangent points: an untouched element has none (NaN)
        gripper, designs, q = self._inputs
        shape = self.fte.shape
        (cx, cy), k, touched, (nx, ny), nxt, _, _ = _taut_route(gripper, designs, q, shape)
        nx_out = np.take_along_axis(nx, nxt, axis=-1)
        ny_out = np.take_along_axis(ny, nxt, axis=-1)
        on = touched & self.valid[..., None]
        last = np.arange(cx.shape[-1]) == cx.shape[-1] - 1
        centres = np.stack([cx, cy], axis=-1)
        arrival = np.stack([cx - k * nx, cy - k * ny], axis=-1)
        departure = np.stack([cx - k * nx_out, cy - k * ny_out], axis=-1)
        centres[~self.valid] = np.nan
        arrival[~on] = np.nan
        departure[~on | last] = np.nan
        for a in (centres, arrival, departure):
            a.setflags(write=False)
        return centres, arrival, departure

    @property
    def centres(self) -> np.ndarray:
        return self._points[0]

    @property
    def arrival(self) -> np.ndarray:
        return self._points[1]

    @property
    def departure(self) -> np.ndarray:
        return self._points[2]


def design_parameters(gripper: Gripper, designs) -> dict[str, np.ndarray]:
    """Parameter path -> its values in ``designs`` (shape ``designs.shape[:-1]``), for every
    target of every design variable. Parameters not in the design space keep the gripper's value."""
    designs = np.asarray(designs, dtype=float)
    return {t: designs[..., i] for i, v in enumerate(gripper.variables) for t in v.targets}


def frame_poses(gripper: Gripper, designs, q) -> dict[str, tuple]:
    """Origin ``(x, y)`` in the base frame (mm) and rotation (rad) of every frame, as components
    broadcasting against the designs' and ``q``'s leading shapes (Eqs. 1-3, for a serial chain).

    A joint's frame sits at its origin ``(x, y)`` in its parent and turns by ``sense * q_j``
    relative to it. No validation.
    """
    params = design_parameters(gripper, designs)
    q = np.asarray(q, dtype=float)
    poses = {gripper.base_frame: (0.0, 0.0, 0.0)}
    for index, joint in enumerate(gripper.joints):
        px, py, pa = poses[joint.parent]
        jx = params.get(f"{joint.name}.x", joint.x)
        jy = params.get(f"{joint.name}.y", joint.y)
        if joint.parent == gripper.base_frame:
            ox, oy = jx, jy  # the base does not turn: no rotation, and exact
        else:
            c, s = np.cos(pa), np.sin(pa)
            ox, oy = px + c * jx - s * jy, py + s * jx + c * jy
        poses[joint.frame] = (ox, oy, pa + joint.sense * q[..., index])
    return poses


def _centre_components(gripper: Gripper, designs: np.ndarray, q, indices=None):
    """Per element, the centre's (x, y) in the base frame as arrays broadcasting to ``S`` (mm).

    Cosines are taken on the frames' angles (shape of ``q``) before broadcasting against the designs.
    ``indices``: only these elements (route indices), in this order; default all of them.
    """
    params = design_parameters(gripper, designs)
    poses = {}
    for name, (ox, oy, angle) in frame_poses(gripper, designs, q).items():
        poses[name] = (ox, oy, None, None) if name == gripper.base_frame else (ox, oy, np.cos(angle), np.sin(angle))
    out = []
    elements = gripper.route.elements
    for element in elements if indices is None else (elements[i] for i in indices):
        lx = params.get(f"{element.name}.x", element.x)
        ly = params.get(f"{element.name}.y", element.y)
        ox, oy, c, s = poses[element.frame]
        if c is None:
            out.append((lx, ly))
        else:
            out.append((ox + c * lx - s * ly, oy + s * lx + c * ly))
    return out


def element_centres(gripper: Gripper, designs: np.ndarray, q) -> np.ndarray:
    """Centres of the route's elements in the base frame, shape ``S + (n, 2)`` (mm). No validation."""
    q = np.asarray(q, dtype=float)
    shape = np.broadcast_shapes(np.shape(designs)[:-1], q.shape[:-1])
    parts = _centre_components(gripper, designs, q)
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


def evaluate(gripper: Gripper, designs, q) -> Evaluation:
    """Evaluate designs at joint angles: FTE, wrap angles, contact distances.

    Parameters
    ----------
    gripper : Gripper
        Any gripper (:func:`tendon_model.paper_gripper`, :func:`tendon_model.load_gripper`).
    designs : array_like, shape (..., n_variables)
        Values of the gripper's design variables, in the order of ``gripper.variable_names``.
    q : array_like, shape (..., n_joints)
        Joint angles (rad), in chain order; the leading shape broadcasts against
        ``designs.shape[:-1]``.

    Returns
    -------
    Evaluation
        ``fte`` (shape S), ``wrap`` (S + (n_elements,)), ``contact`` (S + (n_pulleys,)),
        ``valid`` (S). The efficiency is the product of every pin's (Eq. 9) and pulley's
        (Eqs. 10-11) efficiency but the last element's, the attachment (the text's reading
        of Eq. 12).

    Raises
    ------
    ValueError
        Wrong shapes, non-finite numbers, or angles outside [-2 pi, 2 pi].

    Examples
    --------
    >>> import numpy as np, tendon_model as tm
    >>> g = tm.paper_gripper()
    >>> r = tm.evaluate(g, g.initial_design, g.design_q)
    >>> round(float(r.fte), 4)
    0.6314
    >>> designs = np.stack([g.initial_design, g.design("paper-optimum")])       # (2, 8)
    >>> r = tm.evaluate(g, designs[:, None, None, :], tm.stroke_grid(g, 5))    # q: (5, 5, 2)
    >>> r.fte.shape, r.wrap.shape, r.contact.shape
    ((2, 5, 5), (2, 5, 5, 6), (2, 5, 5, 2))
    """
    plan = gripper_plan(gripper)
    designs = as_designs(designs, plan.n_variables)
    rows = as_rows(designs, plan.n_variables)
    check_values(plan, gripper, designs, rows)
    q = as_q(q, plan.n_joints)
    check_broadcast(designs, q)
    return _evaluate(gripper, designs, q, rows)


def check_broadcast(designs: np.ndarray, q: np.ndarray) -> None:
    """Raise ValueError unless the leading shapes of ``designs`` and ``q`` broadcast together."""
    try:
        broadcast_table(designs.shape[:-1], q.shape[:-1])
    except ValueError:
        raise ValueError(
            f"`designs` (leading shape {designs.shape[:-1]}) and `q` (leading shape {q.shape[:-1]}) "
            "must broadcast together"
        ) from None


def _limited_targets(gripper: Gripper):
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
    limited = _limited_targets(gripper)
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
    params = design_parameters(gripper, designs)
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


def tendon_path_problems(gripper: Gripper, design=None, q=None) -> list[str]:
    """Which consecutive elements have no tangent for one design at one configuration.

    Parameters
    ----------
    gripper : Gripper
    design : array_like, shape (n_variables,), optional
        Default: the gripper's initial design.
    q : array_like, shape (n_joints,), optional
        Joint angles (rad); default: the gripper's ``design_q``.

    Returns
    -------
    list of str
        One message per missing tangent, naming both elements and why (their centres coincide,
        the circles overlap, or one lies inside the other); empty when the tendon path exists.
    """
    design = gripper.initial_design if design is None else as_designs(design, gripper.n_variables)
    q = np.asarray(gripper.design_q if q is None else as_q(q, gripper.n_joints), dtype=float)
    centres, normals, k = _route_geometry(gripper, design, q)
    elements = gripper.route.elements
    out = []
    for i in range(len(elements) - 1):
        nx, _ = normals[i + 1]
        if np.isfinite(nx):
            continue
        a, b = elements[i], elements[i + 1]
        (x1, y1), (x2, y2) = centres[i], centres[i + 1]
        distance = float(np.hypot(x2 - x1, y2 - y1))
        ra, rb = abs(float(k[i])), abs(float(k[i + 1]))
        if distance == 0:
            why = "their centres coincide"
        elif a.sense != b.sense:
            why = (
                f"opposite wrap senses need an inner tangent, so the circles must be at least "
                f"r1 + r2 = {ra + rb:g} mm apart; their centres are {distance:g} mm apart (they overlap)"
            )
        else:
            why = (
                f"equal wrap senses need an outer tangent, so neither circle may lie inside the other "
                f"(centres at least |r1 - r2| = {abs(ra - rb):g} mm apart); their centres are {distance:g} mm apart"
            )
        out.append(f"no tangent from route.elements[{i}] {a.name!r} to route.elements[{i + 1}] {b.name!r}: {why}")
    return out


def _angle(y, x):
    """``arctan2(y, x)`` as ``arctan(y / x)`` plus the quadrant: twice as fast in numpy 2.

    Where ``x = 0`` the quotient is +-inf and arctan gives +-pi/2, as arctan2 does; where
    ``y = +-0`` and ``x < 0`` the result is +-pi, which is the same wrap.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.arctan(y / x) + np.copysign(np.pi, y) * (x < 0)


CHUNK = 16_384
"""Configurations per block in :func:`_evaluate_numpy`: blocks this size keep every temporary
array in cache, which is ~20 % faster than one call on 250,000 configurations."""


def _route_geometry(gripper: Gripper, designs, q):
    """Centres (per element (x, y)), tangent normals (entry first) and signed radii (per element)."""
    route = gripper.route
    params = design_parameters(gripper, designs)
    centres = _centre_components(gripper, designs, q)
    senses = route.senses
    k = [e.sense * params.get(f"{e.name}.radius", e.radius) for e in route.elements]
    normals = [(-senses[0] * np.cos(route.entry_angle), -senses[0] * np.sin(route.entry_angle))]
    for i in range(len(centres) - 1):
        (x1, y1), (x2, y2) = centres[i], centres[i + 1]
        normals.append(tangent_normal(x2 - x1, y2 - y1, k[i + 1] - k[i]))
    return centres, normals, k


TAUT_STEPS = 4
"""At most ``TAUT_STEPS (n + 1)`` steps of the taut path's active-set iteration on a route of
``n`` elements (:func:`tendon_model.model.kernels._taut_path`; one element changes per step): where it
reaches no fixed point by then (none exists: the route's senses contradict each other there)
the configuration has no tendon path."""


def _taut_route(gripper: Gripper, designs, q, shape):
    """The taut tendon's path: the numpy twin of :func:`tendon_model.model.kernels._taut_path`, step
    for step (the same first-minimum choice of the element to add or remove).

    Returns ``centres`` (cx, cy), signed radii ``k``, ``touched`` (bool, ``shape + (n,)``),
    ``n_in`` (nx, ny): per element the left normal of the tangent into it from the previous
    touched element (element 0: the entry), ``nxt`` (int, ``shape + (n,)``): the next touched
    element after each, ``clearance`` (mm, ``shape + (n,)``; -inf at the ends), all as arrays of
    ``shape + (n,)``, and ``converged`` (bool, ``shape``): a fixed point was reached.
    """
    route = gripper.route
    senses = np.array(route.senses, dtype=float)
    params = design_parameters(gripper, designs)
    comps = _centre_components(gripper, designs, q)
    n = len(comps)
    cx = np.stack([np.broadcast_to(x, shape) for x, _ in comps], axis=-1)
    cy = np.stack([np.broadcast_to(y, shape) for _, y in comps], axis=-1)
    k = np.stack(
        [np.broadcast_to(e.sense * params.get(f"{e.name}.radius", e.radius), shape) for e in route.elements], axis=-1
    ).astype(float)
    index = np.arange(n)
    interior = (index > 0) & (index < n - 1)
    touched = np.ones(shape + (n,), dtype=bool)
    entry = (-senses[0] * np.cos(route.entry_angle), -senses[0] * np.sin(route.entry_angle))

    def take(a, i):
        return np.take_along_axis(a, i, axis=-1)

    def normal_between(a, b):
        nx, ny = tangent_normal(take(cx, b) - take(cx, a), take(cy, b) - take(cy, a), take(k, b) - take(k, a))
        return nx, ny

    steps = TAUT_STEPS * (n + 1)
    converged = np.zeros(shape, dtype=bool)
    for step in range(steps):
        last = np.maximum.accumulate(np.where(touched, index, -1), axis=-1)  # last touched <= i
        first = np.minimum.accumulate(np.where(touched, index, n)[..., ::-1], axis=-1)[..., ::-1]  # first >= i
        prev = np.concatenate([np.zeros(shape + (1,), dtype=int), last[..., :-1]], axis=-1)
        nxt = np.concatenate([first[..., 1:], np.full(shape + (1,), n - 1)], axis=-1)
        # the tangent that joins each element's touched neighbours, skipping it: for a touched
        # element the path without it, for an untouched one the path itself
        nx, ny = normal_between(prev, nxt)
        with np.errstate(invalid="ignore"):
            g = senses * ((cx - take(cx, prev)) * nx + (cy - take(cy, prev)) * ny + take(k, prev) - k)
        g = np.where(interior, g, -np.inf)
        n_in = normal_between(prev, index + np.zeros(shape + (n,), dtype=int))
        with np.errstate(invalid="ignore"):
            add = np.where(~touched & interior & (g < 0), g, np.inf)
            remove = np.where(touched & interior & (g >= 0) & np.isfinite(nx), g, -np.inf)
        to_add = np.isfinite(add.min(axis=-1))
        to_remove = ~to_add & np.isfinite(remove.max(axis=-1))
        converged = ~(to_add | to_remove)
        if converged.all() or step == steps - 1:
            break
        rows_add = np.argmin(add, axis=-1)[..., None]
        rows_remove = np.argmax(remove, axis=-1)[..., None]
        current_add = take(touched, rows_add)
        current_remove = take(touched, rows_remove)
        np.put_along_axis(touched, rows_add, np.where(to_add[..., None], True, current_add), axis=-1)
        np.put_along_axis(touched, rows_remove, np.where(to_remove[..., None], False, current_remove), axis=-1)
    nx_in = np.where(index == 0, entry[0], n_in[0])
    ny_in = np.where(index == 0, entry[1], n_in[1])
    return (cx, cy), k, touched, (nx_in, ny_in), nxt, g, converged


_NO_FACTORS = np.empty((1, 1))
"""The kernel's ``eta`` argument when the efficiency factors are not wanted."""

_UNUSED = np.empty((0, 0))
"""The kernel's ``stroke_contact`` argument when it evaluates (it never writes it then)."""


def _evaluate(gripper: Gripper, designs: np.ndarray, q: np.ndarray, rows=None) -> Evaluation:
    """Validated float arrays -> Evaluation, by the compiled kernel (:mod:`tendon_model.model.kernels`).

    The one production path, whatever the number of configurations: each configuration is
    computed alone, so a result does not depend on the batch it came in. ``rows``: ``designs``
    as :func:`tendon_model.model.plan.as_rows` gives them, when the caller has them.
    """
    plan = gripper_plan(gripper)
    design_rows = as_rows(designs, plan.n_variables) if rows is None else rows
    shape, fte, wrap, contact, valid, touched, _ = _kernel(
        plan, design_rows, as_rows(q, plan.n_joints), designs.shape[:-1], q.shape[:-1]
    )
    return Evaluation(
        fte=fte.reshape(shape),
        wrap=wrap.reshape(shape + (plan.n_elements,)),
        contact=contact.reshape(shape + (plan.n_pulleys,)),
        valid=valid.reshape(shape),
        touched=touched.reshape(shape + (plan.n_elements,)),
        names=plan.names,
        pulley_names=plan.pulley_names,
        _inputs=(gripper, designs, q),
    )


def _kernel(plan, design_rows, q_rows, design_lead: tuple, q_lead: tuple, factors: bool = False):
    """One call of :func:`tendon_model.model.kernels.model_kernel` over the broadcast of the two leading
    shapes: ``(shape, fte, wrap, contact, valid, touched, eta)``, flat (``eta`` only with
    ``factors``, else None)."""
    shape, size, bc = broadcast_table(design_lead, q_lead)
    out = np.empty((1, size))
    wrap = np.empty((size, plan.n_elements))
    contact = np.empty((size, plan.n_pulleys))
    valid = np.empty(size, dtype=bool)
    touched = np.empty((size, plan.n_elements), dtype=bool)
    eta = np.empty((size, plan.n_elements)) if factors else _NO_FACTORS
    kernels().model_kernel(
        plan.ints, plan.floats, design_rows, q_rows, bc, out, wrap, contact, _UNUSED, valid, touched, eta
    )
    return shape, out[0], wrap, contact, valid, touched, eta if factors else None


def _element_factors(gripper: Gripper, designs: np.ndarray, q: np.ndarray):
    """Validated ``designs`` (B, n_variables) at every configuration of ``q`` (C, n_joints), by the
    compiled kernel: ``(eta, contact, touched, valid)`` of shapes (B, C, n_elements),
    (B, C, n_pulleys), (B, C, n_elements), (B, C); ``eta`` holds each element's efficiency factor
    (their product is the FTE within rounding), NaN where there is no tendon path."""
    plan = gripper_plan(gripper)
    shape, _, _, contact, valid, touched, eta = _kernel(
        plan, as_rows(designs, plan.n_variables), as_rows(q, plan.n_joints), (len(designs), 1), (len(q),), True
    )
    return (
        eta.reshape(shape + (plan.n_elements,)),
        contact.reshape(shape + (plan.n_pulleys,)),
        touched.reshape(shape + (plan.n_elements,)),
        valid.reshape(shape),
    )


def _evaluate_numpy(gripper: Gripper, designs, q) -> Evaluation:
    """The numpy path: validated inputs -> Evaluation, in blocks of about ``CHUNK``
    configurations along axis 0. Not used in production; the tests check the compiled kernel
    against it (within 1e-12, NaN where it has NaN)."""
    shape = np.broadcast_shapes(designs.shape[:-1], np.shape(q)[:-1])
    per_row = int(np.prod(shape[1:], dtype=np.int64)) if shape else 1
    rows = max(1, CHUNK // max(per_row, 1))
    n = len(gripper.route.elements)

    def _block(gripper, designs, q, shape):
        if gripper.wrapping == "taut":
            return _evaluate_block_taut(gripper, designs, q, shape)
        return (*_evaluate_block(gripper, designs, q, shape), np.ones(shape + (n,), dtype=bool))

    if not shape or shape[0] <= rows:
        fte, wrap, contact, touched = _block(gripper, designs, q, shape)
    else:
        ndim = len(shape)

        def block(a, lo, hi):
            # slice arrays that run along the broadcast's first axis; others broadcast as they are
            a = np.asarray(a)
            aligned = a.ndim - 1
            return a[lo:hi] if aligned == ndim and a.shape[0] > 1 else a

        parts = [
            _block(
                gripper, block(designs, lo, lo + rows), block(q, lo, lo + rows), (min(rows, shape[0] - lo), *shape[1:])
            )
            for lo in range(0, shape[0], rows)
        ]
        fte, wrap, contact, touched = (np.concatenate(p, axis=0) for p in zip(*parts, strict=True))
    valid = np.isfinite(fte)
    if not valid.all():
        wrap[~valid] = np.nan
        contact[~valid] = np.nan
        touched[~valid] = False
    return Evaluation(
        fte=fte,
        wrap=wrap,
        contact=contact,
        valid=valid,
        touched=touched,
        names=gripper.route.names,
        pulley_names=gripper.route.pulley_names,
        _inputs=(gripper, designs, q),
    )


def _wrap_and_cos(n_in, n_out, sense):
    """Wrap (Eq. 8, in [0, 2 pi]) of an element from the left normals of its tangents in and out,
    and ``cos(theta_t) = cos(pi - wrap) = -n_in . n_out`` (Eq. 10)."""
    (ax, ay), (bx, by) = n_in, n_out
    cross, dot = ax * by - ay * bx, ax * bx + ay * by
    signed = sense * _angle(cross, dot)  # in [-pi, pi]
    return signed + TWO_PI * (signed < 0), -dot  # into [0, 2 pi], cheaper than np.mod


def _pulley_alpha(params, e):
    """Eq. 10's alpha of pulley ``e``, with the design's values of its parameters where it has them."""
    return bushing_alpha(
        params.get(f"{e.name}.radius", e.radius),
        params.get(f"{e.name}.journal_radius", e.journal_radius),
        params.get(f"{e.name}.mu_bushing", e.mu_bushing),
    )


def _contact(centre, next_centre, k, n_in, n_out):
    """Contact distance (Sec. III-A1) of the element at ``centre`` with signed radius ``k``."""
    (cx, cy), (nx, ny) = centre, next_centre
    ax, ay = cx - k * n_in[0], cy - k * n_in[1]
    dx, dy = cx - k * n_out[0], cy - k * n_out[1]
    ex, ey, fx, fy = nx - ax, ny - ay, nx - dx, ny - dy
    return np.sqrt(ex * ex + ey * ey) - np.sqrt(fx * fx + fy * fy)


def _evaluate_block_taut(gripper: Gripper, designs, q, shape):
    """:func:`_evaluate_block` under taut wrapping: the path of :func:`_taut_route`, then the
    same formulas on the touched elements (an untouched one: wrap 0, efficiency 1, and a
    pulley's contact distance minus its clearance). Returns ``fte, wrap, contact, touched``."""
    route = gripper.route
    senses = route.senses
    params = design_parameters(gripper, designs)
    (cx, cy), k, touched, (nx, ny), nxt, g, converged = _taut_route(gripper, designs, q, shape)
    n = cx.shape[-1]
    exists = np.all(np.isfinite(nx[..., 1:]) | ~touched[..., 1:], axis=-1) & converged

    def at(a, i):
        return a[..., i]

    def after(a, i):
        return np.take_along_axis(a, nxt[..., i : i + 1], axis=-1)[..., 0]

    pulleys = route.pulley_indices
    wraps, etas = [], []
    contact = np.empty(shape + (len(pulleys),))
    pin_terms = []
    for i in range(n - 1):
        e = route.elements[i]
        w, cos = _wrap_and_cos((at(nx, i), at(ny, i)), (after(nx, i), after(ny, i)), senses[i])
        on = at(touched, i)
        w = np.where(on, w, 0.0)
        wraps.append(w)
        if e.kind == "pulley":
            eta = np.where(on, pulley_efficiency_from_cos(cos, _pulley_alpha(params, e)), 1.0)
            etas.append(eta)
            touching = _contact(
                (at(cx, i), at(cy, i)),
                (after(cx, i), after(cy, i)),
                at(k, i),
                (at(nx, i), at(ny, i)),
                (after(nx, i), after(ny, i)),
            )
            contact[..., pulleys.index(i)] = np.where(on, touching, -at(g, i))
        else:
            pin_terms.append((params.get(f"{e.name}.mu", e.mu), w))
    mus = [m for m, _ in pin_terms]
    if all(isinstance(m, float) and m == mus[0] for m in mus):
        fte = pin_efficiency(sum(w for _, w in pin_terms), mus[0] if mus else 0.0)
    else:
        fte = np.exp(-sum(m * w for m, w in pin_terms))
    for eta in etas:
        fte = fte * eta
    fte = np.where(exists, np.broadcast_to(fte, shape), np.nan)
    wrap = np.stack([np.broadcast_to(w, shape) for w in wraps] + [np.zeros(shape)], axis=-1)
    wrap[wrap >= TWO_PI] = 0.0
    return fte, wrap, contact, touched


def _evaluate_block(gripper: Gripper, designs, q, shape):
    """The hot path. Works on (x, y) components and tangent normals, never on stacked points.

    With ``n_in`` and ``n_out`` the left normals of the tangents into and out of an element,
    the tangent points are ``c - s r n``, so the wrap (Eq. 8) is the angle from ``n_in`` to
    ``n_out`` in the element's sense, and ``cos(theta_t) = cos(pi - wrap) = -n_in . n_out``.
    Returns ``fte``, ``wrap``, ``contact`` of shapes ``shape``, ``shape + (n,)``, ``shape + (pulleys,)``.
    """
    route = gripper.route
    senses = route.senses
    params = design_parameters(gripper, designs)
    centres, normals, k = _route_geometry(gripper, designs, q)
    n = len(centres)
    wraps, cos_t = [], []
    for i in range(n - 1):
        wrap, cos = _wrap_and_cos(normals[i], normals[i + 1], senses[i])
        wraps.append(wrap)
        cos_t.append(cos)
    pulleys = route.pulley_indices
    pins = [i for i in range(n - 1) if i not in pulleys]
    mus = [params.get(f"{route.elements[i].name}.mu", route.elements[i].mu) for i in pins]
    if all(isinstance(m, float) and m == mus[0] for m in mus):
        # one friction coefficient for every pin: exp(-mu sum(wraps)), one product fewer per pin
        fte = pin_efficiency(sum(wraps[i] for i in pins), mus[0] if mus else 0.0)
    else:
        fte = np.exp(-sum(m * wraps[i] for m, i in zip(mus, pins, strict=True)))
    contact = np.empty(shape + (len(pulleys),))
    for j, i in enumerate(pulleys):
        alpha = _pulley_alpha(params, route.elements[i])
        fte = fte * pulley_efficiency_from_cos(cos_t[i], alpha)
        contact[..., j] = _contact(centres[i], centres[i + 1], k[i], normals[i], normals[i + 1])
    fte = np.broadcast_to(fte, shape).copy()
    # the last element is the attachment: no wrap
    wrap = np.stack([np.broadcast_to(w, shape) for w in wraps] + [np.zeros(shape)], axis=-1)
    # -1e-17 + 2 pi rounds to exactly 2 pi: that is a zero wrap.
    wrap[wrap >= TWO_PI] = 0.0
    return fte, wrap, contact


@dataclass(frozen=True)
class ElementTerms:
    """What :func:`_element_terms` returns: per asked element (route index -> array broadcasting
    to ``S``) its wrap (rad; 0 where it rounds to 2 pi, as :func:`evaluate` reports it), its
    efficiency factor (Eq. 9 for a pin, Eqs. 10-11 for a pulley; the product of all but the last
    element's is the FTE); per asked pulley its contact distance (mm). Where a tangent into or
    out of an element is missing, its terms are NaN. These are the terms of the route with every
    element wrapped, whatever the gripper's wrapping."""

    wrap: dict[int, np.ndarray]
    efficiency: dict[int, np.ndarray]
    contact: dict[int, np.ndarray]


def _element_terms(gripper: Gripper, designs, q, indices) -> ElementTerms:
    """The terms of a few route elements (``indices``, none of them the attachment) at joint
    angles ``q``, for validated inputs, computing only the centres and tangents they need.

    The formulas are :func:`_evaluate_block`'s, term by term: the FTE as their product differs
    from :func:`evaluate`'s only by rounding (it sums the pins' wraps before one exponential).
    """
    route = gripper.route
    elements = route.elements
    if any(not 0 <= i < len(elements) - 1 for i in indices):
        raise ValueError(f"element indices must be in [0, {len(elements) - 2}] (not the attachment); got {indices}")
    params = design_parameters(gripper, designs)
    around = sorted({j for i in indices for j in (i - 1, i, i + 1) if j >= 0})
    centres = dict(zip(around, _centre_components(gripper, designs, q, around), strict=True))
    k = {j: elements[j].sense * params.get(f"{elements[j].name}.radius", elements[j].radius) for j in around}
    senses = route.senses
    normals = {}

    def normal(i):  # left normal of the tangent into element i (i = 0: the entry)
        if i not in normals:
            if i == 0:
                a = route.entry_angle
                normals[i] = (-senses[0] * np.cos(a), -senses[0] * np.sin(a))
            else:
                (x1, y1), (x2, y2) = centres[i - 1], centres[i]
                normals[i] = tangent_normal(x2 - x1, y2 - y1, k[i] - k[i - 1])
        return normals[i]

    wrap, efficiency, contact = {}, {}, {}
    for i in indices:
        e = elements[i]
        w, cos = _wrap_and_cos(normal(i), normal(i + 1), senses[i])
        if e.kind == "pulley":
            efficiency[i] = pulley_efficiency_from_cos(cos, _pulley_alpha(params, e))
            contact[i] = _contact(centres[i], centres[i + 1], k[i], normal(i), normal(i + 1))
        else:
            efficiency[i] = pin_efficiency(w, params.get(f"{e.name}.mu", e.mu))
        wrap[i] = np.where(w >= TWO_PI, 0.0, w)
    return ElementTerms(wrap=wrap, efficiency=efficiency, contact=contact)
