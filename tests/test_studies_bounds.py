"""What the bounds cost: KKT multipliers of active bounds, checked by re-optimising."""

from __future__ import annotations

import numpy as np
import pytest

import tendon_model as tm
from tendon_model.analysis.objectives import ProblemSpec
from tendon_model.studies.bounds import KKT_RESIDUAL_LIMIT, bound_costs

# The best design of studies/all.toml on gripper `paper` (scipy-de, the lowest stored F(p) = 1.335123,
# FTE 0.7490, in contact over the stroke). The design quoted in the task brief, [-11, -10, -5.2, 9,
# 19.56, -15.17, 15.66, 8.45], is no optimum of this gripper (FTE 0.173, x_RP2 = 19.56 outside its
# bound 8.5), so the stored one is used.
PAPER_BEST = [-10.999999, -10.0, 5.006573, 9.000013, 6.902857, 27.058008, -7.57385, 9.835914]


@pytest.fixture(scope="module")
def paper():
    return tm.paper_gripper()


def test_linear_objective_has_its_coefficients_as_multipliers(paper):
    # f(x) = -(x0 + 2 x1): the optimum sits on the upper bounds of x_RP0 and y_RP0, and the multipliers
    # of those bounds are 1 and 2 exactly (closed form: grad f = (-1, -2, 0, ...) = -lambda e_i); moving
    # a bound 1 mm gains exactly 1 and 2. Tolerance 1e-8: differences of a linear function with a
    # 1e-5 step are exact to rounding, eps |f| / h ~ 1e-10.
    calls = []

    def f(X):
        calls.append(len(X))
        return -(X[:, 0] + 2.0 * X[:, 1])

    r = bound_costs(paper, paper.lower + 0.5 * (paper.upper - paper.lower), objective=f)
    t = r.table.set_index("variable")
    assert list(t.index) == ["x_RP0", "y_RP0"] and list(t["side"]) == ["upper", "upper"]
    np.testing.assert_allclose(t["multiplier"], [1.0, 2.0], atol=1e-8)
    np.testing.assert_allclose(t["gain_per_mm"], [1.0, 2.0], atol=1e-8)
    np.testing.assert_allclose(t["reoptimised_gain"], [1.0, 2.0], atol=1e-8)
    np.testing.assert_allclose(t["agreement"], [1.0, 1.0], atol=1e-8)
    assert r.kkt_residual < 1e-8
    assert r.n_evals == sum(calls)  # every evaluation counted


def test_paper_best_design_bounds(paper):
    # the paper's wrapping: the signed-wrap workaround applies (the wrap would jump to 2 pi at lift-off)
    r = bound_costs(paper.replace(wrapping="paper"), PAPER_BEST)
    t = r.table.set_index("variable")
    # the active set the studies report: x_RP0, y_RP0 and y_RP1 on their lower bounds
    assert list(t.index) == ["x_RP0", "y_RP0", "y_RP1"] and set(t["side"]) == {"lower"}
    # and the tendon just touches RP2 at the design configuration (its wrap would jump to 2 pi)
    assert r.active_constraints == ("wrap[RP2] >= 0 at q*",)
    assert r.kkt_residual < KKT_RESIDUAL_LIMIT
    assert r.figure == "FTE at the design configuration" and abs(r.figure_value - 0.7490) < 1e-4
    assert (t["multiplier"] > 0).all() and (t["reoptimised_gain"] > 0).all()
    # the 1-mm re-optimisation against the slope (independent: SLSQP on the moved bound); measured
    # 0.93 to 1.17 (curvature over 1 mm), so a factor of 1.5 either way
    assert t["agreement"].between(1 / 1.5, 1.5).all()
    assert t["objective_agreement"].between(1 / 1.5, 1.5).all()
    # x_RP0's bound costs the most: an order of magnitude more than y_RP1's
    assert t.loc["x_RP0", "gain_per_mm"] > 10 * t.loc["y_RP1", "gain_per_mm"]
    assert r.n_evals > 0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"design": [0.0] * 7}, "`design` must be 8 finite numbers"),
        ({"design": [np.nan] * 8}, "`design` must be 8 finite numbers"),
        ({"spec": ProblemSpec(("fte", "contact_margin_ends"))}, "`spec` must have one objective"),
        ({"tolerance": 0.0}, "`tolerance` must be"),
        ({"relaxation": -1.0}, "`relaxation` must be"),
        ({"objective": 3}, "`objective` must be callable"),
    ],
)
def test_bad_arguments_are_named(paper, kwargs, message):
    args = {"design": PAPER_BEST, **kwargs}
    with pytest.raises(ValueError, match=message):
        bound_costs(paper, args.pop("design"), **args)


def test_taut_wrapping_needs_no_wrap_constraint(paper):
    # Under taut wrapping (the default) a pin the tendon leaves has wrap 0 and efficiency 1: the FTE
    # has no cliff at RP2's lift-off edge, so no `wrap >= 0` constraint is added (none is active) and
    # the bounds the design sits on are the same three as under the paper's wrapping.
    assert paper.wrapping == "taut"
    r = bound_costs(paper, PAPER_BEST)
    t = r.table.set_index("variable")
    assert r.active_constraints == () and r.constraint_multipliers == {}
    assert list(t.index) == ["x_RP0", "y_RP0", "y_RP1"] and set(t["side"]) == {"lower"}
    # the same optimum value: the lift-off makes the edge a plateau, it does not move its value
    # (docs/model.md "Lift-off"); 1e-4 as in the paper-wrapping test
    assert abs(r.figure_value - 0.7490) < 1e-4
    assert (t["reoptimised_gain"] > 0).all()
    # RP2 sits at its lift-off edge, where the FTE's slope is one-sided: not a smooth KKT point, and
    # the note says why
    if r.kkt_residual > KKT_RESIDUAL_LIMIT:
        assert any("lift-off edge" in n for n in r.notes)
