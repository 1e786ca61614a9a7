"""The gripper check per part (tendon_model.model.gripper_schema): each checker, called alone on the
paper gripper's parts, finds nothing; given one broken part it names that part's key; and the
combined check is the checkers' problems in order."""

from __future__ import annotations

import dataclasses

import pytest

import tendon_model as tm
from tendon_model.model import gripper_schema as schema

PAPER = tm.paper_gripper()
JOINTS, ELEMENTS, VARIABLES = PAPER.joints, PAPER.route.elements, PAPER.variables


def _replace(parts, i, **changes):
    parts = list(parts)
    parts[i] = dataclasses.replace(parts[i], **changes)
    return tuple(parts)


def _keys(problems) -> list[str]:
    return [key for key, _ in problems]


def test_each_part_of_the_paper_gripper_has_no_problem():
    assert schema.field_problems(PAPER.wrapping, PAPER.name, PAPER.description, PAPER.base_frame) == []
    assert schema.joint_problems(JOINTS, PAPER.base_frame) == []
    assert schema.element_problems(ELEMENTS, JOINTS, PAPER.base_frame) == []
    assert schema.design_q_problems(PAPER.design_q, JOINTS) == []
    assert schema.variable_problems(VARIABLES, JOINTS, ELEMENTS) == []
    assert schema.design_problems(PAPER.designs, len(VARIABLES)) == []
    assert schema.cost_problems(PAPER.cost_alpha, PAPER.cost_gamma) == []
    assert schema.concentric_problems(PAPER.base_frame, JOINTS, ELEMENTS, PAPER.design_q) == []


def test_field_problems_name_the_wrapping_and_the_base_frame():
    problems = schema.field_problems(wrapping="tight", base_frame="no.dots")
    assert _keys(problems) == ["wrapping", "base_frame"]


def test_joint_problems_name_a_reversed_range_under_the_files_degree_key():
    joints = _replace(JOINTS, 1, lower=0.5, upper=0.1)
    assert _keys(schema.joint_problems(joints, PAPER.base_frame)) == ["joints[1].range"]
    problems = schema.joint_problems(joints, PAPER.base_frame, {"joints[1].range": "joints[1].range_deg"})
    assert _keys(problems) == ["joints[1].range_deg"]
    assert "degrees" in problems[0][1]


def test_joint_problems_name_a_parent_that_is_no_earlier_frame():
    joints = _replace(JOINTS, 0, parent=JOINTS[-1].frame)
    assert _keys(schema.joint_problems(joints, PAPER.base_frame)) == ["joints[0].parent"]


def test_element_problems_name_an_element_named_like_a_joint_and_an_unknown_frame():
    elements = _replace(ELEMENTS, 1, name=JOINTS[0].name)
    problems = schema.element_problems(elements, JOINTS, PAPER.base_frame)
    assert problems == [
        ("route.elements[1].name", f"{JOINTS[0].name!r} is used twice (first at joints[0].name); names are unique")
    ]
    elements = _replace(ELEMENTS, 1, frame="nowhere")
    assert _keys(schema.element_problems(elements, JOINTS, PAPER.base_frame)) == ["route.elements[1].frame"]
    # frames are not checked when the base frame could not be read (its problem is reported once)
    assert schema.element_problems(elements, JOINTS, "no.dots") == []


def test_design_q_problems_name_an_angle_outside_its_joints_range():
    q = list(PAPER.design_q)
    q[0] = JOINTS[0].upper + 0.1
    assert _keys(schema.design_q_problems(q, JOINTS)) == ["design_q[0]"]
    assert _keys(schema.design_q_problems(q[:-1], JOINTS)) == ["design_q"]


def test_variable_problems_name_a_target_set_twice_and_reversed_bounds():
    variables = _replace(VARIABLES, 1, targets=VARIABLES[0].targets)
    problems = schema.variable_problems(variables, JOINTS, ELEMENTS)
    assert "variables[1].targets" in _keys(problems)
    assert "is already set by variables[0]" in dict(problems)["variables[1].targets"]
    v = VARIABLES[0]
    variables = _replace(VARIABLES, 0, lower=v.upper, upper=v.lower)
    assert "variables[0]" in _keys(schema.variable_problems(variables, JOINTS, ELEMENTS))


def test_design_problems_name_the_reserved_name_and_a_wrong_length():
    problems = schema.design_problems({"initial": (0.0,) * len(VARIABLES), "short": (0.0,)}, len(VARIABLES))
    assert _keys(problems) == ["designs.initial", "designs.short"]


def test_cost_problems_name_a_non_finite_weight_and_a_weight_over_its_cap():
    assert _keys(schema.cost_problems(float("nan"), PAPER.cost_gamma)) == ["cost.alpha"]
    assert _keys(schema.cost_problems(PAPER.cost_alpha, 2 * schema.COST_GAMMA_MAX)) == ["cost.gamma"]
    assert _keys(schema.cost_problems(-1.0, PAPER.cost_gamma)) == ["cost"]


@pytest.mark.parametrize(
    "changes",
    [
        {"wrapping": "tight", "cost_alpha": float("nan")},
        {"joints": _replace(JOINTS, 1, lower=0.5, upper=0.1), "cost_gamma": 2 * schema.COST_GAMMA_MAX},
        {"elements": _replace(ELEMENTS, 1, name=JOINTS[0].name), "designs": {"initial": ()}},
    ],
)
def test_the_combined_check_is_the_parts_in_order(changes):
    fields = {
        "base_frame": PAPER.base_frame,
        "joints": JOINTS,
        "elements": ELEMENTS,
        "variables": VARIABLES,
        "design_q": PAPER.design_q,
        "designs": PAPER.designs,
        "cost_alpha": PAPER.cost_alpha,
        "cost_gamma": PAPER.cost_gamma,
        "wrapping": PAPER.wrapping,
    } | changes
    f = fields
    expected = (
        schema.field_problems(f["wrapping"], base_frame=f["base_frame"])
        + [p for p in schema.cost_problems(f["cost_alpha"], f["cost_gamma"]) if p[1].startswith("must be a finite")]
        + schema.joint_problems(f["joints"], f["base_frame"])
        + schema.element_problems(f["elements"], f["joints"], f["base_frame"])
        + schema.design_q_problems(f["design_q"], f["joints"])
        + schema.variable_problems(f["variables"], f["joints"], f["elements"])
        + schema.design_problems(f["designs"], len(f["variables"]))
        + [p for p in schema.cost_problems(f["cost_alpha"], f["cost_gamma"]) if not p[1].startswith("must be a finite")]
        + schema.concentric_problems(f["base_frame"], f["joints"], f["elements"], f["design_q"])
    )
    assert expected
    assert schema.consistency_problems(**fields) == expected
