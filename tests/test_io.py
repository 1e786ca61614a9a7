"""Atomic writes: the old file survives a failed write, and no temporary file is left."""

import pandas as pd
import pyarrow.parquet as pq
import pytest

from tendon_model.io import atomic_path, write_parquet_atomic, write_text_atomic


def test_failed_write_keeps_the_old_content(tmp_path):
    path = tmp_path / "out.txt"
    write_text_atomic(path, "old")
    with pytest.raises(RuntimeError), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_parquet_metadata_round_trips(tmp_path):
    path = write_parquet_atomic(tmp_path / "a.parquet", pd.DataFrame({"x": [1, 2]}), {"tendon.study": "ga"})
    meta = pq.read_schema(path).metadata
    assert meta[b"tendon.study"] == b"ga"
    assert pd.read_parquet(path)["x"].tolist() == [1, 2]


def test_written_files_have_ordinary_permissions(tmp_path):
    import os

    mask = os.umask(0o022)
    try:
        path = write_text_atomic(tmp_path / "r.md", "x")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644  # as open() with umask 022 would give
