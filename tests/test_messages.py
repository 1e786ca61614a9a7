"""Messages that named the wrong key, hid a missing tendon path, said nothing, or computed from a value
they should have refused: each now says what is wrong, where, and what was expected."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
import tomli_w

import tendon_model as tm
from tendon_model.cli.app import main
from tendon_model.model.mechanics_stroke import stroke_mechanics
from tendon_model.paths import GRIPPERS_DIR
from tendon_model.review.lint import lint_gripper

PAPER = tm.paper_gripper()

NO_FIXED_POINT = np.array([-9.112, 9.406, 9.634, 6.79, -11.669, 28.666, 10.262, 24.434])
NO_FIXED_POINT_Q = np.array([0.1, 0.15])
"""A paper design (found by a seeded random search in the widened bounds) with no tendon path at
NO_FIXED_POINT_Q although every tangent exists: no set of touched elements is consistent there
(under the taut rule on the segment; also 1e-3 rad either side in each joint)."""


def _paper_file(tmp_path, edit) -> str:
    data = tomllib.loads((GRIPPERS_DIR / "paper.toml").read_text())
    edit(data)
    path = tmp_path / "finger.toml"
    path.write_text(tomli_w.dumps(data))
    return str(path)


def _one_line(capsys, *argv) -> str:
    assert main(list(argv)) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def test_angle_problems_are_reported_under_the_degree_keys_the_file_used(tmp_path, capsys):
    """The old code said `joints[0].range must be ... (rad) ... got [1.5707963267948966, 0.0]` and
    `design_q must have one angle per joint`, keys the file did not have."""

    def reversed_range(data):
        joint = data["joints"][0]
        del joint["range"]
        joint["range_deg"] = [90, 0]

    def one_angle(data):
        del data["design_q"]
        data["design_q_deg"] = [45]

    def outside(data):
        del data["design_q"]
        data["design_q_deg"] = [45, 170]

    err = _one_line(capsys, "evaluate", "--gripper", _paper_file(tmp_path, reversed_range))
    assert "joints[0].range_deg must be [low, high] (degrees) with low < high; got [90, 0]" in err
    assert "joints[0].range " not in err
    err = _one_line(capsys, "evaluate", "--gripper", _paper_file(tmp_path, one_angle))
    assert "design_q_deg must have one angle per joint (2); got 1" in err
    err = _one_line(capsys, "evaluate", "--gripper", _paper_file(tmp_path, outside))
    assert "design_q_deg[1] must lie in the range of joint 'theta2', [0, 90] degrees; got 170" in err
    # radian keys keep their own names and units
    err = _one_line(capsys, "evaluate", "--gripper", _paper_file(tmp_path, lambda d: d.update(design_q=[0.5])))
    assert "design_q must have one angle per joint (2); got 1" in err


def test_draw_of_a_design_without_tendon_path_says_so(tmp_path, capsys):
    """The old code printed "FTE nan" and no warning."""
    design = [str(v) for v in NO_FIXED_POINT]
    q = [str(v) for v in NO_FIXED_POINT_Q]
    assert not tm.evaluate(PAPER, NO_FIXED_POINT, NO_FIXED_POINT_Q).valid
    assert main(["draw", "--design", *design, "--q", *q, "--output", str(tmp_path / "d")]) == 0
    out, err = capsys.readouterr()
    assert "nan" not in out.lower() and "no tendon path" in out
    assert "tendon draw: warning: no tendon path for design" in err
    svg = (tmp_path / "d.svg").read_text()  # text kept as text (svg.fonttype none): the panel's title
    assert "no tendon path" in svg and "FTE = nan" not in svg


@pytest.mark.parametrize("fmt", ["dxf", "svg"])
def test_export_drawings_of_a_design_without_tendon_path_warn(tmp_path, capsys, fmt):
    design = [str(v) for v in NO_FIXED_POINT]
    q = [str(v) for v in NO_FIXED_POINT_Q]
    argv = ["export", "--gripper", "paper", "--design", *design, "--q", *q, "--format", fmt]
    assert main([*argv, "--output", str(tmp_path / "d")]) == 0
    err = capsys.readouterr().err
    assert "tendon export: warning: design design has no tendon path" in err and "layer TENDON empty" in err
    # a design with a path: no warning
    assert main(["export", "--gripper", "paper", "--format", fmt, "--output", str(tmp_path / "i")]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("command", ["draw", "export"])
def test_q_outside_the_range_warns_as_evaluate_does(tmp_path, capsys, command):
    """theta1 in [0, pi/2]: 2 rad lies beyond it. The old draw and export said nothing."""
    rest = ["--output", str(tmp_path / "x")] + (["--gripper", "paper", "--format", "csv"] * (command == "export"))
    assert main([command, "--q", "2", "0", *rest]) == 0
    err = capsys.readouterr().err
    assert f"tendon {command}: warning: --q 2 (2 rad) for joint 'theta1' lies outside its range" in err
    assert main([command, "--q", "1", "0", *rest]) == 0  # inside: no warning
    assert "warning" not in capsys.readouterr().err


def test_the_no_fixed_point_finding_names_the_elements():
    """The old finding said "check ... these elements" and named none."""
    g = PAPER.with_design(NO_FIXED_POINT)
    findings = [f for f in lint_gripper(g, interference=False) if f.code == "no-path"]
    assert findings, "the design has no tendon path somewhere on the stroke"
    (finding,) = findings
    named = finding.subject.split(", ")
    assert named and set(named) <= set(g.route.names)
    assert "no consistent set of touched elements" in finding.message
    assert all(name in finding.message.split("(", 1)[1] for name in named)
    assert "these elements" not in finding.message


def test_stroke_mechanics_ratios_take_joint_names_and_refuse_float_indices():
    """The old code failed on names with "invalid literal for int()" and truncated 1.9 to 1."""
    by_index = stroke_mechanics(PAPER, PAPER.initial_design, 5, ratios=[(0, 1)])
    by_name = stroke_mechanics(PAPER, PAPER.initial_design, 5, ratios=[("theta1", "theta2")])
    np.testing.assert_array_equal(by_name.torque_ratio_min, by_index.torque_ratio_min)
    np.testing.assert_array_equal(by_name.torque_ratio_max, by_index.torque_ratio_max)
    assert by_name.ratios == ((0, 1),)
    with pytest.raises(TypeError, match=r"`ratios`: each joint must be a joint index .* got 1\.9"):
        stroke_mechanics(PAPER, PAPER.initial_design, 5, ratios=[(0, 1.9)])
    with pytest.raises(TypeError, match="`ratios`"):
        stroke_mechanics(PAPER, PAPER.initial_design, 5, ratios=[(0.0, 1)])
    with pytest.raises(ValueError, match="'wrist' names no joint of gripper 'paper'"):
        stroke_mechanics(PAPER, PAPER.initial_design, 5, ratios=[("wrist", 0)])
    with pytest.raises(ValueError, match="`ratios` must hold pairs"):
        stroke_mechanics(PAPER, PAPER.initial_design, 5, ratios=[(0,)])


@pytest.mark.parametrize("release", ["no", "false", 1, None])
def test_mechanics_refuses_a_release_that_is_not_a_bool(release):
    """The old code took bool("no") == True and computed the releasing case."""
    with pytest.raises(ValueError, match="`release` must be True .* or False"):
        tm.mechanics(PAPER, PAPER.initial_design, PAPER.design_q, release=release)
    pulled = tm.mechanics(PAPER, PAPER.initial_design, PAPER.design_q, release=np.False_)
    assert float(pulled.fte) == pytest.approx(float(tm.evaluate(PAPER, PAPER.initial_design, PAPER.design_q).fte))


@pytest.mark.parametrize(
    "designs",
    [
        np.ones(8, dtype=bool),
        [True] * 8,
        np.array(["1"] * 8),
        ["-10.99", "-10", "4.75", "16.5", "5.97", "25.27", "-5.61", "9.01"],
        np.array([1.0] * 7 + [True], dtype=object),
    ],
    ids=["bool-array", "bool-list", "str-array", "str-list", "object-with-bool"],
)
def test_boolean_and_string_designs_are_refused(designs):
    """The old code cast True to 1 mm and "1.5" to 1.5 mm and evaluated them."""
    for call in (
        lambda: tm.evaluate(PAPER, designs, PAPER.design_q),
        lambda: tm.mechanics(PAPER, designs, PAPER.design_q),
        lambda: stroke_mechanics(PAPER, designs, 3),
    ):
        with pytest.raises(ValueError, match=r"`designs` must be an array of real numbers .*; got"):
            call()
    assert math.isfinite(float(tm.evaluate(PAPER, PAPER.initial_design.tolist(), PAPER.design_q).fte))
