"""Uncertain parameters of a gripper: distributions, and the extended gripper that evaluates designs x samples at once.

Model layer: numpy, no files, no plotting.

* :class:`UncertainParameter` -- one parameter of the gripper, by path (``"RP0.mu"``,
  ``"P1.journal_radius"``, ``"theta1.y"``), with a uniform or a normal distribution. A
  parameter that a design variable sets (a pin position of the paper's design space) is
  uncertain as a tolerance around the design's value (``offset=True``).
* :class:`UncertaintySpec` -- a tuple of them, with the SALib problem they make.
* :func:`uncertain_gripper` -- the vectorisation trick: a gripper whose design space is the
  original one plus one variable per uncertain parameter, so that ``designs x samples`` are
  one array of extended designs, evaluated by one call of
  :func:`tendon_model.design_objectives` / :func:`tendon_model.stroke_metrics`.
* :func:`gripper_model` -- the model function of a gripper's outputs for the Sobol analysis
  (:mod:`tendon_model.analysis.sobol`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import UncertaintyError
from ..model.checks import DESIGN_LIMIT_MM
from ..model.gripper import Gripper, Variable

__all__ = [
    "KINDS",
    "UncertaintyError",
    "UncertainParameter",
    "UncertaintySpec",
    "UncertainGripper",
    "uncertain_gripper",
    "gripper_model",
    "sample_problem",
    "OUTPUTS",
]

KINDS = ("uniform", "normal")
"""The distributions: ``uniform`` on [low, high], ``normal`` with mean and sd (sd = 0: a point mass)."""


MODEL_CHUNK_ROWS = 2**15
"""(design, sample) rows per model call of :func:`gripper_model`: the model's working arrays (a
stroke grid per row) then stay at tens of MB whatever the analysis size."""

OUTPUTS = ("fte", "fte_min", "contact_min")
"""The gripper outputs :func:`gripper_model` computes: FTE at the design configuration
(:func:`tendon_model.design_objectives`), the lowest FTE and the smallest pulley contact
distance (mm) over the stroke grid (:func:`tendon_model.stroke_metrics`)."""


def _number(where: str, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise UncertaintyError(f"{where}: `{key}` must be a finite number; got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise UncertaintyError(f"{where}: `{key}` must be a finite number; got {value!r}")
    return value


@dataclass(frozen=True)
class UncertainParameter:
    """One uncertain parameter of a gripper and its distribution.

    Parameters
    ----------
    path : str or sequence of str
        The parameter, ``"<element or joint>.<parameter>"`` (:meth:`tendon_model.Gripper.value`),
        or several that share one value (every pin's ``mu``).
    kind : {"uniform", "normal"}
    low, high : float
        Bounds of a uniform distribution, ``low < high``.
    mean, sd : float
        Mean and standard deviation of a normal one, ``sd >= 0`` (0: the value is ``mean``).
    offset : bool
        The sample is added to the parameter's nominal value (the design's value when a design
        variable sets it, the gripper's otherwise): a tolerance, ``low = -0.1, high = 0.1`` mm.
        Required for a parameter a design variable sets.
    name : str, optional
        Its label in results (default: the path, or the paths joined by ``+``).

    Raises
    ------
    UncertaintyError
        An unknown kind, missing or extra distribution values, ``low >= high``, ``sd < 0``; the
        message names the parameter.
    """

    path: str | tuple[str, ...]
    kind: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    sd: float | None = None
    offset: bool = False
    name: str | None = None

    def __post_init__(self):
        paths = (self.path,) if isinstance(self.path, str) else self.path
        if not (
            isinstance(paths, tuple | list) and paths and all(isinstance(p, str) and "." in p for p in paths)
        ) or len(set(paths)) != len(paths):
            raise UncertaintyError(
                f"uncertain parameter {self.path!r}: `path` must be '<element or joint>.<parameter>' ('RP0.mu') "
                "or a list of distinct ones (one shared value)"
            )
        object.__setattr__(self, "path", paths[0] if len(paths) == 1 else tuple(paths))
        if self.name is None:
            object.__setattr__(self, "name", "+".join(paths))
        where = f"uncertain parameter {self.name!r}"
        if self.kind not in KINDS:
            raise UncertaintyError(f"{where}: `kind` must be one of {', '.join(KINDS)}; got {self.kind!r}")
        if not isinstance(self.offset, bool):
            raise UncertaintyError(f"{where}: `offset` must be true or false; got {self.offset!r}")
        needed, other = ("low", "high"), ("mean", "sd")
        if self.kind == "normal":
            needed, other = other, needed
        for key in other:
            if getattr(self, key) is not None:
                raise UncertaintyError(f"{where}: a {self.kind} distribution takes {' and '.join(needed)}, not `{key}`")
        for key in needed:
            if getattr(self, key) is None:
                raise UncertaintyError(f"{where}: a {self.kind} distribution needs `{key}`")
            object.__setattr__(self, key, _number(where, key, getattr(self, key)))
        if self.kind == "uniform" and not self.low < self.high:
            raise UncertaintyError(f"{where}: needs low < high; got low = {self.low:g}, high = {self.high:g}")
        if self.kind == "normal" and self.sd < 0:
            raise UncertaintyError(f"{where}: `sd` must be >= 0; got {self.sd:g}")

    @property
    def paths(self) -> tuple[str, ...]:
        """The parameter paths it sets (several: one shared value, e.g. every pin's mu)."""
        return (self.path,) if isinstance(self.path, str) else self.path

    @property
    def is_constant(self) -> bool:
        """A point mass (normal with sd = 0): no variance, indices 0, not given to SALib."""
        return self.kind == "normal" and self.sd == 0

    @property
    def centre(self) -> float:
        """The distribution's mean."""
        return 0.5 * (self.low + self.high) if self.kind == "uniform" else self.mean

    def salib(self) -> tuple[str, list[float]]:
        """SALib's ``dists`` entry and ``bounds`` row: ``('unif', [low, high])`` or ``('norm', [mean, sd])``."""
        return ("unif", [self.low, self.high]) if self.kind == "uniform" else ("norm", [self.mean, self.sd])


@dataclass(frozen=True)
class UncertaintySpec:
    """The uncertain parameters of one analysis, in column order of the sample matrix.

    Raises
    ------
    UncertaintyError
        No parameter, or one path twice.
    """

    parameters: tuple[UncertainParameter, ...]

    def __post_init__(self):
        object.__setattr__(self, "parameters", tuple(self.parameters))
        if not self.parameters:
            raise UncertaintyError("an uncertainty spec needs at least one uncertain parameter")
        seen, names = set(), set()
        for p in self.parameters:
            if not isinstance(p, UncertainParameter):
                raise UncertaintyError(f"parameters must be UncertainParameter; got {p!r}")
            for path in p.paths:
                if path in seen:
                    raise UncertaintyError(f"uncertain parameter {path!r} is given twice")
                seen.add(path)
            if p.name in names:
                raise UncertaintyError(f"uncertain parameter name {p.name!r} is given twice")
            names.add(p.name)

    def __len__(self):
        return len(self.parameters)

    @property
    def names(self) -> tuple[str, ...]:
        """The parameters' names (a single path, or the name of a shared one)."""
        return tuple(p.name for p in self.parameters)

    @property
    def varying(self) -> tuple[int, ...]:
        """Indices of the parameters with a spread (all but point masses): SALib's variables."""
        return tuple(i for i, p in enumerate(self.parameters) if not p.is_constant)

    def salib_problem(self) -> dict:
        """SALib's problem dict over :attr:`varying`: ``num_vars``, ``names``, ``bounds``, ``dists``."""
        chosen = [self.parameters[i] for i in self.varying]
        return {
            "num_vars": len(chosen),
            "names": [p.name for p in chosen],
            "bounds": [p.salib()[1] for p in chosen],
            "dists": [p.salib()[0] for p in chosen],
        }

    @property
    def centres(self) -> np.ndarray:
        """Each distribution's mean, shape (n_params,)."""
        return np.array([p.centre for p in self.parameters], dtype=float)


# -- the gripper, extended by the uncertain parameters ----------------------------------------


@dataclass(frozen=True, eq=False)
class UncertainGripper:
    """A gripper whose design space is the original one plus the uncertain parameters.

    Attributes
    ----------
    base : Gripper
        The original gripper.
    spec : UncertaintySpec
    gripper : Gripper
        The extended gripper: the original variables (less any whose every target is uncertain:
        those targets move to the uncertain parameters' variables), then one variable per
        uncertain parameter, named ``"~<name>"``.
    kept : tuple of int
        The original variables kept, in order: columns ``0 .. len(kept) - 1`` of an extended design.
    base_variable : tuple of int or None
        Per uncertain parameter, the original variable that sets it (None: none does).
    nominal : ndarray, shape (n_params,)
        Per uncertain parameter, the gripper's own value (used where no variable sets it).
    """

    base: Gripper
    spec: UncertaintySpec
    gripper: Gripper
    kept: tuple[int, ...]
    base_variable: tuple[int | None, ...]
    nominal: np.ndarray

    def designs(self, designs, samples) -> np.ndarray:
        """Extended designs: every design with every sample, shape ``designs.shape[:-1] + (n_samples, n_ext)``.

        Parameters
        ----------
        designs : array_like, shape (..., n_variables of the base gripper)
        samples : array_like, shape (n_samples, n_params)
            Parameter values (offsets for ``offset`` parameters), columns in ``spec`` order.
        """
        designs = np.asarray(designs, dtype=float)
        samples = np.asarray(samples, dtype=float)
        n_var, n_par = self.base.n_variables, len(self.spec)
        if designs.ndim < 1 or designs.shape[-1] != n_var:
            raise UncertaintyError(f"designs must have shape (..., {n_var}); got {designs.shape}")
        if samples.ndim != 2 or samples.shape[1] != n_par:
            raise UncertaintyError(f"samples must have shape (n_samples, {n_par}); got {samples.shape}")
        lead, n = designs.shape[:-1], samples.shape[0]
        out = np.empty(lead + (n, len(self.kept) + n_par))
        out[..., : len(self.kept)] = designs[..., None, list(self.kept)]
        for k, (p, v) in enumerate(zip(self.spec.parameters, self.base_variable, strict=True)):
            column = len(self.kept) + k
            base = designs[..., None, v] if v is not None else self.nominal[k]
            out[..., column] = base + samples[:, k] if p.offset else samples[:, k]
        return out


def uncertain_gripper(gripper: Gripper, spec: UncertaintySpec) -> UncertainGripper:
    """Extend ``gripper``'s design space by the uncertain parameters of ``spec``.

    Every route element parameter (x, y, radius, mu, journal_radius, mu_bushing) and every
    joint origin (x, y) can be a design variable's target, so every one can be uncertain: the
    compiled kernels and :func:`tendon_model.stroke_metrics` then evaluate designs x samples in
    one vectorised call.

    Raises
    ------
    UncertaintyError
        A path the gripper does not have; a parameter a design variable sets without ``offset``
        (the error's ``key`` is the parameter's name).
    """
    if not isinstance(gripper, Gripper):
        raise UncertaintyError(f"`gripper` must be a Gripper; got {type(gripper).__name__}")
    if not isinstance(spec, UncertaintySpec):
        raise UncertaintyError(f"`spec` must be an UncertaintySpec; got {type(spec).__name__}")
    setter = {t: i for i, v in enumerate(gripper.variables) for t in v.targets}
    names = [f"{e.name}.{q}" for e in gripper.route.elements for q in e.parameters]
    names += [f"{j.name}.{q}" for j in gripper.joints for q in ("x", "y")]
    nominal, base_variable = [], []
    for p in spec.parameters:
        values = []
        for path in p.paths:
            try:
                values.append(gripper.value(path))
            except ValueError:
                raise UncertaintyError(
                    f"uncertain parameter {p.name!r}: gripper {gripper.name!r} has no parameter {path!r}; "
                    f"expected one of {', '.join(names)}",
                    key=p.name,
                ) from None
        setters = {setter.get(path) for path in p.paths}
        v = setter.get(p.paths[0])
        if v is not None and not p.offset:
            raise UncertaintyError(
                f"uncertain parameter {p.name!r} is set by design variable {gripper.variables[v].name!r}: give its "
                "uncertainty as a tolerance around the design's value (offset = true)",
                key=p.name,
            )
        if len(p.paths) > 1 and (setters != {None} or (p.offset and len(set(values)) > 1)):
            raise UncertaintyError(
                f"uncertain parameter {p.name!r}: a shared value needs parameters no design variable sets"
                + (" and, with offset, of equal nominal values" if p.offset else ""),
                key=p.name,
            )
        nominal.append(values[0])
        base_variable.append(v)
    uncertain = {path for p in spec.parameters for path in p.paths}
    variables, kept = [], []
    for i, v in enumerate(gripper.variables):
        targets = tuple(t for t in v.targets if t not in uncertain)
        if targets:
            variables.append(Variable(v.name, targets, v.lower, v.upper, v.initial))
            kept.append(i)
    for p, value, v in zip(spec.parameters, nominal, base_variable, strict=True):
        if v is not None:  # bounds as the design space has them (never enforced by the model)
            source = gripper.variables[v]
            low, high, initial = source.lower, source.upper, source.initial
        else:  # a nominal range that passes the gripper's own limits; the samples are checked per design
            low, high, initial = value, value + 1e-9 * max(1.0, abs(value)), value
        variables.append(Variable(f"~{p.name}", p.paths, low, high, initial))
    extended = gripper.replace(variables=tuple(variables), designs={})
    return UncertainGripper(gripper, spec, extended, tuple(kept), tuple(base_variable), np.array(nominal))


def sample_problem(ug: UncertainGripper, designs, samples, design_names=None) -> tuple[int, str, str] | None:
    """The first uncertain parameter whose samples give some design a value the model refuses.

    Samples are seeded and drawn once (:class:`tendon_model.analysis.robust.RobustSpec`,
    :func:`tendon_model.analysis.sobol.sobol_samples`), so a sample outside the model's limits fails every
    evaluation the same way, and checking them once, before any evaluation, says which parameter is at fault.

    Parameters
    ----------
    ug : UncertainGripper
    designs : array_like, shape (n_designs, n_variables of the base gripper)
        The designs the samples are applied to (for a study: its bounds and initial design, the
        extremes the offsets are added to).
    samples : array_like, shape (n_samples, n_params)
    design_names : sequence of str, optional
        The designs' names, for the message (default: their indices).

    Returns
    -------
    (int, str, str) or None
        The parameter's index in ``ug.spec``, the field of its distribution to blame (``"low"``,
        ``"high"``, ``"mean"``, ``"sd"``; ``""`` for a pulley's alpha or journal) and why
        (``"sample 3 of 48 sets theta1.y to 1.2e+06 (design 0), which must be within ..."``);
        None when every value is accepted: every parameter within its limits
        (:func:`tendon_model.model.route.parameter_problem`: radii, mu, coordinates within
        DESIGN_LIMIT_MM) and every pulley with alpha > 1 and its journal inside it.
    """
    from ..model.geometry import design_parameters
    from ..model.route import PARAMETER_LIMITS, alpha_problem, journal_problem, parameter_problem

    samples = np.asarray(samples, dtype=float)
    ext = ug.designs(np.atleast_2d(np.asarray(designs, dtype=float)), samples)  # (designs, samples, n_ext)
    kinds = {e.name: e.kind for e in ug.base.route.elements}
    first, n = len(ug.kept), len(samples)

    def label(d):
        return f"design {design_names[d]!r}" if design_names is not None else f"design {int(d)}"

    def blame(k, value, d, s, check):
        p = ug.spec.parameters[k]
        if p.kind == "uniform":  # too high only beyond +DESIGN_LIMIT_MM; every other limit is a lowest value
            return "high" if value > DESIGN_LIMIT_MM else "low"
        return "sd" if check(value - samples[s, k] + p.mean) is None else "mean"

    for k, p in enumerate(ug.spec.parameters):
        values = ext[..., first + k]
        for path in p.paths:
            owner, _, parameter = path.partition(".")
            kind = kinds.get(owner, "joint")

            def check(v, kind=kind, parameter=parameter):
                return parameter_problem(kind, parameter, float(v))

            # one vectorised pass; the scalar check only for the first value it flags
            ok = np.abs(values) <= DESIGN_LIMIT_MM
            if (kind, parameter) in PARAMETER_LIMITS:
                low, inclusive, _ = PARAMETER_LIMITS[(kind, parameter)]
                ok &= values >= low if inclusive else values > low
            for d, s in np.argwhere(~ok):
                v = float(values[d, s])
                why = check(v)
                if why:
                    field_ = blame(k, v, d, s, check)
                    return k, field_, f"sample {s} of {n} sets {path} to {v:g} ({label(d)}), which {why}"
    params = design_parameters(ug.gripper, ext)
    for e in ug.base.route.elements:
        paths = [f"{e.name}.{q}" for q in ("radius", "journal_radius", "mu_bushing")]
        owners = [k for k, p in enumerate(ug.spec.parameters) if set(p.paths) & set(paths)]
        if e.kind != "pulley" or not owners:
            continue
        r, rj, mu = (np.broadcast_to(params.get(q, getattr(e, q.partition(".")[2])), ext.shape[:-1]) for q in paths)
        ok = (r / (rj * mu) > 1) & (rj < r)
        if not ok.all():
            d, s = np.argwhere(~ok)[0]
            a, b, c = float(r[d, s]), float(rj[d, s]), float(mu[d, s])
            why = alpha_problem(a, b, c) or f"journal_radius {journal_problem(a, b)}"
            return (
                owners[0],
                "",
                (
                    f"sample {s} of {n} gives pulley {e.name!r} radius {a:g}, journal_radius {b:g}, mu_bushing {c:g} "
                    f"({label(d)}), which {why}"
                ),
            )
    return None


def gripper_model(ug: UncertainGripper, designs, outputs=OUTPUTS, n_grid: int | None = None) -> Callable:
    """A model function for :func:`tendon_model.analysis.sobol.sobol_analysis`: samples -> outputs per design, sample.

    One call of :func:`tendon_model.design_objectives` and/or :func:`tendon_model.stroke_metrics`
    on all ``designs x samples`` extended designs (:meth:`UncertainGripper.designs`).

    Parameters
    ----------
    ug : UncertainGripper
    designs : array_like, shape (n_designs, n_variables)
    outputs : sequence of str
        Of :data:`OUTPUTS`.
    n_grid : int, optional
        Points per joint of the stroke grid (default :data:`tendon_model.model.gripper.STROKE_GRID_POINTS`).

    Returns
    -------
    callable
        ``model(samples (n, n_params)) -> {output: array (n_designs, n)}``.
    """
    from ..model.cost import design_objectives
    from ..model.gripper import STROKE_GRID_POINTS
    from ..model.stroke import stroke_metrics

    bad = [o for o in outputs if o not in OUTPUTS]
    if bad:
        raise UncertaintyError(f"unknown outputs {bad}; expected some of {', '.join(OUTPUTS)}")
    designs = np.asarray(designs, dtype=float)
    n_grid = STROKE_GRID_POINTS if n_grid is None else n_grid

    def chunk(samples):
        ext = ug.designs(designs, samples)
        out = {}
        try:
            if "fte" in outputs:
                out["fte"] = design_objectives(ug.gripper, ext).fte
            if {"fte_min", "contact_min"} & set(outputs):
                m = stroke_metrics(ug.gripper, ext, n_grid)
                out["fte_min"], out["contact_min"] = m.fte_min, m.contact_min
        except ValueError as exc:  # a sample outside a parameter's range (a negative mu, alpha <= 1)
            raise UncertaintyError(f"the parameter samples give a gripper the model rejects: {exc}") from None
        return out

    def model(samples):
        # in chunks of samples: one vectorised call each, memory bounded by MODEL_CHUNK_ROWS rows
        step = max(1, MODEL_CHUNK_ROWS // max(1, len(designs)))
        parts = [chunk(samples[k : k + step]) for k in range(0, max(len(samples), 1), step)]
        return {o: np.concatenate([p[o] for p in parts], axis=-1) for o in outputs}

    return model
