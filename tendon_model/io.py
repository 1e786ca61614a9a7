"""Atomic file writes (a temporary file in the same folder, then a rename), and text from files made safe to write out.

Text read from a file or a folder name (a gripper's ``name``, a study folder's name, a design's
label) is data: :func:`html_text`, :func:`markdown_text` and :func:`markdown_code` escape it
for the HTML and Markdown it is written into, and :func:`file_name` turns it into one file-name
component that cannot leave the folder it is joined to (:func:`inside` checks a path is).
"""

from __future__ import annotations

import html
import os
import re
import subprocess
import tempfile
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import pandas as pd

__all__ = [
    "atomic_path",
    "atomic_paths",
    "PartialWrite",
    "file_name",
    "git_commit",
    "html_text",
    "inside",
    "markdown_code",
    "markdown_text",
    "write_text_atomic",
    "write_parquet_atomic",
]

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]+")
"""Line breaks and other control characters: one space in written-out text (a line break in a
name could start a Markdown heading or table row)."""

_MARKDOWN_SPECIAL = re.compile(r"([\\`*\[\]{}#!|~]|(?<![A-Za-z0-9])_|_(?![A-Za-z0-9]))")
"""Characters that would make Markdown of plain text (emphasis, links, code, tables), escaped with
``\\``; ``_`` only where it could open or close emphasis (inside a word, as in ``x_RP0``, it cannot)."""

_FILE_NAME_CHARS = re.compile(r"[^A-Za-z0-9._-]+")


def _one_line(text) -> str:
    return _CONTROL.sub(" ", str(text))


def html_text(text) -> str:
    """``text`` (any value: ``str()`` of it) as HTML text: ``& < > " '`` escaped, control characters as spaces."""
    return html.escape(_one_line(text), quote=True)


def markdown_text(text) -> str:
    """``text`` as Markdown that a renderer shows as that text: ``&`` and ``<`` as entities, the
    characters Markdown reads as markup (:data:`_MARKDOWN_SPECIAL`) escaped with a backslash
    (also ``|``, so a table cell stays one cell), control characters as spaces."""
    # "&" and "<" as entities: no tag or entity can start; a lone ">" is text mid-line (no line breaks are left)
    return _MARKDOWN_SPECIAL.sub(r"\\\1", _one_line(text)).replace("&", "&amp;").replace("<", "&lt;")


def markdown_code(text) -> str:
    """``text`` as a Markdown code span (shown as typed, HTML included): fenced with one backtick
    more than its longest run of backticks, control characters as spaces. Not for table cells
    (a ``|`` would split the cell: use :func:`markdown_text` there)."""
    text = _one_line(text)
    fence = "`" * (max((len(run) for run in re.findall(r"`+", text)), default=0) + 1)
    pad = " " if text.startswith(("`", " ")) or text.endswith(("`", " ")) else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def file_name(text, fallback: str) -> str:
    """One file-name component made from ``text`` (a gripper's name...): runs of characters other
    than letters, digits, ``.``, ``_`` and ``-`` become ``_``, leading dots and dashes go; ``fallback``
    if nothing is left. It never holds a separator and is never ``.`` or ``..``."""
    name = _FILE_NAME_CHARS.sub("_", str(text)).lstrip(".-")[:100]
    return name if name.strip("_") else fallback


def inside(folder, path) -> Path:
    """``path`` if it lies inside ``folder`` (both resolved, links followed); ValueError otherwise."""
    folder, path = Path(folder), Path(path)
    resolved = path.resolve()
    if not resolved.is_relative_to(folder.resolve()) or resolved == folder.resolve():
        raise ValueError(f"{str(path)!r} is not a file inside {str(folder)!r}")
    return path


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
