"""Atomic file writes: a temporary file in the same folder, then a rename."""

from __future__ import annotations

import os
import subprocess
import tempfile
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import pandas as pd

__all__ = ["atomic_path", "atomic_paths", "PartialWrite", "git_commit", "write_text_atomic", "write_parquet_atomic"]


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    On error the temporary file is removed and ``path`` keeps its old content.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp makes the file 0600; give it the permissions an ordinary open() would
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class PartialWrite(OSError):
    """A write of several files failed: the message names the files not written (and any written)."""


@contextmanager
def atomic_paths(paths):
    """Yield one temporary path beside each of ``paths``; rename them all onto ``paths`` at the end.

    Several files that belong together (a figure's PNG and SVG, one drawing per link) are
    written all or none: every file goes to its temporary first, and only when the block has
    written them all are they renamed, one after another. On an error in the block every
    temporary is removed, no target changes, and :class:`PartialWrite` names the files not
    written; a rename that fails after others succeeded (a full disk does not fail a rename, a
    folder made read-only can) names the files written and those not. A KeyboardInterrupt
    (Ctrl-C, SIGTERM) removes the temporaries and passes on.
    """
    paths = [Path(p) for p in paths]
    temporaries = []
    try:
        for path in paths:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            os.close(fd)
            temporaries.append(Path(tmp))
        yield list(temporaries)
        mode = 0o666 & ~_umask()
        for tmp in temporaries:
            os.chmod(tmp, mode)
    except BaseException as exc:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)
        if not isinstance(exc, Exception):
            raise
        raise PartialWrite(f"{_reason(exc)}; not written: {', '.join(map(str, paths))} (no file changed)") from exc
    done = []
    try:
        for tmp, path in zip(temporaries, paths, strict=True):
            os.replace(tmp, path)
            done.append(path)
    except BaseException as exc:
        for tmp in temporaries[len(done) :]:
            tmp.unlink(missing_ok=True)
        left = ", ".join(map(str, paths[len(done) :]))
        wrote = f"; written (new): {', '.join(map(str, done))}" if done else ""
        if not isinstance(exc, Exception):
            raise
        raise PartialWrite(f"{_reason(exc)}; not written: {left}{wrote}") from exc


def _reason(exc: BaseException) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


@lru_cache(maxsize=1)
def git_commit() -> str:
    """``git rev-parse HEAD`` of the project, or ``"unknown"`` (recorded in every results file)."""
    from .paths import PROJECT_ROOT

    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=10, check=True
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path, text: str) -> Path:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    return Path(path)


def write_parquet_atomic(path, frame: pd.DataFrame, metadata: dict[str, str] | None = None) -> Path:
    """Write ``frame`` to parquet atomically, with ``metadata`` as key-value pairs in the schema."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    if metadata:
        merged = dict(table.schema.metadata or {})
        merged.update({k.encode(): str(v).encode() for k, v in metadata.items()})
        table = table.replace_schema_metadata(merged)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return Path(path)
