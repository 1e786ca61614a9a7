"""Names the tool turns into column names or design names: none replaces another silently."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import tendon_model as tm
from tendon_model.cli.app import main
from tendon_model.specs.grippers import read_gripper, write_gripper

PAPER = tm.paper_gripper()


def _renamed(old: str, new: str) -> dict:
    """The paper's gripper as a dict with element ``old`` renamed ``new`` (and its variables' targets)."""
    text = json.dumps(PAPER.to_dict())
    return json.loads(text.replace(f'"{old}"', f'"{new}"').replace(f'"{old}.', f'"{new}.'))


def test_an_element_named_like_another_ones_load_angle_column_is_refused(tmp_path, capsys):
    # P2 renamed angle_RP1: its load column load_angle_RP1 would be RP1's load-angle column
    data = _renamed("P2", "angle_RP1")
    index = [e["name"] for e in data["route"]["elements"]].index("angle_RP1")
    with pytest.raises(tm.GripperError, match=rf"route\.elements\[{index}\]\.name.*'angle_RP1'.*load_angle_RP1"):
        tm.Gripper.from_dict(data)
    path = tmp_path / "clash.toml"
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    assert main(["evaluate", "--gripper", str(path), "--mechanics"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and f"route.elements[{index}].name" in err
    assert "Traceback" not in err


def test_names_that_do_not_collide_keep_one_column_each(tmp_path):
    # an 'angle_' name without its twin is fine: every element keeps both of its columns
    data = _renamed("P2", "angle_P2")
    path = tmp_path / "fine.toml"
    write_gripper(tm.Gripper.from_dict(data), path)
    out = tmp_path / "m.csv"
    assert main(["evaluate", "--gripper", str(path), "--mechanics", "--output", str(out)]) == 0
    table = pd.read_csv(out)
    names = [e["name"] for e in data["route"]["elements"]]
    for name in names:
        assert f"load_{name}" in table and f"load_angle_{name}" in table
    assert len(set(table.columns)) == len(table.columns)


def test_an_export_label_never_replaces_a_named_design(tmp_path, capsys):
    other = PAPER.initial_design + 0.5  # not the paper's optimum
    assert bool(tm.evaluate(PAPER, other, PAPER.design_q).valid)
    designs = tmp_path / "d.csv"
    pd.DataFrame([other], columns=PAPER.variable_names).assign(label="paper-optimum").to_csv(designs, index=False)
    target = tmp_path / "x.toml"
    argv = ["export", "--gripper", "paper", "--design", str(designs), "--format", "toml", "--output", str(target)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'paper-optimum' is already a named design" in err and "Traceback" not in err
    assert not target.exists()
    # another label: written, and the gripper's own paper-optimum is unchanged
    pd.DataFrame([other], columns=PAPER.variable_names).assign(label="mine").to_csv(designs, index=False)
    assert main(argv) == 0
    g = read_gripper(target)
    np.testing.assert_array_equal(g.design("paper-optimum"), PAPER.design("paper-optimum"))
    np.testing.assert_allclose(g.design("mine"), other, rtol=0, atol=1e-12)
