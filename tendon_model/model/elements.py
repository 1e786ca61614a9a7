"""The kinds of route element, each defined once: its parameters, its file keys and its friction law.

One :class:`ElementKind` record per kind (:data:`ELEMENT_KINDS`). Everything else that depends on a
kind is derived from these records: the parameter tables of :mod:`tendon_model.model.route`
(``ELEMENT_PARAMETERS``, ``PARAMETER_LIMITS``), the element keys a gripper file accepts
(:data:`ELEMENT_KEYS`), the float layout of an element in the compiled plan
(:data:`PLAN_PARAMETERS`, :data:`OFFSETS`: :mod:`tendon_model.model.plan`, the ``E_*`` offsets of
:mod:`tendon_model.model.kernels`), and the friction law both engines call: the compiled kernels
through :func:`efficiency` (numba compiles the functions named in :data:`COMPILED`), the numpy
path through :attr:`ElementKind.law` on arrays. :func:`element_kind` is the one lookup by name, and
refuses a kind it does not know.

The laws are written once, in numpy functions that numba compiles as they are (``np.exp`` on a
float is ``math.exp``): each takes ``(wrap, cos_t, v, f)``, the wrap (Eq. 8, rad), ``cos(theta_t)
= cos(pi - wrap)`` as the engine has it from the tangent normals (Eq. 10), and the element's
parameters as ``v[f + OFFSETS[name]]`` (the plan's floats in the kernels; a list of arrays on the
numpy path, with ``f = 0``).

Adding a kind, or a pin with another friction law, is a change here only: a record, its law, its
code's name and one line in :func:`efficiency` (and in :func:`capstan_coefficient` for a pure
exponential in the wrap); a helper of a law the others do not share goes into :data:`COMPILED`.
Its parameters must be fields of :class:`tendon_model.model.route.Element` (a parameter name no
kind has yet is a new field there). ``tests/test_elements.py`` adds one this way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Parameter",
    "ElementKind",
    "ELEMENT_KINDS",
    "KINDS",
    "ELEMENT_KEYS",
    "PLAN_PARAMETERS",
    "OFFSETS",
    "CAPSTAN",
    "CONTACT",
    "COMPILED",
    "element_kind",
    "kind_code",
    "capstan",
    "bushing_alpha",
    "bushing",
    "alpha_problem",
    "journal_problem",
    "efficiency",
    "capstan_coefficient",
]


@dataclass(frozen=True)
class Parameter:
    """A numeric parameter of an element kind: its name (``<element>.<name>`` in a design space
    and the key in a gripper file), unit (``"mm"`` or ``""``) and lowest value (None: any value;
    ``inclusive``: whether the lowest value itself is allowed)."""

    name: str
    unit: str = ""
    low: float | None = None
    inclusive: bool = True


@dataclass(frozen=True)
class ElementKind:
    """One kind of route element.

    Attributes
    ----------
    name : str
        The ``kind`` of a gripper file's element.
    parameters : tuple of Parameter
        Its numeric parameters, in the order a file and a design space list them.
    law : callable
        Its efficiency factor ``law(wrap, cos_t, v, f)`` (see the module's docstring), for the
        actuator pulling; releasing inverts it (the mechanics' ``T_out = T_in / eta``).
    capstan : str or None
        The parameter ``c`` when the law is a pure exponential in the wrap, ``exp(-c wrap)``:
        then the factors of all such elements multiply into one exponential of the sum of their
        ``c wrap`` (and of the summed wraps when they share one constant ``c``). None otherwise.
    contact : bool
        The element reports a contact distance (Sec. III-A1), and may carry soft constraints.
    may_start, may_end : bool
        Whether the route may start with such an element (the entry is on it) and end with one
        (the attachment, where the tendon is fixed).
    problems : callable or None
        ``problems(values)``: what is wrong with a set of valid parameter values taken together,
        as ``(parameter, message)`` pairs.

    Notes
    -----
    The mechanics need nothing more of a kind: the load and moment on any element follow from
    its strand tensions, and those from its law (:func:`tendon_model.model.kernels.mechanics_kernel`).
    """

    name: str
    parameters: tuple[Parameter, ...]
    law: Callable
    capstan: str | None = None
    contact: bool = False
    may_start: bool = True
    may_end: bool = True
    problems: Callable | None = None

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def code(self) -> int:
        """The kind's code in the plan (its index in :data:`ELEMENT_KINDS`)."""
        return KINDS.index(self.name)


# --- the laws (numpy and numba alike) ------------------------------------------------------------


def capstan(wrap, mu):
    """Capstan efficiency of a tendon slipping over a fixed pin, ``exp(-mu wrap)`` (Eq. 9)."""
    return np.exp(-mu * wrap)


def bushing_alpha(pulley_radius, journal_radius, mu_bushing):
    """``alpha = r_p / (r_j * mu_bushing)`` (the line under Eq. 10)."""
    return pulley_radius / (journal_radius * mu_bushing)


def bushing(cos_t, alpha):
    """Efficiency of a bushing-supported pulley from ``cos(theta_t)`` (Eqs. 10-11):
    ``(alpha^2 + cos_t - sqrt((1 + cos_t)(2 alpha^2 + cos_t - 1))) / (alpha^2 - 1)``."""
    a2 = alpha * alpha
    # 1 + cos_t can round to a tiny negative number at zero wrap.
    radicand = np.maximum((1.0 + cos_t) * (2.0 * a2 + cos_t - 1.0), 0.0)
    return (a2 + cos_t - np.sqrt(radicand)) / (a2 - 1.0)


def _pin_law(wrap, cos_t, v, f):
    return capstan(wrap, v[f + _MU])


def _pulley_law(wrap, cos_t, v, f):
    return bushing(cos_t, bushing_alpha(v[f + _R], v[f + _RJ], v[f + _MUB]))


def alpha_problem(radius: float, journal_radius: float, mu_bushing: float) -> str | None:
    """Why a pulley's ``alpha = radius / (journal_radius * mu_bushing)`` is unusable (Eq. 11 needs
    alpha > 1: a bushing that cannot turn), or None."""
    alpha = bushing_alpha(radius, journal_radius, mu_bushing)
    if alpha > 1:
        return None
    return f"gives alpha = radius / (journal_radius * mu_bushing) = {alpha:g}; must be > 1"


def journal_problem(radius: float, journal_radius: float) -> str | None:
    """Why a pulley's journal (the shaft its bushing turns on, inside the pulley) cannot have
    ``journal_radius`` for a pulley of ``radius``, or None: it must be smaller than the pulley.
    (alpha > 1 alone allows a journal up to 1 / mu_bushing times the pulley, 12 times for the
    paper's bushings: such a pulley cannot be built, so it is refused rather than warned about.)"""
    if journal_radius < radius:
        return None
    return f"must be < the pulley's radius ({radius:g} mm: the journal turns inside the pulley); got {journal_radius!r}"


def _pulley_problems(values) -> list[tuple[str, str]]:
    """A pulley's :func:`alpha_problem`, else its :func:`journal_problem`."""
    problem = alpha_problem(values["radius"], values["journal_radius"], values["mu_bushing"])
    if problem:
        return [("radius", problem)]
    problem = journal_problem(values["radius"], values["journal_radius"])
    return [("journal_radius", problem)] if problem else []


_POSITION = (Parameter("x", "mm"), Parameter("y", "mm"))

ELEMENT_KINDS: dict[str, ElementKind] = {
    kind.name: kind
    for kind in (
        ElementKind(
            name="pin",
            parameters=(*_POSITION, Parameter("radius", "mm", 0.0, True), Parameter("mu", "", 0.0, True)),
            law=_pin_law,
            capstan="mu",
        ),
        ElementKind(
            name="pulley",
            parameters=(
                *_POSITION,
                Parameter("radius", "mm", 0.0, False),
                Parameter("journal_radius", "mm", 0.0, False),
                Parameter("mu_bushing", "", 0.0, False),
            ),
            law=_pulley_law,
            contact=True,
            may_end=False,
            problems=_pulley_problems,
        ),
    )
}
"""The element kinds, by name; a kind's code in the plan is its position here."""

KINDS = tuple(ELEMENT_KINDS)

ELEMENT_KEYS = frozenset({"name", "kind", "frame", "sense"}).union(
    *(kind.parameter_names for kind in ELEMENT_KINDS.values())
)
"""The keys of a gripper file's element: its name, kind, frame and sense, and every kind's parameters."""

PLAN_PARAMETERS = tuple(dict.fromkeys(p for kind in ELEMENT_KINDS.values() for p in kind.parameter_names))
"""Every kind's parameters, each once: an element's floats in the plan, in this order."""

OFFSETS = {p: i for i, p in enumerate(PLAN_PARAMETERS)}
"""A parameter's offset among an element's floats in the plan."""

_R, _MU, _RJ, _MUB = OFFSETS["radius"], OFFSETS["mu"], OFFSETS["journal_radius"], OFFSETS["mu_bushing"]
_PIN, _PULLEY = KINDS.index("pin"), KINDS.index("pulley")

CAPSTAN = tuple(kind.capstan is not None for kind in ELEMENT_KINDS.values())
"""Per kind code: its law is a pure exponential in the wrap (:attr:`ElementKind.capstan`)."""

CONTACT = tuple(kind.contact for kind in ELEMENT_KINDS.values())
"""Per kind code: it reports a contact distance (:attr:`ElementKind.contact`)."""


def element_kind(name) -> ElementKind:
    """The record of kind ``name``; ValueError for a kind this module does not define."""
    kind = ELEMENT_KINDS.get(name) if isinstance(name, str) else None
    if kind is None:
        raise ValueError(f"unknown element kind {name!r}; expected one of {', '.join(map(repr, KINDS))}")
    return kind


def kind_code(name) -> int:
    """The plan's code of kind ``name`` (:func:`element_kind` refuses an unknown one)."""
    return element_kind(name).code


# --- dispatch on the plan's kind code (compiled into the kernels) --------------------------------


def efficiency(code, wrap, cos_t, v, f):
    """The efficiency factor of an element of kind ``code`` whose parameters start at ``v[f]``
    (one line per kind); NaN for a code no kind has (the plan refuses unknown kinds)."""
    if code == _PIN:
        return _pin_law(wrap, cos_t, v, f)
    if code == _PULLEY:
        return _pulley_law(wrap, cos_t, v, f)
    return np.nan


def capstan_coefficient(code, v, f):
    """``c`` of a kind whose law is ``exp(-c wrap)`` (:data:`CAPSTAN`), NaN for any other."""
    if code == _PIN:
        return v[f + _MU]
    return np.nan


COMPILED = (capstan, bushing_alpha, bushing, *(k.law for k in ELEMENT_KINDS.values()), efficiency, capstan_coefficient)
"""The functions the kernels compile (:mod:`tendon_model.model.kernels` registers them with numba):
the laws' helpers, every kind's law and the dispatch."""
