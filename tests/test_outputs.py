"""``--output`` of every command that writes a file of the user's naming (evaluate, draw, export): never
one of the command's own inputs, and a value that names no file is one clear line naming --output."""

from __future__ import annotations

import pandas as pd
import pytest

import tendon_model as tm
from tendon_model.cli.app import main
from tendon_model.specs.grippers import write_gripper
from tendon_model.studies.sample import write_sample_results


def one_line_error(capsys, *argv) -> str:
    assert main(list(argv)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("results")
    write_sample_results(folder, "mine", algorithms=("ga",), seeds=(1, 2), generations=2)
    return folder


def _design_csv(path):
    g = tm.paper_gripper()
    pd.DataFrame([g.initial_design], columns=list(g.variable_names)).to_csv(path, index=False)
    return path


def test_export_refuses_to_overwrite_the_study_it_reads(results, capsys):
    """The old code replaced the study's runs.parquet with a CSV, exit 0."""
    runs = results / "mine" / "runs.parquet"
    before = runs.read_bytes()
    for fmt in ("csv", "json", "toml"):
        err = one_line_error(capsys, "export", "--results", str(results), "--format", fmt, "--output", str(runs))
        assert "--output" in err and "the study's runs file" in err and "refusing to overwrite an input" in err
    assert runs.read_bytes() == before


@pytest.mark.parametrize("how", ["same", "symlink", "hard link"])
def test_export_refuses_to_overwrite_its_design_or_gripper_file(tmp_path, capsys, how):
    """The old code replaced the design file with the coordinate table, and the gripper file with the export."""
    design = _design_csv(tmp_path / "d.csv")
    gripper = tmp_path / "finger.toml"
    write_gripper(tm.paper_gripper(), gripper)
    cases = [
        (design, ["--gripper", "paper", "--design", str(design), "--format", "csv"], "the design file"),
        (gripper, ["--gripper", str(gripper), "--design", "initial", "--format", "toml"], "the gripper file"),
    ]
    for source, argv, what in cases:
        before = source.read_bytes()
        output = {"same": source, "symlink": tmp_path / f"link{source.suffix}", "hard link": tmp_path / "hard"}[how]
        if how == "symlink":
            output.symlink_to(source)
        elif how == "hard link":
            output = output.with_suffix(source.suffix)
            output.hardlink_to(source)
        err = one_line_error(capsys, "export", *argv, "--output", str(output))
        assert f"--output {str(output)!r}" in err and what in err and str(source) in err
        assert source.read_bytes() == before
        if how != "same":
            output.unlink()


def test_export_per_link_refuses_a_link_file_that_is_an_input(tmp_path, capsys):
    """``--format svg --output d`` writes d-A.svg, d-B.svg, ...: a gripper file named like one is refused."""
    gripper = tmp_path / "d-A.svg"  # any name is read as a gripper file if it exists
    write_gripper(tm.paper_gripper(), gripper)
    before = gripper.read_bytes()
    err = one_line_error(
        capsys, "export", "--gripper", str(gripper), "--format", "svg", "--output", str(tmp_path / "d")
    )
    assert f"writes {str(gripper)!r}, which is the gripper file" in err
    assert gripper.read_bytes() == before


def test_draw_and_evaluate_refuse_to_overwrite_their_gripper_file(tmp_path, capsys):
    """A gripper file is read whatever its name: draw's PNG/SVG and evaluate's table could replace it."""
    svg = tmp_path / "finger.svg"
    csv = tmp_path / "finger.csv"
    for path in (svg, csv):
        write_gripper(tm.paper_gripper(), path)
    before = svg.read_bytes(), csv.read_bytes()
    err = one_line_error(capsys, "draw", "--gripper", str(svg), "--output", str(tmp_path / "finger"))
    assert f"writes {str(svg)!r}, which is the gripper file" in err
    err = one_line_error(capsys, "evaluate", "--gripper", str(csv), "--output", str(csv))
    assert "--output" in err and "the gripper file" in err
    assert (svg.read_bytes(), csv.read_bytes()) == before
    assert not list(tmp_path.glob("finger.png"))


@pytest.mark.parametrize("value", [".", "/", "", "sub/"])
@pytest.mark.parametrize("command", ["evaluate", "draw", "export"])
def test_an_output_that_names_no_file_is_one_clear_line(tmp_path, capsys, monkeypatch, command, value):
    """The old code said "PosixPath('.') has an empty name" or "[Errno 16] Device or resource busy"
    (a rename onto /), or wrote nothing with no word of why."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    argv = {
        "evaluate": ["evaluate"],
        "draw": ["draw"],
        "export": ["export", "--gripper", "paper", "--design", "initial", "--format", "csv"],
    }[command]
    err = one_line_error(capsys, *argv, "--output", value)
    assert f"--output {value!r}" in err or (value == "" and "--output: expected" in err)
    assert "expected" in err and "PosixPath" not in err and "Errno" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]


def test_an_output_that_is_a_folder_or_in_a_missing_one(tmp_path, capsys):
    (tmp_path / "dir").mkdir()
    err = one_line_error(capsys, "export", "--gripper", "paper", "--format", "json", "--output", str(tmp_path / "dir"))
    assert "is a folder: expected a file name" in err
    err = one_line_error(capsys, "draw", "--output", str(tmp_path / "none" / "x"))
    assert f"--output {str(tmp_path / 'none' / 'x')!r}: folder" in err and "does not exist" in err


def test_draw_without_output_never_says_output_none(tmp_path, capsys, monkeypatch):
    """The old code's message for a default name whose folder is missing was "--output None: folder ..."."""
    monkeypatch.chdir(tmp_path)
    g = tm.paper_gripper().replace(name="missing/finger")
    path = tmp_path / "g.toml"
    write_gripper(g, path)
    code = main(["draw", "--gripper", str(path)])
    err = capsys.readouterr().err
    assert "--output None" not in err and "Traceback" not in err
    if code == 2:
        assert err.count("\n") == 1 and "--output" in err
