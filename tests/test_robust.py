"""Robust objectives: zero spread is the nominal model, the samples are common random
numbers, and a study file's [uncertainty] table is validated with the file and key named."""

import numpy as np
import pytest

import tendon_model as tm
from tendon_model.analysis.objectives import Constraint, ProblemSpec, problem_values
from tendon_model.analysis.robust import RobustSpec, robust_values
from tendon_model.analysis.uncertainty import UncertainParameter, UncertaintySpec
from tendon_model.model.gripper import stroke_contacts
from tendon_model.specs.study import StudyError, parse_study
from tendon_model.studies.problems import EvaluationCounter


@pytest.fixture(scope="module")
def gripper():
    return tm.paper_gripper()


@pytest.fixture(scope="module")
def designs(gripper):
    rng = np.random.default_rng(3)
    random = gripper.lower + rng.random((6, gripper.n_variables)) * (np.array(gripper.upper) - gripper.lower)
    return np.vstack([gripper.initial_design, gripper.design("paper-optimum"), random])


def _point_masses(gripper):
    """Every kind of uncertain parameter, each a point mass at its nominal value (an offset of 0
    for a design variable's target)."""
    return UncertaintySpec(
        (
            UncertainParameter("P1.mu_bushing", "normal", mean=gripper.value("P1.mu_bushing"), sd=0.0),
            UncertainParameter("P2.journal_radius", "normal", mean=gripper.value("P2.journal_radius"), sd=0.0),
            UncertainParameter("theta1.y", "normal", mean=gripper.value("theta1.y"), sd=0.0),
            UncertainParameter("RP1.x", "normal", mean=0.0, sd=0.0, offset=True),
        )
    )


def _spread(gripper):
    return UncertaintySpec(
        (
            UncertainParameter("P1.mu_bushing", "uniform", low=0.06, high=0.10),
            UncertainParameter("theta1.y", "normal", mean=gripper.value("theta1.y"), sd=0.2),
        )
    )


def test_zero_spread_equals_the_nominal_objectives(gripper, designs):
    robust = RobustSpec(_point_masses(gripper), n_samples=5, seed=1)
    nominal = problem_values(gripper, designs, ProblemSpec(("fte_min_stroke",)))
    values, valid, n_conf = robust_values(gripper, designs, robust)
    fte = np.where(nominal.valid, nominal.fte, 0.0)
    fte_min = np.where(nominal.valid, nominal.values["fte_min_stroke"], 0.0)
    np.testing.assert_allclose(values["fte_mean_robust"], fte, rtol=0, atol=1e-12)
    np.testing.assert_allclose(values["fte_q10_robust"], fte, rtol=0, atol=1e-12)
    np.testing.assert_allclose(values["fte_min_stroke_mean_robust"], fte_min, rtol=0, atol=1e-12)
    np.testing.assert_allclose(values["fte_min_stroke_q10_robust"], fte_min, rtol=0, atol=1e-12)
    contact = nominal.valid & (nominal.values["contact_margin_stroke"] >= 0)
    np.testing.assert_array_equal(values["contact_probability_robust"], contact.astype(float))
    assert 0 < contact.sum() < len(designs)  # both cases are checked
    assert n_conf == 5 * nominal.n_configurations


def test_robust_problem_in_minimisation_form(gripper, designs):
    robust = RobustSpec(_point_masses(gripper), n_samples=3, seed=1)
    spec = ProblemSpec(("fte_min_stroke_q10_robust",), (Constraint("contact_probability", minimum=1.0),), robust)
    vals = problem_values(gripper, designs, spec)
    nominal = problem_values(gripper, designs, ProblemSpec(("fte_min_stroke",)))
    ok = nominal.valid
    np.testing.assert_allclose(vals.F[ok, 0], nominal.F[ok, 0], rtol=0, atol=1e-12)
    lost = ~(nominal.values["contact_margin_stroke"] >= 0)
    np.testing.assert_array_equal(vals.G[:, 0] > 0, lost)


def test_samples_are_common_random_numbers(gripper, designs):
    a, b = RobustSpec(_spread(gripper), 16, seed=7), RobustSpec(_spread(gripper), 16, seed=7)
    np.testing.assert_array_equal(a.samples, b.samples)
    assert not np.array_equal(a.samples, RobustSpec(_spread(gripper), 16, seed=8).samples)
    first, _, _ = robust_values(gripper, designs, a)
    again, _, _ = robust_values(gripper, designs[::-1], a)  # another batch: the same function
    for k in first:
        np.testing.assert_array_equal(first[k], again[k][::-1])
    assert np.ptp(a.samples[:, 0]) > 0 and np.all((a.samples[:, 0] >= 0.06) & (a.samples[:, 0] <= 0.10))


def test_counting_one_design_one_evaluation(gripper, designs):
    robust = RobustSpec(_spread(gripper), 8, seed=1)
    counter = EvaluationCounter(gripper, 100, ProblemSpec(("fte_mean_robust",), (), robust))
    vals, n = counter.evaluate(designs)
    assert n == counter.n_evals == len(designs)
    # the nominal design configurations, and every sample's
    assert vals.n_configurations == (1 + 8) * (1 + len(stroke_contacts(gripper)))


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (0, "key `uncertainty.samples` must be an integer in [1, "),
        (-3, "key `uncertainty.samples` must be an integer in [1, "),
        (1.5, "key `uncertainty.samples` must be an integer"),
    ],
)
def test_bad_sample_count(value, message):
    text = _STUDY.format(objective="fte_q10_robust", uncertainty=_UNCERTAINTY.format(samples=value))
    with pytest.raises(StudyError, match=r"^robust\.toml: " + _escape(message)):
        parse_study(text, "robust.toml")


def test_robust_objective_needs_an_uncertainty_table():
    with pytest.raises(StudyError) as info:
        parse_study(_STUDY.format(objective="fte_min_stroke_q10_robust", uncertainty=""), "robust.toml")
    message = str(info.value)
    assert message.startswith("robust.toml: key `objectives[0]`") and "[uncertainty]" in message
    assert "\n" not in message


def test_bad_parameter_names_file_and_key():
    table = _UNCERTAINTY.format(samples=8).replace("P1.mu_bushing", "P1.nothing")
    with pytest.raises(StudyError, match=r"^robust\.toml: key `uncertainty\.parameter\[0\]\.path` .*P1\.nothing"):
        parse_study(_STUDY.format(objective="fte_q10_robust", uncertainty=table), "robust.toml")
    with pytest.raises(StudyError, match=r"^robust\.toml: key `uncertainty\.quantile` must be in \(0, 1\)"):
        parse_study(
            _STUDY.format(objective="fte_q10_robust", uncertainty=_UNCERTAINTY.format(samples=8) + "quantile = 1.0\n")
            .replace("quantile = 1.0\n", "")
            .replace("seed = 5\n", "seed = 5\nquantile = 1.0\n"),
            "robust.toml",
        )


def test_study_parses_the_robust_problem():
    study = parse_study(
        _STUDY.format(objective="fte_q10_robust", uncertainty=_UNCERTAINTY.format(samples=8)), "robust.toml"
    )
    problem = study.runs[0].problem
    assert problem.robust is not None and problem.robust.samples.shape == (8, 1)
    assert '"samples": 8' in problem.to_json()


def _escape(text):
    import re

    return re.escape(text)


_STUDY = """
objectives = ["{objective}"]
budget = 100
[seeds]
list = [1]
[[run]]
algorithm = "de"
{uncertainty}
"""

_UNCERTAINTY = """
[uncertainty]
samples = {samples}
seed = 5
[[uncertainty.parameter]]
path = "P1.mu_bushing"
kind = "uniform"
low = 0.06
high = 0.10
"""


def test_nominal_versus_robust_section(tmp_path):
    """A tiny robust study: the compare section holds both runs, with the figures of
    robust_summary at the stored best designs, and the robust run meets its constraint."""
    from tendon_model.analysis.robust import robust_summary
    from tendon_model.reports.compare import compare
    from tendon_model.reports.tables import comparison_table
    from tendon_model.specs.study import load_study
    from tendon_model.studies.runner import run_study

    text = (
        "budget = 300\n[seeds]\nlist = [1]\n"
        '[[run]]\nalgorithm = "vector-de"\nlabel = "nominal"\noptions = { pop_size = 12, polish = false }\n'
        'objectives = ["fte_min_stroke"]\nconstraints = [{ kind = "contact_stroke" }]\n'
        '[[run]]\nalgorithm = "vector-de"\nlabel = "robust"\noptions = { pop_size = 12, polish = false }\n'
        'objectives = ["fte_min_stroke_mean_robust"]\nconstraints = [{ kind = "contact_probability", minimum = 0.5 }]\n'
        + _UNCERTAINTY.format(samples=6)
    )
    (tmp_path / "rob.toml").write_text(text)
    study = load_study(tmp_path / "rob.toml")
    run_study(study, tmp_path / "results", jobs=1, progress=False)
    frame = comparison_table(tmp_path / "results", ["rob"])
    t = frame.attrs["robust"]
    assert list(t["algorithm"]) == ["nominal", "robust"] and list(t["robust"]) == [False, True]
    robust = study.runs[1].problem.robust
    runs = __import__("pandas").read_parquet(tmp_path / "results" / "rob" / "runs.parquet")
    g = study.gripper
    for _, row in t.iterrows():
        stored = runs[runs["label"] == row.algorithm].iloc[0]
        s = robust_summary(g, stored[list(g.variable_names)].to_numpy(float), robust)
        assert row.fte_min_stroke_q10_robust == s["fte_min_stroke_q10_robust"]
        assert row.contact_probability_robust == s["contact_probability_robust"]
        assert "uncertainty samples" in stored["message"]
    assert t["contact_probability_robust"].iloc[1] >= 0.5
    md, _ = compare(tmp_path / "results", ["rob"])
    assert "## Nominal versus robust" in md.read_text()
