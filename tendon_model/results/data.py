"""Loading stored study results, checking them, and the gripper they were computed with.

Every check happens before anything is drawn or tabulated: a study without results, a file
missing a column a figure needs, or studies of different grippers stop the command with a
message naming the study, the file and the column, and no figure is written. The gripper (geometry,
route, design space, reference designs, design configuration) comes from the results files'
metadata (:class:`tendon_model.results.folder.StudyFolder`), never from a preset name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ResultsError
from ..model.gripper import Gripper
from .folder import StudyFolder
from .read import common_gripper, default_studies

__all__ = ["StudyResults", "load_results"]


@dataclass
class StudyResults:
    """The stored results of one or more studies, concatenated.

    Attributes
    ----------
    studies : tuple of str
        Study names (folder names under the results folder).
    gripper : Gripper
        The gripper every study's results were computed with (from the files' metadata).
    runs : DataFrame
        ``runs.parquet`` rows of every study; one design column per ``gripper.variable_names``.
    generations, pareto : DataFrame or None
        None where no study has the file (the figures that need it are skipped).
    notes : list of str
        What was skipped or assumed while loading, for the command's output.
    """

    studies: tuple[str, ...]
    gripper: Gripper
    runs: pd.DataFrame
    generations: pd.DataFrame | None = None
    pareto: pd.DataFrame | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def ok_runs(self) -> pd.DataFrame:
        """Runs whose status is ``ok``."""
        return self.runs[self.runs["status"] == "ok"]

    def study_objective(self) -> str:
        """The objective :meth:`best_run` is best by, if it is not the paper cost (whose figure the
        figures give as the FTE at q*); else ``""``."""
        try:
            best = self.best()
        except ResultsError:
            return ""
        return "" if best.figure == "paper_cost" or best.note else best.figure

    def best(self):
        """The :class:`~tendon_model.results.best.BestRun` of these runs (problems of different
        objectives: the highest FTE at q* among their bests, with a note)."""
        from .best import best_run

        return best_run(self.gripper, self.runs, f"study {', '.join(self.studies)}", several="fte")

    def best_run(self) -> pd.Series:
        """Our best optimum: the run of :func:`tendon_model.results.best.best_run`, the one rule
        ``tendon compare``, ``export`` and ``draw`` use (the feasible run with the best value of its
        problem's own objective); where the studies' problems are judged on different objectives,
        the highest FTE at q* among their bests (with a note).

        Falls back to the highest ``fte_design`` of all ``ok`` runs (with a note) when no run is
        feasible, so the figures still show what was found (the report says it is infeasible).

        Raises
        ------
        ResultsError
            No run has status ``ok``.
        """
        from ..errors import NoFeasibleRun

        try:
            best = self.best()
        except NoFeasibleRun:
            ok = self.ok_runs.dropna(subset=["fte_design"])
            if ok.empty:
                studies = ", ".join(self.studies)
                raise ResultsError(f"study {studies}: no run with status 'ok' in runs.parquet") from None
            note = "no run satisfies its study's hard constraints: 'our best' is an infeasible design"
            if note not in self.notes:
                self.notes.append(note)
            contact = ok[ok["in_contact_stroke"].astype(bool)]
            contact = contact if len(contact) else ok
            return contact.loc[contact["fte_design"].idxmax()]
        if best.note and best.note not in self.notes:
            self.notes.append(best.note)
        return best.row

    def best_design(self) -> np.ndarray:
        """Design vector ``(n_variables,)`` of :meth:`best_run`, in the order of ``gripper.variable_names``."""
        return self.best_run()[list(self.gripper.variable_names)].to_numpy(dtype=float)

    def best_label(self) -> str:
        """``"our best (<task_id>)"`` for legends and titles."""
        return f"our best ({self.best_run()['task_id']})"

    def reference_designs(self) -> dict[str, np.ndarray]:
        """Title -> design of every design the figures show side by side: the gripper's initial
        design, each of its named designs (``gripper.design_names``), and our best optimum."""
        g = self.gripper
        designs = {
            ("initial design" if name == "initial" else name): np.asarray(g.design(name)) for name in g.design_names
        }
        designs[f"our best: {self.best_run()['task_id']}"] = self.best_design()
        return designs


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
        With the gripper rebuilt from ``runs.parquet``'s metadata.

    Raises
    ------
    ResultsError
        A study has no ``runs.parquet`` or no rows, a file misses a column or carries no gripper,
        or the studies' grippers differ.
    """
    results = Path(results)
    studies = list(studies) if studies else default_studies(results)
    runs, generations, pareto, grippers, notes = [], [], [], {}, []
    for study in studies:
        folder = StudyFolder.open(results, study)
        folder.check_complete()
        runs.append(folder.runs)
        grippers[study] = folder.gripper
        for kind, bucket in (("generations", generations), ("pareto", pareto)):
            # an empty front is possible (no valid design); an empty history is not
            frame = getattr(folder, kind)
            if frame is not None:
                bucket.append(frame)
            else:
                notes.append(f"study {study!r}: no {kind}.parquet")
    gripper = common_gripper(grippers)
    return StudyResults(
        studies=tuple(studies),
        gripper=gripper,
        runs=_concat(runs),
        generations=_concat(generations) if generations else None,
        pareto=_concat(pareto) if pareto else None,
        notes=notes,
    )
