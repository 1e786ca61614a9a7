"""Stored results that are damaged: part files checked by checksum and recomputed, unreadable
tables named with how to remake them."""

from __future__ import annotations

import shutil
import struct
import subprocess
import sys

import numpy as np
import pytest
from study_tables import TABLES, assert_same, tables

from tendon_model.cli.app import main
from tendon_model.errors import ResultsError
from tendon_model.results.read import read_metadata, read_results_table, stored_gripper
from tendon_model.specs.study import StudyError, load_study
from tendon_model.studies.parts import checksum_path
from tendon_model.studies.runner import run_study

TENDON = [sys.executable, "-m", "tendon_model"]
# four quick tasks (about 1 s in all with one job); NSGA-II also writes pareto rows
STUDY = """
name = "fast"
budget = 300
[seeds]
root = 1
count = 2
[[run]]
algorithm = "slsqp"
[[run]]
algorithm = "nsga2"
options = { pop_size = 20 }
"""
FLIP_SEED = 20240917  # seeds the choice of part files, offsets and bits to flip


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted study (its folder and tables)."""
    folder = tmp_path_factory.mktemp("ref")
    path = folder / "fast.toml"
    path.write_text(STUDY)
    run_study(load_study(path), folder / "results", jobs=1, progress=False)
    return path, folder / "results" / "fast", tables(folder / "results" / "fast")


def footer_start(data: bytes) -> int:
    """Offset of a parquet file's footer (thrift metadata, our key-value metadata in it):
    the file ends with the footer, its 4-byte little-endian length and b"PAR1"."""
    (length,) = struct.unpack("<I", data[-8:-4])
    return len(data) - 8 - length


def test_single_bit_flips_anywhere_in_a_part_are_caught_and_recomputed(reference, tmp_path, capsys):
    """One flipped bit in a value page, the footer metadata or the magic bytes of a part:
    the rerun names that part, recomputes its task alone, and the tables equal the
    uncorrupted run's. Before checksums a flip in a value was read as a different result
    ("4 already done" and another fte_min_stroke)."""
    path, ref_dir, ref = reference
    rng = np.random.default_rng(FLIP_SEED)
    results = tmp_path / "results"
    shutil.copytree(ref_dir, results / "fast")
    parts = sorted((results / "fast" / "parts").glob("*.parquet"))
    cases = []
    for region in ("pages", "pages", "footer", "footer", "magic"):
        part = parts[rng.integers(len(parts))]
        data = part.read_bytes()
        start = footer_start(data)
        low, high = {"pages": (4, start), "footer": (start, len(data) - 8), "magic": (len(data) - 4, len(data))}[region]
        cases.append((part, int(rng.integers(low, high)), int(rng.integers(8))))
    for part, offset, bit in cases:
        flipped = bytearray(part.read_bytes())
        flipped[offset] ^= 1 << bit
        part.write_bytes(bytes(flipped))
        assert main(["study", "run", str(path), "--results", str(results), "--jobs", "1"]) == 0
        out, err = capsys.readouterr()
        where = f"{part.name} at byte {offset}, bit {bit}"
        assert f"{part.name}: damaged part file" in err and f"task {part.stem} is computed again" in err, where
        assert "1 run, 3 already done" in out, where
        assert_same(tables(results / "fast"), ref)


def test_part_without_checksum_is_recomputed_but_another_version_is_still_refused(reference, tmp_path, capsys):
    """A part without checksum (an older tendon, or a run stopped between the part and its
    checksum) is recomputed with a note; an edited study file still finds the parts of the
    old version an error, checksum or not, and nothing is deleted."""
    path, ref_dir, ref = reference
    results = tmp_path / "results"
    shutil.copytree(ref_dir, results / "fast")
    part = sorted((results / "fast" / "parts").glob("*.parquet"))[1]
    checksum_path(part).unlink()
    assert main(["study", "run", str(path), "--results", str(results), "--jobs", "1"]) == 0
    out, err = capsys.readouterr()
    assert f"no checksum file {part.name}.sha256" in err and f"task {part.stem} is computed again" in err
    assert "1 run, 3 already done" in out and checksum_path(part).is_file()
    assert_same(tables(results / "fast"), ref)
    for p in (results / "fast" / "parts").glob("*.sha256"):
        p.unlink()
    edited = tmp_path / "fast.toml"
    edited.write_text(STUDY.replace("budget = 300", "budget = 301"))
    before = sorted(p.name for p in (results / "fast" / "parts").iterdir())
    with pytest.raises(StudyError, match="part file of another version of .*fast.toml"):
        run_study(load_study(edited), results, jobs=1, progress=False)
    assert sorted(p.name for p in (results / "fast" / "parts").iterdir()) == before


@pytest.mark.parametrize("table", TABLES)
def test_truncated_table_is_named_with_how_to_remake_it(reference, tmp_path, table):
    _, ref_dir, _ = reference
    folder = tmp_path / "fast"
    shutil.copytree(ref_dir, folder)
    path = folder / f"{table}.parquet"
    path.write_bytes(path.read_bytes()[:100])
    readers = [lambda: read_metadata(path), lambda: read_results_table(path, table, "fast")]
    if table != "generations":
        readers.append(lambda: stored_gripper(path))
    for read in readers:
        with pytest.raises(ResultsError) as info:
            read()
        message = str(info.value)
        assert str(path) in message and "damaged or truncated" in message and "tendon study run" in message
        assert "\n" not in message


def test_cli_reading_a_truncated_runs_table_exits_2_with_one_line(reference, tmp_path):
    _, ref_dir, _ = reference
    shutil.copytree(ref_dir, tmp_path / "fast")
    runs = tmp_path / "fast" / "runs.parquet"
    runs.write_bytes(runs.read_bytes()[:100])
    proc = subprocess.run([*TENDON, "compare", "--results", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(runs) in lines[0] and "damaged or truncated" in lines[0], proc.stderr
