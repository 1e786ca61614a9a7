"""The reproduction table: every claim present, verdicts computed from values, not asserted."""

import numpy as np
import pytest

from tendon_model.reproduction import configuration_name, reproduction_markdown, reproduction_table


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
    # model-notes.md: under the calibrated preset the paper's optimum loses contact with P1;
    # under p1-on-axis contact holds but the optimum's FTE is not 0.7906.
    row = table[(table["preset"] == "paper") & table["claim"].str.contains("optimised design keeps contact")]
    assert row["verdict"].item() == "disagrees" and row["model"].item() == "no"
    row = table[(table["preset"] == "p1-on-axis") & table["claim"].str.startswith("FTE of the optimised")]
    assert row["verdict"].item() == "disagrees"
    assert row["model_value"].item() == pytest.approx(0.828, abs=5e-4)  # model-notes.md: 0.828
    md = reproduction_markdown(table)
    assert "## The discrepancy" in md and "loses contact with P1" in md


def test_improvement_matches_the_papers_25_percent(table):
    row = table[(table["preset"] == "paper") & table["claim"].str.startswith("improvement")]
    # Sec. IV: "an improvement of 25%", printed as an integer percentage
    assert row["model_value"].item() == pytest.approx(25.0, abs=0.5)


def test_configuration_names():
    assert configuration_name(np.pi / 2, 0.0).startswith("stretched")
    assert configuration_name(0.0, np.pi / 2).startswith("folded")
    assert configuration_name(0.5, 0.5).startswith("theta1=0.5000")
