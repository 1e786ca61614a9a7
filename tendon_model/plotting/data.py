"""Loading stored study results and checking them against the schema of ``results/README.md``.

Every check happens before anything is drawn: a study without results, or a
file missing a column a figure needs, stops the command with a message naming
the study, the file and the column, and no figure is written.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..gripper import VARIABLES
from ..studies.storage import (
    RESULT_COLUMNS,
    ResultsError,
    check_one_version,
    common_setting,
    default_studies,
    read_results_table,
)

__all__ = [
    "REQUIRED_COLUMNS",
    "ResultsError",
    "StudyResults",
    "default_studies",
    "load_results",
]

REQUIRED_COLUMNS = RESULT_COLUMNS
"""Columns each results file must have: the study layer's schema, checked by its reader."""


@dataclass
class StudyResults:
    """The stored results of one or more studies, concatenated.

    Attributes
    ----------
    studies : tuple of str
        Study names (folder names under the results folder).
    runs : DataFrame
        ``runs.parquet`` rows of every study.
    generations, pareto : DataFrame or None
        None where no study has the file (the figures that need it are skipped).
    preset : str
        Gripper preset the runs used (``preset`` column), ``"paper"`` if absent.
    notes : list of str
        What was skipped or assumed while loading, for the command's output.
    """

    studies: tuple[str, ...]
    runs: pd.DataFrame
    generations: pd.DataFrame | None = None
    pareto: pd.DataFrame | None = None
    preset: str = "paper"
    notes: list[str] = field(default_factory=list)

    @property
    def ok_runs(self) -> pd.DataFrame:
        """Runs whose status is ``ok``."""
        return self.runs[self.runs["status"] == "ok"]

    def best_run(self) -> pd.Series:
        """Our best optimum: the highest ``fte_design`` among runs that keep contact over the stroke.

        Falls back to the highest ``fte_design`` of all ``ok`` runs (with a note) when
        no run keeps contact, so the figures still show what was found.

        Raises
        ------
        ResultsError
            No run has status ``ok``.
        """
        ok = self.ok_runs.dropna(subset=["fte_design"])
        if ok.empty:
            raise ResultsError(f"study {', '.join(self.studies)}: no run with status 'ok' in runs.parquet")
        contact = ok[ok["in_contact_stroke"].astype(bool)]
        if contact.empty:
            self.notes.append("no run keeps contact over the stroke: 'our best' is the best FTE regardless")
            contact = ok
        return contact.loc[contact["fte_design"].idxmax()]

    def best_design(self) -> np.ndarray:
        """Design vector (8,) of :meth:`best_run`, mm."""
        return self.best_run()[list(VARIABLES)].to_numpy(dtype=float)

    def best_label(self) -> str:
        """``"our best (<task_id>)"`` for legends and titles."""
        return f"our best ({self.best_run()['task_id']})"


def _concat(frames: list[pd.DataFrame]) -> pd.DataFrame:
    return pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]


def load_results(results: Path, studies: list[str] | None = None) -> StudyResults:
    """Load and check the stored results of ``studies`` (default: :func:`default_studies`).

    Parameters
    ----------
    results : Path
        The results folder (``results/``).
    studies : list of str, optional
        Study names; their rows are concatenated.

    Returns
    -------
    StudyResults

    Raises
    ------
    ResultsError
        A study has no ``runs.parquet`` or no rows, or a file misses a column.
    """
    results = Path(results)
    studies = list(studies) if studies else default_studies(results)
    runs, generations, pareto, notes = [], [], [], []
    for study in studies:
        folder = results / study
        check_one_version(folder, study)
        runs.append(read_results_table(folder / "runs.parquet", "runs", study))
        for kind, bucket in (("generations", generations), ("pareto", pareto)):
            path = folder / f"{kind}.parquet"
            if path.is_file():
                # an empty front is possible (no valid design); an empty history is not
                bucket.append(read_results_table(path, kind, study, allow_empty=kind == "pareto"))
            else:
                notes.append(f"study {study!r}: no {kind}.parquet")
    preset, _, _ = common_setting(dict(zip(studies, runs, strict=True)))
    runs_frame = _concat(runs)
    return StudyResults(
        studies=tuple(studies),
        runs=runs_frame,
        generations=_concat(generations) if generations else None,
        pareto=_concat(pareto) if pareto else None,
        preset=preset,
        notes=notes,
    )
