"""tendon_model.calibration: the two parameters the paper does not give, fitted to Sec. IV."""

import math

import pytest

from tendon_model import gripper as gripper_module
from tendon_model import paper_gripper
from tendon_model.calibration import PUBLISHED_FTE, calibrate
from tendon_model.evaluation import evaluate


@pytest.fixture(scope="module")
def paper_fit():
    return calibrate("paper")


@pytest.fixture(scope="module")
def on_axis_fit():
    return calibrate("p1-on-axis")


def test_published_targets():
    # paper Sec. IV
    assert PUBLISHED_FTE == {"initial_design": 0.6314, "paper_optimum": 0.7906}


def test_paper_calibration_values(paper_fit):
    assert set(paper_fit.parameters) == {"p1_y", "journal_radius"}
    # model-notes: y_B = -6.86677 mm, r_j = 2.81391 mm (printed to 5 decimals)
    assert paper_fit.parameters["p1_y"] == pytest.approx(-6.86677, abs=5e-6)
    assert paper_fit.parameters["journal_radius"] == pytest.approx(2.81391, abs=5e-6)
    # model-notes: alpha = 33.31666
    assert paper_fit.gripper.alpha == pytest.approx(33.31666, abs=5e-6)
    # two parameters, two targets: an exact fit (model-notes: residuals below 1e-12)
    assert paper_fit.max_abs_residual < 1e-10
    assert set(paper_fit.residuals) == {"initial_design", "paper_optimum"}


def test_paper_preset_holds_calibration_output(paper_fit):
    g = paper_gripper("paper")
    # the preset constants are what the command produces (8 decimals stored)
    assert g.p1_y == pytest.approx(paper_fit.parameters["p1_y"], abs=1e-7)
    assert g.journal_radius == pytest.approx(paper_fit.parameters["journal_radius"], abs=1e-7)
    assert gripper_module.CALIBRATED_P1_Y == pytest.approx(paper_fit.parameters["p1_y"], abs=1e-7)
    assert gripper_module.CALIBRATED_JOURNAL_RADIUS == pytest.approx(paper_fit.parameters["journal_radius"], abs=1e-7)


def test_paper_calibrated_gripper_reproduces_targets(paper_fit):
    g = paper_fit.gripper
    for name, target in PUBLISHED_FTE.items():
        got = float(evaluate(g, getattr(g, name), math.pi / 4, math.pi / 4).fte)
        assert got == pytest.approx(target, abs=1e-10)
        assert paper_fit.model[name] == pytest.approx(got, abs=1e-15)
        assert paper_fit.targets[name] == target


def test_on_axis_fits_journal_radius_to_initial_design_only(on_axis_fit):
    assert set(on_axis_fit.parameters) == {"journal_radius"}
    assert set(on_axis_fit.targets) == {"initial_design"}
    assert on_axis_fit.gripper.p1_y == 0.0  # model-notes: P1 at (-20, 0)
    assert on_axis_fit.max_abs_residual < 1e-10
    g = paper_gripper("p1-on-axis")
    assert g.journal_radius == pytest.approx(on_axis_fit.parameters["journal_radius"], abs=1e-7)
    assert gripper_module.ON_AXIS_JOURNAL_RADIUS == pytest.approx(on_axis_fit.parameters["journal_radius"], abs=1e-7)
    # not fitted to the optimum: model-notes gives 0.828, not the published 0.7906
    opt = float(evaluate(g, g.paper_optimum, math.pi / 4, math.pi / 4).fte)
    assert opt == pytest.approx(0.828, abs=5e-4)


@pytest.mark.parametrize("name", ["Paper", "nope", ""])
def test_unknown_preset(name):
    with pytest.raises(ValueError, match="preset"):
        calibrate(name)
