"""tendon_model.paper.calibration: the two parameters the paper does not give, fitted to Sec. IV."""

import math

import pytest

from tendon_model import paper_gripper
from tendon_model.model.evaluation import evaluate
from tendon_model.paper.calibration import (
    CALIBRATED_PARAMETERS,
    PUBLISHED_FTE,
    calibrate,
    calibrated_values,
    with_calibrated,
)

Q = (math.pi / 4, math.pi / 4)


@pytest.fixture(scope="module")
def paper_fit():
    return calibrate("paper")


@pytest.fixture(scope="module")
def on_axis_fit():
    return calibrate("p1-on-axis")


def test_published_targets():
    # paper Sec. IV, keyed by the gripper files' design names
    assert PUBLISHED_FTE == {"initial": 0.6314, "paper-optimum": 0.7906}


def test_calibrated_parameters_are_paths_of_the_paper_files():
    # docs/model.md: P1's y in frame A (the first joint's origin) and r_j, one for both pulleys
    assert CALIBRATED_PARAMETERS == {
        "p1_y": ("theta1.y",),
        "journal_radius": ("P1.journal_radius", "P2.journal_radius"),
    }
    g = paper_gripper()
    for paths in CALIBRATED_PARAMETERS.values():
        assert len({g.value(p) for p in paths}) == 1  # every path of one parameter holds one value


def test_paper_calibration_values(paper_fit):
    assert set(paper_fit.parameters) == {"p1_y", "journal_radius"}
    # docs/model.md: y_B = -6.86677 mm, r_j = 2.81391 mm (printed to 5 decimals)
    assert paper_fit.parameters["p1_y"] == pytest.approx(-6.86677, abs=5e-6)
    assert paper_fit.parameters["journal_radius"] == pytest.approx(2.81391, abs=5e-6)
    # docs/model.md: alpha = 33.31666, for both pulleys
    for pulley in ("P1", "P2"):
        assert paper_fit.gripper.route.element(pulley).alpha == pytest.approx(33.31666, abs=5e-6)
    # two parameters, two targets: an exact fit (docs/model.md: residuals below 1e-12)
    assert paper_fit.max_abs_residual < 1e-10
    assert set(paper_fit.residuals) == {"initial", "paper-optimum"}


def test_paper_preset_holds_calibration_output(paper_fit):
    held = calibrated_values(paper_gripper("paper"))
    # the preset file holds what the command produces (8 decimals stored)
    assert held["p1_y"] == pytest.approx(paper_fit.parameters["p1_y"], abs=1e-7)
    assert held["journal_radius"] == pytest.approx(paper_fit.parameters["journal_radius"], abs=1e-7)
    assert calibrated_values(paper_fit.gripper) == pytest.approx(paper_fit.parameters, abs=0)


def test_paper_calibrated_gripper_reproduces_targets(paper_fit):
    g = paper_fit.gripper
    for name, target in PUBLISHED_FTE.items():
        got = float(evaluate(g, g.design(name), Q).fte)
        assert got == pytest.approx(target, abs=1e-10)
        assert paper_fit.model[name] == pytest.approx(got, abs=1e-15)
        assert paper_fit.targets[name] == target


def test_on_axis_fits_journal_radius_to_initial_design_only(on_axis_fit):
    assert set(on_axis_fit.parameters) == {"journal_radius"}
    assert set(on_axis_fit.targets) == {"initial"}
    assert on_axis_fit.gripper.value("theta1.y") == 0.0  # docs/model.md: P1 at (-20, 0)
    assert on_axis_fit.max_abs_residual < 1e-10
    g = paper_gripper("p1-on-axis")
    assert calibrated_values(g)["journal_radius"] == pytest.approx(on_axis_fit.parameters["journal_radius"], abs=1e-7)
    # not fitted to the optimum: docs/model.md gives 0.828, not the published 0.7906
    opt = float(evaluate(g, g.design("paper-optimum"), Q).fte)
    assert opt == pytest.approx(0.828, abs=5e-4)


def test_with_calibrated_sets_every_path():
    g = with_calibrated(paper_gripper(), {"journal_radius": 2.5, "p1_y": -1.0})
    assert g.value("P1.journal_radius") == g.value("P2.journal_radius") == 2.5
    assert g.value("theta1.y") == -1.0


@pytest.mark.parametrize("name", ["Paper", "nope", "", "three-phalanx"])
def test_unknown_preset(name):
    with pytest.raises(ValueError, match="preset"):
        calibrate(name)
