"""The model's command line: evaluate, calibrate, reproduce; bad input exits 2 without a traceback."""

import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tendon_model import evaluate, paper_gripper
from tendon_model.cli import main
from tendon_model.gripper import VARIABLES


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_evaluate_named_designs_prints_the_papers_efficiencies(capsys):
    code, out, _ = run(capsys, "evaluate", "--design", "initial", "--design", "paper-optimum")
    assert code == 0
    assert "0.6314" in out and "0.7906" in out  # paper Sec. IV, with the calibrated preset


def test_evaluate_eight_numbers_with_negative_values_and_pi_angles(capsys, tmp_path):
    g = paper_gripper()
    out_file = tmp_path / "t.parquet"
    code, _, _ = run(
        capsys,
        "evaluate",
        "--design",
        *map(str, g.paper_optimum),
        "--theta1",
        "pi/2",
        "--theta2",
        "0",
        "--output",
        str(out_file),
    )
    assert code == 0
    table = pd.read_parquet(out_file)
    expected = evaluate(g, g.paper_optimum, np.pi / 2, 0.0)
    assert table["fte"].item() == pytest.approx(float(expected.fte), rel=1e-12)
    assert table["contact_P1"].item() == pytest.approx(float(expected.contact[0]), rel=1e-12)
    assert {f"wrap_{n}" for n in expected.names} <= set(table.columns)


def test_evaluate_design_file_on_a_grid(capsys, tmp_path):
    g = paper_gripper()
    designs = pd.DataFrame([g.initial_design, g.paper_optimum], columns=list(VARIABLES)).assign(label=["a", "b"])
    path = tmp_path / "designs.csv"
    designs.to_csv(path, index=False)
    out_file = tmp_path / "grid.csv"
    code, _, _ = run(capsys, "evaluate", "--design", str(path), "--grid", "3", "--output", str(out_file))
    assert code == 0
    table = pd.read_csv(out_file)
    assert len(table) == 2 * 9
    row = table[(table["label"] == "b") & np.isclose(table["theta1"], 0) & np.isclose(table["theta2"], 0)]
    # model-notes.md: the paper's optimum loses contact with P1 at theta1 = 0 (about -2.05 mm)
    assert row["contact_P1"].item() == pytest.approx(-2.05, abs=0.01)
    assert not row["in_contact"].item()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--design", "1", "2", "3"], "8 numbers"),
        (["--design", "1", "2", "3", "4", "5", "6", "7", "x"], "8 numbers"),
        (["--design", "missing.csv"], "missing.csv"),
        (["--theta1", "45"], "theta1"),
        (["--theta1", "forty"], "--theta1"),
        (["--grid", "1"], "--grid"),
        (["--output", "table.txt"], "--output"),
    ],
)
def test_evaluate_bad_input_exits_2_with_one_line(capsys, args, needle):
    code, _, err = run(capsys, "evaluate", *args)
    assert code == 2
    assert needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_evaluate_unknown_and_missing_columns_are_named(capsys, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("x_RP0,foo\n1,2\n")
    code, _, err = run(capsys, "evaluate", "--design", str(path))
    assert code == 2 and "foo" in err and "y_RP0" in err and "bad.csv" in err


def test_evaluate_invalid_design_warns_and_keeps_the_rest(capsys):
    code, out, err = run(capsys, "evaluate", "--design", *["0"] * 8, "--design", "initial")
    assert code == 0 and "no tendon path" in err
    assert "0.6314" in out


def test_calibrate_prints_fit_and_residuals(capsys):
    code, out, _ = run(capsys, "calibrate")
    assert code == 0
    values = dict(re.findall(r"^\s+(p1_y|journal_radius)\s+=\s+(-?[0-9.]+) mm", out, flags=re.M))
    # model-notes.md: y_B = -6.86677 mm, r_j = 2.81391 mm (5 decimals)
    assert float(values["p1_y"]) == pytest.approx(-6.86677, abs=5e-6)
    assert float(values["journal_radius"]) == pytest.approx(2.81391, abs=5e-6)
    residuals = [float(r) for r in re.findall(r"residual ([-+0-9.e]+)", out)]
    assert len(residuals) == 2 and max(map(abs, residuals)) < 1e-10


def test_reproduce_writes_both_files(capsys, tmp_path):
    code, out, _ = run(capsys, "reproduce", "--results", str(tmp_path))
    assert code == 0
    table = pd.read_parquet(tmp_path / "reproduction.parquet")
    md = (tmp_path / "reproduction.md").read_text()
    assert len(table) > 20 and "| claim |" in md
    assert not list(tmp_path.glob("*.tmp"))


def test_console_script_bad_input_has_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "tendon_model", "evaluate", "--design", "1"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "error" in proc.stderr
