"""tendon_model.gripper: parameters (Appendix A), bounds (Sec. III-B), designs (Appendix B), presets."""

import dataclasses
import math

import numpy as np
import pytest

from tendon_model.gripper import PRESETS, STROKE, VARIABLES, Gripper, paper_gripper

# Appendix A
W, R_P, R_RP, L0, L1, L2 = 10.0, 7.5, 1.5, 40.0, 47.5, 47.5


@pytest.fixture(params=["paper", "p1-on-axis"])
def gripper(request):
    return paper_gripper(request.param)


def test_appendix_a_parameters(gripper):
    assert gripper.width == W
    assert gripper.pulley_radius == R_P
    assert gripper.pin_radius == R_RP
    assert (gripper.base_length, gripper.phalanx1_length, gripper.phalanx2_length) == (L0, L1, L2)
    # Sec. II-B: mu = 0.2 (pins), 0.08 (bushing); Sec. IV: gamma = 1000, alpha = 0.01; design at pi/4, pi/4
    assert (gripper.mu_pin, gripper.mu_bushing) == (0.2, 0.08)
    assert (gripper.cost_alpha, gripper.cost_gamma) == (0.01, 1000.0)
    assert (gripper.design_theta1, gripper.design_theta2) == (math.pi / 4, math.pi / 4)
    # model-notes: P1 at x = -L0/2 in frame A
    assert gripper.p1_x == -L0 / 2


def test_variables_and_stroke():
    # model-notes: order of the bounds table; Appendix A: both joints in [0, pi/2]
    assert VARIABLES == ("x_RP0", "y_RP0", "x_RP1", "y_RP1", "x_RP2", "y_RP2", "x_RP3", "y_RP3")
    assert STROKE == (0.0, math.pi / 2)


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
    np.testing.assert_array_equal(gripper.initial_design, [-13.90, -10.00, -4.80, 20.66, -4.80, 35.98, -6.30, 13.40])
    np.testing.assert_array_equal(gripper.paper_optimum, [-10.99, -10.00, 4.75, 16.50, 5.97, 25.27, -5.61, 9.01])


def test_initial_design_violates_only_the_x_rp0_bound(gripper):
    # model-notes: x_RP0 = -13.90 mm lies outside the paper's own bound [-11, 0] mm
    outside = (gripper.initial_design < gripper.lower) | (gripper.initial_design > gripper.upper)
    assert [v for v, o in zip(VARIABLES, outside, strict=True) if o] == ["x_RP0"]
    assert gripper.initial_design[0] == -13.90 and gripper.lower[0] == -11.0


def test_paper_optimum_is_within_bounds(gripper):
    assert np.all(gripper.paper_optimum >= gripper.lower)
    assert np.all(gripper.paper_optimum <= gripper.upper)


def test_gripper_is_immutable(gripper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        gripper.p1_y = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        gripper.journal_radius = 1.0
    for name in ("initial_design", "paper_optimum", "lower", "upper"):
        arr = getattr(gripper, name)
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError):
            arr[0] = 0.0


def test_with_parameters_copies(gripper):
    other = gripper.with_parameters(journal_radius=1.0)
    assert other.journal_radius == 1.0
    assert gripper.journal_radius != 1.0
    assert isinstance(other, Gripper)


def test_alpha_property(gripper):
    # under Eq. 10
    assert gripper.alpha == pytest.approx(R_P / (gripper.journal_radius * 0.08), rel=1e-15)


def test_presets():
    assert set(PRESETS) == {"paper", "p1-on-axis"}
    assert paper_gripper().preset == "paper"
    assert paper_gripper("p1-on-axis").p1_y == 0.0  # model-notes: P1 at (-20, 0)
    # model-notes: calibrated y_B = -6.86677 mm, r_j = 2.81391 mm (5 decimals)
    assert paper_gripper("paper").p1_y == pytest.approx(-6.86677, abs=5e-6)
    assert paper_gripper("paper").journal_radius == pytest.approx(2.81391, abs=5e-6)
    params = paper_gripper().parameters()
    assert params["preset"] == "paper" and params["p1_y"] == paper_gripper().p1_y


@pytest.mark.parametrize("name", ["Paper", "p1_on_axis", "", "calibrated"])
def test_unknown_preset_raises(name):
    with pytest.raises(ValueError, match="preset"):
        paper_gripper(name)
