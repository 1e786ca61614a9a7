"""Results on disk: part files per task, and the assembled study tables.

Layout and schemas are those of ``results/README.md``. A part file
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

import pandas as pd

from .._version import __version__
from ..errors import ResultsError
from ..io import atomic_path, git_commit, write_parquet_atomic, write_text_atomic
from ..model.gripper import Gripper, GripperError
from ..specs.study import Study, StudyError
from .records import TaskResult

__all__ = [
    "result_columns",
    "run_columns",
    "stored_gripper",
    "gripper_metadata",
    "ResultsError",
    "default_studies",
    "read_results_table",
    "GENERATION_COLUMNS",
    "pareto_columns",
    "study_metadata",
    "part_path",
    "checksum_path",
    "write_part",
    "restore_part",
    "PartScan",
    "read_part",
    "existing_parts",
    "assemble",
    "read_metadata",
    "ASSEMBLED_TABLES",
    "check_one_version",
    "common_gripper",
    "UNPOLISHED_COLUMNS",
]

_KEY = ["study", "task_id", "algorithm", "label", "seed"]
_RUN_HEAD = _KEY + ["problem", "objectives", "gripper", "options", "budget", "n_evals", "n_configurations"]
_RUN_TAIL = ["best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke"]
_RUN_TAIL += ["in_contact_stroke", "feasible"]
# the best design before the polish (the same as the final one where no polish ran)
_UNPOLISHED = ["best_cost", "fte_design", "fte_min_stroke", "fte_mean_stroke", "contact_min_stroke"]
_UNPOLISHED += ["in_contact_stroke", "feasible"]
UNPOLISHED_COLUMNS = {c: f"{c}_unpolished" for c in _UNPOLISHED}
"""Run column -> the column holding the same figure for the best design before the polish."""
_RUN_TAIL += ["polished", "n_evals_polish", *UNPOLISHED_COLUMNS.values()]
_RUN_TAIL += ["wall_time_s", "status", "message"]
GENERATION_COLUMNS = _KEY + ["generation", "n_evals", "best_cost", "best_fte", "best_objective", "n_feasible"]


def run_columns(gripper: Gripper) -> list[str]:
    """The columns of ``runs.parquet`` for a study of ``gripper``: one per design variable."""
    return _RUN_HEAD + list(gripper.variable_names) + _RUN_TAIL


def pareto_columns(gripper: Gripper) -> list[str]:
    return (
        _KEY
        + list(gripper.variable_names)
        + ["fte_design", "contact_margin", "fte_min_stroke", "contact_margin_stroke"]
    )


def result_columns(kind: str, gripper: Gripper) -> list[str]:
    """The columns of an assembled results file (``results/README.md``)."""
    return {"runs": run_columns, "pareto": pareto_columns}.get(kind, lambda g: GENERATION_COLUMNS)(gripper)


_INT_COLUMNS = {"seed", "budget", "n_evals", "n_configurations", "generation", "n_feasible", "n_evals_polish"}
_BOOL_COLUMNS = {"in_contact_stroke", "feasible", "polished", "in_contact_stroke_unpolished", "feasible_unpolished"}
_STR_COLUMNS = {"study", "task_id", "algorithm", "label", "problem", "objectives", "gripper", "options"}
_STR_COLUMNS |= {"status", "message"}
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


def gripper_metadata(gripper: Gripper) -> dict[str, str]:
    """The two metadata keys that carry the complete gripper in every results file."""
    return {"tendon.gripper": json.dumps(gripper.to_dict(), sort_keys=True), "tendon.gripper_sha256": gripper.sha256}


def read_metadata(path) -> dict[str, str]:
    """The ``tendon.*`` key-value metadata of a parquet file.

    Raises
    ------
    ResultsError
        The file is missing, truncated or damaged; the message names it and says how to remake it.
    """
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(path).metadata or {}
    except Exception as exc:  # noqa: BLE001 - any reader failure is reported by file name
        raise _damaged(path, exc) from None
    return {k.decode(): v.decode() for k, v in meta.items() if k.startswith(b"tendon.")}


def _damaged(path, exc: BaseException) -> ResultsError:
    """The error for a stored table that pyarrow cannot read: which file, and how to remake it."""
    path = Path(path)
    if isinstance(exc, FileNotFoundError):
        return ResultsError(f"{path} not found")
    if path.stem in ASSEMBLED_TABLES:
        remake = (
            f"run `tendon study run` on the study file of {path.parent.name!r} again: it reassembles "
            f"the tables from {path.parent / 'parts'} (and reruns the tasks whose part is missing)"
        )
    else:
        remake = "delete it and run the command that writes it again (results/README.md lists them)"
    reason = " ".join(str(exc).split())[:200]
    return ResultsError(
        f"{path} is damaged or truncated, not a readable parquet file ({type(exc).__name__}: {reason}); {remake}"
    )


ASSEMBLED_TABLES = ("runs", "generations", "pareto")
"""The tables :func:`assemble` writes into a study folder (``<name>.parquet``)."""


def stored_gripper(path) -> Gripper:
    """The complete gripper a results file was made with, from its metadata (``tendon.gripper``).

    Raises
    ------
    ResultsError
        The file has no gripper in its metadata (made by another version of the tool) or an
        invalid one; the message names the file.
    """
    meta = read_metadata(path)
    if "tendon.gripper" not in meta:
        raise ResultsError(
            f"{path} carries no gripper (metadata key tendon.gripper; written by an older version of tendon?); "
            "run its study again"
        )
    try:
        return Gripper.from_dict(json.loads(meta["tendon.gripper"]), source=f"{path} (metadata)")
    except (GripperError, ValueError) as exc:
        raise ResultsError(str(exc)) from None


def default_studies(results) -> list[str]:
    """``["all"]`` if ``results/all/runs.parquet`` exists, else every study folder with a runs.parquet.

    Raises
    ------
    ResultsError
        No folder under ``results`` holds a ``runs.parquet``.
    """
    results = Path(results)
    if (results / "all" / "runs.parquet").is_file():
        return ["all"]
    found = sorted(p.parent.name for p in results.glob("*/runs.parquet"))
    if not found:
        raise ResultsError(f"no study results in {results} (no <study>/runs.parquet); run `tendon study run` first")
    return found


def read_results_table(path, kind: str, study: str, allow_empty: bool = False) -> pd.DataFrame:
    """Read an assembled results file and check it against :func:`result_columns`.

    Raises
    ------
    ResultsError
        The file is missing, unreadable, misses columns, or has no rows (unless ``allow_empty``);
        the message names the study, the file and what is wrong.
    """
    path = Path(path)
    if not path.is_file():
        parts = list((path.parent / "parts").glob("*.parquet"))
        if parts:
            raise ResultsError(
                f"study {study!r} is incomplete: {path} not found but {len(parts)} part file(s) in "
                f"{path.parent / 'parts'} (a run is in progress or was interrupted); "
                "run `tendon study run` to finish it"
            )
        raise ResultsError(f"study {study!r} has no results: {path} not found; run `tendon study run` first")
    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # noqa: BLE001 - any reader failure is reported by file name
        raise ResultsError(f"study {study!r}: {_damaged(path, exc)}") from None
    gripper = stored_gripper(path) if kind != "generations" else None
    missing = [c for c in result_columns(kind, gripper) if c not in frame.columns]
    if missing:
        raise ResultsError(f"study {study!r}: {path} is missing column(s) {', '.join(missing)}")
    if frame.empty and not allow_empty:
        raise ResultsError(f"study {study!r}: {path} has no rows")
    return frame


def check_one_version(folder, study: str) -> str:
    """Check that every stored table and part file of a study folder belongs to one version of
    its study file; return that version's sha256.

    Raises
    ------
    ResultsError
        Tables, or tables and part files, of different versions (an interrupted rerun of an
        edited study file): the message names the files.
    """
    folder = Path(folder)
    versions: dict[str, list[str]] = {}
    paths = [folder / f"{t}.parquet" for t in ASSEMBLED_TABLES] + sorted((folder / "parts").glob("*.parquet"))
    for path in paths:
        if path.is_file():
            try:
                sha = read_metadata(path).get("tendon.study_sha256")
            except Exception:  # noqa: BLE001 - unreadable parts are the runner's to report
                continue
            if sha is None:  # not written by a study run: the schema checks judge it
                continue
            versions.setdefault(sha, []).append(path.name if path.parent == folder else f"parts/{path.name}")
    if len(versions) > 1:
        listed = "; ".join(f"{sha[:12]}: {', '.join(names[:3])}" for sha, names in versions.items())
        raise ResultsError(
            f"study {study!r}: {folder} mixes results of {len(versions)} versions of the study file ({listed}); "
            "run `tendon study run` with the current file to finish it, or delete the folder"
        )
    return next(iter(versions), "unknown")


def common_gripper(grippers_by_study: dict[str, Gripper]) -> Gripper:
    """The one gripper (design configuration included) that all these studies share.

    FTEs of different grippers or design configurations are different quantities: a table or
    a figure that puts them side by side would compare what cannot be compared.

    Raises
    ------
    ResultsError
        The studies differ in gripper or design configuration; the message lists each study's.
    """
    settings: dict[str, tuple[Gripper, list[str]]] = {}
    for name, gripper in grippers_by_study.items():
        settings.setdefault(gripper.sha256, (gripper, []))[1].append(name)
    if len(settings) > 1:
        listed = "; ".join(
            f"{', '.join(names)}: gripper {g.name!r} ({g.sha256[:12]}), design configuration "
            + ", ".join(f"{n} = {v:.4f}" for n, v in zip(g.joint_names, g.design_q, strict=True))
            for g, names in settings.values()
        )
        raise ResultsError(
            f"studies of different grippers or design configurations cannot be compared in one table ({listed}); "
            "pick studies of one gripper with --study"
        )
    if not settings:
        raise ResultsError("no studies given")
    return next(iter(settings.values()))[0]


def part_path(out_dir: Path, task_id: str) -> Path:
    return Path(out_dir) / "parts" / f"{task_id}.parquet"


def checksum_path(part: Path) -> Path:
    """The checksum file of a part file: ``<task_id>.parquet.sha256``."""
    part = Path(part)
    return part.with_name(part.name + ".sha256")


def _write_checksum(part: Path, data: bytes) -> None:
    # after the part, so a checksum never vouches for a part that is not there yet; a run
    # stopped between the two leaves a part without checksum, which the next run recomputes
    write_text_atomic(checksum_path(part), f"{hashlib.sha256(data).hexdigest()}  {Path(part).name}\n")


def _typed(frame: pd.DataFrame, columns: list[str]) -> pd.DataFrame:
    frame = frame.reindex(columns=columns)
    for c in columns:
        if c in _INT_COLUMNS:
            frame[c] = frame[c].astype("int64")
        elif c in _STR_COLUMNS:
            frame[c] = frame[c].astype(str)
        elif c in _BOOL_COLUMNS:
            frame[c] = frame[c].astype(bool)
        else:
            frame[c] = frame[c].astype("float64")
    return frame


def _rows(rows: list[dict], key: dict, columns: list[str]) -> list[list]:
    return [[{**key, **r}[c] for c in columns] for r in rows]


def write_part(out_dir: Path, study: Study, result: TaskResult) -> Path:
    """Write one finished task's part file, then its checksum file, atomically; return its path."""
    run = result.run
    key = {k: run[k] for k in _KEY}
    meta = study_metadata(study)
    meta[_PART_GENERATIONS] = json.dumps(_rows(result.generations, key, GENERATION_COLUMNS))
    meta[_PART_PARETO] = json.dumps(_rows(result.pareto, key, pareto_columns(study.gripper)))
    frame = _typed(pd.DataFrame([run]), run_columns(study.gripper))
    path = write_parquet_atomic(part_path(out_dir, run["task_id"]), frame, meta)
    _write_checksum(path, path.read_bytes())
    return path


def restore_part(path: Path, data: bytes) -> Path:
    """Write a part file's bytes (kept from :class:`PartScan` or :func:`verified_bytes`) and
    its checksum again, atomically: for a part deleted during a run."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)
    _write_checksum(path, data)
    return Path(path)


class PartDamaged(StudyError):
    """A part file's bytes are not vouched for by its checksum file: its task must run again."""


class ForeignPart(StudyError):
    """A part file of another study, or of another version of the study file."""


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
            f"{path}: part file of another study or another version of {study.path} "
            f"(study {meta.get('tendon.study')!r}, sha256 {str(meta.get('tendon.study_sha256'))[:12]}, "
            f"expected {study.name!r}, {study.sha256[:12]}); {hint}"
        )
    try:
        if list(run.columns) != run_columns(study.gripper) or len(run) != 1 or run["task_id"].iloc[0] != path.stem:
            raise ValueError("not one runs row of this task")
        gens = pd.DataFrame(json.loads(meta[_PART_GENERATIONS]), columns=GENERATION_COLUMNS)
        pareto = pd.DataFrame(json.loads(meta[_PART_PARETO]), columns=pareto_columns(study.gripper))
    except (KeyError, ValueError, TypeError) as exc:
        raise StudyError(f"{path}: malformed part file ({exc}); {hint}") from None
    return run, _typed(gens, GENERATION_COLUMNS), _typed(pareto, pareto_columns(study.gripper))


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
        scan.parts[path.stem] = read_part(path, study, data)
        scan.data[path.stem] = data
    return scan


def assemble(out_dir: Path, study: Study, parts: dict[str, tuple]) -> list[Path]:
    """Write ``runs.parquet``, ``generations.parquet`` and (NSGA-II) ``pareto.parquet`` atomically.

    Rows follow the study's task order, so the files do not depend on the order tasks finished.
    """
    order = [t.task_id for t in study.tasks()]
    missing = [t for t in order if t not in parts]
    if missing:
        raise StudyError(f"{out_dir}: cannot assemble, {len(missing)} tasks have no part file: {missing[:3]}")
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
        frame = _typed(frame, columns)
        written.append(write_parquet_atomic(out_dir / f"{name}.parquet", frame, meta))
    return written
