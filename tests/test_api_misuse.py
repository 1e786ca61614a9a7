"""Misuse of the public API is a TypeError or ValueError naming the argument and what was
expected, never an AttributeError from inside, a silent cast, or a grid
too large to allocate."""

from __future__ import annotations

import numpy as np
import pytest

import tendon_model as tm

PAPER = tm.paper_gripper()
D0 = PAPER.initial_design
Q0 = PAPER.design_q

CALLS = {
    "evaluate": lambda g: tm.evaluate(g, D0, Q0),
    "design_objectives": lambda g: tm.design_objectives(g, D0),
    "paper_cost": lambda g: tm.paper_cost(g, D0),
    "stroke_metrics": lambda g: tm.stroke_metrics(g, D0, 3),
    "stroke_grid": lambda g: tm.stroke_grid(g, 3),
    "stroke_dependencies": lambda g: tm.stroke_dependencies(g),
}


@pytest.mark.parametrize("call", list(CALLS))
@pytest.mark.parametrize("not_a_gripper", ["paper", None, {}, PAPER.to_dict()], ids=["name", "None", "empty", "dict"])
def test_a_gripper_argument_that_is_not_a_gripper_says_how_to_make_one(call, not_a_gripper):
    with pytest.raises(TypeError, match=r"`gripper` must be a Gripper \(tendon_model.load_gripper"):
        CALLS[call](not_a_gripper)


@pytest.mark.parametrize(
    "n, message",
    [
        (2.5, "must be an integer >= 2; got 2.5"),
        (True, "must be an integer >= 2; got True"),
        (0, "must be >= 2"),
        (1, "must be >= 2"),
        (-3, "must be >= 2"),
        (10**6, r"1000000\^2 configurations, more than 10,000,000 \(MAX_GRID_POINTS\)"),
    ],
)
@pytest.mark.parametrize("call", ["stroke_grid", "stroke_metrics"])
def test_grid_sizes_are_checked_before_anything_is_allocated(call, n, message):
    with pytest.raises(ValueError, match=r"`n` .*" + message):
        tm.stroke_grid(PAPER, n) if call == "stroke_grid" else tm.stroke_metrics(PAPER, D0, n)


def test_the_largest_grid_allowed_is_allowed():
    n = int(np.floor(np.sqrt(10_000_000)))  # 3162^2 <= MAX_GRID_POINTS on two joints
    assert tm.stroke_grid(PAPER, n).shape == (n, n, 2)


def masked(values, first_masked=True):
    mask = np.zeros(np.shape(values), dtype=bool)
    mask.flat[0] = first_masked
    return np.ma.masked_array(values, mask=mask)


@pytest.mark.parametrize(
    "designs, q, name, message",
    [
        (D0 + 0j, Q0, "designs", "got complex numbers"),
        (D0 + 1e-3j, Q0, "designs", "got complex numbers"),
        (masked(D0), Q0, "designs", "masked array with masked entries"),
        (D0, np.asarray(Q0) + 0j, "q", "got complex numbers"),
        (D0, masked(Q0), "q", "masked array with masked entries"),
    ],
)
def test_values_a_float_cast_would_change_are_refused(designs, q, name, message):
    with pytest.raises(ValueError, match=f"`{name}` must be .*{message}"):
        tm.evaluate(PAPER, designs, q)


def test_a_masked_array_with_nothing_masked_is_its_data():
    got = tm.evaluate(PAPER, masked(D0, first_masked=False), masked(Q0, first_masked=False)).fte
    assert got == tm.evaluate(PAPER, D0, Q0).fte
