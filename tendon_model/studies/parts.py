"""Results on disk: part files per task, and the assembled study tables.

Layout and schemas are those of ``results/README.md`` (columns: :mod:`tendon_model.results.schema`). A part file
(``results/<study>/parts/<task_id>.parquet``) holds the task's ``runs`` row as its table,
and its generation and Pareto rows as exact JSON in the schema metadata, beside the
metadata keys every results file carries. Part files are written atomically, each followed
by its checksum file ``<task_id>.parquet.sha256`` (the sha256 of the part's bytes, in the
format of ``sha256sum``), written atomically too. A part whose bytes do not match its
checksum is damaged: it is never used, and its task runs again. A part without a checksum
(written before tendon recorded them, or a run stopped between the two writes) is run
again too: nothing vouches for its bytes, and a rerun gives the same rows. A part whose
study name or study-file hash differs from the study being run is an error naming the
file, never silently reused.
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .._version import __version__
from ..errors import ForeignPart, PartDamaged, StudyError
from ..io import atomic_path, git_commit, write_parquet_atomic, write_text_atomic
from ..results.schema import (
    GENERATION_COLUMNS,
    KEY_COLUMNS,
    arrow_types,
    blank_row,
    gripper_metadata,
    pareto_columns,
    required_columns,
    run_columns,
    typed,
    typed_rows,
)
from ..specs.study import Study, study_version_of
from .records import TaskResult

__all__ = [
    "study_metadata",
    "part_path",
    "checksum_path",
    "write_part",
    "store_part",
    "part_frames",
    "warm_storage",
    "restore_part",
    "PartScan",
    "read_part",
    "existing_parts",
    "assemble",
]

_PART_GENERATIONS = "tendon.part.generations"
_PART_PARETO = "tendon.part.pareto"


def study_metadata(study: Study) -> dict[str, str]:
    """The key-value metadata of every results file of ``study`` (results/README.md)."""
    return {
        "tendon.version": __version__,
        "tendon.git_commit": git_commit(),
        **gripper_metadata(study.gripper),
        "tendon.study": study.name,
        "tendon.study_sha256": study.sha256,
    }


def part_path(out_dir: Path, task_id: str) -> Path:
    return Path(out_dir) / "parts" / f"{task_id}.parquet"


def checksum_path(part: Path) -> Path:
    """The checksum file of a part file: ``<task_id>.parquet.sha256``."""
    part = Path(part)
    return part.with_name(part.name + ".sha256")


def _checksum_text(part: Path, data: bytes) -> str:
    """The checksum file's line for a part of bytes ``data`` (``sha256sum``'s format)."""
    return f"{hashlib.sha256(data).hexdigest()}  {Path(part).name}\n"


def _write_checksum(part: Path, data: bytes) -> None:
    # after the part, so a checksum never vouches for a part that is not there yet; a run
    # stopped between the two leaves a part without checksum, which the next run recomputes
    write_text_atomic(checksum_path(part), _checksum_text(part, data))


def _rows(rows: list[dict], key: dict, columns: list[str]) -> list[list]:
    merged = ({**key, **r} for r in rows)  # once per row, not once per value
    return [[m[c] for c in columns] for m in merged]


def write_part(out_dir: Path, study: Study, result: TaskResult) -> Path:
    """Write one finished task's part file, then its checksum file, atomically; return its path."""
    return store_part(out_dir, study, result)[0]


def store_part(out_dir: Path, study: Study, result: TaskResult, meta: dict | None = None) -> tuple[Path, bytes, tuple]:
    """:func:`write_part`, returning ``(path, bytes written, rows)``; ``meta``: :func:`study_metadata`
    of ``study`` if the caller has it.

    The part is encoded in memory, its checksum taken from those bytes, and the bytes written
    atomically, then the checksum file: the file is never read back. ``rows`` (the run row and
    the generation and Pareto rows, as lists of values in column order) become the frames
    :func:`read_part` gives of the bytes through :func:`part_frames` (the tests check they are
    equal), so a resumed study and an uninterrupted one assemble the same tables.
    """
    run = result.run
    key = {k: run[k] for k in KEY_COLUMNS}
    columns = run_columns(study.gripper)
    gens = _rows(result.generations, key, GENERATION_COLUMNS)
    pareto = _rows(result.pareto, key, pareto_columns(study.gripper))
    meta = dict(study_metadata(study) if meta is None else meta)
    # JSON of the rows: float64 (as repr), int and str values come back exactly
    meta[_PART_GENERATIONS] = json.dumps(gens)
    meta[_PART_PARETO] = json.dumps(pareto)
    row = [run[c] for c in columns]
    data = _parquet_bytes(row, columns, meta)
    path = part_path(out_dir, run["task_id"])
    text = _checksum_text(path, data)  # before the part: the gap between the two files stays short
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)
    write_text_atomic(checksum_path(path), text)
    return path, data, (row, gens, pareto)


def part_frames(study: Study, rows: list[tuple]) -> list[tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]]:
    """The ``(run, generations, pareto)`` frames of parts from their ``rows`` (:func:`store_part`),
    equal to what :func:`read_part` gives of their files; converted all at once, one pandas
    column per table instead of one per part (pandas' conversions took most of a part's time)."""
    tables = []
    for i, columns in enumerate([run_columns(study.gripper), GENERATION_COLUMNS, pareto_columns(study.gripper)]):
        parts = [[r[0]] if i == 0 else r[i] for r in rows]
        frame = typed_rows([row for part in parts for row in part], columns)
        ends = np.cumsum([0] + [len(part) for part in parts])
        tables.append([frame.iloc[a:b].reset_index(drop=True) for a, b in zip(ends[:-1], ends[1:], strict=True)])
    return list(zip(*tables, strict=True))


def warm_storage(study: Study) -> None:
    """Encode one blank runs row of ``study`` in memory (nothing written): pyarrow's parquet writer
    and the columns' pandas metadata are then ready before the first part (start-up, once)."""
    columns = run_columns(study.gripper)
    _parquet_bytes(blank_row(columns), columns, {})


_PANDAS_SCHEMA: dict[tuple, bytes] = {}  # columns -> the pandas metadata pyarrow gives a typed frame of them


def _parquet_bytes(row: list, columns: list[str], metadata: dict[str, str]) -> bytes:
    """The one-row table ``row`` (values in the order of ``columns``) as parquet bytes, ``metadata`` in its schema.

    The same bytes as ``typed(pd.DataFrame([row]))`` written by :func:`write_parquet_atomic` (a
    test checks it), but the table is built from the values, with pandas' schema metadata kept
    from the first such frame of these columns: pandas' conversion of 40 one-value columns took
    most of a part's time.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    key = tuple(columns)
    if key not in _PANDAS_SCHEMA:
        frame = typed_rows([row], columns)
        _PANDAS_SCHEMA[key] = pa.Table.from_pandas(frame, preserve_index=False).schema.metadata[b"pandas"]
    types = arrow_types(columns)
    values = [str(v) if t == pa.large_string() else v for v, t in zip(row, types, strict=True)]
    meta = {b"pandas": _PANDAS_SCHEMA[key], **{k.encode(): str(v).encode() for k, v in metadata.items()}}
    schema = pa.schema(list(zip(columns, types, strict=True)), metadata=meta)
    # from_pandas: NaN stored as null, as pyarrow stores a pandas frame's NaN (the same bytes)
    table = pa.table([pa.array([v], t, from_pandas=True) for v, t in zip(values, types, strict=True)], schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


def restore_part(path: Path, data: bytes) -> Path:
    """Write a part file's bytes (kept from :class:`PartScan` or :func:`verified_bytes`) and
    its checksum again, atomically: for a part deleted during a run."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)
    _write_checksum(path, data)
    return Path(path)


def verified_bytes(path: Path) -> bytes:
    """The bytes of a part file, checked against its checksum file.

    Raises
    ------
    PartDamaged
        No checksum file, an unreadable one, or bytes whose sha256 differs; the message says which.
    """
    path = Path(path)
    data = path.read_bytes()
    try:
        recorded = checksum_path(path).read_text(encoding="utf-8").split()[0].lower()
    except FileNotFoundError:
        raise PartDamaged(
            f"{path}: no checksum file {checksum_path(path).name} (written by an older tendon, or a run "
            "stopped between the part and its checksum)"
        ) from None
    except (OSError, UnicodeDecodeError, IndexError) as exc:
        raise PartDamaged(f"{path}: unreadable checksum file {checksum_path(path).name} ({exc})") from None
    actual = hashlib.sha256(data).hexdigest()
    if actual != recorded:
        raise PartDamaged(
            f"{path}: damaged part file: its sha256 {actual[:12]} differs from the recorded {recorded[:12]}"
        )
    return data


def read_part(path: Path, study: Study, data: bytes | None = None) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Read and check a part file: ``(run, generations, pareto)`` frames.

    ``data``, if given, is the part's content (already checked by :func:`verified_bytes`):
    it is parsed instead of the file, so the rows are those of the bytes that were checked.

    Raises
    ------
    ForeignPart
        Of another study or another version of the study file.
    StudyError
        Unreadable or inconsistent.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    hint = f"delete it (or the folder {path.parent}) to recompute"
    try:
        table = pq.read_table(path if data is None else io.BytesIO(data))
        meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
        run = table.to_pandas()
    except Exception as exc:  # noqa: BLE001 - any unreadable file is reported by name
        raise StudyError(f"{path}: unreadable part file ({type(exc).__name__}: {exc}); {hint}") from None
    if meta.get("tendon.study") != study.name or meta.get("tendon.study_sha256") != study.sha256:
        raise ForeignPart(
            f"{path}: part file of {_changed(meta, study)} "
            f"(study {meta.get('tendon.study')!r}, sha256 {str(meta.get('tendon.study_sha256'))[:12]}, "
            f"expected {study.name!r}, {study.sha256[:12]}); {hint}"
        )
    if list(run.columns) == required_columns("runs", study.gripper):
        raise PartDamaged(
            f"{path}: written by an older tendon, without the columns of every objective and constraint; "
            "its task runs again"
        )
    try:
        if list(run.columns) != run_columns(study.gripper) or len(run) != 1 or run["task_id"].iloc[0] != path.stem:
            raise ValueError("not one runs row of this task")
        gens = pd.DataFrame(json.loads(meta[_PART_GENERATIONS]), columns=GENERATION_COLUMNS)
        pareto = pd.DataFrame(json.loads(meta[_PART_PARETO]), columns=pareto_columns(study.gripper))
    except (KeyError, ValueError, TypeError) as exc:
        raise StudyError(f"{path}: malformed part file ({exc}); {hint}") from None
    return run, typed(gens, GENERATION_COLUMNS), typed(pareto, pareto_columns(study.gripper))


def _changed(meta: dict[str, str], study: Study) -> str:
    """What a part of another version was made with, as the error says it: another study, another
    version of the study file, or (the study file's bytes unchanged) another version of its gripper,
    named by its file. The version hashes the file's bytes with the gripper's hash, so with the
    part's gripper hash the file's bytes can be checked alone."""
    if meta.get("tendon.study") != study.name:
        return f"another study than {study.path}"
    part_gripper = meta.get("tendon.gripper_sha256")
    if part_gripper == study.gripper.sha256 or study_version_of(study.source, part_gripper) != meta.get(
        "tendon.study_sha256"
    ):
        return f"another version of {study.path}"
    gripper = f"the gripper file {study.gripper_file}" if study.gripper_file else f"the gripper of {study.path}"
    return f"another version of {gripper} (the study file is unchanged; its gripper was edited since)"


@dataclass
class PartScan:
    """The part files of a study folder, as :func:`existing_parts` found them."""

    parts: dict[str, tuple] = field(default_factory=dict)
    """Task id -> ``(run, generations, pareto)`` of every part whose checksum holds."""
    data: dict[str, bytes] = field(default_factory=dict)
    """Task id -> that part's bytes (to write it again if the folder is deleted during the run)."""
    damaged: dict[Path, str] = field(default_factory=dict)
    """Part file -> why it is not used (damaged, or no checksum): its task runs again."""


def existing_parts(out_dir: Path, study: Study) -> PartScan:
    """Every part file in ``out_dir/parts``, checked; keyed by task id.

    Temporary files (``.<name>.tmp`` left by a run killed while writing) are removed: only a
    finished rename makes a part. A part file of a task the study does not have, or of another
    study or version (an intact one, or one without checksum that reads as such), is an error,
    raised before anything is used. A part that fails its checksum goes into
    :attr:`PartScan.damaged`, so that its task runs again; it is left on disk until the new
    part replaces it.
    """
    parts_dir = Path(out_dir) / "parts"
    scan = PartScan()
    if not parts_dir.is_dir():
        return scan
    for stale in parts_dir.glob(".*.tmp"):
        stale.unlink(missing_ok=True)
    wanted = {t.task_id for t in study.tasks()}
    for path in sorted(parts_dir.glob("*.parquet")):
        if path.name.startswith("."):
            continue
        if path.stem not in wanted:
            raise StudyError(f"{path}: part file of a task that {study.path} does not have; delete it to go on")
        try:
            data = verified_bytes(path)
        except PartDamaged as exc:
            if checksum_path(path).is_file():  # bytes that fail their checksum say nothing
                scan.damaged[path] = str(exc)
                continue
            reason = str(exc)
            try:  # no checksum: still refuse a part of another version, as before checksums
                read_part(path, study)
            except ForeignPart:
                raise
            except StudyError:
                reason += ", and it is unreadable"
            scan.damaged[path] = reason
            continue
        try:
            scan.parts[path.stem] = read_part(path, study, data)
        except PartDamaged as exc:  # an older schema: recomputed, as a damaged part is
            scan.damaged[path] = str(exc)
            continue
        scan.data[path.stem] = data
    return scan


def assemble(out_dir: Path, study: Study, parts: dict[str, tuple], keep_current: bool = False) -> list[Path]:
    """Write ``runs.parquet``, ``generations.parquet`` and (NSGA-II) ``pareto.parquet`` atomically.

    Rows follow the study's task order, so the files do not depend on the order tasks finished.
    With ``keep_current`` a file that already holds these rows, of this study's version, is left
    as it is (bytes and time), so that a rerun with nothing to run changes nothing that make or a
    reader would see as new.
    """
    order = [t.task_id for t in study.tasks()]
    missing = [t for t in order if t not in parts]
    if missing:
        tasks = "1 task has" if len(missing) == 1 else f"{len(missing)} tasks have"
        raise StudyError(f"{out_dir}: cannot assemble, {tasks} no part file: {missing[:3]}")
    meta = study_metadata(study)
    out_dir = Path(out_dir)
    written = []
    for i, (name, columns) in enumerate(
        [
            ("runs", run_columns(study.gripper)),
            ("generations", GENERATION_COLUMNS),
            ("pareto", pareto_columns(study.gripper)),
        ]
    ):
        if name == "pareto" and not any(r.problem.n_obj > 1 for r in study.runs):
            continue
        frames = [parts[t][i] for t in order if len(parts[t][i])]
        frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=columns)
        frame = typed(frame, columns)
        path = out_dir / f"{name}.parquet"
        if not (keep_current and _holds(path, frame, meta)):
            write_parquet_atomic(path, frame, meta)
        written.append(path)
    return written


def _holds(path: Path, frame: pd.DataFrame, meta: dict[str, str]) -> bool:
    """True if the parquet file ``path`` holds ``frame``'s rows and schema, of the study version and
    gripper in ``meta`` (the tool's version and commit in it may be older: the rows are the same)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception:  # noqa: BLE001 - missing or unreadable: written again
        return False
    stored = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    keys = ("tendon.study", "tendon.study_sha256", "tendon.gripper_sha256")
    if any(stored.get(k) != meta.get(k) for k in keys):
        return False
    return table.equals(pa.Table.from_pandas(frame, preserve_index=False))
