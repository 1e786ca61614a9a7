"""A stored study's tables, and their bit-identical comparison (the determinism promises: the
same rows whatever the jobs, backend, resume or recomputed part, on one machine)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

TABLES = ("runs", "generations", "pareto")


def tables(out: Path) -> dict[str, pd.DataFrame]:
    """The study folder's tables, wall times aside."""
    frames = {t: pd.read_parquet(Path(out) / f"{t}.parquet") for t in TABLES}
    frames["runs"] = frames["runs"].drop(columns="wall_time_s")
    return frames


def assert_same(a: dict, b: dict) -> None:
    """Bit-identical tables (wall times aside)."""
    for t in TABLES:
        pd.testing.assert_frame_equal(a[t], b[t], check_exact=True)
