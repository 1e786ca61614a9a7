"""Objectives and constraints as data: values against an independent full-grid evaluation."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model import design_objectives, evaluate, paper_gripper, stroke_grid
from tendon_model.analysis.objectives import (
    INVALID_OBJECTIVE,
    INVALID_VIOLATION,
    MECHANICS_OBJECTIVES,
    OBJECTIVES,
    Constraint,
    ProblemSpec,
    problem_values,
)
from tendon_model.analysis.robust import ROBUST_OBJECTIVES
from tendon_model.specs.problems import parse_problem


@pytest.fixture(scope="module", params=["paper", "three-phalanx"])
def case(request):
    g = paper_gripper(request.param)
    rng = np.random.default_rng(3)
    lo, hi = g.lower, g.upper
    x = lo - 0.1 * (hi - lo) + rng.random((40, g.n_variables)) * 1.2 * (hi - lo)
    x = np.vstack([g.initial_design, x])
    return g, x


def test_whole_stroke_objectives_equal_the_full_grid(case):
    g, x = case
    # robust ones: test_robust.py; the mechanics ones: test_mechanics_objectives.py
    nominal = tuple(name for name in OBJECTIVES if name not in {*ROBUST_OBJECTIVES, *MECHANICS_OBJECTIVES})
    spec = ProblemSpec(nominal, (Constraint("contact_stroke", 0.5), Constraint("contact_ends", 0.0)))
    vals = problem_values(g, x, spec, n=7)
    # independent reference: evaluate on the full 7^N grid, reduce by hand
    q = stroke_grid(g, 7).reshape(-1, g.n_joints)
    ev = evaluate(g, x[:, None, :], q[None])
    obj = design_objectives(g, x)
    valid = ev.valid.all(axis=1) & obj.valid
    assert np.array_equal(vals.valid, valid)
    v = valid
    # within 1e-12: the same model evaluated in another order (closed: min/mean of the same numbers)
    np.testing.assert_allclose(vals.values["fte_min_stroke"][v], ev.fte[v].min(axis=1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(vals.values["fte_mean_stroke"][v], ev.fte[v].mean(axis=1), rtol=0, atol=1e-12)
    per_pulley = ev.contact[v].min(axis=1)
    np.testing.assert_allclose(vals.values["contact_margin_stroke"][v], per_pulley.min(axis=1), atol=1e-12)
    # F: minimisation form in the spec's order; maximised objectives negated
    k = list(nominal).index("fte_min_stroke")
    np.testing.assert_allclose(vals.F[v, k], -ev.fte[v].min(axis=1), atol=1e-12)
    assert np.all(vals.F[~v, k] == INVALID_OBJECTIVE["fte_min_stroke"])
    np.testing.assert_array_equal(vals.F[:, 0], obj.cost)
    # G: 0.5 mm margin per pulley, then the paper's end points
    n_p = len(g.route.pulley_indices)
    np.testing.assert_allclose(vals.G[v, :n_p], 0.5 - per_pulley, atol=1e-12)
    np.testing.assert_array_equal(vals.G[obj.valid, n_p:], -obj.stroke_contact[obj.valid])
    assert np.all(vals.G[~v, :n_p] == INVALID_VIOLATION)
    # the design configuration, the soft constraints' end points, and the factorised stroke grid
    from tendon_model.model.gripper import stroke_contacts
    from tendon_model.model.stroke import stroke_metrics

    # (per design, on average: under taut wrapping a design the tendon leaves somewhere is
    # evaluated over the full grid, so the count depends on the batch)
    expected = 1 + len(stroke_contacts(g)) + stroke_metrics(g, x, 7).n_configurations_evaluated
    assert vals.n_configurations == expected


def test_linear_constraint_is_exact():
    g = paper_gripper()
    c = Constraint("linear", coefficients=(("y_RP1", -1.0), ("y_RP2", 0.5)), upper=2.0)
    x = np.array([g.initial_design, g.design("paper-optimum")])
    G = problem_values(g, x, ProblemSpec(("fte",), (c,))).G
    np.testing.assert_array_equal(G[:, 0], -x[:, 3] + 0.5 * x[:, 5] - 2.0)


def test_feasibility_and_violation():
    g = paper_gripper()
    spec = ProblemSpec(("fte",), (Constraint("contact_stroke"),))
    designs = np.stack([g.initial_design, g.design("paper-optimum")])
    # docs/model.md (the paper's wrapping): the initial design keeps contact (4.58 mm), the paper's
    # optimum loses P1 by 2.05 mm
    vals = problem_values(g.replace(wrapping="paper"), designs, spec)
    assert vals.violation[0] == 0.0
    assert vals.violation[1] == pytest.approx(2.05, abs=0.005)
    # taut wrapping: P1 left at theta1 = 0, its contact minus the straight tendon's clearance, which
    # the brute-force oracle computes independently (tests/test_taut.py); still a violation
    taut = problem_values(g, designs, spec)
    assert taut.violation[0] == 0.0 and taut.violation[1] > 1.0


@pytest.mark.parametrize(
    ("objectives", "constraints", "message"),
    [
        (["fte", "nope"], None, "key `objectives[1]` must be one of"),
        (["fte", "fte"], None, "1 to 3 different objectives"),
        (["fte"], [{"kind": "linear", "coefficients": {"x_RP9": 1.0}}], "names no design variable"),
        (["fte"], [{"kind": "linear", "coefficients": {"x_RP0": "a"}}], "must be a finite number"),
        (["fte"], [{"kind": "contact_ends", "margin_mm": -0.1}], "must be a distance >= 0 mm"),
        (["fte"], ["contact_stroke"], "must be a table"),
    ],
)
def test_bad_problem_names_the_key(objectives, constraints, message):
    with pytest.raises(ValueError, match=r"s\.toml: .*" + message.replace("[", r"\[").replace("]", r"\]")):
        parse_problem(objectives, constraints, paper_gripper(), "s.toml")
