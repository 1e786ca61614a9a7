"""Global (Sobol) sensitivity of any model function to a gripper's uncertain parameters: samples, indices, intervals.

Model layer: numpy (and SALib for the Sobol design and estimators), no files, no plotting.
:func:`sobol_analysis` -- Saltelli's sampling scheme on a scrambled Sobol sequence
(:func:`SALib.sample.sobol.sample`) and the first-order and total indices with bootstrap
confidence intervals (:func:`SALib.analyze.sobol.analyze`: the estimators of Saltelli et al.
2010, "Variance based sensitivity analysis of model output", CPC 181, and Jansen 1999), for
any model function ``samples (n, d) -> {output: array (..., n)}``; the leading axes (one per
design) are analysed one by one, from one model call. The uncertain parameters and the model
function of a gripper are :mod:`tendon_model.analysis.uncertainty`'s.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import UncertaintyError
from .uncertainty import MODEL_CHUNK_ROWS, UncertaintySpec

__all__ = [
    "MAX_N_BASE",
    "SOBOL_MEMORY_BUDGET_BYTES",
    "SobolResult",
    "sobol_analysis",
    "sobol_samples",
    "sobol_indices",
    "bootstrap_counts",
    "check_n_base",
    "check_sobol_memory",
    "sobol_memory_bytes",
]


MAX_N_BASE = 2**20
"""Largest ``n_base``: (2 d + 2) 2^20 samples is already ~19 million model evaluations for d = 8."""


SOBOL_MEMORY_BUDGET_BYTES = 4 * 2**30
"""Memory an analysis may take (4 GiB): :func:`check_sobol_memory` refuses a size whose
:func:`sobol_memory_bytes` exceeds it before anything is allocated (n_base = 2^20 on
8 parameters and 3 designs ended in a MemoryError after 37 s)."""


def check_n_base(n_base, where: str = "n_base") -> int:
    """``n_base`` as an int: a power of two in [2, MAX_N_BASE].

    SALib's Sobol sampler only warns for other counts ("Convergence properties of the Sobol'
    sequence is only valid if N is equal to 2^n"); its balance properties, and so the
    estimators' convergence, need a power of two, so anything else is refused here.
    """
    if isinstance(n_base, bool) or not isinstance(n_base, int | np.integer):
        raise UncertaintyError(f"{where} must be an integer power of two (2^k, k >= 1); got {n_base!r}")
    n_base = int(n_base)
    if n_base < 2 or n_base & (n_base - 1):
        raise UncertaintyError(f"{where} must be a power of two (2^k, k >= 1), as Sobol' sequences need; got {n_base}")
    if n_base > MAX_N_BASE:
        raise UncertaintyError(f"{where} must be at most 2^20 = {MAX_N_BASE} (MAX_N_BASE); got {n_base}")
    return n_base


@dataclass(frozen=True)
class SobolResult:
    """First-order and total Sobol indices, per output, design (leading axes) and parameter.

    Attributes
    ----------
    outputs : tuple of str
    names : tuple of str
        The parameters' names (:attr:`UncertaintySpec.names`).
    S1, S1_conf, ST, ST_conf : dict of str to ndarray, shape (..., n_params)
        Per output: the indices and the half-widths of their bootstrap confidence intervals
        (``conf_level``). A point-mass parameter has 0 everywhere.
    n_base, n_samples, seed : int
    conf_level : float
    mean, std : dict of str to ndarray, shape (...)
        Each output's sample mean and standard deviation over the base samples (matrix A).
    timings : dict of str to float
        Wall time (s) of ``sampling``, ``model``, ``analysis`` and ``total`` (the rest is glue).
    """

    outputs: tuple[str, ...]
    names: tuple[str, ...]
    S1: dict
    S1_conf: dict
    ST: dict
    ST_conf: dict
    n_base: int
    n_samples: int
    seed: int
    conf_level: float
    mean: dict
    std: dict
    timings: dict = field(default_factory=dict)


def sobol_memory_bytes(n_params: int, n_base: int, n_designs: int, n_outputs: int, num_resamples: int = 100) -> int:
    """Peak memory (bytes) of a Sobol analysis, an upper estimate of what it holds at once.

    ``n = (n_params + 2) n_base`` samples: SALib's design and our copy (``2 n n_params`` floats);
    every output for every design (``n n_designs n_outputs``); per analysed row, the bootstrap
    counts and the estimator's columns (``num_resamples n_base`` and ``3 (2 n_params + 4) n_base``),
    with half as much again for temporaries; the model's working set (:data:`MODEL_CHUNK_ROWS` rows
    of 8 kB). Measured on the shipped analysis (8 parameters, 3 designs, 3 outputs): peak growth
    252 MiB at n_base 8192 (estimate 295), 356 MiB at 32768 (estimate 409); test_uncertainty.py
    checks a measured growth against it.
    """
    n = (n_params + 2) * n_base
    floats = 2 * n * n_params + n * n_designs * n_outputs + num_resamples * n_base + 3 * (2 * n_params + 4) * n_base
    return 12 * floats + 8192 * MODEL_CHUNK_ROWS


def check_sobol_memory(n_params: int, n_base: int, n_designs: int, n_outputs: int, where: str = "n_base") -> None:
    """Refuse an analysis size whose :func:`sobol_memory_bytes` exceeds
    :data:`SOBOL_MEMORY_BUDGET_BYTES`, before anything is allocated."""
    need = sobol_memory_bytes(n_params, n_base, n_designs, n_outputs)
    if need > SOBOL_MEMORY_BUDGET_BYTES:
        raise UncertaintyError(
            f"{where}: {n_base} with {n_params} parameters, {n_designs} designs and {n_outputs} outputs needs about "
            f"{need / 2**30:.1f} GiB, more than the analysis memory budget of "
            f"{SOBOL_MEMORY_BUDGET_BYTES / 2**30:.0f} GiB (SOBOL_MEMORY_BUDGET_BYTES): lower n_base, or analyse "
            "fewer designs or parameters"
        )


def sobol_samples(spec: UncertaintySpec, n_base: int, seed: int) -> np.ndarray:
    """Saltelli's design on a scrambled Sobol sequence, in parameter units: shape ((d + 2) n_base, n_params)
    with d the number of :attr:`UncertaintySpec.varying` parameters (point masses are their mean)."""
    from SALib.sample import sobol as sobol_sample

    n_base = check_n_base(n_base)
    problem = spec.salib_problem()
    out = np.tile(spec.centres, (n_base * (problem["num_vars"] + 2), 1))
    if problem["num_vars"]:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # never let a SALib warning pass silently
            values = sobol_sample.sample(problem, n_base, calc_second_order=False, scramble=True, seed=seed)
        out[:, list(spec.varying)] = values
    return out


def bootstrap_counts(n_base: int, num_resamples: int, seed: int) -> np.ndarray:
    """How often each of the ``n_base`` base samples appears in each bootstrap resample, shape
    ``(num_resamples, n_base)``: the resamples :func:`SALib.analyze.sobol.analyze` draws with
    ``seed`` (``default_rng(seed).integers(N, size=(N, num_resamples))``, column k = resample k)."""
    r = np.random.default_rng(seed).integers(n_base, size=(n_base, num_resamples))
    flat = (r + n_base * np.arange(num_resamples)).T.ravel()
    return np.bincount(flat, minlength=num_resamples * n_base).reshape(num_resamples, n_base).astype(float)


def sobol_indices(y, d: int, n_base: int, counts: np.ndarray, z: float) -> np.ndarray:
    """S1, S1_conf, ST, ST_conf (each shape ``(d,)``) of one output ``y`` of Saltelli's design
    without second order (rows A, AB_1..AB_d, B per base sample), as SALib computes them.

    S1_j = mean(B (AB_j - A)) / var(A, B) (Saltelli et al. 2010) and ST_j = mean((A - AB_j)^2) /
    (2 var(A, B)) (Jansen 1999), on the output standardised as SALib does; the confidence half-width
    is ``z`` times the standard deviation (ddof 1) of the estimates over the bootstrap resamples
    ``counts`` (:func:`bootstrap_counts`). A resampled mean is ``counts @ values / n_base``: one
    matrix product for every resample and parameter instead of SALib's loop over parameters with
    an ``(n_base, num_resamples)`` array each.
    """
    y = np.asarray(y, dtype=float)
    y = (y - y.mean()) / y.std()
    step = d + 2
    A, B = y[0::step], y[step - 1 :: step]
    AB = np.stack([y[j + 1 :: step] for j in range(d)], axis=1)
    eps = np.finfo(float).eps
    columns = np.column_stack([B[:, None] * (AB - A[:, None]), (A[:, None] - AB) ** 2, A, A * A, B, B * B])
    full = columns.mean(axis=0)
    boot = counts @ columns / n_base

    def indices(m):
        first, total = m[..., :d], 0.5 * m[..., d : 2 * d]
        a, a2, b, b2 = (m[..., 2 * d + k] for k in range(4))
        var = (a2 + b2) / 2 - ((a + b) / 2) ** 2
        var = np.asarray(var)[..., None]
        ok = var > eps
        safe = np.where(ok, var, 1.0)
        return np.where(ok, first / safe, 0.0), np.where(ok, total / safe, 0.0)

    s1, st = indices(full)
    s1_boot, st_boot = indices(boot)
    return np.stack([s1, z * s1_boot.std(axis=0, ddof=1), st, z * st_boot.std(axis=0, ddof=1)])


def _design_label(row: int, lead: tuple, names) -> str:
    """A design for messages: its name (``'ga-best'``), else its index as plain integers (``2``, ``(1, 0)``)."""
    if names is not None and len(lead) == 1 and row < len(names):
        return repr(names[row])
    index = tuple(int(i) for i in np.unravel_index(row, lead)) if lead else ()
    return str(index[0]) if len(index) == 1 else str(index)


def sobol_analysis(
    spec: UncertaintySpec,
    model: Callable[[np.ndarray], Mapping[str, np.ndarray]],
    n_base: int,
    seed: int,
    num_resamples: int = 100,
    conf_level: float = 0.95,
    design_names=None,
) -> SobolResult:
    """Sobol indices (first order S1, total ST, bootstrap confidence intervals) of a model's outputs.

    Samples with :func:`sobol_samples` ((d + 2) n_base points, one model call), then estimates
    per output and per leading index with :func:`sobol_indices`: SALib's estimators
    (:func:`SALib.analyze.sobol.analyze`, no second order; S1 after Saltelli et al. 2010, ST after
    Jansen 1999) and its seeded bootstrap with ``num_resamples`` resamples, the resampled means
    computed as one matrix product (the tests check the numbers against SALib's own).

    Parameters
    ----------
    spec : UncertaintySpec
    model : callable
        ``samples (n, n_params) -> {output: array (..., n)}``: any leading axes (one per design).
    n_base : int
        A power of two (:func:`check_n_base`).
    seed : int
        Seeds the scrambled Sobol sequence and the bootstrap.
    design_names : sequence of str, optional
        Names of the designs along a single leading axis, for messages.

    Raises
    ------
    UncertaintyError
        A bad ``n_base`` or ``seed``, a model output of the wrong shape or with non-finite values
        (a sample with no tendon path).
    """
    from scipy.stats import norm

    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**32:
        raise UncertaintyError(f"seed must be an integer in [0, 2^32); got {seed!r}")
    seed = int(seed)
    n_base = check_n_base(n_base)
    check_sobol_memory(len(spec), n_base, 1, 1)  # the model's outputs add to it: its callers check those
    start = time.perf_counter()
    samples = sobol_samples(spec, n_base, seed)
    t_sample = time.perf_counter()
    outputs = model(samples)
    t_model = time.perf_counter()
    problem = spec.salib_problem()
    varying = list(spec.varying)
    n = len(samples)
    S1, S1c, ST, STc, mean, std = {}, {}, {}, {}, {}, {}
    analysis = 0.0
    counts = None
    z = float(norm.ppf(0.5 + conf_level / 2))
    for name, y in outputs.items():
        y = np.asarray(y, dtype=float)
        if y.ndim < 1 or y.shape[-1] != n:
            raise UncertaintyError(f"model output {name!r} must have shape (..., {n}); got {y.shape}")
        lead = y.shape[:-1]
        flat = y.reshape(-1, n)
        bad = ~np.isfinite(flat)
        if bad.any():
            row = int(np.argmax(bad.any(axis=1)))
            raise UncertaintyError(
                f"model output {name!r} is not finite for {int(bad[row].sum())} of {n} samples of design "
                f"{_design_label(row, lead, design_names)} (no tendon path there): narrow the distributions"
            )
        res = np.zeros((4, len(flat), len(spec)))
        t0 = time.perf_counter()
        if counts is None:
            counts = bootstrap_counts(n_base, num_resamples, seed)
        for r, row in enumerate(flat):
            if problem["num_vars"] and np.ptp(row) > 0:
                res[:, r, varying] = sobol_indices(row, problem["num_vars"], n_base, counts, z)
        analysis += time.perf_counter() - t0
        base = flat[:, :n_base]  # matrix A of the design: an unbiased sample of the output
        for store, k in zip((S1, S1c, ST, STc), range(4), strict=True):
            store[name] = res[k].reshape(lead + (len(spec),))
        mean[name] = base.mean(axis=1).reshape(lead)
        std[name] = base.std(axis=1).reshape(lead)
    total = time.perf_counter() - start
    return SobolResult(
        outputs=tuple(outputs),
        names=spec.names,
        S1=S1,
        S1_conf=S1c,
        ST=ST,
        ST_conf=STc,
        n_base=n_base,
        n_samples=n,
        seed=seed,
        conf_level=conf_level,
        mean=mean,
        std=std,
        timings={"sampling": t_sample - start, "model": t_model - t_sample, "analysis": analysis, "total": total},
    )
