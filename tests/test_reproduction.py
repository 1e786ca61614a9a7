"""The reproduction table: every claim present, verdicts computed from values, not asserted."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from text_numbers import assert_same_text

from tendon_model import paper_gripper
from tendon_model.model.evaluation import evaluate
from tendon_model.model.gripper import STROKE_GRID_POINTS, stroke_grid
from tendon_model.model.gripper_schema import WRAPPINGS
from tendon_model.paper.calibration import RESIDUAL_FLOOR, calibrate, format_residual
from tendon_model.paper.reproduction import (
    FIGURE_TOLERANCE,
    PAPER_PRESETS,
    TAUT_HEADER,
    WRAPPING_HEADING,
    check_paper_gripper,
    configuration_name,
    reproduction_markdown,
    reproduction_table,
)


@pytest.fixture(scope="module")
def table():
    return reproduction_table()


def test_one_row_per_claim_and_preset(table):
    for preset in ("paper", "p1-on-axis"):
        claims = table.loc[table["preset"] == preset, "claim"]
        assert claims.is_unique
        text = " ".join(claims)
        for needle in (
            "initial design at theta1",
            "optimised design at theta1",
            "improvement",
            "lowest FTE of the initial",
            "highest FTE of the optimised",
            "RP2's wrap",
            "keeps contact",
        ):
            assert needle in text, needle


def test_calibration_targets_are_marked_fitted(table):
    paper = table[table["preset"] == "paper"]
    fitted = paper[paper["verdict"] == "fitted"]["claim"].tolist()
    assert fitted == [
        "FTE of the initial design at theta1 = theta2 = pi/4",
        "FTE of the optimised design at theta1 = theta2 = pi/4",
    ]


def test_verdicts_follow_difference_and_tolerance(table):
    numeric = table[table["verdict"].isin(["agrees", "disagrees"]) & table["difference"].notna()]
    assert len(numeric) > 10
    expected = np.where(numeric["difference"].abs() <= numeric["tolerance"], "agrees", "disagrees")
    assert (numeric["verdict"].to_numpy() == expected).all()
    np.testing.assert_allclose(numeric["difference"], numeric["model_value"] - numeric["paper_value"])


def test_the_discrepancy_shows(table):
    # docs/model.md: under the calibrated preset the paper's optimum loses contact with P1;
    # under p1-on-axis contact holds but the optimum's FTE is not 0.7906.
    row = table[(table["preset"] == "paper") & table["claim"].str.contains("optimised design keeps contact")]
    assert row["verdict"].item() == "disagrees" and row["model"].item() == "no"
    row = table[(table["preset"] == "p1-on-axis") & table["claim"].str.startswith("FTE of the optimised")]
    assert row["verdict"].item() == "disagrees"
    assert row["model_value"].item() == pytest.approx(0.828, abs=5e-4)  # docs/model.md: 0.828
    md = reproduction_markdown(table)
    assert "## The discrepancy" in md and "loses contact with P1" in md


def test_improvement_matches_the_papers_25_percent(table):
    row = table[(table["preset"] == "paper") & table["claim"].str.startswith("improvement")]
    # Sec. IV: "an improvement of 25%", printed as an integer percentage
    assert row["model_value"].item() == pytest.approx(25.0, abs=0.5)


def test_configuration_names():
    # docs/model.md: theta1 = pi/2, theta2 = 0 is the stretched finger; theta1 = 0, theta2 = pi/2 the folded one
    assert configuration_name(np.pi / 2, 0.0).startswith("stretched")
    assert configuration_name(0.0, np.pi / 2).startswith("folded")
    assert configuration_name(0.5, 0.5).startswith("theta1=0.5000")


def test_paper_presets_only():
    assert PAPER_PRESETS == ("paper", "p1-on-axis")
    for name in PAPER_PRESETS:
        check_paper_gripper(paper_gripper(name))  # no error
    with pytest.raises(ValueError, match="paper's presets only.*'three-phalanx'"):
        check_paper_gripper(paper_gripper("three-phalanx"))
    edited = paper_gripper().with_values({"RP0.mu": 0.3})  # a paper file with other numbers
    with pytest.raises(ValueError, match="paper's presets only"):
        check_paper_gripper(edited)
    with pytest.raises(ValueError, match="paper's presets only"):
        reproduction_table(("three-phalanx",))
    with pytest.raises(ValueError, match="paper's finger"):
        configuration_name(0.1, 0.2, paper_gripper("three-phalanx"))


def test_one_preset_table_is_that_presets_rows(table):
    one = reproduction_table(("p1-on-axis",))
    expected = table[table["preset"] == "p1-on-axis"].reset_index(drop=True)
    assert one.equals(expected)


def test_report_names_the_calibration_as_the_release_did(table):
    """The calibration line keeps the release's names of the two designs and prints
    residuals at a precision no machine changes (the fit's residuals are rounding,
    about 1e-15, which differs between CPUs and BLAS builds)."""
    md = reproduction_markdown(table, [calibrate("paper")])
    line = next(x for x in md.splitlines() if x.startswith("- Preset `paper`"))
    # docs/model.md: y_B = -6.86677 mm, r_j = 2.81391 mm; one unit of the printed 6th decimal
    assert_same_text(
        line,
        "- Preset `paper`: p1_y = -6.866770 mm, journal_radius = 2.813907 mm (least squares; "
        "residuals initial_design: below 1e-12, paper_optimum: below 1e-12).",
    )


def test_residuals_print_the_same_whatever_the_rounding():
    """The residuals of two machines (this one's and another CPU's) print alike; a
    residual that is not rounding prints its value."""
    assert format_residual(8.881784197001252e-16) == format_residual(-4.107825191113079e-15) == "below 1e-12"
    assert format_residual(-5.551115123125783e-16) == "below 1e-12"
    assert format_residual(3.2e-5) == "+3.2e-05"
    assert format_residual(-RESIDUAL_FLOOR) == "-1.0e-12"


def test_report_is_the_releases(table):
    """tests/data/release_reproduction.md is `make reproduce`'s report written by the release
    in the first version (its residuals since printed as "below 1e-12"): the refactor changes
    none of its words, and each of its numbers is the release's within one unit of its last
    printed digit (another CPU may round a value at a rounding boundary the other way)."""
    from pathlib import Path

    stored = (Path(__file__).parent / "data" / "release_reproduction.md").read_text(encoding="utf-8")
    report = reproduction_markdown(table, [calibrate(p) for p in PAPER_PRESETS])
    # the release's report is the paper-convention part: the report less its taut column and
    # the section on it (both added with taut wrapping)
    assert_same_text(_without_taut(report), stored)


_CELL = re.compile(r"(?<!\\)\|")  # a cell boundary: a pipe not escaped as \|


def _without_taut(report: str) -> str:
    """``report`` without the section :data:`WRAPPING_HEADING` and without the column
    :data:`TAUT_HEADER` of each table (every other word and number as they are)."""
    lines, column, skipping = [], None, False
    for line in report.split("\n"):
        if line.startswith("## "):
            skipping = line == WRAPPING_HEADING
        if skipping:
            continue
        if not line.startswith("|"):
            column = None
        else:
            cells = _CELL.split(line)
            if column is None:  # a table's header
                column = [c.strip() for c in cells].index(TAUT_HEADER)
            line = "|".join(cells[:column] + cells[column + 1 :])
        lines.append(line)
    return "\n".join(lines)


def test_without_taut_strips_only_the_taut_column_and_section():
    """The helper the release comparison relies on removes that column and that section, and
    nothing else (escaped pipes inside a cell stay)."""
    text = f"intro\n\n{WRAPPING_HEADING}\n\ngone\n\n## Next\n\n"
    text += f"| a | {TAUT_HEADER} | b |\n|---|---|---|\n| x\\|y | 1 | 2 |\n"
    assert _without_taut(text) == "intro\n\n## Next\n\n| a | b |\n|---|---|\n| x\\|y | 2 |\n"


def test_report_with_other_paper_numbers_is_not_the_releases(table):
    """The release comparison can fail: one model value changed by more than a unit of its
    last printed digit is caught, though the taut column is stripped."""
    changed = table.copy()
    row = changed.index[changed["claim"].str.startswith("highest FTE of the optimised")][0]
    changed.loc[row, "model"] = changed.loc[row, "taut"]  # the taut value in the paper column
    stored = (Path(__file__).parent / "data" / "release_reproduction.md").read_text(encoding="utf-8")
    with pytest.raises(AssertionError):
        assert_same_text(_without_taut(reproduction_markdown(changed, [calibrate(p) for p in PAPER_PRESETS])), stored)


def _row(table, preset, start):
    return table[(table["preset"] == preset) & table["claim"].str.startswith(start)].iloc[0]


def test_model_column_is_the_paper_convention(table):
    """The model column and its verdicts are computed with wrapping = "paper", whatever the
    preset's default: the highest FTE of the paper's optimum over the stroke is the paper
    convention's (docs/model.md: 0.820)."""
    g = paper_gripper("paper").replace(wrapping="paper")
    fte = evaluate(g, g.design("paper-optimum"), stroke_grid(g, STROKE_GRID_POINTS)).fte
    row = _row(table, "paper", "highest FTE of the optimised design over the stroke")
    assert row["model_value"] == pytest.approx(np.nanmax(fte), abs=1e-12)
    assert row["model_value"] == pytest.approx(0.820, abs=5e-4)  # docs/model.md's table: 0.820


@pytest.mark.parametrize("preset", PAPER_PRESETS)
def test_taut_column_holds_the_default_grippers_values(table, preset):
    """Each claim's taut value is the shipped (default, taut-wrapping) gripper's, computed here
    independently of the reproduction's code."""
    g = paper_gripper(preset)
    assert g.wrapping == "taut"  # the default the column shows
    q = stroke_grid(g, STROKE_GRID_POINTS)
    for design, name in (("initial", "initial design"), ("paper-optimum", "optimised design")):
        at = float(evaluate(g, g.design(design), g.design_q).fte)
        stroke = evaluate(g, g.design(design), q)
        expected = {
            f"FTE of the {name} at theta1": at,
            f"lowest FTE of the {name} over the stroke": np.nanmin(stroke.fte),
            f"highest FTE of the {name} over the stroke": np.nanmax(stroke.fte),
        }
        for start, value in expected.items():
            row = _row(table, preset, start)
            assert row["taut_value"] == pytest.approx(value, abs=1e-12), start
            assert row["taut"] == f"{value:.4f}"
        contact = _row(table, preset, f"smallest contact distance of the {name}")
        assert contact["taut"].startswith(f"{np.nanmin(stroke.contact):.3f} mm")


def test_taut_values_where_the_paper_optimum_leaves_p1(table):
    """Under taut wrapping the paper's optimum leaves P1 near the folded end: its highest FTE over
    the stroke is higher than the paper convention's, nearer the Fig. 8 caption's 0.83, and its
    contact with P1 at theta1 = 0 is negative under both (under taut: minus the distance by which
    the straight tendon misses P1)."""
    high = _row(table, "paper", "highest FTE of the optimised design over the stroke")
    assert high["taut_value"] > high["model_value"] + 0.01
    assert abs(high["taut_value"] - 0.83) <= FIGURE_TOLERANCE  # Fig. 8 caption: 0.83
    g = paper_gripper("paper")
    q = stroke_grid(g, STROKE_GRID_POINTS)[0]  # theta1 = 0
    for wrapping in WRAPPINGS:
        r = evaluate(g.replace(wrapping=wrapping), g.design("paper-optimum"), q)
        assert (r.contact[..., r.pulley_names.index("P1")] < 0).all(), wrapping
    r = evaluate(g, g.design("paper-optimum"), q)
    assert not r.touched[..., r.names.index("P1")].any()  # taut: P1 not touched at theta1 = 0
    # at pi/4 both designs touch every element: the same FTE under both (and so the same calibration)
    for design in ("initial", "paper-optimum"):
        assert evaluate(g, g.design(design), g.design_q).touched.all()
        row = _row(table, "paper", "FTE of the " + ("initial" if design == "initial" else "optimised"))
        assert row["taut"] == row["model"]


def test_report_shows_the_taut_column_and_says_why(table):
    md = reproduction_markdown(table)
    assert f"| claim | source | paper | model | {TAUT_HEADER} | difference |" in md
    high = _row(table, "paper", "highest FTE of the optimised design over the stroke")
    assert f"| {high['model']} | {high['taut']} |" in md
    section = md.partition(WRAPPING_HEADING)[2].partition("\n## ")[0]
    assert 'wrapping = "paper"' in section and 'wrapping = "taut"' in section
    assert "P1 not touched at" in section  # the paper optimum leaves P1 somewhere over the stroke
    assert f"{high['model']} under `paper`, {high['taut']} under `taut`" in section


def test_a_paper_file_with_paper_wrapping_is_the_papers_finger(table):
    """The wrapping convention is how the finger is modelled, not which finger: a paper preset
    with wrapping = "paper" is accepted, and its claims are the preset's (both conventions are
    computed whatever the gripper holds)."""
    from tendon_model.paper.reproduction import _claims_for

    g = paper_gripper("p1-on-axis").replace(wrapping="paper")
    check_paper_gripper(g)
    one = pd.DataFrame(_claims_for(g))
    assert one.equals(table[table["preset"] == "p1-on-axis"].reset_index(drop=True))


# Another machine, simulated: OpenBLAS's kernels of an older CPU and numpy's SIMD dispatch cut
# to its baseline. On this machine that alone moves the fit's residuals from 8.9e-16 to -4.1e-15.
OTHER_CPU = {"OPENBLAS_CORETYPE": "Prescott", "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"}


def test_the_report_reads_the_same_on_another_cpu(table):
    """The report computed with other BLAS kernels and other SIMD paths has the same
    words, and numbers within one unit of their last printed digit."""
    import os
    import subprocess
    import sys

    script = (
        "import sys; from tendon_model.paper.calibration import calibrate; "
        "from tendon_model.paper.reproduction import PAPER_PRESETS, reproduction_markdown, reproduction_table; "
        "sys.stdout.write(reproduction_markdown(reproduction_table(), [calibrate(p) for p in PAPER_PRESETS]))"
    )
    env = {k: v for k, v in os.environ.items() if k not in OTHER_CPU} | OTHER_CPU
    other = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    here = reproduction_markdown(table, [calibrate(p) for p in PAPER_PRESETS])
    assert_same_text(other.stdout, here)
