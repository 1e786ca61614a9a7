"""The model's command line: evaluate, calibrate, reproduce; bad input exits 2 without a traceback."""

import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import tomli_w

from tendon_model import evaluate, paper_gripper, stroke_grid, write_gripper
from tendon_model.cli.app import main

G = paper_gripper()
VARIABLES = G.variable_names
OPTIMUM = G.design("paper-optimum")


@pytest.fixture(autouse=True)
def in_the_checkout(monkeypatch):
    """Relative gripper paths (tendon_model/data/grippers/paper.toml) as a user in the checkout types them."""
    from tendon_model.paths import PROJECT_ROOT

    monkeypatch.chdir(PROJECT_ROOT)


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
    code, _, _ = run(capsys, "evaluate", "--design", *map(str, OPTIMUM), "--q", "pi/2", "0", "--output", str(out_file))
    assert code == 0
    table = pd.read_parquet(out_file)
    expected = evaluate(g, OPTIMUM, [np.pi / 2, 0.0])
    assert table["fte"].item() == pytest.approx(float(expected.fte), rel=1e-12)
    assert table["contact_P1"].item() == pytest.approx(float(expected.contact[0]), rel=1e-12)
    assert list(table.columns) == [
        "label",
        "theta1",
        "theta2",
        "fte",
        *(f"wrap_{n}" for n in expected.names),
        "contact_P1",
        "contact_P2",
        "in_contact",
        "valid",
        "untouched",
    ]
    assert (table["theta1"].item(), table["theta2"].item()) == (np.pi / 2, 0.0)


def test_evaluate_design_file_on_a_grid(capsys, tmp_path):
    g = paper_gripper()
    designs = pd.DataFrame([g.initial_design, OPTIMUM], columns=list(VARIABLES)).assign(label=["a", "b"])
    path = tmp_path / "designs.csv"
    designs.to_csv(path, index=False)
    out_file = tmp_path / "grid.csv"
    # the same finger under the paper's wrapping convention, as a gripper file says it
    paper_wrapping = write_gripper(g.replace(wrapping="paper"), tmp_path / "paper-wrapping.toml")
    rows = {}
    for gripper in ("paper", str(paper_wrapping)):
        args = ("evaluate", "--gripper", gripper, "--design", str(path), "--grid", "3", "--output", str(out_file))
        code, _, _ = run(capsys, *args)
        assert code == 0
        table = pd.read_csv(out_file)
        assert len(table) == 2 * 9
        rows[gripper] = table[(table["label"] == "b") & np.isclose(table["theta1"], 0) & np.isclose(table["theta2"], 0)]
    # docs/model.md: under the paper's convention the paper's optimum loses contact with P1 at
    # theta1 = 0 (about -2.05 mm)
    row = rows[str(paper_wrapping)]
    assert row["contact_P1"].item() == pytest.approx(-2.05, abs=0.01)
    assert not row["in_contact"].item()
    # the default (taut) leaves P1 there: still out of contact, the contact distance minus the
    # distance by which the straight tendon misses P1, as the model gives it
    row = rows["paper"]
    taut = evaluate(g, OPTIMUM, (0.0, 0.0))
    assert not taut.touched[taut.names.index("P1")]
    assert row["contact_P1"].item() == pytest.approx(float(taut.contact[taut.pulley_names.index("P1")]), abs=1e-9)
    assert row["contact_P1"].item() < 0 and not row["in_contact"].item()
    # and says so: the untouched column names the elements the taut tendon runs straight past
    assert row["untouched"].item() == "P1"
    assert rows[str(paper_wrapping)]["untouched"].isna().all()  # (CSV reads an empty label as NaN)


def test_the_untouched_column_is_the_models_touched_flags(tmp_path):
    from tendon_model.cli.model import evaluation_table

    g = paper_gripper()
    designs = pd.DataFrame([g.initial_design, OPTIMUM], columns=list(VARIABLES)).assign(label=["a", "b"])
    q = stroke_grid(g, 5).reshape(-1, 2)
    table = evaluation_table(g, designs, q)
    r = evaluate(g, designs[list(VARIABLES)].to_numpy(float)[:, None, :], q)
    expected = [",".join(n for n, t in zip(r.names, row, strict=True) if not t) for row in r.touched.reshape(-1, 6)]
    assert list(table["untouched"]) == expected and "P1" in expected


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--design", "1", "2", "3"], "takes 8 numbers (gripper 'paper': x_RP0, y_RP0"),
        (["--design", "1", "2", "3", "4", "5", "6", "7", "x"], "8 numbers"),
        (["--design", "missing.csv"], "missing.csv"),
        (["--design", "optimum"], "'initial', 'paper-optimum'"),
        (["--q", "45", "0"], "--q"),
        (["--q", "forty", "0"], "--q"),
        (["--q", "pi/4"], "--q takes one angle per joint of gripper 'paper' (theta1, theta2); got 1"),
        (["--q", "0", "0", "0"], "got 3"),
        (["--q", "0", "0", "--grid", "3"], "not allowed with"),
        (["--grid", "1"], "--grid"),
        (["--output", "table.txt"], "--output"),
        (["--gripper", "nope"], "--gripper 'nope': expected a shipped gripper (p1-on-axis, paper, paper-radii"),
        (["--gripper", "nope.toml"], "nope.toml: gripper file not found"),
        (["--gripper", "three-phalanx", "--design", *["0"] * 8], "takes 9 numbers"),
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
    # the columns are the gripper's variables: a paper design file is not a three-phalanx one
    path = tmp_path / "paper.csv"
    pd.DataFrame([G.initial_design], columns=list(VARIABLES)).to_csv(path, index=False)
    code, _, err = run(capsys, "evaluate", "--gripper", "three-phalanx", "--design", str(path))
    assert code == 2 and "missing columns ['r_P23']" in err and "paper.csv" in err


def test_evaluate_invalid_design_warns_and_keeps_the_rest(capsys):
    code, out, err = run(capsys, "evaluate", "--design", *["0"] * 8, "--design", "initial")
    assert code == 0 and "no tendon path" in err
    assert "0.6314" in out


@pytest.mark.parametrize(
    "args", [[], ["--gripper", "paper"], ["--gripper", "tendon_model/data/grippers/paper.toml"], ["--preset", "paper"]]
)
def test_calibrate_prints_fit_and_residuals(capsys, args):
    code, out, _ = run(capsys, "calibrate", *args)
    assert code == 0
    values = dict(re.findall(r"^\s+(p1_y|journal_radius)\s+=\s+(-?[0-9.]+) mm", out, flags=re.M))
    # docs/model.md: y_B = -6.86677 mm, r_j = 2.81391 mm (5 decimals)
    assert float(values["p1_y"]) == pytest.approx(-6.86677, abs=5e-6)
    assert float(values["journal_radius"]) == pytest.approx(2.81391, abs=5e-6)
    # two targets, two parameters: an exact fit, printed at a precision no machine changes
    assert re.findall(r"residual (.+)$", out, flags=re.M) == ["below 1e-12"] * 2
    # docs/model.md: alpha = 33.31666, for both pulleys (one unit of the 5th decimal)
    alpha = re.search(r"alpha\s+= ([0-9.]+)\s+\(P1, P2\)", out)
    assert alpha and float(alpha.group(1)) == pytest.approx(33.31666, abs=1e-5)


def test_calibrate_all_and_other_grippers(capsys, tmp_path):
    code, out, _ = run(capsys, "calibrate", "--gripper", "all")
    assert code == 0 and "preset 'paper'" in out and "preset 'p1-on-axis'" in out
    err = one_line_error(capsys, "calibrate", "--gripper", "three-phalanx")
    assert "paper's presets only" in err and "'three-phalanx'" in err
    # a paper file with other numbers is not the paper's finger
    path = tmp_path / "edited.toml"
    write_gripper(G.with_values({"RP0.mu": 0.3}), path)
    err = one_line_error(capsys, "calibrate", "--gripper", str(path))
    assert "paper's presets only" in err


def test_a_paper_file_with_paper_wrapping_is_a_paper_preset(capsys, tmp_path):
    """The wrapping convention is how the finger is modelled, not which finger: calibrate and
    reproduce take the paper's file with wrapping = "paper" as that preset (both evaluate the
    paper's convention, and the reproduction shows the taut values beside it, whatever the file)."""
    path = write_gripper(paper_gripper("p1-on-axis").replace(wrapping="paper"), tmp_path / "paper-wrapping.toml")
    code, out, _ = run(capsys, "calibrate", "--gripper", str(path))
    assert code == 0 and "preset 'p1-on-axis'" in out
    code, _, _ = run(capsys, "reproduce", "--results", str(tmp_path), "--gripper", str(path))
    assert code == 0
    table = pd.read_parquet(tmp_path / "reproduction.parquet")
    assert set(table["preset"]) == {"p1-on-axis"} and {"taut", "taut_value"} <= set(table.columns)


def test_reproduce_is_for_the_paper_presets(capsys, tmp_path):
    err = one_line_error(
        capsys, "reproduce", "--results", str(tmp_path), "--gripper", "tendon_model/data/grippers/three-phalanx.toml"
    )
    assert "paper's presets only" in err
    assert not list(tmp_path.glob("reproduction.*"))
    code, out, _ = run(capsys, "reproduce", "--results", str(tmp_path), "--gripper", "p1-on-axis")
    assert code == 0
    table = pd.read_parquet(tmp_path / "reproduction.parquet")
    assert set(table["preset"]) == {"p1-on-axis"}


def test_reproduce_writes_both_files(capsys, tmp_path):
    code, out, _ = run(capsys, "reproduce", "--results", str(tmp_path))
    assert code == 0
    table = pd.read_parquet(tmp_path / "reproduction.parquet")
    md = (tmp_path / "reproduction.md").read_text()
    assert len(table) > 20 and "| claim |" in md
    assert not list(tmp_path.glob("*.tmp"))
    # the results carry the complete grippers they were computed from, and their hashes
    import json

    import pyarrow.parquet as pq

    from tendon_model import Gripper

    meta = pq.read_schema(tmp_path / "reproduction.parquet").metadata
    grippers = json.loads(meta[b"tendon.grippers"])
    hashes = json.loads(meta[b"tendon.gripper_sha256"])
    assert set(grippers) == set(hashes) == {"paper", "p1-on-axis"}
    for name, data in grippers.items():
        g = Gripper.from_dict(data)
        assert g == paper_gripper(name) and g.sha256 == hashes[name]


def test_console_script_bad_input_has_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "tendon_model", "evaluate", "--design", "1"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "error" in proc.stderr


# --- design files are read strictly -------------------------------------------------------------

HEADER = ",".join(VARIABLES)
ROW = "-10.99,-10,4.75,16.5,5.97,25.27,-5.61,9.01"


def write_lines(path, lines):
    path.write_text("".join(line + "\n" for line in lines))
    return path


def test_a_gripper_file_with_an_unknown_wrapping_is_refused(capsys, tmp_path):
    """House rules: one line naming the file and the key, exit 2, before anything runs."""
    data = paper_gripper().to_dict() | {"wrapping": "sideways"}
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    err = one_line_error(capsys, "evaluate", "--gripper", str(path))
    assert str(path) in err and "wrapping" in err and "'sideways'" in err


def one_line_error(capsys, *args):
    code, out, err = run(capsys, *args)
    assert code == 2, (out, err)
    assert "Traceback" not in err and "Warning" not in err
    assert len(err.strip().splitlines()) == 1, err
    return err


@pytest.mark.parametrize(
    "lines, needles",
    [
        # one field too many: pandas took the first value for an index and shifted the row
        ([HEADER, ROW + ",7"], ["line 2: expected 8 fields (x_RP0, ..., y_RP3), got 9"]),
        ([HEADER, ROW, ROW, ROW + ",7"], ["line 4: expected 8 fields", "got 9"]),
        ([HEADER, ROW, ROW.rsplit(",", 1)[0]], ["line 3: expected 8 fields", "got 7"]),
        ([HEADER + ",label", ROW], ["line 2: expected 9 fields (x_RP0, ..., label), got 8"]),
        ([HEADER, ROW, ROW, ROW.replace("16.5", "abc")], ["line 4, column y_RP1: expected a number (mm); got 'abc'"]),
        ([HEADER, ROW.replace("-10,", ",", 1)], ["line 2, column y_RP0: expected a number (mm); got ''"]),
        ([HEADER, ROW.replace("4.75", " ")], ["line 2, column x_RP1", "got ' '"]),
        ([HEADER, ROW.replace("4.75", "inf")], ["line 2, column x_RP1", "finite", "'inf'"]),
        ([HEADER, ROW.replace("4.75", "NaN")], ["line 2, column x_RP1", "finite", "'NaN'"]),
        ([HEADER, ROW.replace("4.75", "1e200")], ["line 2, column x_RP1", "10,000 mm", "'1e200'"]),
        ([HEADER + ",x_RP0", ROW + ",1"], ["line 1", "x_RP0", "more than once"]),
        (["," + HEADER, "0," + ROW], ["line 1", "unknown columns ['']", "index"]),
        ([HEADER], ["no design rows"]),
        ([], ["no header"]),
    ],
)
def test_design_csv_is_read_strictly(capsys, tmp_path, lines, needles):
    path = write_lines(tmp_path / "designs.csv", lines)
    err = one_line_error(capsys, "evaluate", "--design", str(path))
    assert str(path) in err
    for needle in needles:
        assert needle in err


def test_design_csv_forms_that_are_fine(capsys, tmp_path):
    g = paper_gripper()
    values = [float(v) for v in ROW.split(",")]
    expected = float(evaluate(g, np.array(values), g.design_q).fte)
    quoted = ",".join(f'"{v}"' for v in ROW.split(","))
    text = "\ufeff" + f"label,{HEADER}\r\n" + f'"a, b",{ROW}\r\n' + f"c,{quoted}\r\n" + "\r\n"
    path = tmp_path / "designs.csv"
    path.write_text(text, encoding="utf-8")
    out_file = tmp_path / "t.parquet"
    code, _, err = run(capsys, "evaluate", "--design", str(path), "--output", str(out_file))
    assert code == 0, err
    table = pd.read_parquet(out_file)
    assert table["label"].tolist() == ["a, b", "c"]
    assert table["fte"].tolist() == pytest.approx([expected, expected], rel=1e-12)


def test_design_csv_label_column_anywhere_and_default_labels(capsys, tmp_path):
    names = list(VARIABLES)
    lines = [",".join([*names[:3], "label", *names[3:]]), ",".join([*ROW.split(",")[:3], "x", *ROW.split(",")[3:]])]
    path = write_lines(tmp_path / "designs.csv", lines)
    out_file = tmp_path / "t.csv"
    assert run(capsys, "evaluate", "--design", str(path), "--output", str(out_file))[0] == 0
    assert pd.read_csv(out_file)["label"].tolist() == ["x"]
    path = write_lines(tmp_path / "plain.csv", [HEADER, ROW, ROW])
    assert run(capsys, "evaluate", "--design", str(path), "--output", str(out_file))[0] == 0
    assert pd.read_csv(out_file)["label"].tolist() == ["plain[0]", "plain[1]"]


def parquet_designs(path, **columns):
    g = paper_gripper()
    frame = pd.DataFrame([g.initial_design, OPTIMUM], columns=list(VARIABLES))
    for name, values in columns.items():
        frame[name] = values
    frame.to_parquet(path, index=False)
    return path


@pytest.mark.parametrize(
    "columns, needles",
    [
        ({"x_RP0": ["-13.9", "-10.99"]}, ["column x_RP0", "numbers"]),
        ({"y_RP1": [True, False]}, ["column y_RP1", "numbers"]),
        ({"y_RP1": [1.0, np.inf]}, ["row 2, column y_RP1", "finite"]),
        ({"y_RP1": [1.0, np.nan]}, ["row 2, column y_RP1"]),
        ({"x_RP3": [1e200, 1.0]}, ["row 1, column x_RP3: must be within +-10,000 mm", "got 1e+200"]),
        ({"foo": [1, 2]}, ["unknown columns ['foo']"]),
    ],
)
def test_design_parquet_is_checked_like_csv(capsys, tmp_path, columns, needles):
    path = parquet_designs(tmp_path / "designs.parquet", **columns)
    err = one_line_error(capsys, "evaluate", "--design", str(path))
    assert str(path) in err
    for needle in needles:
        assert needle in err


def test_design_parquet_integer_columns_are_fine(capsys, tmp_path):
    path = parquet_designs(tmp_path / "designs.parquet", x_RP0=[-13, -11], label=["a", "b"])
    code, out, err = run(capsys, "evaluate", "--design", str(path))
    assert code == 0, err
    assert "a" in out and "b" in out


# --- the output never replaces an input -------------------------------------------------------


@pytest.mark.parametrize("how", ["same", "spelled differently", "symlink", "hard link"])
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_output_onto_a_design_file_is_refused(capsys, tmp_path, how, suffix):
    source = tmp_path / f"good{suffix}"
    if suffix == ".csv":
        write_lines(source, [HEADER, ROW])
    else:
        parquet_designs(source)
    before = source.read_bytes()
    (tmp_path / "sub").mkdir()
    output = {
        "same": source,
        "spelled differently": tmp_path / "sub" / ".." / source.name,
        "symlink": tmp_path / f"link{suffix}",
        "hard link": tmp_path / f"hard{suffix}",
    }[how]
    if how == "symlink":
        output.symlink_to(source)
    elif how == "hard link":
        output.hardlink_to(source)
    err = one_line_error(capsys, "evaluate", "--design", "initial", "--design", str(source), "--output", str(output))
    assert str(output) in err and str(source) in err and "--output" in err
    assert source.read_bytes() == before
    assert not list(tmp_path.glob(".*.tmp"))


# --- sizes are checked before anything is allocated ----------------------------------------------


def test_grid_beyond_the_row_limit_is_refused_before_allocating(capsys):
    err = one_line_error(capsys, "evaluate", "--grid", "100000")
    assert "--grid 100000 with 1 design gives 10,000,000,000 rows" in err
    assert "the limit is 10,000,000" in err
    # N^joints configurations: 216^3 = 10,077,696 rows for the three-phalanx finger
    err = one_line_error(capsys, "evaluate", "--gripper", "three-phalanx", "--grid", "216")
    assert "--grid 216 (216^3 configurations) with 1 design gives 10,077,696 rows" in err


def test_row_limit_counts_designs_times_configurations(capsys, tmp_path, monkeypatch):
    import tendon_model.specs.designs as mc

    monkeypatch.setattr(mc, "MAX_EVALUATION_ROWS", 18)
    out_file = tmp_path / "t.csv"
    args = ["evaluate", "--design", "initial", "--design", "paper-optimum", "--grid", "3", "--output", str(out_file)]
    assert run(capsys, *args)[0] == 0
    monkeypatch.setattr(mc, "MAX_EVALUATION_ROWS", 17)
    err = one_line_error(capsys, *args)
    assert "--grid 3 with 2 designs gives 18 rows" in err and "limit is 17" in err
    monkeypatch.setattr(mc, "MAX_EVALUATION_ROWS", 1)
    err = one_line_error(capsys, "evaluate", "--design", "initial", "--design", "paper-optimum")
    assert "2 designs" in err and "limit is 1" in err
    path = write_lines(tmp_path / "many.csv", [HEADER, ROW, ROW, ROW])
    err = one_line_error(capsys, "evaluate", "--design", str(path))
    assert str(path) in err and "more than 1 design row" in err


@pytest.mark.parametrize("grid", ["1", "0", "-3", "2.5", "ten", "1e3"])
def test_grid_must_be_an_integer_of_at_least_2(capsys, grid):
    err = one_line_error(capsys, "evaluate", "--grid", grid)
    assert "--grid" in err and "integer >= 2" in err


def test_help_documents_the_limits_and_negative_angles(capsys):
    assert main(["evaluate", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "--q -pi/2 3pi/8" in out and "--gripper" in out and "N^joints" in out
    assert "10,000,000" in out and "MAX_EVALUATION_ROWS" in out
    assert "10,000 (DESIGN_LIMIT_MM)" in out
    assert "--theta1" not in out and "--preset" not in out  # gone (--preset is a hidden alias)


# --- angles and values beginning with '-' ----------------------------------------------------------


@pytest.mark.parametrize(
    "text, value",
    [
        ("-pi/2", -np.pi / 2),
        ("-3pi/8", -3 * np.pi / 8),
        ("-0.5*pi", -0.5 * np.pi),
        ("-pi", -np.pi),
        ("-1e-3", -1e-3),
        ("-.5", -0.5),
        ("-2.5E-1", -0.25),
        ("2e-1pi", 0.2 * np.pi),
        ("pi/2e0", np.pi / 2),
    ],
)
def test_negative_angles_are_values(capsys, tmp_path, text, value):
    g = paper_gripper()
    out_file = tmp_path / "t.parquet"
    code, _, err = run(capsys, "evaluate", "--q", text, text, "--output", str(out_file))
    assert code == 0, err
    row = pd.read_parquet(out_file).iloc[0]
    assert row["theta1"] == pytest.approx(value, rel=1e-15) and row["theta2"] == pytest.approx(value, rel=1e-15)
    assert row["fte"] == pytest.approx(float(evaluate(g, g.initial_design, [value, value]).fte), rel=1e-12)


def test_designs_with_negative_forms_are_values(capsys, tmp_path):
    g = paper_gripper()
    texts = ["-1.099e1", "-10", "4.75", "16.5", "5.97", "25.27", "-5.61", "9.01"]
    out_file = tmp_path / "t.parquet"
    code, _, err = run(capsys, "evaluate", "--design", *texts, "--output", str(out_file))
    assert code == 0, err
    expected = evaluate(g, np.array([float(t) for t in texts]), g.design_q)
    assert pd.read_parquet(out_file)["fte"].item() == pytest.approx(float(expected.fte), rel=1e-12)
    code, out, err = run(capsys, "evaluate", "--design", "-.5", *texts[1:])
    assert code == 0, err


@pytest.mark.parametrize("first", ["-inf", "-nan", "inf", "nan", "-Infinity", "1e200", "-1e400"])
def test_non_finite_or_absurd_design_numbers_are_rejected(capsys, first):
    err = one_line_error(capsys, "evaluate", "--design", first, *ROW.split(",")[1:])
    assert "--design" in err and "x_RP0" in err and repr(first) in err
    assert "finite" in err or "10,000 mm" in err


@pytest.mark.parametrize("text", ["pi/0", "-pi/0", "3pi/0.0", "pi/", "-pi/x", "inf", "-inf", "nan", "1e400", "0x1p0"])
def test_malformed_angles_name_the_option(capsys, text):
    err = one_line_error(capsys, "evaluate", f"--q=0,{text}")
    assert "--q" in err and repr(text) in err


def test_q_as_one_comma_separated_argument(capsys, tmp_path):
    out_file = tmp_path / "t.csv"
    assert run(capsys, "evaluate", "--q=-pi/2,3pi/8", "--output", str(out_file))[0] == 0
    row = pd.read_csv(out_file).iloc[0]
    assert (row["theta1"], row["theta2"]) == pytest.approx((-np.pi / 2, 3 * np.pi / 8), rel=1e-15)


def test_an_empty_angle_names_the_option(capsys):
    # Python 3.11's argparse hands `--q=--` over as an empty list
    err = one_line_error(capsys, "evaluate", "--q=--")
    assert "--q" in err


def test_absurd_magnitudes_give_one_clear_line_and_no_numpy_warning():
    # a subprocess: numpy's RuntimeWarnings would show on its real stderr with source paths
    values = ["1e200", "-10", "4.75", "16.5", "5.97", "25.27", "-5.61", "9.01"]
    proc = subprocess.run(
        [sys.executable, "-m", "tendon_model", "evaluate", "--design", *values], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Warning" not in proc.stderr and "no tendon path" not in proc.stderr
    assert "x_RP0" in proc.stderr and "10,000 mm" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_in_range_extremes_evaluate_without_numpy_warnings(tmp_path):
    g = paper_gripper()
    rows = [
        [1e4, -1e4, 1e4, 1e4, -1e4, 1e4, -1e4, -1e4],
        [0.0] * 8,
        [1e-300] * 8,
        [g.value("theta1.x"), g.value("theta1.y"), *g.initial_design[2:]],  # RP0 on P1's centre
        [*g.initial_design[:4], *g.initial_design[2:4], *g.initial_design[6:]],  # RP2 on RP1
    ]
    path = tmp_path / "extremes.csv"
    pd.DataFrame(rows, columns=list(VARIABLES)).to_csv(path, index=False)
    proc = subprocess.run(
        [sys.executable, "-W", "error", "-m", "tendon_model", "evaluate", "--design", str(path), "--grid", "5"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr and "Traceback" not in proc.stderr


# --- any gripper ------------------------------------------------------------------------------------


def test_evaluate_a_gripper_file_on_its_whole_stroke(capsys, tmp_path):
    g = paper_gripper("three-phalanx")
    out_file = tmp_path / "grid.parquet"
    code, _, err = run(
        capsys,
        "evaluate",
        "--gripper",
        "tendon_model/data/grippers/three-phalanx.toml",
        "--grid",
        "3",
        "--output",
        str(out_file),
    )
    assert code == 0, err
    table = pd.read_parquet(out_file)
    assert list(table.columns[:5]) == ["label", "mcp", "pip", "dip", "fte"]
    assert [c for c in table.columns if c.startswith("contact_")] == ["contact_P1", "contact_P2", "contact_P3"]
    assert len(table) == 27  # 3^3 configurations, one design
    expected = evaluate(g, g.initial_design, np.stack([table["mcp"], table["pip"], table["dip"]], axis=-1))
    np.testing.assert_array_equal(table["fte"], expected.fte)


def test_design_values_out_of_range_through_a_variable_are_named(capsys):
    g = paper_gripper("three-phalanx")
    values = [str(v) for v in g.initial_design[:-1]] + ["-1"]
    err = one_line_error(capsys, "evaluate", "--gripper", "three-phalanx", "--design", *values)
    assert "--design 'design': variable 'r_P23' sets P2.radius, P3.radius, which must be > 0 mm" in err


def test_a_bad_gripper_file_gives_one_line_per_problem(capsys, tmp_path):
    data = G.to_dict()
    data["route"]["elements"][1]["journal_radius"] = -1.5
    data["route"]["elements"][2]["frame"] = "Z"
    import tomli_w

    path = tmp_path / "my-finger.toml"
    path.write_text(tomli_w.dumps(data))
    code, out, err = run(capsys, "evaluate", "--gripper", str(path))
    assert code == 2 and out == "" and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 2
    assert lines[0] == f"tendon evaluate: error: {path}: route.elements[1].journal_radius must be > 0 mm; got -1.5"
    assert lines[1].startswith(f"{path}: route.elements[2].frame 'Z' names no frame")


# --- angles in a person's units ------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, value",
    [
        ("90deg", np.pi / 2),
        ("90°", np.pi / 2),
        ("-45deg", -np.pi / 4),
        ("22.5DEG", np.pi / 8),
        ("pi/2", np.pi / 2),
        ("5pi/9", 5 * np.pi / 9),
        ("3*pi/8", 3 * np.pi / 8),
        ("1.2", 1.2),
    ],
)
def test_q_takes_degrees_multiples_of_pi_and_radians(capsys, tmp_path, text, value):
    out_file = tmp_path / "t.csv"
    code, _, err = run(capsys, "evaluate", "--q", text, "0", "--output", str(out_file))
    assert code == 0, err
    assert pd.read_csv(out_file).iloc[0]["theta1"] == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("text", ["1+1", "__import__('os')", "2*pi*2", "pi/2deg", "90 degrees", "90d", "deg"])
def test_q_refuses_other_text_naming_the_accepted_forms(capsys, text):
    err = one_line_error(capsys, "evaluate", "--q", text, "0")
    assert "--q" in err and repr(text) in err
    assert "90deg" in err and "pi/2" in err


def test_q_in_degrees_without_unit_is_refused_saying_how_to_write_degrees(capsys):
    err = one_line_error(capsys, "evaluate", "--q", "90", "100")
    assert "--q" in err and "'90'" in err and "a plain number is in rad" in err and "write 90deg" in err


@pytest.mark.parametrize("command", ["draw", "export"])
def test_draw_and_export_take_q_in_degrees(tmp_path, capsys, command):
    rest = ["--output", str(tmp_path / "x")] + (["--gripper", "paper", "--format", "csv"] * (command == "export"))
    assert main([command, "--q", "-10deg", "0°", *rest]) == 0
    err = capsys.readouterr().err
    assert "-10deg (-0.1745 rad) for joint 'theta1' lies outside its range" in err


def test_q_at_a_range_end_rounded_is_inside_and_beyond_it_shows_the_difference(capsys):
    """theta1's range is [0, pi/2]; printed at 4 digits, [0, 1.571]. pi/2 typed as 1.5708 or 1.571
    is the end (within half a unit of the printed 4th digit, 5e-4 rad); 1.5714 is beyond it by more,
    and the warning prints it with the digits that tell it from 1.571."""
    for text in ("1.5708", "1.571", "90deg", "pi/2", "-0.0001"):
        code, _, err = run(capsys, "evaluate", "--q", text, "0")
        assert code == 0 and "warning" not in err, (text, err)
    code, _, err = run(capsys, "evaluate", "--q", "1.5714", "0")
    assert code == 0
    assert "--q 1.5714 (1.5714 rad) for joint 'theta1' lies outside its range [0, 1.571] rad" in err
