"""Robust objectives: the FTE and the worst FTE over the stroke under parameter uncertainty.

Model layer: numpy, no files. A :class:`RobustSpec` is an uncertainty spec
(:class:`~tendon_model.analysis.uncertainty.UncertaintySpec`), a sample count, a seed and a quantile. Its
samples are drawn once, when it is made (common random numbers): every call of
:func:`robust_values` evaluates every design on the same samples, so an optimiser sees a
deterministic function of the design.

``designs (n) x samples (m)`` are one array of ``n * m`` extended designs
(:func:`~tendon_model.analysis.uncertainty.uncertain_gripper`), evaluated by one call of
:func:`tendon_model.design_objectives` and, for the whole-stroke outputs, one of
:func:`tendon_model.stroke_metrics`.

A sample with no tendon path transmits nothing: its FTE and worst FTE count as 0 and it does
not keep contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.contact import in_contact
from ..model.gripper import STROKE_GRID_POINTS, Gripper
from .uncertainty import UncertainGripper, UncertaintyError, UncertaintySpec, uncertain_gripper

__all__ = [
    "ROBUST_OBJECTIVES",
    "ROBUST_STROKE_OBJECTIVES",
    "MAX_SAMPLES",
    "RobustSpec",
    "random_samples",
    "robust_values",
    "robust_summary",
    "summary_line",
]

ROBUST_OBJECTIVES = (
    "fte_mean_robust",
    "fte_q10_robust",
    "fte_min_stroke_mean_robust",
    "fte_min_stroke_q10_robust",
    "contact_probability_robust",
)
"""Names of the values :func:`robust_values` computes (``q10``: the spec's quantile, 0.1 by default)."""

ROBUST_STROKE_OBJECTIVES = frozenset(ROBUST_OBJECTIVES[2:])
"""Those that need the whole stroke (:func:`tendon_model.stroke_metrics`)."""

MAX_SAMPLES = 100_000
"""Most samples per design: each one is a full model evaluation of every design."""


def random_samples(spec: UncertaintySpec, n_samples: int, seed: int) -> np.ndarray:
    """``n_samples`` independent draws of every parameter of ``spec``, seeded.

    Parameters
    ----------
    spec : UncertaintySpec
    n_samples : int
        At least 1.
    seed : int
        Seeds :func:`numpy.random.default_rng`; the same seed gives the same samples.

    Returns
    -------
    ndarray, shape (n_samples, len(spec))
        Columns in ``spec`` order; a point mass (normal, sd = 0) is its mean exactly.
    """
    rng = np.random.default_rng(seed)
    out = np.empty((n_samples, len(spec)))
    for k, p in enumerate(spec.parameters):
        if p.kind == "uniform":
            out[:, k] = rng.uniform(p.low, p.high, n_samples)
        elif p.sd == 0:
            out[:, k] = p.mean
        else:
            out[:, k] = rng.normal(p.mean, p.sd, n_samples)
    return out


@dataclass(frozen=True, eq=False)
class RobustSpec:
    """The uncertainty a study's robust objectives are estimated over, with its fixed samples.

    Parameters
    ----------
    spec : UncertaintySpec
        The uncertain parameters.
    n_samples : int
        Samples per design, in [1, MAX_SAMPLES].
    seed : int
        Seeds the samples, in [0, 2^32).
    quantile : float
        The low quantile of the ``*_q10_robust`` objectives, in (0, 1); default 0.1.

    Attributes
    ----------
    samples : ndarray, shape (n_samples, len(spec))
        Drawn once (:func:`random_samples`): the common random numbers of every evaluation.

    Raises
    ------
    UncertaintyError
        A bad argument; the message names it.
    """

    spec: UncertaintySpec
    n_samples: int
    seed: int
    quantile: float = 0.1
    samples: np.ndarray = field(init=False, repr=False)
    _extended: dict = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.spec, UncertaintySpec):
            raise UncertaintyError(f"`spec` must be an UncertaintySpec; got {type(self.spec).__name__}")
        n = self.n_samples
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= MAX_SAMPLES:
            raise UncertaintyError(f"`n_samples` must be an integer in [1, {MAX_SAMPLES}]; got {n!r}")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or not 0 <= s < 2**32:
            raise UncertaintyError(f"`seed` must be an integer in [0, 2^32); got {s!r}")
        q = self.quantile
        if isinstance(q, bool) or not isinstance(q, int | float) or not math.isfinite(q) or not 0 < q < 1:
            raise UncertaintyError(f"`quantile` must be a number in (0, 1); got {q!r}")
        object.__setattr__(self, "n_samples", int(n))
        object.__setattr__(self, "seed", int(s))
        object.__setattr__(self, "quantile", float(q))
        samples = random_samples(self.spec, self.n_samples, self.seed)
        samples.setflags(write=False)
        object.__setattr__(self, "samples", samples)

    def extended(self, gripper: Gripper) -> UncertainGripper:
        """``gripper`` extended by the uncertain parameters (made once per gripper)."""
        key = gripper.sha256
        if key not in self._extended:
            self._extended[key] = uncertain_gripper(gripper, self.spec)
        return self._extended[key]

    @classmethod
    def from_dict(cls, data: dict) -> RobustSpec:
        """The spec :meth:`to_dict` wrote (the same seed: the same samples)."""
        from .uncertainty import UncertainParameter

        parameters = [
            UncertainParameter(**{k: tuple(v) if k == "path" and isinstance(v, list) else v for k, v in p.items()})
            for p in data["parameters"]
        ]
        return cls(UncertaintySpec(parameters), data["samples"], data["seed"], data["quantile"])

    def to_dict(self) -> dict:
        """The spec as plain data (for the runs row): samples, seed, quantile, parameters."""
        return {
            "samples": self.n_samples,
            "seed": self.seed,
            "quantile": self.quantile,
            "parameters": [
                {k: v for k, v in vars(p).items() if v is not None and not (k == "offset" and v is False)}
                for p in self.spec.parameters
            ],
        }


def robust_values(
    gripper: Gripper, designs, robust: RobustSpec, stroke: bool = True, n: int = STROKE_GRID_POINTS
) -> tuple[dict, np.ndarray, int]:
    """Every robust value of ``designs`` over ``robust``'s samples, from one model call each.

    Parameters
    ----------
    gripper : Gripper
        The nominal gripper.
    designs : array_like, shape (..., n_variables)
    robust : RobustSpec
    stroke : bool
        Also the whole-stroke values (worst FTE, contact probability).
    n : int
        Stroke grid points per joint.

    Returns
    -------
    values : dict of str to ndarray, shape (...)
        ``fte_mean_robust``, ``fte_q10_robust`` (the FTE's mean and ``robust.quantile`` quantile
        over the samples); with ``stroke``, ``fte_min_stroke_mean_robust``,
        ``fte_min_stroke_q10_robust`` (the same of the worst FTE over the stroke) and
        ``contact_probability_robust`` (share of samples with a tendon path and every pulley in
        contact over the whole stroke grid, by :func:`tendon_model.model.contact.in_contact`).
    valid : ndarray of bool, shape (...)
        At least one sample has a tendon path.
    n_configurations : float
        Joint configurations evaluated per design: samples x configurations per sample.

    Raises
    ------
    UncertaintyError
        A sample the model rejects (a parameter out of its range).
    """
    from ..model.checks import as_designs, grid_points
    from ..model.cost import design_objectives_rows
    from ..model.plan import as_rows, check_values, gripper_plan
    from ..model.stroke import stroke_metrics_rows

    if not isinstance(robust, RobustSpec):
        raise UncertaintyError(f"`robust` must be a RobustSpec; got {type(robust).__name__}")
    ug = robust.extended(gripper)
    ext = ug.designs(designs, robust.samples)
    q = robust.quantile
    try:
        # the extended designs, checked once (as design_objectives and stroke_metrics would each check them)
        extended = ug.gripper
        plan = gripper_plan(extended)
        ext = as_designs(ext, plan.n_variables)
        rows = as_rows(ext, plan.n_variables)
        check_values(plan, extended, ext, rows)
        obj = design_objectives_rows(extended, ext, rows)
        fte = np.where(obj.valid, obj.fte, 0.0)
        values = {"fte_mean_robust": fte.mean(axis=-1), "fte_q10_robust": np.quantile(fte, q, axis=-1)}
        per_sample = 1 + len(plan.constraints)
        valid = obj.valid.any(axis=-1)
        if stroke:
            m = stroke_metrics_rows(extended, ext, grid_points(n, extended.n_joints))
            fte_min = np.where(m.valid, m.fte_min, 0.0)
            contact = m.valid & np.all(in_contact(m.contact_min_per_pulley), axis=-1)
            values.update(
                fte_min_stroke_mean_robust=fte_min.mean(axis=-1),
                fte_min_stroke_q10_robust=np.quantile(fte_min, q, axis=-1),
                contact_probability_robust=contact.mean(axis=-1),
            )
            per_sample += m.n_configurations_evaluated
            valid = valid & m.valid.any(axis=-1)
    except ValueError as exc:
        if isinstance(exc, UncertaintyError):
            raise
        raise UncertaintyError(f"the uncertainty samples give a gripper the model rejects: {exc}") from None
    return values, valid, robust.n_samples * per_sample


def robust_summary(gripper: Gripper, design, robust: RobustSpec, n: int = STROKE_GRID_POINTS) -> dict:
    """One design's nominal and robust figures: what a robust design gives up and gains.

    Parameters
    ----------
    gripper : Gripper
    design : array_like, shape (n_variables,)
    robust : RobustSpec
    n : int
        Stroke grid points per joint.

    Returns
    -------
    dict
        ``fte`` and ``fte_min_stroke`` (nominal; NaN without a tendon path), ``contact_stroke``
        (nominal contact over the whole stroke), and every value of :func:`robust_values`.
    """
    from ..model.cost import design_objectives
    from ..model.stroke import stroke_metrics

    x = np.asarray(design, dtype=float)
    obj = design_objectives(gripper, x)
    m = stroke_metrics(gripper, x, n)
    values, _, _ = robust_values(gripper, x, robust, True, n)
    return {
        "fte": float(obj.fte),
        "fte_min_stroke": float(m.fte_min),
        "contact_stroke": bool(m.valid and in_contact(m.contact_min)),
        **{k: float(v) for k, v in values.items()},
    }


def summary_line(summary: dict, robust: RobustSpec) -> str:
    """:func:`robust_summary` as one sentence for a run's message."""
    q = f"{100 * robust.quantile:g} %"
    return (
        f"over {robust.n_samples} uncertainty samples (seed {robust.seed}) the best design has FTE mean "
        f"{summary['fte_mean_robust']:.4f}, {q} quantile {summary['fte_q10_robust']:.4f}; worst stroke FTE mean "
        f"{summary['fte_min_stroke_mean_robust']:.4f}, {q} quantile {summary['fte_min_stroke_q10_robust']:.4f}; "
        f"contact probability {summary['contact_probability_robust']:.3f} (nominal: FTE {summary['fte']:.4f}, "
        f"worst {summary['fte_min_stroke']:.4f})"
    )
