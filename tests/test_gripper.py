"""tendon_model.model.gripper: the paper's finger as data (Appendix A geometry, Sec. III-B bounds,
Appendix B designs, docs/model.md conventions), and the Gripper value's own behaviour."""

import dataclasses
import math
import pickle

import numpy as np
import pytest

from tendon_model import PRESETS, Gripper, paper_gripper, stroke_grid
from tendon_model.model.evaluation import evaluate

# Appendix A
W, R_P, R_RP, L0, L1, L2 = 10.0, 7.5, 1.5, 40.0, 47.5, 47.5
# docs/model.md: the design vector, in the order of the paper's bounds table
VARIABLES = ("x_RP0", "y_RP0", "x_RP1", "y_RP1", "x_RP2", "y_RP2", "x_RP3", "y_RP3")


@pytest.fixture(params=["paper", "p1-on-axis"])
def gripper(request):
    return paper_gripper(request.param)


def test_appendix_a_parameters(gripper, paper_reference):
    route = gripper.route
    # docs/model.md topology: names, kinds, frames and wrap senses in tendon order
    assert [(e.name, e.kind, e.frame, e.sense) for e in route.elements] == list(paper_reference.route)
    # Appendix A: pulley radii 7.5 mm, routing point radii 1.5 mm; pulleys at their frames' origins
    np.testing.assert_array_equal(route.radii, [R_RP, R_P, R_RP, R_RP, R_P, R_RP])
    assert all((e.x, e.y) == (0.0, 0.0) for e in route.elements if e.kind == "pulley")
    # Sec. II-B: mu = 0.2 (pins), 0.08 (bushing); Sec. IV: gamma = 1000, alpha = 0.01; design at pi/4, pi/4
    assert {e.mu for e in route.elements if e.kind == "pin"} == {0.2}
    assert {e.mu_bushing for e in route.elements if e.kind == "pulley"} == {0.08}
    assert (gripper.cost_alpha, gripper.cost_gamma) == (0.01, 1000.0)
    assert gripper.design_q == (math.pi / 4, math.pi / 4)
    # Sec. II-A1: the tendon enters RP0 at its right-most point, angle 0 in frame A
    assert route.entry_angle == 0.0


def test_joints_follow_model_doc(gripper):
    theta1, theta2 = gripper.joints
    assert gripper.joint_names == ("theta1", "theta2") and gripper.base_frame == "A"
    # frame B at P1's centre, (-L0/2, p1_y) in A, counter-clockwise; frame C at (0, L1) in B, clockwise
    assert (theta1.frame, theta1.parent, theta1.x, theta1.sense) == ("B", "A", -L0 / 2, +1)
    assert (theta2.frame, theta2.parent, theta2.x, theta2.y, theta2.sense) == ("C", "B", 0.0, L1, -1)
    # both joints over [0, pi/2]
    assert (theta1.lower, theta1.upper, theta2.lower, theta2.upper) == (0.0, math.pi / 2, 0.0, math.pi / 2)
    np.testing.assert_array_equal(gripper.q_lower, [0.0, 0.0])
    np.testing.assert_array_equal(gripper.q_upper, [math.pi / 2, math.pi / 2])
    assert gripper.joint_of_frame("A") is None
    assert gripper.joint_of_frame("B") == 0 and gripper.joint_of_frame("C") == 1


def test_design_space_is_the_eight_pin_coordinates(gripper):
    assert gripper.variable_names == VARIABLES
    assert [v.targets for v in gripper.variables] == [(f"{n[2:]}.{n[0]}",) for n in VARIABLES]
    assert gripper.n_variables == 8 and gripper.n_joints == 2


def test_bounds_are_the_sec_3b_table(gripper):
    lower = [
        -0.5 * L0 + R_P + R_RP,  # x_RP0: -0.5 L0 + r_P1 + r_RP0
        -W,  # y_RP0: -W (as printed, no radius term)
        -W + R_RP,  # x_RP1
        R_P + R_RP,  # y_RP1: r_P1 + r_RP1
        -W + R_RP,  # x_RP2
        0.5 * L1 + R_RP,  # y_RP2
        -W + R_RP,  # x_RP3
        R_P + R_RP,  # y_RP3: r_P2 + r_RP3
    ]
    upper = [
        0.0,  # x_RP0
        W - R_RP,  # y_RP0: w - r_RP0
        W - R_RP,  # x_RP1
        0.5 * L1 - R_RP,  # y_RP1
        W - R_RP,  # x_RP2
        L1 - R_P - R_RP,  # y_RP2: L1 - r_P2 - r_RP2
        W - R_RP,  # x_RP3
        L2 - R_RP - 2 * W,  # y_RP3: L2 - r_RP3 - 2W
    ]
    np.testing.assert_array_equal(gripper.lower, lower)
    np.testing.assert_array_equal(gripper.upper, upper)
    assert np.all(gripper.lower < gripper.upper)


def test_appendix_b_designs(gripper):
    assert gripper.design_names == ("initial", "paper-optimum")
    np.testing.assert_array_equal(gripper.initial_design, [-13.90, -10.00, -4.80, 20.66, -4.80, 35.98, -6.30, 13.40])
    np.testing.assert_array_equal(gripper.design("initial"), gripper.initial_design)
    np.testing.assert_array_equal(
        gripper.design("paper-optimum"), [-10.99, -10.00, 4.75, 16.50, 5.97, 25.27, -5.61, 9.01]
    )
    # the route's own pin positions are the initial design
    np.testing.assert_array_equal([gripper.value(v.targets[0]) for v in gripper.variables], gripper.initial_design)


def test_initial_design_violates_only_the_x_rp0_bound(gripper):
    # docs/model.md: x_RP0 = -13.90 mm lies outside the paper's own bound [-11, 0] mm
    outside = (gripper.initial_design < gripper.lower) | (gripper.initial_design > gripper.upper)
    assert [v for v, o in zip(gripper.variable_names, outside, strict=True) if o] == ["x_RP0"]
    assert gripper.initial_design[0] == -13.90 and gripper.lower[0] == -11.0


def test_paper_optimum_is_within_bounds(gripper):
    assert np.all(gripper.design("paper-optimum") >= gripper.lower)
    assert np.all(gripper.design("paper-optimum") <= gripper.upper)


def test_unknown_design_name(gripper):
    with pytest.raises(ValueError, match=r"no design 'optimum'.*'initial', 'paper-optimum'"):
        gripper.design("optimum")


def test_gripper_is_immutable(gripper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        gripper.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        gripper.route.elements[1].radius = 1.0
    with pytest.raises(TypeError):
        gripper.designs["x"] = (0.0,) * 8
    for name in ("initial_design", "lower", "upper", "q_lower", "q_upper"):
        arr = getattr(gripper, name)
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError):
            arr[0] = 0.0
    assert not gripper.design("paper-optimum").flags.writeable


def test_with_values_copies_and_keeps_one_copy_of_each_number(gripper):
    other = gripper.with_values({"P1.journal_radius": 1.0, "theta1.y": 0.5})
    assert other.value("P1.journal_radius") == 1.0 and other.value("theta1.y") == 0.5
    assert gripper.value("P1.journal_radius") != 1.0
    assert isinstance(other, Gripper) and other != gripper
    # a radius is stored once; changing it changes the route, and so alpha (Eq. 10)
    bigger = gripper.with_values({"P1.radius": 10.0})
    p1 = bigger.route.element("P1")
    assert p1.radius == 10.0 and p1.alpha == pytest.approx(10.0 / (p1.journal_radius * 0.08), rel=1e-15)
    assert bigger.route.element("P2").radius == R_P
    with pytest.raises(ValueError, match="no parameter 'P1.mu'"):
        gripper.with_values({"P1.mu": 0.1})
    with pytest.raises(ValueError, match="radius"):
        gripper.with_values({"RP1.radius": -1.0})


def test_with_design_writes_the_targets(gripper):
    optimum = gripper.design("paper-optimum")
    g = gripper.with_design(optimum)
    np.testing.assert_array_equal([g.value(v.targets[0]) for v in g.variables], optimum)
    # the parameters are the route's: evaluating the new gripper's own values gives the same numbers
    own = np.array([g.value(v.targets[0]) for v in g.variables])
    np.testing.assert_array_equal(evaluate(g, own, g.design_q).fte, evaluate(gripper, optimum, g.design_q).fte)


def test_alpha_per_pulley(gripper):
    # under Eq. 10, from each pulley's own radius and bushing
    for e in gripper.route.elements:
        if e.kind == "pulley":
            assert e.alpha == pytest.approx(R_P / (e.journal_radius * 0.08), rel=1e-15)


def test_equality_hash_and_pickle(gripper):
    again = Gripper.from_dict(gripper.to_dict())
    assert again == gripper and hash(again) == hash(gripper) and again.sha256 == gripper.sha256
    assert pickle.loads(pickle.dumps(gripper)) == gripper
    assert gripper.with_values({"RP0.mu": 0.3}).sha256 != gripper.sha256
    assert len(gripper.sha256) == 64


def test_stroke_grid_covers_every_joint_range():
    g = paper_gripper("three-phalanx")
    q = stroke_grid(g, 4)
    assert q.shape == (4, 4, 4, 3)
    for k, j in enumerate(g.joints):
        np.testing.assert_array_equal(np.unique(q[..., k]), np.linspace(j.lower, j.upper, 4))
    # axis k runs over joint k
    np.testing.assert_array_equal(q[:, 0, 0, 0], np.linspace(g.joints[0].lower, g.joints[0].upper, 4))
    np.testing.assert_array_equal(q[0, 0, :, 2], np.linspace(g.joints[2].lower, g.joints[2].upper, 4))


def test_presets():
    assert {"paper", "p1-on-axis", "three-phalanx"} <= set(PRESETS)
    assert paper_gripper().name == "paper"
    assert paper_gripper("p1-on-axis").value("theta1.y") == 0.0  # docs/model.md: P1 at (-20, 0)
    # docs/model.md: calibrated y_B = -6.86677 mm, r_j = 2.81391 mm (5 decimals)
    assert paper_gripper("paper").value("theta1.y") == pytest.approx(-6.86677, abs=5e-6)
    for pulley in ("P1", "P2"):
        assert paper_gripper("paper").value(f"{pulley}.journal_radius") == pytest.approx(2.81391, abs=5e-6)
    assert all(isinstance(d, str) and d for d in PRESETS.values())


@pytest.mark.parametrize("name", ["Paper", "p1_on_axis", "", "calibrated", None])
def test_unknown_preset_raises(name):
    with pytest.raises(ValueError, match="no shipped gripper"):
        paper_gripper(name)
