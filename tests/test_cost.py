"""tendon_model.model.cost: Eq. 12 and the stroke-contact soft constraints (Sec. III-A).

Under the paper's wrapping, the convention of the independent reference (conftest.py) and of the
paper's numbers; tests/test_taut.py checks the cost under the default, taut wrapping."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_model import paper_gripper
from tendon_model.model.cost import (
    INVALID_COST,
    SOFT_LIMIT,
    design_objectives,
    paper_cost,
    soft_constraint,
)
from tendon_model.model.evaluation import evaluate
from tendon_model.model.gripper import stroke_contact_names, stroke_contacts, stroke_grid
from tendon_model.model.stroke import stroke_extremes

Q = math.pi / 4
G = paper_gripper("paper").replace(wrapping="paper")


@pytest.fixture(scope="module")
def paper():
    return G


FAST = settings(max_examples=150, deadline=None)
design_st = st.tuples(*(st.floats(lo, hi) for lo, hi in zip(G.lower, G.upper, strict=True))).map(np.array)
# strictly inside the bounds: at a bound a pin can touch a pulley (test_touching_pin_on_bound_is_valid)
inner_design_st = st.tuples(*(st.floats(lo + 1e-3, hi - 1e-3) for lo, hi in zip(G.lower, G.upper, strict=True))).map(
    np.array
)


def independent_cost(ref, gripper, design):
    """Eq. 12 from the scalar reference: 1/eta(pi/4, pi/4) + alpha sum exp(-gamma D) over the
    four soft constraints (docs/model.md: P1 at theta1 = 0, pi/2; P2 at theta2 = 0, pi/2, the
    other joint at its design value)."""
    fte = ref.evaluate(gripper, design, (Q, Q)).fte
    d = [
        ref.evaluate(gripper, design, (0.0, Q)).contact[0],
        ref.evaluate(gripper, design, (math.pi / 2, Q)).contact[0],
        ref.evaluate(gripper, design, (Q, 0.0)).contact[1],
        ref.evaluate(gripper, design, (Q, math.pi / 2)).contact[1],
    ]
    if min(d) <= -0.5:  # exp(-gamma D) overflows a double below D ~ -0.71 mm
        return None, d
    return 1.0 / fte + sum(0.01 * math.exp(-1000.0 * x) for x in d), d


def test_initial_design_cost(paper):
    # Sec. IV: FTE 0.6314; its contact distances are > 3 mm, so the soft term is exp(-3000) ~ 0
    assert paper_cost(paper, paper.initial_design) == pytest.approx(1 / 0.6314, abs=2e-3)
    o = design_objectives(paper, paper.initial_design)
    assert o.stroke_contact.shape == (4,) and np.all(o.stroke_contact > 3.0)
    # Sec. III-A / docs/model.md: P1 at theta1 = 0 and pi/2, P2 at theta2 = 0 and pi/2
    assert stroke_contacts(paper) == ((0, 0, 0), (0, 0, 1), (1, 1, 0), (1, 1, 1))
    assert stroke_contact_names(paper) == (
        "P1 at theta1=lower",
        "P1 at theta1=upper",
        "P2 at theta2=lower",
        "P2 at theta2=upper",
    )


def test_cost_equals_eq12_where_exp_is_exact(paper_reference, paper):
    """Designs with all four D > -0.5 mm (where exp(-gamma D) < exp(500) is exact): about 2 % of
    uniform designs in bounds, so sample many with a fixed seed and check the count too."""
    rng = np.random.default_rng(12)
    designs = rng.uniform(paper.lower, paper.upper, size=(4000, 8))
    o = design_objectives(paper, designs)
    keep = o.valid & (o.contact_margin > -0.5)
    assert keep.sum() >= 40
    for design, cost in zip(designs[keep][:60], o.cost[keep][:60], strict=True):
        expected, d = independent_cost(paper_reference, paper, design)
        assert expected is not None
        # exp(500) scale: compare relatively; both are double-precision closed forms
        assert cost == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(paper_cost(paper, designs[keep]), o.cost[keep], rtol=0, atol=0)


def test_stroke_contacts_match_reference(paper_reference, paper):
    for design in (paper.initial_design, paper.design("paper-optimum")):
        _, d = independent_cost(paper_reference, paper, design)
        o = design_objectives(paper, design)
        np.testing.assert_allclose(o.stroke_contact, d, rtol=0, atol=1e-10)
        assert o.contact_margin == pytest.approx(min(d), abs=1e-10)
    # docs/model.md: the paper's optimum has D = -2.05 mm at P1, theta1 = 0 (the first constraint)
    optimum = paper.design("paper-optimum")
    assert design_objectives(paper, optimum).stroke_contact[0] == pytest.approx(-2.05, abs=0.005)


def test_other_joint_does_not_change_stroke_contacts(paper):
    # docs/model.md: factorisation, so the design configuration's other joint is irrelevant
    a = design_objectives(paper, paper.design("paper-optimum"), [0.2, 1.3]).stroke_contact
    b = design_objectives(paper, paper.design("paper-optimum"), [1.1, 0.4]).stroke_contact
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_one_design_configuration_the_grippers(paper):
    """Paper_cost and design_objectives default to the gripper's design_q, so a gripper
    with another design configuration gives one cost whichever function is asked."""
    other = paper.replace(design_q=(0.3, 1.2))
    designs = np.stack([paper.initial_design, paper.design("paper-optimum")])
    cost = paper_cost(other, designs)
    np.testing.assert_array_equal(cost, design_objectives(other, designs).cost)
    np.testing.assert_array_equal(cost, paper_cost(paper, designs, [0.3, 1.2]))
    assert not np.array_equal(cost, paper_cost(paper, designs))
    fte = evaluate(paper, designs, np.array([0.3, 1.2])).fte
    np.testing.assert_array_equal(design_objectives(other, designs).fte, fte)


@FAST
@given(st.floats(-0.5, 50.0), st.floats(1e-3, 1.0), st.floats(1.0, 1000.0))
def test_soft_constraint_is_exp_where_representable(d, alpha, gamma):
    # Eq. 12's term, exact while gamma * |D| <= 500 (SOFT_LIMIT)
    expected = alpha * math.exp(-gamma * d)
    assert soft_constraint(d, alpha, gamma) == pytest.approx(expected, rel=1e-14)


def test_soft_constraint_finite_and_strictly_increasing_past_overflow():
    # D from -0.4 to -50 mm at gamma = 1000: exp(-gamma D) overflows below D ~ -0.71 mm
    d = np.linspace(-0.4, -50.0, 20001)
    v = soft_constraint(d, 0.01, 1000.0)
    assert np.all(np.isfinite(v))
    assert np.all(np.diff(v) > 0)  # strictly increasing as D decreases
    with np.errstate(over="ignore"):
        assert not np.isfinite(0.01 * np.exp(-1000.0 * -50.0))  # the naive form overflows


def test_soft_constraint_continuous_at_the_limit():
    # value and slope of the linear continuation equal those of exp at x = SOFT_LIMIT
    eps = 1e-6
    below = soft_constraint(-(SOFT_LIMIT - eps), 1.0, 1.0)
    above = soft_constraint(-(SOFT_LIMIT + eps), 1.0, 1.0)
    e = math.exp(SOFT_LIMIT)
    assert below == pytest.approx(e * math.exp(-eps), rel=1e-12)
    assert above == pytest.approx(e * (1 + eps), rel=1e-12)
    assert (above - below) / (2 * eps) == pytest.approx(e, rel=1e-5)


@FAST
@given(design_st)
def test_paper_cost_finite_in_bounds(design):
    # closed bounds of Sec. III-B (hypothesis tries the corners): always a finite number
    cost = paper_cost(G, design)
    assert np.isfinite(cost)
    assert cost >= 1.0  # F >= 1/eta >= 1


@FAST
@given(inner_design_st)
def test_paper_cost_of_valid_designs_below_invalid_cost(design):
    o = design_objectives(G, design)
    assert o.valid
    assert 1.0 <= o.cost < INVALID_COST


def test_touching_pin_on_bound_is_valid(paper):
    # the initial design clipped into the bounds (its x_RP0 lies outside them), RP3 on y_RP3's lower bound
    design = np.clip(paper.initial_design, paper.lower, paper.upper)
    design[6:8] = [0.0, paper.value("P2.radius") + paper.value("RP3.radius")]
    assert np.all(design >= paper.lower) and np.all(design <= paper.upper)
    # touching circles have an inner tangent (through the contact point): the path exists
    assert paper_cost(paper, design) < INVALID_COST


def test_invalid_designs_cost_invalid_cost(paper):
    inside = paper.initial_design.copy()
    inside[2:4] = 0.0  # RP1 at P1's centre: no tendon path
    designs = np.stack([paper.initial_design, inside])
    cost = paper_cost(paper, designs)
    assert cost[1] == INVALID_COST
    assert np.isfinite(cost[0]) and cost[0] < INVALID_COST
    o = design_objectives(paper, designs)
    np.testing.assert_array_equal(o.valid, [True, False])
    assert np.isnan(o.fte[1]) and np.all(np.isnan(o.stroke_contact[1])) and o.contact_margin[1] == -np.inf


def test_cost_shapes(paper):
    designs = np.tile(paper.initial_design, (3, 4, 1))
    assert paper_cost(paper, designs).shape == (3, 4)
    o = design_objectives(paper, designs)
    assert o.stroke_contact.shape == (3, 4, 4)
    assert o.fte.shape == o.cost.shape == o.valid.shape == o.contact_margin.shape == (3, 4)


def test_cost_bad_input(paper):
    with pytest.raises(ValueError, match=r"`designs`.*\(\.\.\., 8\)"):
        paper_cost(paper, np.zeros((3, 7)))
    with pytest.raises(ValueError, match="designs"):
        paper_cost(paper, np.full(8, np.nan))
    with pytest.raises(ValueError, match=r"`q` must be in radians"):
        paper_cost(paper, paper.initial_design, [45, Q])
    with pytest.raises(ValueError, match=r"`q` must be finite"):
        design_objectives(paper, paper.initial_design, [Q, np.inf])
    with pytest.raises(ValueError, match=r"`q` must have shape \(\.\.\., 2\)"):
        design_objectives(paper, paper.initial_design, Q)


# --- stroke extremes ---------------------------------------------------------------------------------


def test_stroke_extremes_are_the_grid_minima(paper):
    """stroke_extremes is min over stroke_grid(g, n) of evaluate's FTE and of every pulley's
    contact (its definition), vectorised over designs: within 1e-12, as it evaluates
    each element's factor over the joints it depends on only (tests/test_stroke.py)."""
    rng = np.random.default_rng(5)
    inside = paper.initial_design.copy()
    inside[2:4] = 0.0  # RP1 at P1's centre: no tendon path anywhere
    designs = np.concatenate([rng.uniform(paper.lower, paper.upper, size=(30, 8)), [paper.initial_design, inside]])
    fte_min, contact_min = stroke_extremes(paper, designs, n=6)
    ev = evaluate(paper, designs[:, None, None, :], stroke_grid(paper, 6))
    valid = ev.valid.all(axis=(1, 2))
    np.testing.assert_array_equal(valid, np.arange(32) != 31)
    np.testing.assert_allclose(fte_min[valid], ev.fte[valid].min(axis=(1, 2)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(contact_min[valid], ev.contact[valid].min(axis=(1, 2, 3)), rtol=0, atol=1e-12)
    assert np.all(np.isnan(fte_min[~valid])) and np.all(contact_min[~valid] == -np.inf)
    # docs/model.md / reproduction: the initial design's lowest FTE over the 21 x 21 grid is 0.614
    f, c = stroke_extremes(paper, paper.initial_design)
    assert f == pytest.approx(0.614, abs=5e-4) and c > 0


def test_pulley_radius_out_of_range_through_a_variable_is_refused():
    """A design that sets a pulley's radius to <= 0 through a design variable is named, not evaluated."""
    g = paper_gripper("three-phalanx")
    x = np.stack([g.initial_design, g.initial_design])
    x[1, g.variable_names.index("r_P23")] = -1.0
    for call in (lambda: paper_cost(g, x), lambda: stroke_extremes(g, x, 3), lambda: evaluate(g, x, g.design_q)):
        with pytest.raises(ValueError, match=r"'r_P23' sets P2.radius, P3.radius, which must be > 0 mm.*\(1,\)"):
            call()
    x[1, g.variable_names.index("r_P23")] = 0.1  # alpha = 0.1 / (2 * 0.08) < 1
    with pytest.raises(ValueError, match=r"pulley 'P2' gets alpha = .*; must be > 1 at index \(1,\)"):
        design_objectives(g, x)
