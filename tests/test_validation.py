"""Checks at the public boundary: designs must be finite and of a sane magnitude (DESIGN_LIMIT_MM)."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_model import design_objectives, evaluate, paper_cost, paper_gripper, stroke_grid
from tendon_model.model.checks import DESIGN_LIMIT_MM, as_designs, as_q
from tendon_model.model.stroke import stroke_extremes

G = paper_gripper()
Q = G.design_q
OPTIMUM = G.design("paper-optimum")
P1_X, P1_Y, L1 = G.value("theta1.x"), G.value("theta1.y"), G.value("theta2.y")


def test_design_limit_covers_the_bounds_and_hypothesis_ranges_of_the_tests():
    # the paper's finger is ~100 mm; its bounds span tens of mm; test strategies stay within 100 mm
    assert np.max(np.abs([G.lower, G.upper])) < 100.0 < DESIGN_LIMIT_MM
    assert DESIGN_LIMIT_MM == 1e4


@pytest.mark.parametrize("value", [1e200, -1e200, 1e5, -np.nextafter(DESIGN_LIMIT_MM, np.inf)])
def test_absurd_magnitudes_are_rejected_with_name_value_and_index(value):
    d = np.array([G.initial_design, OPTIMUM])
    d[1, 5] = value
    with pytest.raises(ValueError, match=r"`designs`.*10,000 mm.*at index \(1, 5\)") as info:
        as_designs(d)
    assert f"got {float(value)!r} at" in str(info.value)
    with pytest.raises(ValueError, match=r"`x`"):
        as_designs(d, name="x")
    funcs = (
        lambda x: evaluate(G, x, Q),
        lambda x: paper_cost(G, x),
        lambda x: design_objectives(G, x),
        lambda x: stroke_extremes(G, x, 3),
    )
    for func in funcs:
        with pytest.raises(ValueError, match="`designs`"):
            func(d)


def test_the_limit_itself_is_accepted():
    d = np.array([DESIGN_LIMIT_MM, -DESIGN_LIMIT_MM, *G.initial_design[2:]])
    assert as_designs(d) is not None
    evaluate(G, d, Q)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_still_named_finite(bad):
    d = G.initial_design.copy()
    d[2] = bad
    with pytest.raises(ValueError, match=r"`designs` must be finite \(mm\); got .* at index \(2,\)"):
        as_designs(d)


# In-range designs, with the values where NaNs are expected: a pin at a pulley's centre or on
# another pin, coordinates that underflow when squared, the limit itself.
SPECIAL = [0.0, 1e-300, -1e-300, 5e-324, 1e-160, 1e-12, DESIGN_LIMIT_MM, -DESIGN_LIMIT_MM, 20.0, -20.0]
SPECIAL += [P1_Y, -P1_Y, L1, 1.0, -1.0]
coordinate = st.one_of(st.sampled_from(SPECIAL), st.floats(-DESIGN_LIMIT_MM, DESIGN_LIMIT_MM))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(*[coordinate] * 8), min_size=1, max_size=5))
def test_no_runtime_warning_for_in_range_designs(rows):
    designs = np.array(rows, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = evaluate(G, designs[:, None, None, :], stroke_grid(G, 3))
        _ = r.in_contact, r.arrival, r.departure
        design_objectives(G, designs)


def test_no_runtime_warning_for_pins_on_circle_centres():
    d = G.initial_design.copy()
    cases = []
    for slot, xy in [(0, (P1_X, P1_Y)), (1, (0.0, 0.0)), (2, (0.0, L1)), (3, (0.0, 0.0))]:
        case = d.copy()
        case[2 * slot : 2 * slot + 2] = xy
        cases.append(case)
    same_pins = d.copy()
    same_pins[4:6] = same_pins[2:4]  # RP2 on RP1
    cases.append(same_pins)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = evaluate(G, np.array(cases), Q)
        design_objectives(G, np.array(cases))
    assert not r.valid[:4].any()


def test_q_must_have_one_angle_per_joint():
    assert as_q([0.1, 0.2, 0.3], 3).shape == (3,)
    with pytest.raises(ValueError, match=r"`q` must have shape \(\.\.\., 3\) \(one angle per joint, rad\); got \(2,\)"):
        as_q([0.1, 0.2], 3)
    with pytest.raises(ValueError, match=r"`angles` must be in radians within \[-2 pi, 2 pi\]; got 90"):
        as_q([0.1, 90.0], 2, name="angles")
    g = paper_gripper("three-phalanx")
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        evaluate(g, g.initial_design, G.design_q)
    with pytest.raises(ValueError, match=r"`designs` must have shape \(\.\.\., 9\)"):
        evaluate(g, G.initial_design, g.design_q)
