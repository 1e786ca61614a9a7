"""Uncertain parameters (tendon_model/analysis/uncertainty.py): validation, and that applying a sample
matrix through the extended gripper changes exactly the named parameters.

The reference is the scalar oracle (tests/oracle.py, the model's equations on plain floats) of
``g.with_values`` / ``g.with_design``: an independent computation, so agreement is to rounding
(1e-12, the kernel-versus-numpy tolerance of tests/test_kernels.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy_engine import design_objectives_numpy, evaluate_numpy
from oracle import scalar_evaluate, taut_fixed_points

from tendon_model import design_objectives, evaluate, paper_gripper, stroke_metrics
from tendon_model.analysis.sobol import check_n_base, sobol_samples
from tendon_model.analysis.uncertainty import UncertainParameter, UncertaintyError, UncertaintySpec, uncertain_gripper

P = UncertainParameter
TOLERANCE = 1e-12  # rounding only: the same equations (tests/test_kernels.py's tolerance)


def spec():
    return UncertaintySpec(
        [
            P(("RP0.mu", "RP1.mu", "RP2.mu", "RP3.mu"), "uniform", 0.15, 0.25, name="pin mu"),
            P("P1.mu_bushing", "uniform", 0.06, 0.10),
            P("P2.journal_radius", "normal", mean=2.8, sd=0.1),
            P("theta1.y", "normal", mean=-6.9, sd=0.2),
            P("RP1.x", "uniform", -0.1, 0.1, offset=True),
        ]
    )


def _reference_fte(gripper, design, q):
    """The oracle's FTE under ``gripper.wrapping``: the scalar oracle with every element wrapped
    ("paper"), or the brute-force taut path, which must be unique ("taut")."""
    if gripper.wrapping == "paper":
        return scalar_evaluate(gripper, design, q).fte
    paths = taut_fixed_points(gripper, design, q)
    assert len(paths) == 1, paths
    return paths[0].fte


@pytest.mark.parametrize("wrapping", ["taut", "paper"])
def test_samples_change_exactly_the_named_parameters(wrapping):
    """A general property of the extended gripper, under either convention: its FTE is the
    reference's with the named parameters changed. (The paper's optimum has RP2 at its lift-off
    edge, docs/model.md: moving x_RP1 by the tolerance leaves RP2 in some samples, so the two
    conventions give different numbers there, and each is compared with its own oracle.)"""
    g = paper_gripper().replace(wrapping=wrapping)
    ug = uncertain_gripper(g, spec())
    assert ug.gripper.wrapping == wrapping
    designs = np.stack([g.initial_design, g.design("paper-optimum")])
    samples = sobol_samples(spec(), 8, seed=3)[:5]
    ext = ug.designs(designs, samples)
    fte = design_objectives(ug.gripper, ext).fte
    for d, design in enumerate(designs):
        for s, row in enumerate(samples):
            moved = design.copy()
            moved[2] += row[4]  # x_RP1 + tolerance
            values = {f"RP{i}.mu": row[0] for i in range(4)}
            values |= {"P1.mu_bushing": row[1], "P2.journal_radius": row[2], "theta1.y": row[3]}
            ref = g.with_values(values)
            expected = _reference_fte(ref, moved, np.array(ref.design_q))
            assert abs(fte[d, s] - expected) <= TOLERANCE
            # and the other parameters stay the gripper's own
            assert ug.gripper.with_design(ext[d, s]).value("P2.mu_bushing") == g.value("P2.mu_bushing")


def test_uncertain_friction_targets_agree_with_the_numpy_path():
    # the uncertainty analysis makes mu, mu_bushing, journal radius and a joint's y design variables: kernel vs numpy
    g = paper_gripper()
    ug = uncertain_gripper(g, spec())
    ext = ug.designs(g.initial_design[None], sobol_samples(spec(), 16, seed=1))
    q = np.array(g.design_q)
    a, b = evaluate(ug.gripper, ext, q), evaluate_numpy(ug.gripper, ext, q)
    np.testing.assert_allclose(a.fte, b.fte, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(a.wrap, b.wrap, atol=TOLERANCE, rtol=0)
    oa, ob = design_objectives(ug.gripper, ext), design_objectives_numpy(ug.gripper, ext)
    np.testing.assert_allclose(oa.stroke_contact, ob.stroke_contact, atol=TOLERANCE, rtol=0)
    # the whole stroke on the extended gripper: its nominal sample is the original gripper's
    nominal = ug.designs(
        g.initial_design[None], np.array([[0.2, 0.08, g.value("P2.journal_radius"), g.value("theta1.y"), 0.0]])
    )
    m, m0 = stroke_metrics(ug.gripper, nominal[0]), stroke_metrics(g, g.initial_design[None])
    np.testing.assert_allclose(m.fte_min, m0.fte_min, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(m.contact_min, m0.contact_min, atol=TOLERANCE, rtol=0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"path": "RP0.mu", "kind": "beta", "low": 0, "high": 1}, "'RP0.mu': `kind` must be one of uniform, normal"),
        ({"path": "RP0.mu", "kind": "uniform", "low": 0.3, "high": 0.2}, "'RP0.mu': needs low < high"),
        ({"path": "RP0.mu", "kind": "normal", "mean": 0.2, "sd": -0.1}, "'RP0.mu': `sd` must be >= 0"),
        ({"path": "RP0.mu", "kind": "normal", "low": 0.2, "high": 0.3}, "takes mean and sd, not `low`"),
        ({"path": "RP0.mu", "kind": "uniform", "low": 0.2}, "needs `high`"),
        ({"path": "RP0", "kind": "uniform", "low": 0.2, "high": 0.3}, "must be '<element or joint>.<parameter>'"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, message):
    with pytest.raises(UncertaintyError, match=message.replace("(", r"\(")):
        P(**kwargs)


def test_zero_sd_is_a_point_mass():
    p = P("RP0.mu", "normal", mean=0.2, sd=0.0)
    assert p.is_constant
    s = UncertaintySpec([p, P("RP1.mu", "uniform", 0.1, 0.3)])
    samples = sobol_samples(s, 4, seed=0)
    assert samples.shape == (12, 2) and np.all(samples[:, 0] == 0.2)


def test_unknown_paths_and_design_targets_are_refused():
    g = paper_gripper()
    with pytest.raises(UncertaintyError, match="'RP9.mu': gripper 'paper' has no parameter 'RP9.mu'"):
        uncertain_gripper(g, UncertaintySpec([P("RP9.mu", "uniform", 0.1, 0.3)]))
    with pytest.raises(UncertaintyError, match="set by design variable 'x_RP1'.*offset = true"):
        uncertain_gripper(g, UncertaintySpec([P("RP1.x", "uniform", 4, 5)]))
    with pytest.raises(UncertaintyError, match="given twice"):
        UncertaintySpec([P("RP1.mu", "uniform", 0.1, 0.3), P("RP1.mu", "uniform", 0.1, 0.2)])


@pytest.mark.parametrize("n", [0, 1, 3, 1000, 2**21, 4.0, True])
def test_n_base_must_be_a_power_of_two(n):
    with pytest.raises(UncertaintyError, match="n_base must be"):
        check_n_base(n)


def test_our_sobol_estimates_equal_salib_s_own():
    """The matrix-product bootstrap gives SALib's numbers: same estimators, same resamples."""
    import warnings

    from SALib.analyze import sobol as salib_sobol

    from tendon_model.analysis.sobol import bootstrap_counts, sobol_indices

    rng = np.random.default_rng(7)
    d, n = 5, 256
    y = rng.standard_normal((d + 2) * n) ** 3 + np.repeat(rng.random(n), d + 2)
    problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0, 1]] * d}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = salib_sobol.analyze(problem, y, calc_second_order=False, num_resamples=50, conf_level=0.95, seed=11)
    from scipy.stats import norm

    ours = sobol_indices(y, d, n, bootstrap_counts(n, 50, 11), float(norm.ppf(0.975)))
    for k, key in enumerate(("S1", "S1_conf", "ST", "ST_conf")):
        np.testing.assert_allclose(ours[k], ref[key], rtol=1e-10, atol=1e-12, err_msg=key)
