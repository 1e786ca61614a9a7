"""What plotting reads stored results with: the one seam between plotting and the study layer.

Plotting reads stored results only, with the study layer's own readers and checks (those
``tendon compare`` uses), and rebuilds the gripper from the files themselves: every results
file carries ``tendon.gripper`` (JSON of :meth:`tendon_model.Gripper.to_dict`) and
``tendon.gripper_sha256`` in its parquet metadata. Every name plotting needs from the study
layer is imported here and nowhere else:

* from :mod:`tendon_model.studies.storage`: ``ResultsError``, ``default_studies``,
  ``read_metadata``, ``read_results_table``, ``check_one_version``, ``stored_gripper``;
* from :mod:`tendon_model.studies.config`: ``LOCAL_ALGORITHMS``;
* from :mod:`tendon_model.studies.compare`: ``first_hits``, ``stored_targets``.

Issue 8 migrates the study layer while plotting is migrated on its own branch. Where the
study layer does not import at all (mid-migration), the stand-ins below take its place; they
follow the migration's spec (results files: a column per design variable, named after
``gripper.variable_names``; the gripper in the metadata). Once the study layer imports, the
real names are used, and a name it lacks is an ImportError here, not a silent fallback.
MERGE: delete the ``except ImportError`` branch and the stand-ins.

:func:`common_gripper` (one gripper shared by several studies, compared by sha256) stays
here: what plotting needs is the :class:`~tendon_model.Gripper` itself.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..gripper import Gripper

__all__ = [
    "KEY_COLUMNS",
    "LOCAL_ALGORITHMS",
    "ResultsError",
    "check_one_version",
    "common_gripper",
    "default_studies",
    "first_hits",
    "gripper_metadata",
    "read_metadata",
    "read_results_table",
    "result_columns",
    "stored_gripper",
    "stored_targets",
]

KEY_COLUMNS = ["study", "task_id", "algorithm", "seed"]
"""The columns that identify a run in every results table."""


def result_columns(kind: str, gripper: Gripper) -> list[str]:
    """The columns of an assembled results file of ``kind`` (``runs``, ``generations``, ``pareto``)
    for results of ``gripper``: the design columns are its variable names, in order."""
    variables = list(gripper.variable_names)
    if kind == "runs":
        return (
            KEY_COLUMNS
            + ["problem", "gripper", "options", "budget", "n_evals"]
            + variables
            + ["best_cost", "fte_design", "fte_min_stroke", "contact_min_stroke", "in_contact_stroke"]
            + ["wall_time_s", "status", "message"]
        )
    if kind == "generations":
        return KEY_COLUMNS + ["generation", "n_evals", "best_cost", "best_fte"]
    if kind == "pareto":
        return KEY_COLUMNS + variables + ["fte_design", "contact_margin"]
    raise ValueError(f"`kind` must be one of runs, generations, pareto; got {kind!r}")


def gripper_metadata(gripper: Gripper) -> dict[str, str]:
    """The two metadata keys that carry ``gripper`` in a results file."""
    return {"tendon.gripper": json.dumps(gripper.to_dict(), sort_keys=True), "tendon.gripper_sha256": gripper.sha256}


try:
    from ..studies import storage as _storage  # noqa: F401 - does the study layer import?
except ImportError:  # MERGE: delete from here ...
    _storage = None

if _storage is not None:
    from ..studies.compare import first_hits, stored_targets
    from ..studies.config import LOCAL_ALGORITHMS
    from ..studies.storage import (
        ResultsError,
        check_one_version,
        default_studies,
        read_metadata,
        read_results_table,
        stored_gripper,
    )
else:
    LOCAL_ALGORITHMS = ("slsqp",)
    """Local methods (one gradient run); multistart SLSQP counts as global (issue 8)."""

    DEFAULT_TARGETS = (0.70, 0.72, 0.74, 0.748)

    class ResultsError(ValueError):
        """Stored results are missing or do not follow the schema (exit status 2 on the command line)."""

    def read_metadata(path) -> dict[str, str]:
        """The ``tendon.*`` key-value metadata of a parquet file."""
        import pyarrow.parquet as pq

        meta = pq.read_schema(path).metadata or {}
        return {k.decode(): v.decode() for k, v in meta.items() if k.startswith(b"tendon.")}

    def stored_gripper(path) -> Gripper:
        """The gripper a results file was computed with, rebuilt from its metadata.

        Raises
        ------
        ResultsError
            The file carries no gripper, or not a valid one.
        """
        text = read_metadata(path).get("tendon.gripper")
        if text is None:
            raise ResultsError(f"{path} carries no gripper (metadata key tendon.gripper); re-run its study")
        try:
            return Gripper.from_dict(json.loads(text), source=f"{path}: tendon.gripper")
        except (json.JSONDecodeError, ValueError) as exc:
            raise ResultsError(f"{path}: the stored gripper is not valid: {exc}") from None

    def default_studies(results) -> list[str]:
        """``["all"]`` if ``results/all/runs.parquet`` exists, else every study folder with a runs.parquet."""
        results = Path(results)
        if (results / "all" / "runs.parquet").is_file():
            return ["all"]
        found = sorted(p.parent.name for p in results.glob("*/runs.parquet"))
        if not found:
            raise ResultsError(f"no study results in {results} (no <study>/runs.parquet); run `tendon study run` first")
        return found

    def read_results_table(path, kind: str, study: str, allow_empty: bool = False) -> pd.DataFrame:
        """Read an assembled results file and check its columns against its stored gripper's schema."""
        path = Path(path)
        if not path.is_file():
            parts = list((path.parent / "parts").glob("*.parquet"))
            if parts:
                raise ResultsError(
                    f"study {study!r} is incomplete: {path} not found but {len(parts)} part file(s) in "
                    f"{path.parent / 'parts'}; run `tendon study run` to finish it"
                )
            raise ResultsError(f"study {study!r} has no results: {path} not found; run `tendon study run` first")
        try:
            frame = pd.read_parquet(path)
        except Exception as exc:  # noqa: BLE001 - any reader failure is reported by file name
            raise ResultsError(f"study {study!r}: {path} is unreadable ({type(exc).__name__}: {exc})") from None
        try:
            gripper = stored_gripper(path)
        except ResultsError as exc:
            raise ResultsError(f"study {study!r}: {exc}") from None
        missing = [c for c in result_columns(kind, gripper) if c not in frame.columns]
        if missing:
            raise ResultsError(f"study {study!r}: {path} is missing column(s) {', '.join(missing)}")
        if frame.empty and not allow_empty:
            raise ResultsError(f"study {study!r}: {path} has no rows")
        return frame

    def check_one_version(folder, study: str) -> str:
        """The one study-file version (sha256) every table of a study folder belongs to."""
        versions: dict[str, list[str]] = {}
        for table in ("runs", "generations", "pareto"):
            path = Path(folder) / f"{table}.parquet"
            if path.is_file():
                sha = read_metadata(path).get("tendon.study_sha256")
                if sha is not None:
                    versions.setdefault(sha, []).append(path.name)
        if len(versions) > 1:
            listed = "; ".join(f"{sha[:12]}: {', '.join(names)}" for sha, names in versions.items())
            raise ResultsError(f"study {study!r}: {folder} mixes results of {len(versions)} versions ({listed})")
        return next(iter(versions), "unknown")

    def first_hits(gens: pd.DataFrame, target: float) -> pd.Series:
        """Per task: the cumulative evaluations at which ``best_fte`` first reaches ``target``."""
        hit = gens[gens["best_fte"] >= target]
        return hit.groupby("task_id")["n_evals"].min()

    def stored_targets(results) -> tuple[float, ...]:
        """The targets the stored ``compare.parquet`` used, else the comparison's defaults."""
        path = Path(results) / "compare.parquet"
        if path.is_file():
            stored = read_metadata(path).get("tendon.compare.targets")
            if stored:
                return tuple(json.loads(stored))
        return DEFAULT_TARGETS

    # MERGE: ... to here.


def common_gripper(grippers_by_study: dict[str, Gripper]) -> Gripper:
    """The one gripper (same sha256: geometry, route, design space and design configuration)
    that the results of all these studies were computed with.

    FTEs of different grippers or design configurations are different quantities: a figure that
    put them side by side would compare what cannot be compared.

    Raises
    ------
    ResultsError
        The studies differ; the message names each study's gripper and hash.
    """
    by_hash: dict[str, list[str]] = {}
    for study, gripper in grippers_by_study.items():
        by_hash.setdefault(gripper.sha256, []).append(study)
    if not by_hash:
        raise ResultsError("no studies given")
    if len(by_hash) > 1:
        first = {sha: grippers_by_study[names[0]] for sha, names in by_hash.items()}
        listed = "; ".join(
            f"{', '.join(names)}: gripper {first[sha].name!r} (sha256 {sha[:12]}, design configuration "
            f"{tuple(round(q, 4) for q in first[sha].design_q)} rad)"
            for sha, names in by_hash.items()
        )
        raise ResultsError(
            f"studies of different grippers or design configurations cannot be plotted together ({listed}); "
            "pick studies of one gripper with --study"
        )
    return next(iter(grippers_by_study.values()))
