"""A finger as one complete, immutable value: joints, route, design space, configurations.

All lengths in mm, angles in rad. A :class:`Gripper` holds everything the model needs and
nothing twice: a serial chain of revolute joints (each with its parent frame, its origin in
the parent, its sense of rotation and its range), the tendon route (pins and pulleys with
their own friction parameters), the named design space (which numbers of the gripper an
optimiser moves, with bounds and an initial value), the design configuration and named
reference designs. :meth:`Gripper.to_dict` / :meth:`Gripper.from_dict` round-trip it; the
file format (TOML) lives in :mod:`tendon_model.gripper_files`, the paper's finger in
``grippers/paper.toml``.

Joint angles are an array ``q`` whose last axis has one entry per joint, in chain order.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from .route import CCW, CW, ELEMENT_PARAMETERS, Element, Route, element_problems

__all__ = [
    "Gripper",
    "GripperError",
    "Joint",
    "Variable",
    "JOINT_PARAMETERS",
    "STROKE_GRID_POINTS",
    "stroke_grid",
]

STROKE_GRID_POINTS = 21
"""Samples per joint when a result is summarised over the stroke (21^N configurations)."""

JOINT_PARAMETERS = ("x", "y")
"""A joint's numeric parameters: its origin in the parent frame (mm)."""

_SENSES = {"ccw": CCW, "cw": CW}


class GripperError(ValueError):
    """A gripper description that cannot be used; the message names the source and every key path."""


@dataclass(frozen=True)
class Joint:
    """One revolute joint of the serial chain; it creates the frame ``frame``.

    Attributes
    ----------
    name : str
        The joint's name: the label of its entry in ``q``.
    frame : str
        The frame it moves (route elements and the next joints refer to it).
    parent : str
        The frame it is mounted in: the base frame or an earlier joint's frame.
    x, y : float
        Its origin in the parent frame (mm).
    sense : {+1, -1}
        +1: the frame turns counter-clockwise by ``q``; -1: clockwise.
    lower, upper : float
        Its range (rad): the stroke.
    outline : tuple of (x, y)
        The link it moves, as a polygon in its own frame (mm): drawings only.
    """

    name: str
    frame: str
    parent: str
    x: float
    y: float
    sense: int
    lower: float
    upper: float
    outline: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict:
        out = {
            "name": self.name,
            "frame": self.frame,
            "parent": self.parent,
            "x": float(self.x),
            "y": float(self.y),
            "sense": "ccw" if self.sense > 0 else "cw",
            "range": [float(self.lower), float(self.upper)],
        }
        if self.outline:
            out["outline"] = [[float(a), float(b)] for a, b in self.outline]
        return out


@dataclass(frozen=True)
class Variable:
    """One design variable: a named number that sets one or more parameters of the gripper.

    Attributes
    ----------
    name : str
        Column name in designs and stored results, e.g. ``"x_RP0"`` or ``"pulley_radius"``.
    targets : tuple of str
        Parameter paths it sets, ``"<element or joint>.<parameter>"`` (``"RP1.x"``,
        ``"P2.radius"``, ``"joint2.y"``); several targets stay equal (one radius for two pulleys).
    lower, upper, initial : float
        Bounds and initial value, in the targets' unit (mm for positions and radii).
    """

    name: str
    targets: tuple[str, ...]
    lower: float
    upper: float
    initial: float

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "targets": list(self.targets),
            "lower": float(self.lower),
            "upper": float(self.upper),
            "initial": float(self.initial),
        }


def _frozen(values) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Gripper:
    """An immutable description of one finger (see the module docstring).

    Attributes
    ----------
    name, description : str
    base_frame : str
        Name of the fixed frame everything is drawn in ("A" for the paper).
    joints : tuple of Joint
        The serial chain, parents before children.
    route : Route
        Pins and pulleys in tendon order.
    variables : tuple of Variable
        The design space, in design-vector order.
    design_q : tuple of float
        The configuration the paper's cost optimises for (rad), one per joint.
    cost_alpha, cost_gamma : float
        alpha and gamma (1/mm) of the soft contact constraints of Eq. 12.
    designs : mapping of str to tuple of float
        Named reference designs (``"initial"`` is always the design space's initial values).
    base_outline : tuple of (x, y)
        The base as a polygon in the base frame (mm): drawings only.
    """

    name: str
    joints: tuple[Joint, ...]
    route: Route
    variables: tuple[Variable, ...]
    design_q: tuple[float, ...]
    base_frame: str = "A"
    cost_alpha: float = 0.01
    cost_gamma: float = 1000.0
    description: str = ""
    designs: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    base_outline: tuple[tuple[float, float], ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "design_q", tuple(float(v) for v in self.design_q))
        named = {k: tuple(float(v) for v in vals) for k, vals in dict(self.designs).items()}
        object.__setattr__(self, "designs", MappingProxyType(named))
        problems = gripper_problems(self)
        if problems:
            raise GripperError("gripper " + repr(self.name) + ": " + "; ".join(problems))

    # -- the chain -------------------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def q_lower(self) -> np.ndarray:
        return _frozen([j.lower for j in self.joints])

    @property
    def q_upper(self) -> np.ndarray:
        return _frozen([j.upper for j in self.joints])

    def joint_of_frame(self, frame: str) -> int | None:
        """Index of the joint that creates ``frame`` (None for the base frame)."""
        for i, j in enumerate(self.joints):
            if j.frame == frame:
                return i
        return None

    # -- the design space -----------------------------------------------------------------
    @property
    def n_variables(self) -> int:
        return len(self.variables)

    @property
    def variable_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the design variables."""
        return _frozen([v.lower for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the design variables."""
        return _frozen([v.upper for v in self.variables])

    @property
    def initial_design(self) -> np.ndarray:
        """The design space's initial values (may lie outside the bounds, as the paper's does)."""
        return _frozen([v.initial for v in self.variables])

    def design(self, name: str) -> np.ndarray:
        """A named design: ``"initial"`` or one of ``designs``."""
        if name == "initial":
            return self.initial_design
        if name not in self.designs:
            raise ValueError(f"gripper {self.name!r} has no design {name!r}; expected one of {self.design_names}")
        return _frozen(self.designs[name])

    @property
    def design_names(self) -> tuple[str, ...]:
        return ("initial", *self.designs)

    # -- parameters by path ---------------------------------------------------------------
    def value(self, path: str) -> float:
        """The gripper's value of parameter ``path`` (``"RP1.x"``, ``"theta2.y"``, ``"P1.journal_radius"``)."""
        owner, _, parameter = path.partition(".")
        for e in self.route.elements:
            if e.name == owner and parameter in e.parameters:
                return float(getattr(e, parameter))
        for j in self.joints:
            if j.name == owner and parameter in JOINT_PARAMETERS:
                return float(getattr(j, parameter))
        raise ValueError(f"gripper {self.name!r} has no parameter {path!r}")

    def with_values(self, values: dict[str, float]) -> Gripper:
        """A copy with parameters replaced by path (``{"P1.radius": 8.0}``); bounds stay as they are."""
        values = dict(values)
        for path in values:
            self.value(path)  # raises for an unknown path
        elements = tuple(
            replace(e, **{p: float(values[f"{e.name}.{p}"]) for p in e.parameters if f"{e.name}.{p}" in values})
            for e in self.route.elements
        )
        joints = tuple(
            replace(j, **{p: float(values[f"{j.name}.{p}"]) for p in JOINT_PARAMETERS if f"{j.name}.{p}" in values})
            for j in self.joints
        )
        return replace(self, joints=joints, route=replace(self.route, elements=elements))

    def with_design(self, design) -> Gripper:
        """The gripper with one design's values written into its parameters (for drawings and files)."""
        design = np.asarray(design, dtype=float)
        return self.with_values({t: float(design[i]) for i, v in enumerate(self.variables) for t in v.targets})

    def replace(self, **changes) -> Gripper:
        """A copy with some fields changed (the gripper itself is immutable)."""
        return replace(self, **changes)

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Everything, as plain TOML/JSON types; :meth:`from_dict` gives the same gripper back."""
        out = {
            "name": self.name,
            "description": self.description,
            "base_frame": self.base_frame,
            "design_q": list(self.design_q),
            "cost": {"alpha": float(self.cost_alpha), "gamma": float(self.cost_gamma)},
            "joints": [j.to_dict() for j in self.joints],
            "route": {
                "entry_angle": float(self.route.entry_angle),
                "elements": [e.to_dict() for e in self.route.elements],
            },
            "variables": [v.to_dict() for v in self.variables],
            "designs": {k: list(v) for k, v in self.designs.items()},
        }
        if self.base_outline:
            out["base_outline"] = [[float(a), float(b)] for a, b in self.base_outline]
        return out

    @property
    def sha256(self) -> str:
        """Hash of :meth:`to_dict` (canonical JSON): two grippers with the same hash are the same."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    @classmethod
    def from_dict(cls, data, source: str = "gripper") -> Gripper:
        """Build and validate a gripper from :meth:`to_dict`'s form.

        Raises
        ------
        GripperError
            Every problem found, one per line, each with ``source`` and its key path
            (``my-finger.toml: route.elements[3].radius must be >= 0 mm; got -1.5``).
        """
        return _from_dict(data, source)

    def __reduce__(self):
        # pickled (to worker processes) as its dict: the one serial form
        return (_from_dict, (self.to_dict(), self.name))

    def __eq__(self, other):
        return isinstance(other, Gripper) and self.to_dict() == other.to_dict()

    def __hash__(self):
        return hash(self.sha256)

    def __repr__(self):
        return f"Gripper({self.name!r}: {self.n_joints} joints, {len(self.route.elements)} elements, {self.n_variables} variables)"


def gripper_problems(g: Gripper) -> list[str]:
    """Consistency of a whole gripper: frames, names, targets, bounds. Messages name the part."""
    out = []
    frames = [g.base_frame]
    names = []
    for i, j in enumerate(g.joints):
        where = f"joints[{i}]"
        if j.parent not in frames:
            out.append(f"{where}.parent {j.parent!r} is not the base frame or an earlier joint's frame {frames}")
        if j.frame in frames:
            out.append(f"{where}.frame {j.frame!r} is used twice")
        frames.append(j.frame)
        names.append(j.name)
        if j.sense not in (CCW, CW):
            out.append(f"{where}.sense must be 'ccw' or 'cw'")
        if not (math.isfinite(j.lower) and math.isfinite(j.upper) and j.lower < j.upper):
            out.append(f"{where}.range must be [low, high] (rad) with low < high; got [{j.lower}, {j.upper}]")
        for p in JOINT_PARAMETERS:
            if not math.isfinite(getattr(j, p)):
                out.append(f"{where}.{p} must be a finite number (mm)")
    for i, e in enumerate(g.route.elements):
        if e.frame not in frames:
            out.append(f"route.elements[{i}].frame {e.frame!r} names no frame; expected one of {frames}")
        names.append(e.name)
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        out.append(f"names must be unique across joints and route elements; {duplicates} appear twice")
    if len(g.design_q) != len(g.joints):
        out.append(f"design_q must have one angle per joint ({len(g.joints)}); got {len(g.design_q)}")
    else:
        for j, q in zip(g.joints, g.design_q, strict=True):
            if not j.lower <= q <= j.upper:
                out.append(f"design_q for joint {j.name!r} must lie in its range [{j.lower}, {j.upper}]; got {q}")
    valid_paths = {f"{e.name}.{p}" for e in g.route.elements for p in e.parameters}
    valid_paths |= {f"{j.name}.{p}" for j in g.joints for p in JOINT_PARAMETERS}
    seen_vars, seen_targets = set(), set()
    for i, v in enumerate(g.variables):
        where = f"variables[{i}]"
        if v.name in seen_vars:
            out.append(f"{where}.name {v.name!r} is used twice")
        seen_vars.add(v.name)
        if not v.targets:
            out.append(f"{where}.targets must name at least one parameter")
        for t in v.targets:
            if t not in valid_paths:
                out.append(
                    f"{where}.targets: {t!r} is not a parameter of the gripper (expected '<element or joint>.<parameter>')"
                )
            if t in seen_targets:
                out.append(f"{where}.targets: {t!r} is set by two variables")
            seen_targets.add(t)
        if not (math.isfinite(v.lower) and math.isfinite(v.upper) and v.lower < v.upper):
            out.append(f"{where} bounds must satisfy lower < upper; got [{v.lower}, {v.upper}]")
        if not math.isfinite(v.initial):
            out.append(f"{where}.initial must be a finite number")
    for name, values in g.designs.items():
        if name == "initial":
            out.append("designs: 'initial' is reserved for the design space's initial values")
        if len(values) != len(g.variables):
            out.append(f"designs.{name} must have {len(g.variables)} values (one per variable); got {len(values)}")
    if not (g.cost_alpha >= 0 and g.cost_gamma > 0):
        out.append(f"cost.alpha must be >= 0 and cost.gamma > 0 (1/mm); got {g.cost_alpha}, {g.cost_gamma}")
    return out


def stroke_grid(gripper: Gripper, n: int = STROKE_GRID_POINTS) -> np.ndarray:
    """Joint angles covering the stroke: ``n`` points per joint, shape ``(n,) * N + (N,)`` (rad)."""
    axes = [np.linspace(j.lower, j.upper, n) for j in gripper.joints]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


# -- from_dict ------------------------------------------------------------------------------


class _Errors:
    def __init__(self, source: str):
        self.source, self.lines = source, []

    def add(self, key: str, message: str):
        self.lines.append(f"{self.source}: {key} {message}")

    def raise_if_any(self):
        if self.lines:
            raise GripperError("\n".join(self.lines))


def _number(errors, key, value, unit="", default=None, required=True):
    if value is None:
        if default is not None or not required:
            return default
        errors.add(key, "is missing")
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        errors.add(key, f"must be a finite number{' (' + unit + ')' if unit else ''}; got {value!r}")
        return None
    return float(value)


def _string(errors, key, value, required=True, default=None):
    if value is None:
        if not required:
            return default
        errors.add(key, "is missing")
        return None
    if not isinstance(value, str) or not value:
        errors.add(key, f"must be a non-empty string; got {value!r}")
        return None
    return value


def _table(errors, key, value, allowed) -> dict:
    if not isinstance(value, dict):
        errors.add(key, f"must be a table; got {value!r}")
        return {}
    for k in value:
        if k not in allowed:
            errors.add(f"{key}.{k}" if key else k, f"is not a known key; expected one of {', '.join(sorted(allowed))}")
    return value


def _list(errors, key, value) -> list:
    if not isinstance(value, list):
        errors.add(key, f"must be a list; got {value!r}")
        return []
    return value


def _sense(errors, key, value):
    if value not in _SENSES:
        errors.add(key, f"must be 'ccw' or 'cw'; got {value!r}")
        return None
    return _SENSES[value]


def _points(errors, key, value):
    if value is None:
        return ()
    pts = []
    for i, p in enumerate(_list(errors, key, value)):
        if not (isinstance(p, list) and len(p) == 2):
            errors.add(f"{key}[{i}]", f"must be a pair [x, y] (mm); got {p!r}")
            continue
        a, b = (_number(errors, f"{key}[{i}]", c, "mm") for c in p)
        if a is not None and b is not None:
            pts.append((a, b))
    return tuple(pts)


_TOP = {
    "name",
    "description",
    "base_frame",
    "design_q",
    "cost",
    "joints",
    "route",
    "variables",
    "designs",
    "base_outline",
}
_JOINT = {"name", "frame", "parent", "x", "y", "sense", "range", "outline"}
_ELEMENT = {"name", "kind", "frame", "sense", "x", "y", "radius", "mu", "journal_radius", "mu_bushing"}
_VARIABLE = {"name", "targets", "lower", "upper", "initial"}


def _from_dict(data, source: str) -> Gripper:
    errors = _Errors(source)
    data = _table(errors, "", data, _TOP)
    name = _string(errors, "name", data.get("name"))
    description = data.get("description", "")
    if not isinstance(description, str):
        errors.add("description", f"must be a string; got {description!r}")
    base_frame = _string(errors, "base_frame", data.get("base_frame"), required=False, default="A")
    joints = []
    for i, raw in enumerate(_list(errors, "joints", data.get("joints", []))):
        key = f"joints[{i}]"
        raw = _table(errors, key, raw, _JOINT)
        rng = raw.get("range")
        lower = upper = None
        if not (isinstance(rng, list) and len(rng) == 2):
            errors.add(f"{key}.range", f"must be [low, high] (rad); got {rng!r}")
        else:
            lower, upper = (_number(errors, f"{key}.range", v, "rad") for v in rng)
            if lower is not None and upper is not None and not lower < upper:
                errors.add(f"{key}.range", f"must have low < high; got {rng!r}")
        parts = (
            _string(errors, f"{key}.name", raw.get("name")),
            _string(errors, f"{key}.frame", raw.get("frame")),
            _string(errors, f"{key}.parent", raw.get("parent")),
            _number(errors, f"{key}.x", raw.get("x"), "mm"),
            _number(errors, f"{key}.y", raw.get("y"), "mm"),
            _sense(errors, f"{key}.sense", raw.get("sense")),
            lower,
            upper,
        )
        outline = _points(errors, f"{key}.outline", raw.get("outline"))
        if all(p is not None for p in parts):
            joints.append(Joint(*parts, outline=outline))
    route_raw = _table(errors, "route", data.get("route", {}), {"entry_angle", "elements"})
    entry = _number(errors, "route.entry_angle", route_raw.get("entry_angle"), "rad", default=0.0)
    elements = []
    for i, raw in enumerate(_list(errors, "route.elements", route_raw.get("elements", []))):
        key = f"route.elements[{i}]"
        raw = _table(errors, key, raw, _ELEMENT)
        kind = raw.get("kind")
        if kind not in ELEMENT_PARAMETERS:
            errors.add(f"{key}.kind", f"must be 'pin' or 'pulley'; got {kind!r}")
            continue
        for k in raw:
            if k in _ELEMENT and k not in ("name", "kind", "frame", "sense") and k not in ELEMENT_PARAMETERS[kind]:
                errors.add(
                    f"{key}.{k}", f"is not a parameter of a {kind}; expected {', '.join(ELEMENT_PARAMETERS[kind])}"
                )
        values = {
            p: _number(errors, f"{key}.{p}", raw.get(p), "mm" if p in ("x", "y", "radius", "journal_radius") else "")
            for p in ELEMENT_PARAMETERS[kind]
        }
        ename = _string(errors, f"{key}.name", raw.get("name"))
        frame = _string(errors, f"{key}.frame", raw.get("frame"))
        sense = _sense(errors, f"{key}.sense", raw.get("sense"))
        if None in values.values() or None in (ename, frame, sense):
            continue
        problems = element_problems(kind, sense, values)
        for field_name, message in problems:
            errors.add(f"{key}.{field_name}", message)
        if problems:
            continue
        element = Element(ename, kind, frame, sense=sense, **values)
        elements.append(element)
    if len(elements) < 2 and not errors.lines:
        errors.add("route.elements", "must list at least two elements (pins and pulleys in tendon order)")
    variables = []
    for i, raw in enumerate(_list(errors, "variables", data.get("variables", []))):
        key = f"variables[{i}]"
        raw = _table(errors, key, raw, _VARIABLE)
        targets = raw.get("targets")
        if isinstance(targets, str):
            targets = [targets]
        if not (isinstance(targets, list) and targets and all(isinstance(t, str) for t in targets)):
            errors.add(f"{key}.targets", f"must be a parameter path or a list of them ('RP1.x'); got {targets!r}")
            targets = None
        parts = (
            _string(errors, f"{key}.name", raw.get("name")),
            tuple(targets) if targets else None,
            _number(errors, f"{key}.lower", raw.get("lower")),
            _number(errors, f"{key}.upper", raw.get("upper")),
            _number(errors, f"{key}.initial", raw.get("initial")),
        )
        if all(p is not None for p in parts):
            if not parts[2] < parts[3]:
                errors.add(key, f"must have lower < upper; got lower = {parts[2]}, upper = {parts[3]}")
            variables.append(Variable(*parts))
    design_q = data.get("design_q")
    if not (isinstance(design_q, list) and design_q):
        errors.add("design_q", f"must be a list of joint angles (rad), one per joint; got {design_q!r}")
        design_q = []
    design_q = [_number(errors, f"design_q[{i}]", v, "rad") for i, v in enumerate(design_q)]
    cost = _table(errors, "cost", data.get("cost", {}), {"alpha", "gamma"})
    alpha = _number(errors, "cost.alpha", cost.get("alpha"), default=0.01)
    gamma = _number(errors, "cost.gamma", cost.get("gamma"), "1/mm", default=1000.0)
    designs = {}
    for dname, vals in _table(errors, "designs", data.get("designs", {}), set(data.get("designs", {}) or {})).items():
        vals = [
            _number(errors, f"designs.{dname}[{i}]", v) for i, v in enumerate(_list(errors, f"designs.{dname}", vals))
        ]
        if None not in vals:
            designs[dname] = tuple(vals)
    base_outline = _points(errors, "base_outline", data.get("base_outline"))
    errors.raise_if_any()
    try:
        route = Route(tuple(elements), entry_angle=entry)
        return Gripper(
            name=name,
            joints=tuple(joints),
            route=route,
            variables=tuple(variables),
            design_q=tuple(design_q),
            base_frame=base_frame,
            cost_alpha=alpha,
            cost_gamma=gamma,
            description=description,
            designs=MappingProxyType(designs),
            base_outline=base_outline,
        )
    except ValueError as exc:
        message = str(exc)
        prefix = f"gripper {name!r}: "
        message = message[len(prefix) :] if message.startswith(prefix) else message
        raise GripperError("\n".join(f"{source}: {m}" for m in message.split("; "))) from None
